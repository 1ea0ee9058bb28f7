//! The hydrostatic read-out of a tank of water at rest: pressure against height, fitted away
//! from the side walls, against ρ0 g h.
//!
//! The wall-adjacent layers carry an artefact of the Akinci pressure mirroring (the bottom
//! layer reads about 9 % high), so the profile is fitted on the layers above the bottom one
//! and below the top two, and extrapolated to the bottom layer.

use sph::prelude::*;

/// The hydrostatic tank of the tests and `sph bench deep --hydro`: 10 × 15 × 10 particles of
/// r = 2 cm, two spacings from the walls of a single-layer tank 13 × 30 × 13 spacings inside,
/// DFSPH at `tolerance_pct` mean density error and 0.1 % divergence error (2–200 density
/// iterations, warm started). Returns the world and the tank's inner size.
pub fn tank(tolerance_pct: f32) -> (FluidWorld, Vec3) {
    jittered_tank(tolerance_pct, None)
}

/// Like [`tank`], each particle moved off its lattice site by up to [`START_JITTER`] spacings
/// per axis, drawn from `seed` (`None`: on the lattice). A start that differs below anything
/// the physics resolves leads the settled water through different rounding, so that the
/// read-outs of several seeds show how far rounding alone moves them.
pub fn jittered_tank(tolerance_pct: f32, seed: Option<u64>) -> (FluidWorld, Vec3) {
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: SolverSettings::Dfsph {
            max_density_error_pct: tolerance_pct,
            min_iterations: 2,
            max_iterations: 200,
            divergence_solve: true,
            max_divergence_error_pct: 0.1,
            max_divergence_iterations: 100,
            warm_start: true,
        },
        ..Default::default()
    };
    let size = Vec3::new(13.0 * d, 30.0 * d, 13.0 * d);
    let mut world = crate::tank::tank_world(settings, size);
    let mut rng = seed.map(crate::rng::Rng::new);
    let points = sph::emitter::lattice(Vec3::splat(2.0 * d), [10, 15, 10], d);
    world.add_particles(points.into_iter().map(|p| {
        let offset = rng.as_mut().map_or(Vec3::ZERO, |rng| {
            Vec3::from_array(std::array::from_fn(|_| {
                rng.range_f32(-START_JITTER..START_JITTER) * d
            }))
        });
        (p + offset, Vec3::ZERO)
    }));
    (world, size)
}

/// The largest offset from the lattice, in spacings per axis, of [`jittered_tank`]'s starts.
pub const START_JITTER: f32 = 1.0e-3;

/// Settles [`jittered_tank`] for 1200 steps of 2 ms after `prepare` has set up its world and
/// averages [`pressure_profile`] and the solver's figures over the last `window` steps.
pub fn settled_profile(
    tolerance_pct: f32,
    seed: Option<u64>,
    window: usize,
    prepare: impl FnOnce(&mut FluidWorld),
) -> SettledProfile {
    const STEPS: usize = 1200;
    let (mut world, size) = jittered_tank(tolerance_pct, seed);
    prepare(&mut world);
    let d = world.settings().spacing();
    let n0 = world.len();
    let window = window.clamp(1, STEPS);
    let mut out = SettledProfile::default();
    for s in 0..STEPS {
        let st = world.step(0.002);
        if s >= STEPS - window {
            let p = pressure_profile(world.positions(), world.pressures(), size, d, 1000.0, 9.81);
            let w = 1.0 / window as f64;
            out.slope_ratio += p.slope_ratio * w;
            out.bottom_ratio += p.bottom_ratio * w;
            out.mean_error += st.density_error_avg as f64 * w;
            out.iterations += st.pressure_iterations as f64 * w;
            out.divergence_iterations += st.divergence_iterations as f64 * w;
            let v = world.velocities();
            let mean_sq =
                v.iter().map(|v| v.length_squared() as f64).sum::<f64>() / v.len().max(1) as f64;
            out.rms_speed += mean_sq.sqrt() * w;
            out.window_max_speed += st.max_speed as f64 * w;
            out.last = Some(p);
        }
        out.max_speed = st.max_speed;
    }
    out.lost = n0 - world.len();
    out
}

/// What [`settled_profile`] read over its window.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SettledProfile {
    /// [`PressureProfile::slope_ratio`] averaged over the window.
    pub slope_ratio: f64,
    /// [`PressureProfile::bottom_ratio`] averaged over the window.
    pub bottom_ratio: f64,
    /// Mean density error over the window (fraction).
    pub mean_error: f64,
    /// Density iterations per step over the window.
    pub iterations: f64,
    /// Divergence iterations per step over the window.
    pub divergence_iterations: f64,
    /// Rms speed of the fluid over the window (m/s).
    pub rms_speed: f64,
    /// Largest speed at the last step (m/s): one step's read-out, which a pressure pulse in
    /// that step can double (see `window_max_speed`).
    pub max_speed: f32,
    /// Largest speed of each step averaged over the window (m/s).
    pub window_max_speed: f64,
    /// Particles lost over the run.
    pub lost: usize,
    /// The last step's profile.
    pub last: Option<PressureProfile>,
}

/// What [`pressure_profile`] read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureProfile {
    /// Fitted dp/dy (Pa/m).
    pub slope: f64,
    /// The fit's pressure at the bottom layer (Pa).
    pub fitted_bottom: f64,
    /// ρ0 g (surface − bottom) (Pa).
    pub expected_bottom: f64,
    /// −slope / (ρ0 g).
    pub slope_ratio: f64,
    /// fitted_bottom / expected_bottom.
    pub bottom_ratio: f64,
    /// The bottom layer's own mean pressure / expected_bottom.
    pub raw_bottom_ratio: f64,
    /// Particles in the fit.
    pub fitted: usize,
    /// Particles in the bottom layer (away from the side walls).
    pub bottom_layer: usize,
    /// Height of the free surface (m): the top layer's mean height plus r.
    pub surface: f32,
    /// Height of the lowest particle (m).
    pub bottom: f32,
}

/// Reads `pressures` (one per particle of `positions`) of water resting in a tank whose inside
/// spans x, z ∈ [0, size]: particles within 3 spacings `d` of a side wall are left out. `g` is
/// the magnitude of gravity.
pub fn pressure_profile(
    positions: &[Vec3],
    pressures: &[f32],
    size: Vec3,
    d: f32,
    rest_density: f32,
    g: f32,
) -> PressureProfile {
    let r = 0.5 * d;
    let top = positions.iter().map(|x| x.y).fold(f32::MIN, f32::max);
    let bottom = positions.iter().map(|x| x.y).fold(f32::MAX, f32::min);
    let layer: Vec<f32> = positions
        .iter()
        .map(|x| x.y)
        .filter(|y| *y > top - 0.5 * d)
        .collect();
    // the free surface lies half a spacing above the top particle centres
    let surface = layer.iter().sum::<f32>() / layer.len().max(1) as f32 + r;
    let inner = |x: &Vec3| {
        x.x > 3.0 * d && x.x < size.x - 3.0 * d && x.z > 3.0 * d && x.z < size.z - 3.0 * d
    };
    let (mut n, mut sy, mut sp, mut syy, mut syp) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    let (mut b, mut bn) = (0.0f64, 0usize);
    for (x, &pi) in positions.iter().zip(pressures) {
        if !inner(x) {
            continue;
        }
        let (y, pi) = (x.y as f64, pi as f64);
        if x.y < bottom + 0.5 * d {
            b += pi;
            bn += 1;
        } else if x.y > bottom + 1.5 * d && x.y < surface - 2.0 * d {
            n += 1.0;
            sy += y;
            sp += pi;
            syy += y * y;
            syp += y * pi;
        }
    }
    let rho_g = rest_density as f64 * g as f64;
    let slope = (n * syp - sy * sp) / (n * syy - sy * sy);
    let intercept = (sp - slope * sy) / n;
    let fitted_bottom = intercept + slope * bottom as f64;
    let expected_bottom = rho_g * (surface - bottom) as f64;
    PressureProfile {
        slope,
        fitted_bottom,
        expected_bottom,
        slope_ratio: -slope / rho_g,
        bottom_ratio: fitted_bottom / expected_bottom,
        raw_bottom_ratio: b / bn.max(1) as f64 / expected_bottom,
        fitted: n as usize,
        bottom_layer: bn,
        surface,
        bottom,
    }
}
