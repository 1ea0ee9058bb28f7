//! Simulation settings: the numbers a user tunes, with validation that names the bad field.

use crate::error::ValidationError;
use crate::kernel::KernelKind;
use glam::Vec3;
use serde::{Deserialize, Serialize};

pub(crate) fn check(
    ok: bool,
    field: &str,
    reason: impl Into<String>,
) -> Result<(), ValidationError> {
    if ok {
        Ok(())
    } else {
        Err(ValidationError::new(field, reason))
    }
}

pub(crate) fn positive(value: f32, field: &str) -> Result<(), ValidationError> {
    check(
        value.is_finite() && value > 0.0,
        field,
        format!("must be a finite number > 0 (got {value})"),
    )
}

fn yes() -> bool {
    true
}

/// Which pressure solver: the one name of the solver families across the workspace (the
/// plugin's settings, the CLI, the suites, the benches and the app all use it).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum SolverKind {
    /// Müller, Charypar & Gross 2003, the report's solver: cheap, compressible.
    Muller2003,
    /// Weakly compressible SPH with the Tait equation (Becker & Teschner 2007).
    Wcsph,
    /// Divergence-free SPH (Bender & Koschier 2015): incompressible to a tolerance.
    #[default]
    Dfsph,
}

impl SolverKind {
    /// All three, from the report's to the most accurate.
    pub const ALL: [SolverKind; 3] = [SolverKind::Muller2003, SolverKind::Wcsph, SolverKind::Dfsph];

    /// Short name, as in scene files and JSON output: "Muller2003", "WCSPH" or "DFSPH".
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Muller2003 => "Muller2003",
            SolverKind::Wcsph => "WCSPH",
            SolverKind::Dfsph => "DFSPH",
        }
    }

    /// Name for people: "Müller 2003", "WCSPH" or "DFSPH".
    pub fn display_name(self) -> &'static str {
        match self {
            SolverKind::Muller2003 => "Müller 2003",
            SolverKind::Wcsph => "WCSPH",
            SolverKind::Dfsph => "DFSPH",
        }
    }

    /// Reads a solver name, case-insensitive: `muller2003` (also `muller`, `müller2003`,
    /// `mueller2003`), `wcsph` or `dfsph`.
    pub fn parse(name: &str) -> Option<Self> {
        match name.trim().to_lowercase().as_str() {
            "muller" | "muller2003" | "müller2003" | "müller" | "mueller2003" | "mueller" => {
                Some(SolverKind::Muller2003)
            }
            "wcsph" => Some(SolverKind::Wcsph),
            "dfsph" => Some(SolverKind::Dfsph),
            _ => None,
        }
    }

    /// The solver's default parameters ([`SolverSettings::MULLER_DEFAULT`],
    /// [`SolverSettings::WCSPH_DEFAULT`], [`SolverSettings::DFSPH_DEFAULT`]).
    pub fn default_settings(self) -> SolverSettings {
        match self {
            SolverKind::Muller2003 => SolverSettings::MULLER_DEFAULT,
            SolverKind::Wcsph => SolverSettings::WCSPH_DEFAULT,
            SolverKind::Dfsph => SolverSettings::DFSPH_DEFAULT,
        }
    }
}

impl std::fmt::Display for SolverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SolverKind {
    type Err = ValidationError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::parse(s).ok_or_else(|| {
            ValidationError::new(
                "solver",
                format!("unknown solver {s:?} (muller2003, wcsph or dfsph)"),
            )
        })
    }
}

/// Where a scene is stepped: the one switch between the two executors of a scene, the CPU
/// world ([`crate::world::FluidWorld`], the reference) and the GPU world (the `sph_gpu`
/// crate). The CPU world itself ignores it; the hosts (the `sph` CLI, the Bevy plugin, the
/// app) read it and choose.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum Backend {
    /// The CPU (rayon threads).
    #[serde(alias = "Cpu", alias = "CPU")]
    Cpu,
    /// The GPU (wgpu compute shaders); a host fails, or falls back to the CPU saying why, when
    /// there is no usable adapter or the scene asks for something the GPU does not implement.
    #[serde(alias = "Gpu", alias = "GPU")]
    Gpu,
    /// The GPU when the adapter is a real one (not a software driver such as lavapipe) and
    /// every effect of the scene is implemented there, otherwise the CPU.
    #[default]
    #[serde(alias = "Auto", alias = "AUTO")]
    Auto,
}

impl Backend {
    /// All three choices.
    pub const ALL: [Backend; 3] = [Backend::Cpu, Backend::Gpu, Backend::Auto];

    /// Short name, as in scene files, options and JSON output: "cpu", "gpu" or "auto".
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
            Backend::Auto => "auto",
        }
    }

    /// Reads a backend name, case-insensitive: `cpu`, `gpu` or `auto`.
    pub fn parse(name: &str) -> Option<Self> {
        match name.trim().to_lowercase().as_str() {
            "cpu" => Some(Backend::Cpu),
            "gpu" => Some(Backend::Gpu),
            "auto" => Some(Backend::Auto),
            _ => None,
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = ValidationError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Backend::parse(s).ok_or_else(|| {
            ValidationError::new(
                "backend",
                format!("unknown backend {s:?} (cpu, gpu or auto)"),
            )
        })
    }
}

/// The pressure solver and its parameters.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum SolverSettings {
    /// Müller, Charypar & Gross 2003, the report's solver: p = k (ρ − ρ0), symmetric pressure
    /// force −Σ m_j (p_i + p_j)/(2ρ_j) ∇W. Cheap, compressible.
    Muller2003 {
        /// Gas constant k (m²/s²): the speed of sound is √k.
        gas_constant: f32,
        /// Keep negative pressures (ρ < ρ0), as the paper and the report do. They give the
        /// fluid cohesion but pull particles into clumps, which jitter; `false` clamps them to
        /// zero.
        #[serde(default = "yes")]
        negative_pressure: bool,
    },
    /// Weakly compressible SPH with the Tait equation p = B((ρ/ρ0)^γ − 1) (Becker & Teschner
    /// 2007); negative pressures are clamped to zero.
    Wcsph {
        /// Stiffness B (Pa).
        stiffness: f32,
        /// Exponent γ (7 for water).
        exponent: f32,
    },
    /// Divergence-free SPH (Bender & Koschier 2015, 2017): a divergence solve on the velocity
    /// and a density solve on the predicted density, each iterated to a tolerance.
    Dfsph {
        /// Tolerance of the density solve: mean compression, in per cent.
        max_density_error_pct: f32,
        /// Fewest density iterations per step.
        min_iterations: u32,
        /// Most density iterations per step.
        max_iterations: u32,
        /// Run the divergence solve.
        divergence_solve: bool,
        /// Tolerance of the divergence solve: mean compression rate × dt, in per cent.
        max_divergence_error_pct: f32,
        /// Most divergence iterations per step.
        max_divergence_iterations: u32,
        /// Start each solve from the previous step's pressures.
        warm_start: bool,
    },
}

impl SolverSettings {
    /// The report's solver with a gas constant that keeps a 1 m deep pool within a few per cent.
    pub const MULLER_DEFAULT: SolverSettings = SolverSettings::Muller2003 {
        gas_constant: 1000.0,
        negative_pressure: true,
    };
    /// WCSPH with the stiffness used by the peer benchmark.
    pub const WCSPH_DEFAULT: SolverSettings = SolverSettings::Wcsph {
        stiffness: 50_000.0,
        exponent: 7.0,
    };
    /// DFSPH at SPlisHSPlasH's default tolerances (0.01 % density, 0.1 % divergence).
    pub const DFSPH_DEFAULT: SolverSettings = SolverSettings::Dfsph {
        max_density_error_pct: 0.01,
        min_iterations: 2,
        max_iterations: 100,
        divergence_solve: true,
        max_divergence_error_pct: 0.1,
        max_divergence_iterations: 100,
        warm_start: true,
    };

    /// [`DFSPH_DEFAULT`](Self::DFSPH_DEFAULT) with the density tolerance
    /// `max_density_error_pct` (mean compression, per cent).
    pub fn dfsph(max_density_error_pct: f32) -> Self {
        match Self::DFSPH_DEFAULT {
            SolverSettings::Dfsph {
                min_iterations,
                max_iterations,
                divergence_solve,
                max_divergence_error_pct,
                max_divergence_iterations,
                warm_start,
                ..
            } => SolverSettings::Dfsph {
                max_density_error_pct,
                min_iterations,
                max_iterations,
                divergence_solve,
                max_divergence_error_pct,
                max_divergence_iterations,
                warm_start,
            },
            other => other,
        }
    }

    /// Which solver these are the parameters of.
    pub fn kind(&self) -> SolverKind {
        match self {
            SolverSettings::Muller2003 { .. } => SolverKind::Muller2003,
            SolverSettings::Wcsph { .. } => SolverKind::Wcsph,
            SolverSettings::Dfsph { .. } => SolverKind::Dfsph,
        }
    }

    /// Short name: "Muller2003", "WCSPH" or "DFSPH" ([`SolverKind::name`]).
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ValidationError> {
        match *self {
            SolverSettings::Muller2003 { gas_constant, .. } => {
                positive(gas_constant, "solver.gas_constant")
            }
            SolverSettings::Wcsph {
                stiffness,
                exponent,
            } => {
                positive(stiffness, "solver.stiffness")?;
                check(
                    exponent.is_finite() && (1.0..=10.0).contains(&exponent),
                    "solver.exponent",
                    format!("must be in [1, 10] (got {exponent})"),
                )
            }
            SolverSettings::Dfsph {
                max_density_error_pct,
                min_iterations,
                max_iterations,
                max_divergence_error_pct,
                max_divergence_iterations,
                ..
            } => {
                positive(max_density_error_pct, "solver.max_density_error_pct")?;
                positive(max_divergence_error_pct, "solver.max_divergence_error_pct")?;
                check(
                    (1..=10_000).contains(&max_iterations),
                    "solver.max_iterations",
                    format!("must be in [1, 10000] (got {max_iterations})"),
                )?;
                check(
                    min_iterations <= max_iterations,
                    "solver.min_iterations",
                    format!("must not exceed max_iterations ({min_iterations} > {max_iterations})"),
                )?;
                check(
                    (1..=10_000).contains(&max_divergence_iterations),
                    "solver.max_divergence_iterations",
                    format!("must be in [1, 10000] (got {max_divergence_iterations})"),
                )
            }
        }
    }
}

/// How viscosity is modelled.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ViscosityModel {
    /// No viscosity.
    None,
    /// The "standard" SPH form 2(d+2) ν Σ V_j/ρ̂_j (v_ij·x_ij)/(|x_ij|²+0.01h²) ∇W_ij
    /// (Monaghan 2005; SPlisHSPlasH's `Standard`).
    #[default]
    Standard,
    /// The report's eq. 9: μ Σ m_j (v_j − v_i)/ρ_j ∇²W_visc (Müller 2003).
    MullerLaplacian,
}

/// How the step size is chosen.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TimeStepMode {
    /// Every substep has this size (s). If a particle would move more than half its diameter
    /// in a step ([`FIXED_SPLIT_CFL`](crate::world::FIXED_SPLIT_CFL)), a compressible solver's
    /// sound more than one, or the step is beyond the explicit-viscosity bound, the step is
    /// split, and the split is reported.
    Fixed {
        /// Step size (s).
        dt: f32,
    },
    /// dt = cfl · 2r / max speed (also bounded by the speed of sound for the compressible
    /// solvers), clamped to [dt_min, dt_max]; a frame is filled with as many substeps as needed.
    Cfl {
        /// Courant number λ (0.4 is SPlisHSPlasH's effective default).
        cfl: f32,
        /// Smallest step (s); if the CFL condition wants less, the step is clamped and that is reported.
        dt_min: f32,
        /// Largest step (s).
        dt_max: f32,
    },
}

impl Default for TimeStepMode {
    /// CFL-adaptive: λ = 0.4, steps in [10 µs, 5 ms].
    fn default() -> Self {
        TimeStepMode::Cfl {
            cfl: 0.4,
            dt_min: 1.0e-5,
            dt_max: 5.0e-3,
        }
    }
}

impl TimeStepMode {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ValidationError> {
        match *self {
            TimeStepMode::Fixed { dt } => {
                positive(dt, "time_step.dt")?;
                check(
                    dt <= 0.1,
                    "time_step.dt",
                    format!("must be at most 0.1 s (got {dt})"),
                )
            }
            TimeStepMode::Cfl {
                cfl,
                dt_min,
                dt_max,
            } => {
                positive(cfl, "time_step.cfl")?;
                check(
                    cfl <= 2.0,
                    "time_step.cfl",
                    format!("must be at most 2 (got {cfl})"),
                )?;
                positive(dt_min, "time_step.dt_min")?;
                positive(dt_max, "time_step.dt_max")?;
                check(
                    dt_min <= dt_max,
                    "time_step.dt_min",
                    format!("must not exceed dt_max ({dt_min} > {dt_max})"),
                )?;
                check(
                    dt_max <= 0.1,
                    "time_step.dt_max",
                    format!("must be at most 0.1 s (got {dt_max})"),
                )
            }
        }
    }
}

/// An axis-aligned box.
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box between two corners.
    pub const fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// True if `p` is inside (inclusive).
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Checks that the corners are finite and ordered.
    pub fn validate(&self, field: &str) -> Result<(), ValidationError> {
        check(
            self.min.is_finite() && self.max.is_finite(),
            field,
            "corners must be finite",
        )?;
        check(
            self.min.cmplt(self.max).all(),
            field,
            format!(
                "min {} must be below max {} on every axis",
                self.min, self.max
            ),
        )
    }
}

/// Everything that defines the fluid and its numerics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationSettings {
    /// Particle radius r (m); the lattice spacing is 2r, the particle mass ρ0 (2r)³.
    pub particle_radius: f32,
    /// Support radius h as a multiple of r (4 is the common choice: h = 2 spacings).
    pub support_factor: f32,
    /// Rest density ρ0 (kg/m³).
    pub rest_density: f32,
    /// Kinematic viscosity ν (m²/s).
    pub kinematic_viscosity: f32,
    /// Viscosity model.
    pub viscosity: ViscosityModel,
    /// Gravity (m/s²).
    pub gravity: Vec3,
    /// Smoothing kernel.
    pub kernel: KernelKind,
    /// Pressure solver.
    pub solver: SolverSettings,
    /// Step size control.
    pub time_step: TimeStepMode,
    /// Most fluid particles at once (emitters stop at it).
    pub max_particles: usize,
    /// Particles leaving this box are removed (recycled for emitters).
    pub domain: Aabb,
    /// Most substeps in one call of `advance` (protects the frame rate; excess time is dropped
    /// and reported).
    pub max_substeps: u32,
    /// Where the hosts step the scene ([`Backend`]; `auto` by default). The CPU world ignores
    /// it.
    pub backend: Backend,
}

/// The largest particle budget accepted (memory guard).
pub const MAX_PARTICLE_BUDGET: usize = 50_000_000;

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            particle_radius: 0.025,
            support_factor: 4.0,
            rest_density: 1000.0,
            kinematic_viscosity: 0.01,
            viscosity: ViscosityModel::Standard,
            gravity: Vec3::new(0.0, -9.81, 0.0),
            kernel: KernelKind::CubicSpline,
            solver: SolverSettings::DFSPH_DEFAULT,
            time_step: TimeStepMode::default(),
            max_particles: 100_000,
            domain: Aabb::new(Vec3::splat(-100.0), Vec3::splat(100.0)),
            max_substeps: 64,
            backend: Backend::Auto,
        }
    }
}

impl SimulationSettings {
    /// Support radius h (m).
    pub fn support_radius(&self) -> f32 {
        self.particle_radius * self.support_factor
    }

    /// Lattice spacing 2r (m).
    pub fn spacing(&self) -> f32 {
        2.0 * self.particle_radius
    }

    /// Rest volume of a fluid particle (2r)³ (m³).
    pub fn particle_volume(&self) -> f32 {
        self.spacing().powi(3)
    }

    /// Mass of a fluid particle (kg).
    pub fn particle_mass(&self) -> f32 {
        self.rest_density * self.particle_volume()
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ValidationError> {
        positive(self.particle_radius, "particle_radius")?;
        check(
            (1.0e-4..=10.0).contains(&self.particle_radius),
            "particle_radius",
            format!("must be in [0.0001, 10] m (got {})", self.particle_radius),
        )?;
        check(
            self.support_factor.is_finite() && (2.0..=8.0).contains(&self.support_factor),
            "support_factor",
            format!("must be in [2, 8] (got {})", self.support_factor),
        )?;
        positive(self.rest_density, "rest_density")?;
        check(
            self.kinematic_viscosity.is_finite() && self.kinematic_viscosity >= 0.0,
            "kinematic_viscosity",
            format!("must be finite and ≥ 0 (got {})", self.kinematic_viscosity),
        )?;
        check(
            self.gravity.is_finite() && self.gravity.length() <= 1000.0,
            "gravity",
            format!("must be finite, at most 1000 m/s² (got {})", self.gravity),
        )?;
        self.solver.validate()?;
        self.time_step.validate()?;
        check(
            self.max_particles <= MAX_PARTICLE_BUDGET,
            "max_particles",
            format!(
                "must be at most {MAX_PARTICLE_BUDGET} (got {})",
                self.max_particles
            ),
        )?;
        self.domain.validate("domain")?;
        let cells = (self.domain.max - self.domain.min) / self.support_radius();
        check(
            cells.max_element() < 1.0e6,
            "domain",
            format!(
                "spans {} support radii; the grid holds at most 10⁶ per axis",
                cells.max_element()
            ),
        )?;
        check(
            (1..=100_000).contains(&self.max_substeps),
            "max_substeps",
            format!("must be in [1, 100000] (got {})", self.max_substeps),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backend_names_parse_and_serialise_lowercase() {
        for b in Backend::ALL {
            assert_eq!(b.name().parse::<Backend>().unwrap(), b);
            assert_eq!(b.to_string(), b.name());
        }
        assert_eq!(Backend::parse(" GPU "), Some(Backend::Gpu));
        let e = "cuda".parse::<Backend>().unwrap_err();
        assert!(
            e.to_string().contains("cuda") && e.to_string().contains("backend"),
            "{e}"
        );
        assert_eq!(SimulationSettings::default().backend, Backend::Auto);
        let s: SimulationSettings = ron::from_str("(backend: gpu)").unwrap();
        assert_eq!(s.backend, Backend::Gpu);
        let s: SimulationSettings = serde_json::from_str(r#"{"backend": "cpu"}"#).unwrap();
        assert_eq!(s.backend, Backend::Cpu);
        let json = serde_json::to_string(&SimulationSettings::default()).unwrap();
        assert!(json.contains(r#""backend":"auto""#), "{json}");
        assert!(ron::from_str::<SimulationSettings>("(backend: tpu)").is_err());
    }

    #[test]
    fn defaults_are_valid_and_bad_fields_are_named() {
        assert!(SimulationSettings::default().validate().is_ok());
        let mut s = SimulationSettings {
            particle_radius: -1.0,
            ..Default::default()
        };
        assert_eq!(s.validate().unwrap_err().path, "particle_radius");
        s.particle_radius = 0.02;
        s.rest_density = f32::NAN;
        assert_eq!(s.validate().unwrap_err().path, "rest_density");
        s.rest_density = 1000.0;
        s.solver = SolverSettings::Dfsph {
            max_density_error_pct: 0.1,
            min_iterations: 5,
            max_iterations: 2,
            divergence_solve: true,
            max_divergence_error_pct: 0.1,
            max_divergence_iterations: 10,
            warm_start: true,
        };
        assert_eq!(s.validate().unwrap_err().path, "solver.min_iterations");
        s.solver = SolverSettings::DFSPH_DEFAULT;
        s.max_particles = 1_000_000_000;
        assert_eq!(s.validate().unwrap_err().path, "max_particles");
    }
}
