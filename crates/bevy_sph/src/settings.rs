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

/// Everything that defines the fluid and its numerics, flat so an inspector can show it.
///
/// Changes are applied at the next fixed step; invalid values are refused (the previous ones
/// stay in force) and the reason is kept in [`crate::FluidParticles::settings_error`]. The
/// particle radius applies when the fluid is reset.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct SphSettings {
    /// Pressure solver.
    pub solver: SolverKind,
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
    /// Müller 2003: gas constant k (m²/s²).
    pub gas_constant: f32,
    /// Müller 2003: keep negative pressures.
    pub negative_pressure: bool,
    /// WCSPH: stiffness B (Pa).
    pub stiffness: f32,
    /// WCSPH: exponent γ.
    pub exponent: f32,
    /// DFSPH: density tolerance (mean compression, %).
    pub max_density_error_pct: f32,
    /// DFSPH: fewest density iterations.
    pub min_iterations: u32,
    /// DFSPH: most density iterations.
    pub max_iterations: u32,
    /// DFSPH: run the divergence solve.
    pub divergence_solve: bool,
    /// DFSPH: divergence tolerance (%).
    pub max_divergence_error_pct: f32,
    /// DFSPH: most divergence iterations.
    pub max_divergence_iterations: u32,
    /// DFSPH: warm start.
    pub warm_start: bool,
    /// Substep control.
    pub time_step: TimeStepMode,
    /// Most fluid particles (emitters stop at it).
    pub max_particles: usize,
    /// Particles leaving this box are removed.
    pub domain_min: Vec3,
    /// Upper corner of the domain.
    pub domain_max: Vec3,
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
        let solver = match self.solver {
            SolverKind::Muller2003 => SolverSettings::Muller2003 {
                gas_constant: self.gas_constant,
                negative_pressure: self.negative_pressure,
            },
            SolverKind::Wcsph => SolverSettings::Wcsph {
                stiffness: self.stiffness,
                exponent: self.exponent,
            },
            SolverKind::Dfsph => SolverSettings::Dfsph {
                max_density_error_pct: self.max_density_error_pct,
                min_iterations: self.min_iterations,
                max_iterations: self.max_iterations,
                divergence_solve: self.divergence_solve,
                max_divergence_error_pct: self.max_divergence_error_pct,
                max_divergence_iterations: self.max_divergence_iterations,
                warm_start: self.warm_start,
            },
        };
        SimulationSettings {
            particle_radius: self.particle_radius,
            support_factor: self.support_factor,
            rest_density: self.rest_density,
            kinematic_viscosity: self.kinematic_viscosity,
            viscosity: self.viscosity,
            gravity,
            kernel: self.kernel,
            solver,
            time_step: self.time_step,
            max_particles: self.max_particles,
            domain: Aabb::new(self.domain_min, self.domain_max),
            max_substeps: self.max_substeps,
            backend: self.backend,
        }
    }

    /// The plugin's view of core settings (gravity is kept separately in [`SphGravity`]).
    pub fn from_core(s: &SimulationSettings) -> Self {
        // every solver's fields start at the core's defaults; the solver in force then
        // overwrites its own (and sets the choice)
        let mut out = Self {
            solver: SolverKind::Dfsph,
            kernel: s.kernel,
            particle_radius: s.particle_radius,
            support_factor: s.support_factor,
            rest_density: s.rest_density,
            viscosity: s.viscosity,
            kinematic_viscosity: s.kinematic_viscosity,
            // the solver fields are set by `absorb` below
            gas_constant: 0.0,
            negative_pressure: false,
            stiffness: 0.0,
            exponent: 0.0,
            max_density_error_pct: 0.0,
            min_iterations: 0,
            max_iterations: 0,
            divergence_solve: false,
            max_divergence_error_pct: 0.0,
            max_divergence_iterations: 0,
            warm_start: false,
            time_step: s.time_step,
            max_particles: s.max_particles,
            domain_min: s.domain.min,
            domain_max: s.domain.max,
            max_substeps: s.max_substeps,
            max_separation_speed: DEFAULT_MAX_SEPARATION_SPEED,
            backend: s.backend,
        };
        for solver in [
            SolverSettings::MULLER_DEFAULT,
            SolverSettings::WCSPH_DEFAULT,
            SolverSettings::DFSPH_DEFAULT,
            s.solver,
        ] {
            out.absorb(solver);
        }
        out
    }

    /// Copies the parameters of one solver in and makes it the chosen one.
    fn absorb(&mut self, solver: SolverSettings) {
        match solver {
            SolverSettings::Muller2003 {
                gas_constant,
                negative_pressure,
            } => {
                self.solver = SolverKind::Muller2003;
                self.gas_constant = gas_constant;
                self.negative_pressure = negative_pressure;
            }
            SolverSettings::Wcsph {
                stiffness,
                exponent,
            } => {
                self.solver = SolverKind::Wcsph;
                self.stiffness = stiffness;
                self.exponent = exponent;
            }
            SolverSettings::Dfsph {
                max_density_error_pct,
                min_iterations,
                max_iterations,
                divergence_solve,
                max_divergence_error_pct,
                max_divergence_iterations,
                warm_start,
            } => {
                self.solver = SolverKind::Dfsph;
                self.max_density_error_pct = max_density_error_pct;
                self.min_iterations = min_iterations;
                self.max_iterations = max_iterations;
                self.divergence_solve = divergence_solve;
                self.max_divergence_error_pct = max_divergence_error_pct;
                self.max_divergence_iterations = max_divergence_iterations;
                self.warm_start = warm_start;
            }
        }
    }

    /// Makes `solver` the chosen solver (with its parameters) and `time_step` the substep
    /// control, keeping everything else, including the other solvers' parameters: how a
    /// measured preset ([`sph::presets::Preset`]) is applied.
    pub fn set_numerics(&mut self, solver: SolverSettings, time_step: TimeStepMode) {
        self.absorb(solver);
        self.time_step = SphSettings::from_core(&SimulationSettings {
            time_step,
            ..Default::default()
        })
        .time_step;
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
        // the fields of the solvers not in force hold the core's defaults
        let s = SphSettings::default();
        assert_eq!(s.solver, SolverKind::Dfsph);
        assert_eq!(
            (s.gas_constant, s.stiffness, s.exponent),
            (1000.0, 50_000.0, 7.0)
        );
    }

    #[test]
    fn numerics_are_replaced_and_the_rest_is_kept() {
        let mut s = SphSettings {
            gas_constant: 123.0,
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
        assert_eq!((s.gas_constant, s.particle_radius), (123.0, 0.004));
    }
}
