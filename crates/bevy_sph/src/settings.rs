//! The plugin's settings as `Reflect` resources: [`SphSettings`] and [`SphGravity`] (pause
//! and single step are the clock's, [`crate::clock`]).

use bevy::prelude::*;
use sph::error::ValidationError;
use sph::guards::{DEFAULT_MAX_SEPARATION_SPEED, StepGuards};
use sph::settings::{Aabb, SimulationSettings, SolverSettings};

/// Which pressure solver runs: the core's [`SolverKind`] (reflectable through the core's
/// `bevy_reflect` feature).
pub use sph::settings::SolverKind;

/// Where the fluid is stepped: the core's [`Backend`] (`cpu`, `gpu` or `auto`; see
/// [`crate::gpu`]).
pub use sph::settings::Backend;

/// The smoothing kernel: the core's [`KernelKind`].
pub use sph::kernel::KernelKind;
/// How the substeps inside a fixed step are chosen: the core's [`TimeStepMode`].
pub use sph::settings::TimeStepMode;
/// How viscosity is modelled: the core's [`ViscosityModel`].
pub use sph::settings::ViscosityModel;

/// Everything that defines the fluid and its numerics, in the core's own types: the solver
/// is the core's [`SolverSettings`] (its kind and parameters), the kernel, viscosity model and
/// step control the core's enums, so an inspector edits exactly what the core runs. It is
/// [`SimulationSettings`] without gravity (that is [`SphGravity`]) and with the step guard.
///
/// Changes are applied at the next fixed step; invalid values are refused (the previous ones
/// stay in force) and the reason is kept in [`crate::FluidParticles::settings_error`]. The
/// particle radius applies when the fluid is reset.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct SphSettings {
    /// Pressure solver and its parameters (`SolverKind::default_settings()` gives one kind's
    /// defaults).
    pub solver: SolverSettings,
    /// Smoothing kernel.
    pub kernel: KernelKind,
    /// Particle radius r (m); spacing 2r. Applies on reset.
    pub particle_radius: f32,
    /// Support radius h / r.
    pub support_factor: f32,
    /// Rest density (kg/m³).
    pub rest_density: f32,
    /// Viscosity model.
    pub viscosity: ViscosityModel,
    /// Kinematic viscosity ν (m²/s).
    pub kinematic_viscosity: f32,
    /// Substep control.
    pub time_step: TimeStepMode,
    /// Most fluid particles (emitters stop at it).
    pub max_particles: usize,
    /// Particles leaving this box are removed.
    pub domain: Aabb,
    /// Most substeps per fixed step.
    pub max_substeps: u32,
    /// Step guard: the most speed the pressure solve may give a particle (m/s);
    /// `f32::INFINITY` turns it off. 10 m/s by default; a game that spawns fluid into a
    /// collider sets it to its own flow speed. See [`sph::guards`].
    pub max_separation_speed: f32,
    /// Where the fluid is stepped: `Auto` (the default) takes the GPU on a hardware adapter
    /// when the scene runs there, `Gpu` asks for it (and reports why not, in
    /// [`crate::FluidParticles::backend_error`]), `Cpu` never uses it. See [`crate::gpu`].
    pub backend: Backend,
}

impl Default for SphSettings {
    fn default() -> Self {
        Self::from_core(&SimulationSettings::default())
    }
}

impl SphSettings {
    /// The core settings these stand for, with gravity `gravity`.
    pub fn to_core(&self, gravity: Vec3) -> SimulationSettings {
        SimulationSettings {
            particle_radius: self.particle_radius,
            support_factor: self.support_factor,
            rest_density: self.rest_density,
            kinematic_viscosity: self.kinematic_viscosity,
            viscosity: self.viscosity,
            gravity,
            kernel: self.kernel,
            solver: self.solver,
            time_step: self.time_step,
            max_particles: self.max_particles,
            domain: self.domain,
            max_substeps: self.max_substeps,
            backend: self.backend,
        }
    }

    /// The plugin's view of core settings (gravity is kept separately in [`SphGravity`]; the
    /// step guard at its default).
    pub fn from_core(s: &SimulationSettings) -> Self {
        Self {
            solver: s.solver,
            kernel: s.kernel,
            particle_radius: s.particle_radius,
            support_factor: s.support_factor,
            rest_density: s.rest_density,
            viscosity: s.viscosity,
            kinematic_viscosity: s.kinematic_viscosity,
            time_step: s.time_step,
            max_particles: s.max_particles,
            domain: s.domain,
            max_substeps: s.max_substeps,
            max_separation_speed: DEFAULT_MAX_SEPARATION_SPEED,
            backend: s.backend,
        }
    }

    /// The kind of the solver in force.
    pub fn solver_kind(&self) -> SolverKind {
        self.solver.kind()
    }

    /// Switches to the solver of `kind` with its default parameters; keeps the parameters in
    /// force if it is already that kind.
    pub fn set_solver_kind(&mut self, kind: SolverKind) {
        if self.solver.kind() != kind {
            self.solver = kind.default_settings();
        }
    }

    /// Makes `solver` the solver (with its parameters) and `time_step` the substep control,
    /// keeping everything else: how a measured preset ([`sph::presets::Preset`]) is applied.
    pub fn set_numerics(&mut self, solver: SolverSettings, time_step: TimeStepMode) {
        self.solver = solver;
        self.time_step = time_step;
    }

    /// The step guards these stand for.
    pub fn guards(&self) -> StepGuards {
        StepGuards {
            max_separation_speed: self.max_separation_speed,
        }
    }

    /// Checks these settings (with the given gravity) without applying them.
    pub fn validate(&self, gravity: Vec3) -> Result<(), ValidationError> {
        self.to_core(gravity).validate()?;
        self.guards().validate("")
    }
}

/// Gravity acting on the fluid (m/s²).
#[derive(Resource, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Resource)]
pub struct SphGravity(pub Vec3);

impl Default for SphGravity {
    fn default() -> Self {
        Self(Vec3::new(0.0, -9.81, 0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_round_trip_through_the_core() {
        for solver in [
            SolverSettings::MULLER_DEFAULT,
            SolverSettings::WCSPH_DEFAULT,
            SolverSettings::DFSPH_DEFAULT,
        ] {
            let core = SimulationSettings {
                solver,
                ..Default::default()
            };
            let plugin = SphSettings::from_core(&core);
            assert_eq!(plugin.to_core(core.gravity), core);
        }
        let mut s = SphSettings::default();
        assert_eq!(s.solver_kind(), SolverKind::Dfsph);
        s.solver = SolverSettings::dfsph(0.5);
        s.set_solver_kind(SolverKind::Dfsph);
        assert_eq!(
            s.solver,
            SolverSettings::dfsph(0.5),
            "the same kind keeps its parameters"
        );
        s.set_solver_kind(SolverKind::Wcsph);
        assert_eq!(s.solver, SolverSettings::WCSPH_DEFAULT);
    }

    #[test]
    fn numerics_are_replaced_and_the_rest_is_kept() {
        let mut s = SphSettings {
            particle_radius: 0.004,
            ..Default::default()
        };
        let solver = SolverSettings::Wcsph {
            stiffness: 2.0e4,
            exponent: 7.0,
        };
        let step = TimeStepMode::Fixed { dt: 2.5e-4 };
        s.set_numerics(solver, step);
        let core = s.to_core(Vec3::NEG_Y);
        assert_eq!((core.solver, core.time_step), (solver, step));
        assert_eq!(s.particle_radius, 0.004);
    }
}
