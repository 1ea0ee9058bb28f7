//! Surface tension and adhesion (`sph::effects::surface_tension`, after Akinci, Akinci &
//! Teschner 2013), against references:
//!
//! - a cube of water in zero gravity, with no boundary, rounds into a drop; without surface
//!   tension it stays a cube;
//! - a drop set oscillating in its l = 2 mode oscillates with Rayleigh's period
//!   T = 2π / ω, ω² = l(l−1)(l+2) σ / (ρ R³) (Rayleigh 1879, "On the capillary phenomena of
//!   jets"), with the model's constant κ (one value for all radii and tensions);
//! - adhesion holds a film of water under a ceiling plate when its pull on the film exceeds
//!   gravity (twice the force balance), and not when it does not (half), nor without it.

use glam::Vec3;
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::effects::EffectSpec;
use sph::emitter::lattice;
use sph::prelude::*;

/// Particle radius: spacing d = 1 cm, support radius h = 2 cm.
const R: f32 = 0.005;
const D: f32 = 2.0 * R;

fn settings(gravity: Vec3) -> SimulationSettings {
    SimulationSettings {
        particle_radius: R,
        gravity,
        // a little viscosity keeps the particle noise down; Lamb's damping of the l = 2
        // mode, 5ν/R² = 0.8 1/s at R = 8 cm, shifts its frequency by 0.1 %
        viscosity: ViscosityModel::Standard,
        kinematic_viscosity: 0.001,
        solver: SolverSettings::DFSPH_DEFAULT,
        time_step: TimeStepMode::Fixed { dt: 0.001 },
        ..Default::default()
    }
}

fn surface_tension(sigma: f32) -> EffectSpec {
    EffectSpec::SurfaceTension {
        surface_tension: sigma,
        adhesion: 0.0,
    }
}

fn centre(world: &FluidWorld) -> Vec3 {
    world.positions().iter().copied().sum::<Vec3>() / world.len() as f32
}

/// Largest distance from the centre over the RMS distance: √3 ≈ 1.73 for a cube's corners
/// (1.6 on the lattice), √(5/3) ≈ 1.29 for a sphere.
fn corner_ratio(world: &FluidWorld) -> f32 {
    let c = centre(world);
    let (mut max, mut sum) = (0.0f32, 0.0f64);
    for p in world.positions() {
        let r = (*p - c).length();
        max = max.max(r);
        sum += (r * r) as f64;
    }
    max / (sum / world.len() as f64).sqrt() as f32
}

#[test]
fn a_cube_rounds_into_a_drop_and_stays_a_cube_without_surface_tension() {
    let run = |effects: Vec<EffectSpec>| {
        let mut world = FluidWorld::new(settings(Vec3::ZERO)).unwrap();
        let block = lattice(Vec3::ZERO, [12, 12, 12], D);
        world.add_particles(block.into_iter().map(|p| (p, Vec3::ZERO)));
        world.set_effects(effects).unwrap();
        let start = corner_ratio(&world);
        for _ in 0..800 {
            world.step(0.001);
        }
        assert_eq!(world.len(), 1728);
        assert_eq!(world.last_stats().non_finite, 0);
        (start, corner_ratio(&world))
    };
    let (start, with) = run(vec![surface_tension(2.0)]);
    let (_, without) = run(vec![]);
    println!(
        "corner ratio: start {start:.3}, 0.8 s with σ = 2 N/m {with:.3}, without {without:.3}"
    );
    assert!(start > 1.55, "a cube: {start}");
    assert!(with < 1.40, "not round: {with} (sphere 1.29)");
    assert!(
        without > 1.5,
        "a cube without surface tension does not round: {without}"
    );
}

/// Least-squares fit of q(t) = c + e^(−βt) (a cos ωt + b sin ωt) over a grid of ω (rad/s) and
/// β (1/s), refined around the best ω; returns (ω, β, relative RMS residual).
fn fit_damped_oscillation(samples: &[(f64, f64)], omega_max: f64) -> (f64, f64, f64) {
    let residual = |w: f64, b: f64| {
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        for &(t, q) in samples {
            let e = (-b * t).exp();
            let f = [1.0, e * (w * t).cos(), e * (w * t).sin()];
            for i in 0..3 {
                r[i] += f[i] * q;
                for j in 0..3 {
                    m[i][j] += f[i] * f[j];
                }
            }
        }
        let x = solve3(m, r);
        samples
            .iter()
            .map(|&(t, q)| {
                let e = (-b * t).exp();
                (q - x[0] - e * (x[1] * (w * t).cos() + x[2] * (w * t).sin())).powi(2)
            })
            .sum::<f64>()
    };
    let mean = samples.iter().map(|s| s.1).sum::<f64>() / samples.len() as f64;
    let var: f64 = samples.iter().map(|s| (s.1 - mean).powi(2)).sum();
    let span = samples.last().unwrap().0 - samples[0].0;
    let mut best = (0.0, 0.0, f64::INFINITY);
    let search = |lo: f64, hi: f64, steps: usize, best: &mut (f64, f64, f64)| {
        for k in 0..=steps {
            let w = lo + (hi - lo) * k as f64 / steps as f64;
            // at least 1.5 periods in the record
            if w * span < 3.0 * std::f64::consts::PI {
                continue;
            }
            for bk in 0..40 {
                let b = bk as f64 * 0.25;
                let res = residual(w, b);
                if res < best.2 {
                    *best = (w, b, res);
                }
            }
        }
    };
    search(0.5, omega_max, 200, &mut best);
    let dw = (omega_max - 0.5) / 200.0;
    let w0 = best.0;
    search(w0 - dw, w0 + dw, 40, &mut best);
    (best.0, best.1, (best.2 / var).sqrt())
}

fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let mut x = [0.0; 3];
    for k in 0..3 {
        let mut a = m;
        for (row, value) in a.iter_mut().zip(r) {
            row[k] = value;
        }
        x[k] = det(a) / d;
    }
    x
}

/// The l = 2 period of a drop of `radius` spacings with surface tension `sigma`: measured
/// (s), Rayleigh's (s), and the fit's relative residual.
///
/// The lattice sphere first settles for 0.15 s with surface tension and strong XSPH damping;
/// then it gets the l = 2 potential flow v = A (−x, −y, 2z), A = 0.1 ω_Rayleigh (a
/// deformation of a few per cent), and the quadrupole moment q = ⟨2z² − x² − y²⟩ is recorded
/// every 5 ms for 1.8 Rayleigh periods and fitted with a damped cosine.
pub fn l2_period(radius: f32, sigma: f32) -> (f64, f64, f64) {
    let mut world = FluidWorld::new(settings(Vec3::ZERO)).unwrap();
    let n = radius.ceil() as i32 + 1;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f32, j as f32, k as f32) * D;
                if p.length() <= radius * D {
                    world.add_particle(p, Vec3::ZERO);
                }
            }
        }
    }
    let rho = world.settings().rest_density as f64;
    let big_r = (radius * D) as f64;
    let omega = (8.0 * sigma as f64 / (rho * big_r.powi(3))).sqrt();
    let rayleigh = std::f64::consts::TAU / omega;
    world
        .set_effects(vec![
            surface_tension(sigma),
            EffectSpec::Xsph { factor: 0.5 },
        ])
        .unwrap();
    for _ in 0..150 {
        world.step(0.001);
    }
    world.set_effects(vec![surface_tension(sigma)]).unwrap();
    let c = centre(&world);
    let a = 0.1 * omega as f32;
    for (p, v) in world
        .particles
        .position
        .iter()
        .zip(world.particles.velocity.iter_mut())
    {
        let x = *p - c;
        *v = Vec3::new(-x.x, -x.y, 2.0 * x.z) * a;
    }
    let steps = (1.8 * rayleigh / 0.001) as usize;
    let mut samples = Vec::new();
    for s in 0..steps {
        world.step(0.001);
        if s % 5 == 0 {
            let c = centre(&world);
            let q = world
                .positions()
                .iter()
                .map(|p| {
                    let x = *p - c;
                    (2.0 * x.z * x.z - x.x * x.x - x.y * x.y) as f64
                })
                .sum::<f64>()
                / world.len() as f64;
            samples.push((s as f64 * 0.001, q));
        }
    }
    assert_eq!(world.last_stats().non_finite, 0);
    let (w, _beta, residual) = fit_damped_oscillation(&samples, 4.0 * omega);
    (std::f64::consts::TAU / w, rayleigh, residual)
}

#[test]
fn a_drop_oscillates_with_rayleighs_period() {
    // κ is a compromise over R = 8–10 spacings and σ = 0.5–4 N/m, where the measured periods
    // are within −7 % … +18 % of Rayleigh's (see sph::effects::surface_tension)
    let (measured, rayleigh, residual) = l2_period(8.0, 2.0);
    println!(
        "R = 8 cm, σ = 2 N/m: l = 2 period {measured:.3} s, Rayleigh {rayleigh:.3} s \
         ({:+.1} %), fit residual {residual:.2}",
        100.0 * (measured / rayleigh - 1.0)
    );
    assert!(residual < 0.5, "not an oscillation: residual {residual}");
    assert!(
        (measured / rayleigh - 1.0).abs() < 0.25,
        "period {measured} s, Rayleigh {rayleigh} s"
    );
}

/// A plate of boundary particles whose underside is the plane y = 0, and one layer of fluid
/// particles (10 × 10) one spacing below it, under gravity, with surface tension 2 N/m and
/// adhesion `adhesion`.
fn film_under_a_ceiling(adhesion: f32) -> FluidWorld {
    let mut world = FluidWorld::new(settings(Vec3::new(0.0, -9.81, 0.0))).unwrap();
    let plate = sph::sampling::box_surface(
        Vec3::new(-0.08, 0.0, -0.08),
        Vec3::new(0.18, 2.0 * D, 0.18),
        D,
    )
    .unwrap();
    world.add_boundary(BoundarySet::new(
        "ceiling",
        BoundaryMotion::Static,
        plate,
        Pose::default(),
    ));
    let film = lattice(Vec3::new(0.0, -D, 0.0), [10, 1, 10], D);
    world.add_particles(film.into_iter().map(|p| (p, Vec3::ZERO)));
    world
        .set_effects(vec![EffectSpec::SurfaceTension {
            surface_tension: 2.0,
            adhesion,
        }])
        .unwrap();
    world
}

/// The adhesion (N/m) at which the plate's pull on a film particle at rest one spacing below
/// it equals gravity: β λ Σ_b Ψ_b A(r_b) (y_b − y)/r_b = g, with the boundary volumes Ψ_b
/// the world computed.
fn critical_adhesion() -> f32 {
    use sph::effects::surface_tension::{AdhesionKernel, COHESION_WEIGHT, coefficient};
    let mut world = film_under_a_ceiling(0.0);
    world.step(1.0e-6);
    let h = world.settings().support_radius();
    let kernel = AdhesionKernel::new(h);
    let x = Vec3::new(4.0 * D, -D, 4.0 * D);
    let b = &world.boundaries;
    let pull: f32 = b
        .position
        .iter()
        .zip(&b.volume)
        .map(|(xb, vol)| {
            let r = (x - *xb).length();
            vol * kernel.a(r) * (xb.y - x.y) / r
        })
        .sum();
    // the pull per N/m of adhesion
    let per_unit = coefficient(1.0, world.settings().rest_density, h) * COHESION_WEIGHT * pull;
    9.81 / per_unit
}

/// Fraction of the film still within two spacings of the plate after 0.5 s (free fall takes
/// it 1.2 m away).
fn hanging_fraction(adhesion: f32) -> f32 {
    let mut world = film_under_a_ceiling(adhesion);
    for _ in 0..500 {
        world.step(0.001);
    }
    let hanging = world.positions().iter().filter(|p| p.y > -2.0 * D).count();
    hanging as f32 / world.len() as f32
}

#[test]
fn adhesion_holds_a_film_under_a_ceiling_above_the_force_balance_and_not_below() {
    let critical = critical_adhesion();
    let strong = hanging_fraction(2.0 * critical);
    let weak = hanging_fraction(0.5 * critical);
    let none = hanging_fraction(0.0);
    println!(
        "adhesion that balances gravity: {critical:.1} N/m; hanging after 0.5 s: \
         2× {strong:.2}, 0.5× {weak:.2}, none {none:.2}"
    );
    assert!(
        strong > 0.9,
        "twice the pull of gravity: only {strong} hangs"
    );
    assert!(weak < 0.1, "half the pull of gravity: {weak} hangs");
    assert!(none < 0.1, "no adhesion: {none} hangs");
}
