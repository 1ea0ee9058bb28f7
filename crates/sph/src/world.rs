//! The fluid world: particles, boundaries, colliders, emitters and the step that advances them.

use crate::boundary::{Boundaries, BoundaryId, BoundarySet};
use crate::collider::{Collider, resolve_particles};
use crate::effects::{Effect, EffectContext, EffectKind, EffectSpec, Effects, ExplicitViscosity};
use crate::emitter::{EmitterState, FluidBlock, KillVolume, NozzleEmitter};
use crate::error::ValidationError;
use crate::grid::CellGrid;
use crate::guards::{StepGuards, limit_separation, snapshot};
use crate::kernel::{CubicSpline, Kernel, KernelKind, MullerKernels, WendlandC2};
use crate::neighbors::{DensityFields, ListPlan, NeighborLists};
use crate::particles::Particles;
use crate::settings::{SimulationSettings, TimeStepMode, check};
use crate::solver::{Fields, PressureSolver, Solver, StepContext};
use crate::stats::{FrameStats, SOFT_MACH, StepStats};
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

/// A fluid simulation with no window and no engine around it.
///
/// ```
/// use sph::prelude::*;
/// let mut world = FluidWorld::new(SimulationSettings::default()).unwrap();
/// world.add_collider(Collider::tank(Vec3::ZERO, Vec3::splat(0.5), 0.1));
/// world.fill_block(&FluidBlock { min: Vec3::ZERO, max: Vec3::splat(0.2), velocity: Vec3::ZERO });
/// let frame = world.advance(1.0 / 60.0);
/// assert!(frame.substeps >= 1);
/// ```
#[derive(Debug, Clone)]
pub struct FluidWorld {
    settings: SimulationSettings,
    solver: Solver,
    /// Fluid particles (cell-sorted after every step).
    pub particles: Particles,
    /// Boundary particle sets.
    pub boundaries: Boundaries,
    /// Analytic colliders.
    pub colliders: Vec<Collider>,
    /// Emitters and their running state.
    pub emitters: Vec<EmitterState>,
    /// Kill volumes.
    pub kill_volumes: Vec<KillVolume>,
    /// Guards on the state of a step (see [`crate::guards`]).
    pub guards: StepGuards,
    grid: CellGrid,
    neighbors: NeighborLists,
    fields: Fields,
    order: Vec<u32>,
    remove_mask: Vec<bool>,
    effects: Effects,
    time: f64,
    steps: u64,
    fixed_remainder: f64,
    last: StepStats,
    last_frame: FrameStats,
}

impl FluidWorld {
    /// An empty world with these settings.
    pub fn new(settings: SimulationSettings) -> Result<Self, ValidationError> {
        settings.validate()?;
        Ok(Self {
            solver: Solver::from_settings(&settings.solver),
            grid: CellGrid::new(settings.support_radius()),
            settings,
            particles: Particles::default(),
            boundaries: Boundaries::default(),
            colliders: Vec::new(),
            emitters: Vec::new(),
            kill_volumes: Vec::new(),
            guards: StepGuards::default(),
            neighbors: NeighborLists::default(),
            fields: Fields::default(),
            order: Vec::new(),
            remove_mask: Vec::new(),
            effects: Effects::default(),
            time: 0.0,
            steps: 0,
            fixed_remainder: 0.0,
            last: StepStats::default(),
            last_frame: FrameStats::default(),
        })
    }

    /// The settings in force.
    pub fn settings(&self) -> &SimulationSettings {
        &self.settings
    }

    /// Replaces the settings. Invalid settings are refused and the old ones stay. The particle
    /// radius and support factor fix the particles' mass: changing them needs a fresh world
    /// (unless there are no particles yet).
    pub fn set_settings(&mut self, settings: SimulationSettings) -> Result<(), ValidationError> {
        settings.validate()?;
        if !self.particles.is_empty() {
            check(
                settings.particle_radius == self.settings.particle_radius,
                "particle_radius",
                "cannot change while particles exist: rebuild the scene to apply it",
            )?;
        }
        if settings.support_radius() != self.settings.support_radius() {
            self.grid.set_cell_size(settings.support_radius());
        }
        if settings.solver != self.settings.solver {
            self.solver = Solver::from_settings(&settings.solver);
        }
        self.settings = settings;
        Ok(())
    }

    /// The DFSPH solver in use (None for the other solvers), e.g. to pick its
    /// [`DfsphMethod`](crate::solver::DfsphMethod). A change of the solver settings replaces it
    /// with a fresh one.
    pub fn dfsph_mut(&mut self) -> Option<&mut crate::solver::Dfsph> {
        match &mut self.solver {
            Solver::Dfsph(d) => Some(d),
            _ => None,
        }
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken so far.
    pub fn step_count(&self) -> u64 {
        self.steps
    }

    /// Sets the simulated time (s) and the step count: for a host that continues here a run
    /// another executor stepped (the GPU backend's `write_to`), so the clock does not jump.
    pub fn set_clock(&mut self, time: f64, steps: u64) {
        self.time = time;
        self.steps = steps;
    }

    /// Statistics of the last substep.
    pub fn last_stats(&self) -> &StepStats {
        &self.last
    }

    /// Statistics of the last call of [`FluidWorld::advance`].
    pub fn last_frame(&self) -> &FrameStats {
        &self.last_frame
    }

    /// Number of fluid particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// True if there is no fluid.
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// Positions of the fluid particles.
    pub fn positions(&self) -> &[Vec3] {
        &self.particles.position
    }

    /// Velocities of the fluid particles.
    pub fn velocities(&self) -> &[Vec3] {
        &self.particles.velocity
    }

    /// Normalised densities ρ/ρ0 from the last step, one per particle (empty before the first step).
    pub fn densities(&self) -> &[f32] {
        let n = self.particles.len().min(self.fields.density.len());
        &self.fields.density[..n]
    }

    /// Pressures (Pa) from the last step.
    pub fn pressures(&self) -> &[f32] {
        let n = self.particles.len().min(self.fields.pressure.len());
        &self.fields.pressure[..n]
    }

    /// Room left in the particle budget.
    pub fn budget_left(&self) -> usize {
        self.settings
            .max_particles
            .saturating_sub(self.particles.len())
    }

    /// Adds one particle if the budget allows; returns its id.
    pub fn add_particle(&mut self, position: Vec3, velocity: Vec3) -> Option<u32> {
        if self.budget_left() == 0 {
            return None;
        }
        Some(self.particles.push(position, velocity))
    }

    /// Adds particles until the budget is full; returns how many were added.
    pub fn add_particles(&mut self, points: impl IntoIterator<Item = (Vec3, Vec3)>) -> usize {
        let mut added = 0;
        for (p, v) in points {
            if self.add_particle(p, v).is_none() {
                break;
            }
            added += 1;
        }
        added
    }

    /// Fills a block with fluid at rest density; returns how many particles were added.
    pub fn fill_block(&mut self, block: &FluidBlock) -> usize {
        let v = block.velocity;
        let pts = block.lattice(self.settings.particle_radius);
        self.add_particles(pts.into_iter().map(|p| (p, v)))
    }

    /// Removes every fluid particle.
    pub fn clear_fluid(&mut self) {
        self.particles.clear();
    }

    /// Adds a boundary particle set.
    pub fn add_boundary(&mut self, set: BoundarySet) -> BoundaryId {
        self.boundaries.add(set)
    }

    /// Adds an analytic collider; returns its index.
    pub fn add_collider(&mut self, collider: Collider) -> usize {
        self.colliders.push(collider);
        self.colliders.len() - 1
    }

    /// Adds an emitter; returns its index.
    pub fn add_emitter(&mut self, emitter: NozzleEmitter) -> usize {
        self.emitters.push(EmitterState::new(emitter));
        self.emitters.len() - 1
    }

    /// Fastest thing in the scene: fluid, emitters, kinematic boundaries, moving colliders (m/s).
    ///
    /// The fluid's speed is taken from the particles' current velocities, not from the last
    /// step's statistics, so particles added or velocities changed by the host since then
    /// limit the next step (a block added at 3 m/s to a resting pool must not be stepped with
    /// the resting pool's step). Non-finite velocities are left out: those particles are
    /// quarantined at the start of the next step (see [`StepStats::non_finite`]). A collider
    /// that spins counts with the speed of its farthest point (bounded colliders; a spinning
    /// plane counts with its linear velocity only).
    pub fn max_speed(&self) -> f32 {
        let fluid = self
            .particles
            .velocity
            .par_iter()
            .with_min_len(4096)
            .map(|v| {
                let v2 = v.length_squared();
                if v2.is_finite() { v2 } else { 0.0 }
            })
            .reduce(|| 0.0, f32::max)
            .sqrt();
        let emit = self
            .emitters
            .iter()
            .filter(|e| e.emitter.enabled)
            .map(|e| e.emitter.speed)
            .fold(0.0, f32::max);
        let coll = self
            .colliders
            .iter()
            .map(collider_speed)
            .fold(0.0, f32::max);
        fluid.max(emit).max(coll).max(self.boundaries.max_speed())
    }

    /// The step-size bounds of the current state with Courant number `cfl` (see
    /// [`StepLimits`]).
    pub fn step_limits(&self, cfl: f32) -> StepLimits {
        let d = self.settings.spacing();
        let v = self.max_speed() + self.settings.gravity.length() * 1.0e-3;
        let advective = cfl * d / v.max(1.0e-6);
        let acoustic = self
            .solver
            .sound_speed(self.settings.rest_density)
            .map_or(f32::INFINITY, |c| cfl * d / c.max(1.0e-6));
        // explicit viscosity (the settings' or an effect's) and boundary friction; the
        // implicit viscosity has no bound
        let viscous = self
            .base_viscosity()
            .map_or(f32::INFINITY, |v| v.step_limit(d))
            .min(self.effects.step_limit(d));
        StepLimits {
            advective,
            acoustic,
            viscous,
        }
    }

    /// The bounds that split a fixed step: [`FluidWorld::step_limits`] with the advective
    /// bound at Courant number [`FIXED_SPLIT_CFL`] and the acoustic one at 1.
    pub fn fixed_split_limits(&self) -> StepLimits {
        StepLimits {
            advective: self.step_limits(FIXED_SPLIT_CFL).advective,
            ..self.step_limits(1.0)
        }
    }

    /// Largest step the stability bounds allow with Courant number `cfl`: the smallest of
    /// [`StepLimits`].
    pub fn cfl_limit(&self, cfl: f32) -> f32 {
        self.step_limits(cfl).min()
    }

    /// Declares an effect (see [`crate::effects`]); it runs from the next step. Refused, with
    /// nothing changed, if its parameters are invalid, its kind is already declared, or it is
    /// a second bulk viscosity. A bulk viscosity effect replaces the settings' `viscosity`.
    pub fn add_effect(&mut self, effect: EffectSpec) -> Result<(), ValidationError> {
        let mut specs = self.effects.specs().to_vec();
        specs.push(effect);
        self.effects.set(specs)
    }

    /// Replaces the declared effects (validated as a list; on error the old ones stay).
    /// Effects whose parameters did not change keep their buffers.
    pub fn set_effects(&mut self, effects: Vec<EffectSpec>) -> Result<(), ValidationError> {
        self.effects.set(effects)
    }

    /// Removes the effect of this kind, and its buffers; returns it if it was declared.
    pub fn remove_effect(&mut self, kind: EffectKind) -> Option<EffectSpec> {
        let mut specs = self.effects.specs().to_vec();
        let k = specs.iter().position(|s| s.kind() == kind)?;
        let removed = specs.remove(k);
        self.effects
            .set(specs)
            .expect("a valid list stays valid without one of its entries");
        Some(removed)
    }

    /// Adds a force of the program's own (see [`crate::effects::custom`]); it runs from the
    /// next step with the acceleration effects. Refused if it has no name or the name is
    /// taken.
    pub fn add_custom_force(
        &mut self,
        force: impl crate::effects::custom::CustomForce,
    ) -> Result<(), ValidationError> {
        self.effects.add_custom(force)
    }

    /// Removes the custom force of this name; true if there was one.
    pub fn remove_custom_force(&mut self, name: &str) -> bool {
        self.effects.remove_custom(name)
    }

    /// The custom forces' names and their wall time in the last step (ms).
    pub fn custom_forces(&self) -> Vec<(String, f64)> {
        self.effects.custom()
    }

    /// The custom forces' names, in the order they were added (no allocation).
    pub fn custom_force_names(&self) -> impl Iterator<Item = &str> {
        self.effects.custom_names()
    }

    /// True if a custom force is added (the GPU backend refuses such a world by name).
    pub fn effects_have_custom_forces(&self) -> bool {
        self.effects.has_custom()
    }

    /// The declared effects, in order.
    pub fn effects(&self) -> &[EffectSpec] {
        self.effects.specs()
    }

    /// Bytes held in effect buffers (zero while no effect that needs one is declared).
    pub fn effect_memory_bytes(&self) -> usize {
        self.effects.memory_bytes()
    }

    /// The settings' explicit viscosity, if it is in force: its model is not `None`, ν > 0 and
    /// no bulk viscosity effect replaces it.
    pub fn base_viscosity(&self) -> Option<ExplicitViscosity> {
        if self.effects.declares_bulk_viscosity() {
            return None;
        }
        ExplicitViscosity::from_settings(self.settings.viscosity, self.settings.kinematic_viscosity)
    }

    /// Advances by `frame_time` seconds in substeps chosen by the time-step mode.
    pub fn advance(&mut self, frame_time: f32) -> FrameStats {
        on_pool(|| self.advance_here(frame_time))
    }

    fn advance_here(&mut self, frame_time: f32) -> FrameStats {
        let mut frame = FrameStats {
            dt_min: f32::INFINITY,
            ..Default::default()
        };
        if !(frame_time.is_finite() && frame_time > 0.0) {
            self.last_frame = frame;
            return frame;
        }
        let max_substeps = self.settings.max_substeps;
        // above this speed a compressible solver is too soft for the flow (FrameStats::too_soft)
        let soft_speed = self
            .solver
            .sound_speed(self.settings.rest_density)
            .map_or(f32::INFINITY, |c| SOFT_MACH * c);
        match self.settings.time_step {
            TimeStepMode::Fixed { dt } => {
                self.fixed_remainder += frame_time as f64;
                while self.fixed_remainder >= dt as f64 * (1.0 - 1.0e-6) {
                    if frame.substeps >= max_substeps {
                        frame.dropped = self.fixed_remainder;
                        self.fixed_remainder = 0.0;
                        break;
                    }
                    // guard: never move a particle more than half its diameter in one
                    // substep, nor take a step the explicit viscosity cannot stand
                    let limits = self.fixed_split_limits();
                    let limit = limits.min();
                    let parts = if dt > limit {
                        frame.fixed_step_splits += 1;
                        if limits.viscous <= limit {
                            frame.viscosity_limited += 1;
                        }
                        let wanted = (dt / limit).ceil();
                        if wanted > MAX_FIXED_SPLIT as f32 {
                            // the parts are still beyond the bound: say so
                            frame.cfl_clamped += 1;
                        }
                        wanted.min(MAX_FIXED_SPLIT as f32) as u32
                    } else {
                        1
                    };
                    for _ in 0..parts {
                        let s = self.step_here(dt / parts as f32);
                        record(&mut frame, &s, soft_speed);
                    }
                    self.fixed_remainder -= dt as f64;
                }
            }
            TimeStepMode::Cfl {
                cfl,
                dt_min,
                dt_max,
            } => {
                let mut remaining = frame_time as f64;
                while remaining > 1.0e-9 {
                    if frame.substeps >= max_substeps {
                        frame.dropped = remaining;
                        break;
                    }
                    let limits = self.step_limits(cfl);
                    let want = limits.min();
                    if want < dt_min {
                        frame.cfl_clamped += 1;
                    }
                    if limits.viscous <= want && want < dt_max {
                        frame.viscosity_limited += 1;
                    }
                    let dt = want.clamp(dt_min, dt_max) as f64;
                    let n = (remaining / dt).ceil().max(1.0);
                    let dt = (remaining / n) as f32;
                    let s = self.step_here(dt);
                    record(&mut frame, &s, soft_speed);
                    remaining -= dt as f64;
                }
            }
        }
        if frame.substeps == 0 {
            frame.dt_min = 0.0;
        }
        frame.last = self.last;
        self.last_frame = frame;
        frame
    }

    /// Takes one step of size `dt` (s). Non-finite or non-positive `dt` does nothing.
    pub fn step(&mut self, dt: f32) -> StepStats {
        on_pool(|| self.step_here(dt))
    }

    fn step_here(&mut self, dt: f32) -> StepStats {
        if !(dt.is_finite() && dt > 0.0) {
            return self.last;
        }
        let h = self.settings.support_radius();
        match self.settings.kernel {
            KernelKind::CubicSpline => self.step_with(CubicSpline::new(h), 0, dt),
            KernelKind::WendlandC2 => self.step_with(WendlandC2::new(h), 1, dt),
            KernelKind::Muller2003 => self.step_with(MullerKernels::new(h), 2, dt),
        }
    }

    fn step_with<K: Kernel>(&mut self, kernel: K, kernel_tag: u32, dt: f32) -> StepStats {
        let s = self.settings;
        let mut stats = StepStats {
            dt,
            ..Default::default()
        };
        let t_start = Instant::now();

        // moving parts, emitters, removal (kinematic boundary sets move at the end of the step)
        for c in &mut self.colliders {
            if c.linear_velocity != Vec3::ZERO || c.angular_velocity != Vec3::ZERO {
                c.advance(dt);
            }
        }
        let spacing = s.spacing();
        for e in &mut self.emitters {
            let room = s.max_particles.saturating_sub(self.particles.len());
            let particles = &mut self.particles;
            stats.emitted += e.emit(dt, spacing, room, |p, v| {
                particles.push(p, v);
            });
        }
        self.remove_particles(&mut stats);
        let t_emit = Instant::now();

        // neighbour search and densities
        let n = self.particles.len();
        // while the water rests the last build's candidates still hold every pair within h
        // (see `neighbors::LIST_SKIN`): no sort, no grid, no scan of the cells
        let h = kernel.support_radius();
        let plan = self
            .neighbors
            .plan(h, &self.particles.position, &self.boundaries);
        let reuse = plan == ListPlan::Reuse;
        // the three grids' cells: h, or h (1 + skin) for a build that keeps a skin
        let cell = h * plan.cell_factor();
        if self.grid.cell_size() != cell {
            self.grid.set_cell_size(cell);
        }
        self.boundaries.set_cell_factor(plan.cell_factor());
        if !reuse {
            self.grid
                .sort_order(&self.particles.position, &mut self.order);
            self.particles.permute(&self.order);
            self.grid.build_sorted(&self.particles.position);
        }
        // kinematic sets far from the fluid are left out (see `Boundaries`); the box is
        // only needed if there are some
        let fluid_box = self.boundaries.has_kinematic().then(|| {
            self.particles
                .position
                .par_iter()
                .with_min_len(4096)
                .fold(
                    || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                    |(lo, hi), &x| (lo.min(x), hi.max(x)),
                )
                .reduce(
                    || (Vec3::INFINITY, Vec3::NEG_INFINITY),
                    |a, b| (a.0.min(b.0), a.1.max(b.1)),
                )
        });
        stats.boundary_placed = self.boundaries.prepare_near(&kernel, kernel_tag, fluid_box);
        self.fields.resize(n);
        let volume = s.particle_volume();
        let out = DensityFields {
            density: &mut self.fields.density,
            gradient_sum: &mut self.fields.gradient_sum,
            gradient_square_sum: &mut self.fields.gradient_square_sum,
            boundary_gradient_sum: &mut self.fields.boundary_gradient_sum,
            boundary_motion_rate: &mut self.fields.boundary_motion_rate,
            neighbor_count: &mut self.fields.neighbor_count,
        };
        if reuse && stats.boundary_placed == 0 {
            stats.lists_reused = true;
            self.neighbors.rebuild_from_skin(
                &kernel,
                &self.particles.position,
                &self.boundaries,
                volume,
                out,
            );
        } else {
            if reuse {
                // the boundary changed after all: sort and build as usual
                self.grid
                    .sort_order(&self.particles.position, &mut self.order);
                self.particles.permute(&self.order);
                self.grid.build_sorted(&self.particles.position);
            }
            self.neighbors.build(
                &kernel,
                &self.particles.position,
                &self.grid,
                &self.boundaries,
                volume,
                out,
            );
        }
        if n > 0 {
            let (sum, max) = self
                .fields
                .density
                .par_iter()
                .map(|&r| ((r - 1.0).max(0.0) as f64, r - 1.0))
                .reduce(|| (0.0, f32::MIN), |a, b| (a.0 + b.0, a.1.max(b.1)));
            stats.density_error_avg = (sum / n as f64) as f32;
            stats.density_error_max = max;
            stats.mean_neighbors = self.neighbors.fluid_pairs() as f32 / n as f32;
        }
        stats.boundary_active = self.neighbors.boundary_active();

        let base_viscosity = self.base_viscosity();
        self.particles.carry_only(self.solver.carried_fields());
        let (position, velocity, carried) = self.particles.step_view();
        let mut ctx = StepContext {
            kernel,
            dt,
            rest_density: s.rest_density,
            volume,
            position,
            velocity,
            carried,
            neighbors: &self.neighbors,
            boundary: &self.boundaries,
            fields: &mut self.fields,
            stats: &mut stats,
        };
        // what the solves derive from the neighbour build (DFSPH's factors), timed with it
        self.solver.prepare(&mut ctx);
        let t_neighbors = Instant::now();
        // the separation-speed guard (crate::guards) watches both solves of DFSPH
        let separation = self
            .guards
            .limits_separation()
            .then_some(self.guards.max_separation_speed);
        let guard_divergence = separation.filter(|_| self.solver.has_divergence_solve());
        if guard_divergence.is_some() {
            snapshot(&mut ctx.fields.velocity_before, ctx.velocity);
        }
        self.solver.divergence(&mut ctx);
        if let Some(limit) = guard_divergence {
            ctx.stats.pressure_clamped +=
                limit_separation(&ctx.fields.velocity_before, ctx.velocity, limit);
        }
        let t_divergence = Instant::now();

        // gravity, the settings' viscosity and the declared effects (see crate::effects)
        let fields = &mut *ctx.fields;
        self.effects.run(
            &EffectContext {
                kernel,
                dt,
                rest_density: s.rest_density,
                volume,
                position: ctx.position,
                density: &fields.density,
                neighbors: ctx.neighbors,
                boundary: ctx.boundary,
            },
            base_viscosity,
            s.gravity,
            ctx.velocity,
            &mut fields.acceleration,
            ctx.stats,
        );
        let t_non_pressure = Instant::now();

        if separation.is_some() {
            snapshot(&mut ctx.fields.velocity_before, ctx.velocity);
        }
        self.solver.pressure(&mut ctx);
        if let Some(limit) = separation {
            ctx.stats.pressure_clamped +=
                limit_separation(&ctx.fields.velocity_before, ctx.velocity, limit);
        }
        let t_pressure = Instant::now();

        // integrate and collide
        self.particles
            .position
            .par_iter_mut()
            .with_min_len(1024)
            .zip(self.particles.velocity.par_iter())
            .for_each(|(x, v)| *x += *v * dt);
        // a solver's drift correction moves the particles without giving them its velocity
        let shift = std::mem::take(&mut self.fields.position_shift);
        if shift.len() == n {
            self.particles
                .position
                .par_iter_mut()
                .with_min_len(1024)
                .zip(shift.par_iter())
                .for_each(|(x, d)| *x += *d);
        }
        self.fields.position_shift = shift;
        self.fields.position_shift.clear();
        if !self.colliders.is_empty() {
            stats.collider_contacts = resolve_particles(
                &self.colliders,
                &mut self.particles.position,
                &mut self.particles.velocity,
                s.particle_radius,
            );
        }
        // kinematic boundary sets move last, as in SPlisHSPlasH: the solves saw the walls where
        // they were and predicted their motion over this dt from their velocity, so the next
        // step starts where they predicted even when dt changes. Moved at the start of the
        // step instead, a wall runs u·(dt_new − dt_old) into the water unforeseen whenever the
        // step grows (1.7 % mean compression in a cup jerked at 2 m/s when dt doubled).
        self.boundaries.advance_kinematic(dt);
        let (max_v2, v2_sum) = self
            .particles
            .velocity
            .par_iter()
            .map(|v| {
                let v2 = v.length_squared();
                (v2, v2 as f64)
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1 + b.1));
        let t_end = Instant::now();

        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        stats.times.emit_ms = ms(t_start, t_emit);
        stats.times.neighbors_ms = ms(t_emit, t_neighbors);
        stats.times.divergence_ms = ms(t_neighbors, t_divergence);
        stats.times.non_pressure_ms = ms(t_divergence, t_non_pressure);
        stats.times.pressure_ms = ms(t_non_pressure, t_pressure);
        stats.times.integrate_ms = ms(t_pressure, t_end);
        stats.max_speed = max_v2.sqrt();
        stats.kinetic_energy = 0.5 * s.particle_mass() as f64 * v2_sum;
        stats.fluid_particles = n;
        stats.boundary_particles = self.boundaries.particle_count();
        self.time += dt as f64;
        self.steps += 1;
        stats.time = self.time;
        self.last = stats;
        stats
    }

    /// Quarantines non-finite particles and removes those outside the domain or in kill volumes.
    fn remove_particles(&mut self, stats: &mut StepStats) {
        let domain = self.settings.domain;
        let kill = &self.kill_volumes;
        let p = &self.particles;
        self.remove_mask.clear();
        self.remove_mask.resize(p.len(), false);
        let (non_finite, removed) = self
            .remove_mask
            .par_iter_mut()
            .with_min_len(4096)
            .zip(p.position.par_iter().zip(p.velocity.par_iter()))
            .map(|(m, (x, v))| {
                if !(x.is_finite() && v.is_finite()) {
                    *m = true;
                    (1usize, 0usize)
                } else if !domain.contains(*x) || kill.iter().any(|k| k.region.contains(*x)) {
                    *m = true;
                    (0, 1)
                } else {
                    (0, 0)
                }
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if non_finite + removed > 0 {
            let mask = &self.remove_mask;
            self.particles.remove_where(|i| mask[i]);
        }
        stats.non_finite = non_finite;
        stats.removed = removed;
    }
}

/// Runs `f` on a worker of rayon's pool. A step is a few dozen parallel passes; called from a
/// thread outside the pool (a program's main thread, a Bevy task), each of them would be handed
/// to the pool and waited for through the kernel (two futex calls and a context switch per
/// pass, a fifth of a 2,000-particle substep on 2 cores); from a worker they split by work
/// stealing.
fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        f()
    } else {
        rayon::scope(|_| f())
    }
}

/// Largest stable viscous step in units of (2r)²/ν. Measured with DFSPH, the cubic kernel and
/// the standard viscosity: a resting block in a tank at r = 4 mm, ν = 0.01 m²/s stays at rest
/// at ν dt/(2r)² = 0.125 and blows up within 100 steps at 0.156; this keeps a margin.
pub const VISCOUS_NUMBER: f32 = 0.1;

/// The step-size bounds of a state (s): the smallest one limits the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// cfl · 2r / v_max: no particle moves more than `cfl` diameters.
    pub advective: f32,
    /// cfl · 2r / c for the compressible solvers (speed of sound c), else infinite.
    pub acoustic: f32,
    /// [`VISCOUS_NUMBER`] · (2r)² / ν for the explicit viscous terms in force (the settings'
    /// viscosity, a `Viscosity` or `BoundaryFriction` effect; the largest ν binds), else
    /// infinite (also with `ImplicitViscosity`, which needs no bound).
    pub viscous: f32,
}

impl StepLimits {
    /// The binding bound.
    pub fn min(&self) -> f32 {
        self.advective.min(self.acoustic).min(self.viscous)
    }
}

/// Courant number of the guard that splits fixed steps ([`TimeStepMode::Fixed`]): no particle
/// moves more than this many diameters in a part (the compressible solvers' sound crosses at
/// most one). At one diameter DFSPH threw 14 of 144 particles through a single-layer wall in
/// fixed 0.1 s steps without viscosity (`tests/tests/step_limits.rs`); it loses particles in
/// impacts from Courant 0.7 on (`docs/deep_water.md`, section 1).
pub const FIXED_SPLIT_CFL: f32 = 0.5;

/// Most parts a fixed step is split into (see [`TimeStepMode::Fixed`]); a step that would
/// need more is split into this many and counted in [`FrameStats::cfl_clamped`].
pub const MAX_FIXED_SPLIT: u32 = 1000;

/// Speed of a collider's fastest surface point: linear plus angular speed times the distance
/// from its position to the farthest corner of its bounding box (planes: linear only).
fn collider_speed(c: &Collider) -> f32 {
    let spin = c.angular_velocity.length();
    let reach = if spin > 0.0 {
        c.aabb().map_or(0.0, |(lo, hi)| {
            (lo - c.position)
                .abs()
                .max((hi - c.position).abs())
                .length()
        })
    } else {
        0.0
    };
    let speed = c.linear_velocity.length() + spin * reach;
    if speed.is_finite() { speed } else { 0.0 }
}

fn record(frame: &mut FrameStats, s: &StepStats, soft_speed: f32) {
    frame.substeps += 1;
    frame.too_soft += u32::from(s.max_speed > soft_speed);
    frame.density_error_avg_peak = frame.density_error_avg_peak.max(s.density_error_avg);
    frame.density_error_max_peak = frame.density_error_max_peak.max(s.density_error_max);
    frame.max_speed = frame.max_speed.max(s.max_speed);
    frame.solver_capped +=
        u32::from(s.pressure_hit_max_iterations || s.divergence_hit_max_iterations);
    frame.emitted += s.emitted;
    frame.boundary_active = frame.boundary_active.max(s.boundary_active);
    frame.boundary_placed += s.boundary_placed;
    frame.lists_reused += u32::from(s.lists_reused);
    frame.simulated += s.dt as f64;
    frame.dt_min = frame.dt_min.min(s.dt);
    frame.dt_max = frame.dt_max.max(s.dt);
    frame.pressure_iterations += s.pressure_iterations;
    frame.non_finite += s.non_finite;
    frame.pressure_clamped += s.pressure_clamped;
    frame.removed += s.removed;
    frame.times.accumulate(&s.times);
}
