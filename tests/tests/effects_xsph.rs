//! XSPH velocity smoothing (`sph::effects::xsph`, Monaghan 1989), against references:
//!
//! - one step on white-noise velocities: v_i' = (1 − εS_i) v_i + ε Σ_j w_ij v_j with
//!   w_ij = V 2W_ij/(ρ̂_i + ρ̂_j), S_i = Σ_j w_ij, so for independent velocities of equal
//!   variance the expected ⟨|v'|²⟩/⟨|v|²⟩ is the mean of (1 − εS_i)² + ε² Σ_j w_ij² (computed
//!   here from the lattice);
//! - a disordered block resting in a tank carries less velocity noise with XSPH than without.

use glam::Vec3;
use integration_tests::{dfsph, tank_with_walls};
use sph::effects::EffectSpec;
use sph::emitter::lattice;
use sph::kernel::{CubicSpline, Kernel};
use sph::prelude::*;

/// Deterministic uniform numbers in [−1, 1) (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32;
        2.0 * u - 1.0
    }
    fn vec(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
}

#[test]
fn one_step_on_white_noise_reduces_the_variance_by_the_filters_factor() {
    let r = 0.01;
    let d = 2.0 * r;
    let eps = 0.5;
    let settings = SimulationSettings {
        particle_radius: r,
        gravity: Vec3::ZERO,
        viscosity: ViscosityModel::None,
        // pressure from density only: on the lattice it is uniform inside, and a 10 µs step
        // leaves it so; the velocities change by the smoothing alone
        solver: SolverSettings::Muller2003 {
            gas_constant: 1000.0,
            negative_pressure: false,
        },
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).unwrap();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let block = lattice(Vec3::ZERO, [14, 14, 14], d);
    world.add_particles(block.into_iter().map(|p| (p, rng.vec())));
    world
        .set_effects(vec![EffectSpec::Xsph { factor: eps }])
        .unwrap();
    // the step sorts the particles; compare by id
    let before: Vec<(u32, Vec3, Vec3)> = world
        .particles
        .id
        .iter()
        .zip(world.positions().iter().zip(world.velocities()))
        .map(|(&id, (&x, &v))| (id, x, v))
        .collect();
    world.step(1.0e-5);
    let kernel = CubicSpline::new(world.settings().support_radius());
    let volume = world.settings().particle_volume();
    let density = world.densities();
    let mut by_id = vec![(Vec3::ZERO, 0.0f32); before.len()];
    for ((&id, v), rho) in world
        .particles
        .id
        .iter()
        .zip(world.velocities())
        .zip(density)
    {
        by_id[id as usize] = (*v, *rho);
    }
    // interior: two support radii from every face
    let lo = 2.0 * world.settings().support_radius();
    let hi = 13.0 * d - lo;
    let (mut measured, mut initial, mut expected) = (0.0f64, 0.0f64, 0.0f64);
    for &(id, x, v) in &before {
        if x.min_element() < lo || x.max_element() > hi {
            continue;
        }
        let rho_i = by_id[id as usize].1;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for &(jd, xj, _) in &before {
            let dist = (x - xj).length();
            if jd == id || dist >= kernel.support_radius() {
                continue;
            }
            let w = (volume * 2.0 * kernel.w(dist) / (rho_i + by_id[jd as usize].1)) as f64;
            s += w;
            s2 += w * w;
        }
        let f = eps as f64;
        expected += (1.0 - f * s).powi(2) + f * f * s2;
        initial += v.length_squared() as f64;
        measured += by_id[id as usize].0.length_squared() as f64;
    }
    let interior = before
        .iter()
        .filter(|(_, x, _)| x.min_element() >= lo && x.max_element() <= hi)
        .count();
    let ratio = measured / initial;
    let predicted = expected / interior as f64;
    println!(
        "XSPH ε = {eps}, {interior} interior particles: ⟨|v'|²⟩/⟨|v|²⟩ = {ratio:.4}, \
         filter factor {predicted:.4}"
    );
    assert!(ratio < 0.7, "the noise is not reduced: {ratio}");
    assert!(
        (ratio / predicted - 1.0).abs() < 0.05,
        "{ratio} against {predicted}"
    );
}

/// Mean kinetic energy per particle (J/kg) over the last 0.2 s of 0.8 s of a block of
/// jittered particles settling in a tank, with or without XSPH.
fn resting_noise(xsph: Option<f32>) -> f64 {
    let r = 0.01;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        viscosity: ViscosityModel::Standard,
        kinematic_viscosity: 1.0e-4,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    // the block fills the tank's floor, two spacings from every wall: it only settles
    let width = 15.0 * d;
    let mut world = tank_with_walls(
        settings,
        Vec3::new(width, 0.5, width),
        Vec3::splat(2.0 * d),
        [12, 12, 12],
        2,
    );
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for p in world.particles.position.iter_mut() {
        *p += rng.vec() * (0.15 * d);
    }
    if let Some(factor) = xsph {
        world.add_effect(EffectSpec::Xsph { factor }).unwrap();
    }
    let (mut sum, mut samples) = (0.0f64, 0);
    for f in 0..48 {
        let frame = world.advance(1.0 / 60.0);
        assert_eq!(frame.non_finite, 0);
        if f >= 36 {
            sum += frame.last.kinetic_energy
                / (world.len() as f64 * world.settings().particle_mass() as f64);
            samples += 1;
        }
    }
    sum / samples as f64
}

#[test]
fn a_disordered_resting_block_is_quieter_with_xsph() {
    let without = resting_noise(None);
    let with = resting_noise(Some(0.1));
    println!(
        "mean ½|v|² per kg, 0.6–0.8 s: without XSPH {without:.3e}, with ε = 0.1 {with:.3e} \
         (rms {:.4} vs {:.4} m/s)",
        (2.0 * without).sqrt(),
        (2.0 * with).sqrt()
    );
    assert!(with < 0.5 * without, "{with} vs {without}");
}
