//! Viscosity effects (`sph::effects::viscosity`, `sph::effects::implicit_viscosity`) against
//! the viscous decay of a shear flow with an exact solution.
//!
//! The flow: a free drop (zero gravity, radius R) whose two hemispheres turn against each
//! other, the toroidal l = 2 mode v = j₂(βr/R) z (−y, x, 0)/r² (j₂ the spherical Bessel
//! function). It is divergence-free and tangential to the surface (the drop keeps its shape),
//! and with β = 2.5011, the first root of β j₁(β) = 4 j₂(β), its shear stress vanishes on
//! the free surface: an exact solution of the Stokes equations in a free sphere, with no ends
//! and no walls, decaying as e^(−ν β² t / R²) (Lamb 1932, "Hydrodynamics", §355; the
//! toroidal modes of a sphere). The amplitude is the projection of the velocities on the
//! mode.
//!
//! The implicit viscosity (Weiler et al. 2018) runs at ν dt/(2r)² = 1.25, twelve times the
//! explicit bound [`VISCOUS_NUMBER`]; the explicit standard viscosity blows up at that step,
//! and at its bound decays at the rate of its effective viscosity (0.70 ν at h = 2 spacings,
//! see `sph::effects::viscosity::lattice_normalisation`).

use glam::Vec3;
use sph::effects::EffectSpec;
use sph::prelude::*;
use sph::world::VISCOUS_NUMBER;

const R: f32 = 0.01;
const D: f32 = 2.0 * R;
/// Drop radius in spacings.
const RADIUS: f32 = 10.0;
const NU: f32 = 0.1;
/// First root of β j₁(β) = 4 j₂(β).
const BETA: f64 = 2.501_132_6;

fn j2(x: f64) -> f64 {
    if x < 1.0e-3 {
        return x * x / 15.0;
    }
    (3.0 / (x * x) - 1.0) * x.sin() / x - 3.0 * x.cos() / (x * x)
}

/// The mode's velocity at `p` for a drop of radius `radius` (m), unit amplitude.
fn mode(p: Vec3, radius: f64) -> Vec3 {
    let r = p.length() as f64;
    if r < 1.0e-9 {
        return Vec3::ZERO;
    }
    let s = (j2(BETA * r / radius) / (r * r)) as f32;
    Vec3::new(-p.y, p.x, 0.0) * (p.z * s)
}

/// The drop, the radius of the sphere of its volume, and its mode amplitude (0.1 m/s at
/// most).
fn drop_with_mode(effect: EffectSpec) -> (FluidWorld, f64) {
    let settings = SimulationSettings {
        particle_radius: R,
        gravity: Vec3::ZERO,
        viscosity: ViscosityModel::None,
        solver: SolverSettings::DFSPH_DEFAULT,
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).unwrap();
    let n = RADIUS as i32 + 1;
    let mut points = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f32, j as f32, k as f32) * D;
                if p.length() <= RADIUS * D {
                    points.push(p);
                }
            }
        }
    }
    let radius =
        (3.0 * points.len() as f64 * (D as f64).powi(3) / (4.0 * std::f64::consts::PI)).cbrt();
    let peak = points
        .iter()
        .map(|p| mode(*p, radius).length())
        .fold(0.0f32, f32::max);
    let scale = 0.1 / peak;
    world.add_particles(points.into_iter().map(|p| (p, mode(p, radius) * scale)));
    world.set_effects(vec![effect]).unwrap();
    (world, radius)
}

/// Projection of the velocities on the mode.
fn amplitude(world: &FluidWorld, radius: f64) -> f64 {
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (p, v) in world.positions().iter().zip(world.velocities()) {
        let m = mode(*p, radius);
        num += v.dot(m) as f64;
        den += m.length_squared() as f64;
    }
    num / den
}

/// Runs `duration` seconds in steps of `dt`: the measured decay rate (1/s) and the exact one
/// for viscosity ν, or None if the run blew up (non-finite values or speeds above 1 m/s,
/// ten times the start).
fn decay_rate(effect: EffectSpec, dt: f32, duration: f32) -> Option<(f64, f64)> {
    let (mut world, radius) = drop_with_mode(effect);
    let a0 = amplitude(&world, radius);
    let steps = (duration / dt).round() as usize;
    for _ in 0..steps {
        world.step(dt);
        let s = world.last_stats();
        if s.non_finite > 0 || !s.max_speed.is_finite() || s.max_speed >= 1.0 {
            return None;
        }
    }
    let ratio = amplitude(&world, radius) / a0;
    let rate = -ratio.ln() / (steps as f64 * dt as f64);
    rate.is_finite()
        .then_some((rate, NU as f64 * BETA * BETA / (radius * radius)))
}

#[test]
fn implicit_viscosity_is_stable_far_beyond_the_explicit_bound_and_damps_at_the_exact_rate() {
    let dt = 0.005;
    let number = NU * dt / (D * D);
    assert!(number >= 1.0, "ν dt/(2r)² = {number}");
    let implicit = EffectSpec::ImplicitViscosity {
        kinematic_viscosity: NU,
        boundary_viscosity: 0.0,
        tolerance: 1.0e-3,
        max_iterations: 100,
    };
    let (rate, exact) = decay_rate(implicit, dt, 0.1).expect("the implicit solve stays stable");
    println!(
        "implicit, ν dt/(2r)² = {number:.2}: decay rate {rate:.2} 1/s, exact νβ²/R² = \
         {exact:.2} 1/s ({:+.1} %)",
        100.0 * (rate / exact - 1.0)
    );
    assert!((rate / exact - 1.0).abs() < 0.15, "{rate} against {exact}");
    let explicit = EffectSpec::Viscosity {
        model: ViscosityModel::Standard,
        kinematic_viscosity: NU,
    };
    assert_eq!(
        decay_rate(explicit, dt, 0.1),
        None,
        "explicit viscosity at ν dt/(2r)² = {number} should blow up"
    );
}

#[test]
fn explicit_viscosity_at_its_bound_damps_at_its_effective_viscosity() {
    let dt = VISCOUS_NUMBER * D * D / NU;
    let explicit = EffectSpec::Viscosity {
        model: ViscosityModel::Standard,
        kinematic_viscosity: NU,
    };
    let (rate, exact) = decay_rate(explicit, dt, 0.1).expect("stable at its bound");
    // the standard form's lattice sum at h = 2 spacings (cubic spline)
    let effective = 1.0
        / sph::effects::viscosity::lattice_normalisation(&sph::kernel::CubicSpline::new(2.0 * D), D)
            as f64;
    println!(
        "explicit standard at its bound (dt = {dt:.1e} s): decay rate {rate:.2} 1/s, exact \
         {exact:.2} 1/s for ν, {:.2} 1/s for its effective {effective:.2} ν ({:+.1} %)",
        effective * exact,
        100.0 * (rate / (effective * exact) - 1.0)
    );
    assert!(
        (rate / (effective * exact) - 1.0).abs() < 0.15,
        "{rate} against {}",
        effective * exact
    );
}
