//! Opt-in effects: what a scene asks for beyond pressure and gravity.
//!
//! | effect | module | kind | source |
//! | --- | --- | --- | --- |
//! | explicit viscosity (standard, Müller 2003 Laplacian) | [`viscosity`] | acceleration, step bound | Monaghan 2005; Müller et al. 2003 eq. 14 |
//! | implicit viscosity | [`implicit_viscosity`] | velocity solve, no step bound | Weiler et al. 2018 |
//! | XSPH velocity smoothing | [`xsph`] | acceleration | Monaghan 1989 |
//! | surface tension and adhesion | [`surface_tension`] | acceleration | Akinci, Akinci & Teschner 2013 |
//! | vorticity confinement | [`vorticity`] | acceleration | Fedkiw et al. 2001; Macklin & Müller 2013 |
//! | boundary friction | [`boundary_friction`] | acceleration, step bound | Akinci et al. 2012 |
//!
//! A scene declares effects with [`EffectSpec`] (`Scene::effects`), a program with
//! [`FluidWorld::add_effect`](crate::world::FluidWorld::add_effect). Each effect is one type
//! implementing [`Effect`]; the world keeps the declared ones in a list and, in each step,
//! after the divergence solve: fills the accelerations with gravity, lets every acceleration
//! effect add to them, applies them to the velocities, then runs the velocity effects
//! (implicit solves), then the pressure solve.
//!
//! **What is not declared costs nothing.** An effect's buffers are part of the effect: they
//! exist only once it is added (and are sized at its first step), and are freed when it is
//! removed. With no acceleration effect at all, gravity is added to the velocities directly
//! and the acceleration array is not touched. Each effect's wall time is recorded under its
//! kind in [`PhaseTimes::effect_ms`](crate::stats::PhaseTimes::effect_ms), and only effects
//! that ran are timed.
//!
//! **A program's own forces** ([`custom::CustomForce`], added with
//! [`FluidWorld::add_custom_force`](crate::world::FluidWorld::add_custom_force)) run beside
//! the acceleration effects and are timed the same way, under their own names.

pub mod boundary_friction;
pub mod custom;
pub mod implicit_viscosity;
pub mod spec;
pub mod surface_tension;
pub mod viscosity;
pub mod vorticity;
pub mod xsph;

pub use boundary_friction::BoundaryFriction;
pub use implicit_viscosity::ImplicitViscosity;
pub use spec::{EffectSpec, validate_list};
pub use surface_tension::SurfaceTension;
pub use viscosity::ExplicitViscosity;
pub use vorticity::VorticityConfinement;
pub use xsph::Xsph;

use crate::boundary::Boundaries;
use crate::kernel::Kernel;
use crate::neighbors::NeighborLists;
use crate::stats::StepStats;
use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Number of effect kinds (the length of [`PhaseTimes::effect_ms`](crate::stats::PhaseTimes::effect_ms)).
pub const EFFECT_KINDS: usize = 6;

/// The kinds of effect, one per module.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum EffectKind {
    /// Explicit viscosity (also the settings' `viscosity`).
    Viscosity,
    /// Implicit viscosity (Weiler et al. 2018).
    ImplicitViscosity,
    /// XSPH velocity smoothing.
    Xsph,
    /// Surface tension and adhesion (Akinci et al. 2013).
    SurfaceTension,
    /// Vorticity confinement.
    VorticityConfinement,
    /// Friction against boundary particles.
    BoundaryFriction,
}

impl EffectKind {
    /// All kinds, in the order of [`PhaseTimes::effect_ms`](crate::stats::PhaseTimes::effect_ms).
    pub const ALL: [EffectKind; EFFECT_KINDS] = [
        EffectKind::Viscosity,
        EffectKind::ImplicitViscosity,
        EffectKind::Xsph,
        EffectKind::SurfaceTension,
        EffectKind::VorticityConfinement,
        EffectKind::BoundaryFriction,
    ];

    /// Position in [`EffectKind::ALL`] and in the timing array.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            EffectKind::Viscosity => "Viscosity",
            EffectKind::ImplicitViscosity => "ImplicitViscosity",
            EffectKind::Xsph => "Xsph",
            EffectKind::SurfaceTension => "SurfaceTension",
            EffectKind::VorticityConfinement => "VorticityConfinement",
            EffectKind::BoundaryFriction => "BoundaryFriction",
        }
    }

    /// True for the two that model the fluid's bulk viscosity (at most one may be declared,
    /// and one that is declared replaces the settings' viscosity).
    pub fn is_bulk_viscosity(self) -> bool {
        matches!(self, EffectKind::Viscosity | EffectKind::ImplicitViscosity)
    }
}

/// What an effect sees during a step: the state after the neighbour search and the
/// divergence solve.
pub struct EffectContext<'a, K: Kernel> {
    /// The kernel.
    pub kernel: K,
    /// Step size (s).
    pub dt: f32,
    /// Rest density ρ0 (kg/m³).
    pub rest_density: f32,
    /// Rest volume of a fluid particle V = (2r)³ (m³); its mass is ρ0 V.
    pub volume: f32,
    /// Positions (cell-sorted, matching the neighbour lists).
    pub position: &'a [Vec3],
    /// Normalised densities ρ̂ = ρ/ρ0.
    pub density: &'a [f32],
    /// Neighbour lists with kernel gradients.
    pub neighbors: &'a NeighborLists,
    /// Boundary particles (positions, velocities, Akinci volumes Ψ).
    pub boundary: &'a Boundaries,
}

impl<K: Kernel> EffectContext<'_, K> {
    /// Number of fluid particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True if there is no fluid.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Mass of a fluid particle (kg).
    pub fn particle_mass(&self) -> f32 {
        self.rest_density * self.volume
    }
}

/// An opt-in effect: a non-pressure force, or a change of the velocities, with its own
/// buffers.
///
/// The methods are generic over the kernel (dispatched statically, as the solvers are), so
/// the world holds effects as the closed enum of this module's types rather than as trait
/// objects.
pub trait Effect {
    /// Which kind it is (for timing and the one-of-a-kind rule).
    fn kind(&self) -> EffectKind;

    /// True if [`Effect::accelerate`] does something.
    fn accelerates(&self) -> bool {
        false
    }

    /// Adds this effect's accelerations (m/s²) to `acceleration`, one per particle, from the
    /// velocities at the start of the step.
    fn accelerate<K: Kernel>(
        &mut self,
        _ctx: &EffectContext<'_, K>,
        _velocity: &[Vec3],
        _acceleration: &mut [Vec3],
    ) {
    }

    /// True if [`Effect::correct_velocities`] does something.
    fn corrects_velocities(&self) -> bool {
        false
    }

    /// Changes the velocities after the accelerations were applied and before the pressure
    /// solve (implicit effects); returns the solver iterations it took.
    fn correct_velocities<K: Kernel>(
        &mut self,
        _ctx: &EffectContext<'_, K>,
        _velocity: &mut [Vec3],
    ) -> u32 {
        0
    }

    /// Largest stable step (s) at lattice spacing `spacing`: infinite unless explicit.
    fn step_limit(&self, _spacing: f32) -> f32 {
        f32::INFINITY
    }

    /// Bytes held in buffers.
    fn memory_bytes(&self) -> usize {
        0
    }
}

/// An effect the world runs: one of this module's types.
#[derive(Debug, Clone)]
pub enum ActiveEffect {
    /// Explicit viscosity.
    Viscosity(ExplicitViscosity),
    /// Implicit viscosity.
    ImplicitViscosity(ImplicitViscosity),
    /// XSPH.
    Xsph(Xsph),
    /// Surface tension and adhesion.
    SurfaceTension(SurfaceTension),
    /// Vorticity confinement.
    VorticityConfinement(VorticityConfinement),
    /// Boundary friction.
    BoundaryFriction(BoundaryFriction),
}

macro_rules! dispatch {
    ($self:expr, $e:ident => $body:expr) => {
        match $self {
            ActiveEffect::Viscosity($e) => $body,
            ActiveEffect::ImplicitViscosity($e) => $body,
            ActiveEffect::Xsph($e) => $body,
            ActiveEffect::SurfaceTension($e) => $body,
            ActiveEffect::VorticityConfinement($e) => $body,
            ActiveEffect::BoundaryFriction($e) => $body,
        }
    };
}

impl ActiveEffect {
    /// The effect a spec declares (no buffers yet: they are sized at the first step).
    pub fn from_spec(spec: &EffectSpec) -> Self {
        match *spec {
            EffectSpec::Viscosity {
                model,
                kinematic_viscosity,
            } => ActiveEffect::Viscosity(ExplicitViscosity {
                model,
                kinematic_viscosity,
            }),
            EffectSpec::ImplicitViscosity {
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            } => ActiveEffect::ImplicitViscosity(ImplicitViscosity::new(
                kinematic_viscosity,
                boundary_viscosity,
                tolerance,
                max_iterations,
            )),
            EffectSpec::Xsph { factor } => ActiveEffect::Xsph(Xsph { factor }),
            EffectSpec::SurfaceTension {
                surface_tension,
                adhesion,
            } => ActiveEffect::SurfaceTension(SurfaceTension::new(surface_tension, adhesion)),
            EffectSpec::VorticityConfinement { strength } => {
                ActiveEffect::VorticityConfinement(VorticityConfinement::new(strength))
            }
            EffectSpec::BoundaryFriction {
                kinematic_viscosity,
            } => ActiveEffect::BoundaryFriction(BoundaryFriction {
                kinematic_viscosity,
            }),
        }
    }
}

impl Effect for ActiveEffect {
    fn kind(&self) -> EffectKind {
        dispatch!(self, e => e.kind())
    }
    fn accelerates(&self) -> bool {
        dispatch!(self, e => e.accelerates())
    }
    fn accelerate<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &[Vec3],
        acceleration: &mut [Vec3],
    ) {
        dispatch!(self, e => e.accelerate(ctx, velocity, acceleration))
    }
    fn corrects_velocities(&self) -> bool {
        dispatch!(self, e => e.corrects_velocities())
    }
    fn correct_velocities<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        velocity: &mut [Vec3],
    ) -> u32 {
        dispatch!(self, e => e.correct_velocities(ctx, velocity))
    }
    fn step_limit(&self, spacing: f32) -> f32 {
        dispatch!(self, e => e.step_limit(spacing))
    }
    fn memory_bytes(&self) -> usize {
        dispatch!(self, e => e.memory_bytes())
    }
}

/// The effects of a world: the declared specs, the effects that run for the active ones, and
/// the program's custom forces.
#[derive(Debug, Clone, Default)]
pub struct Effects {
    specs: Vec<EffectSpec>,
    running: Vec<(EffectSpec, ActiveEffect)>,
    custom: Vec<custom::CustomSlot>,
}

impl Effects {
    /// The declared effects, in order.
    pub fn specs(&self) -> &[EffectSpec] {
        &self.specs
    }

    /// True if nothing is declared.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// Replaces the list (validated first; on error nothing changes). Effects whose spec did
    /// not change keep their buffers.
    pub fn set(&mut self, specs: Vec<EffectSpec>) -> Result<(), crate::error::ValidationError> {
        validate_list(&specs, "effects")?;
        let mut old = std::mem::take(&mut self.running);
        for spec in specs.iter().filter(|s| s.is_active()) {
            // kinds are unique in a valid list: an unchanged spec keeps its effect
            match old.iter().position(|(s, _)| s == spec) {
                Some(k) => self.running.push(old.swap_remove(k)),
                None => self.running.push((*spec, ActiveEffect::from_spec(spec))),
            }
        }
        self.specs = specs;
        Ok(())
    }

    /// True if a bulk viscosity effect is declared (the settings' viscosity is then unused).
    pub fn declares_bulk_viscosity(&self) -> bool {
        self.specs.iter().any(|s| s.kind().is_bulk_viscosity())
    }

    /// The effects that run (the active ones), with their specs.
    pub fn running(&self) -> impl Iterator<Item = &ActiveEffect> {
        self.running.iter().map(|(_, e)| e)
    }

    /// Bytes held in effect buffers.
    pub fn memory_bytes(&self) -> usize {
        self.running().map(Effect::memory_bytes).sum()
    }

    /// Smallest step bound of the explicit effects and custom forces (s), infinite if none.
    pub fn step_limit(&self, spacing: f32) -> f32 {
        self.running()
            .map(|e| e.step_limit(spacing))
            .chain(self.custom.iter().map(|c| c.step_limit(spacing)))
            .fold(f32::INFINITY, f32::min)
    }

    /// Adds a custom force; refused if it has no name or its name is taken.
    pub fn add_custom(
        &mut self,
        force: impl custom::CustomForce,
    ) -> Result<(), crate::error::ValidationError> {
        let slot = custom::CustomSlot::new(force, &self.custom)?;
        self.custom.push(slot);
        Ok(())
    }

    /// Removes the custom force of this name; true if there was one.
    pub fn remove_custom(&mut self, name: &str) -> bool {
        let before = self.custom.len();
        self.custom.retain(|c| c.name != name);
        self.custom.len() != before
    }

    /// The custom forces' names and their wall time in the last step (ms), in the order they
    /// were added.
    pub fn custom(&self) -> Vec<(String, f64)> {
        self.custom
            .iter()
            .map(|c| (c.name.clone(), c.last_ms))
            .collect()
    }

    /// The custom forces' names, in the order they were added (no allocation).
    pub fn custom_names(&self) -> impl Iterator<Item = &str> {
        self.custom.iter().map(|c| c.name.as_str())
    }

    /// True if a custom force is added.
    pub fn has_custom(&self) -> bool {
        !self.custom.is_empty()
    }

    /// Runs the non-pressure part of a step: gravity, `base` (the settings' viscosity, if it
    /// is in force) and every effect. `acceleration` is scratch. Times go to `stats.times`.
    pub(crate) fn run<K: Kernel>(
        &mut self,
        ctx: &EffectContext<'_, K>,
        base: Option<ExplicitViscosity>,
        gravity: Vec3,
        velocity: &mut [Vec3],
        acceleration: &mut [Vec3],
        stats: &mut StepStats,
    ) {
        let dt = ctx.dt;
        let accelerating =
            base.is_some() || self.running().any(Effect::accelerates) || !self.custom.is_empty();
        if accelerating {
            acceleration
                .par_iter_mut()
                .with_min_len(1024)
                .for_each(|a| *a = gravity);
            if let Some(mut b) = base {
                let t = Instant::now();
                b.accelerate(ctx, velocity, acceleration);
                stats.times.effect_ms[EffectKind::Viscosity.index()] += ms_since(t);
            }
            for (_, e) in self.running.iter_mut().filter(|(_, e)| e.accelerates()) {
                let t = Instant::now();
                e.accelerate(ctx, velocity, acceleration);
                stats.times.effect_ms[e.kind().index()] += ms_since(t);
            }
            if !self.custom.is_empty() {
                let state = custom::ForceState {
                    dt,
                    rest_density: ctx.rest_density,
                    volume: ctx.volume,
                    position: ctx.position,
                    velocity,
                    density: ctx.density,
                    neighbors: ctx.neighbors,
                    boundary: ctx.boundary,
                };
                for c in &mut self.custom {
                    let t = Instant::now();
                    c.accelerate(&state, acceleration);
                    c.last_ms = ms_since(t);
                    stats.times.custom_ms += c.last_ms;
                }
            }
            velocity
                .par_iter_mut()
                .with_min_len(1024)
                .zip(acceleration.par_iter())
                .for_each(|(v, a)| *v += *a * dt);
        } else {
            let dv = gravity * dt;
            velocity
                .par_iter_mut()
                .with_min_len(1024)
                .for_each(|v| *v += dv);
        }
        for (_, e) in self
            .running
            .iter_mut()
            .filter(|(_, e)| e.corrects_velocities())
        {
            let t = Instant::now();
            stats.viscosity_iterations += e.correct_velocities(ctx, velocity);
            stats.times.effect_ms[e.kind().index()] += ms_since(t);
        }
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Resizes a per-particle buffer to `n` (allocation-free once its capacity suffices).
pub(crate) fn sized<T: Clone + Default>(buffer: &mut Vec<T>, n: usize) -> &mut [T] {
    buffer.resize(n, T::default());
    buffer
}

/// Bytes of a buffer's capacity.
pub(crate) fn bytes_of<T>(buffer: &Vec<T>) -> usize {
    buffer.capacity() * std::mem::size_of::<T>()
}
