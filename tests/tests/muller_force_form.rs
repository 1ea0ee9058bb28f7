//! Why Müller 2003 fails stability case 11 (resting water never rests): its pressure force.
//!
//! The report's solver and WCSPH with a linear equation of state (γ = 1) differ in one term
//! only. Both use p = max(B (ρ̂ − 1), 0) and the same mirrored Akinci boundary force
//! V_b p_i / (ρ0 ρ̂_i²); between fluid particles Müller 2003 (eq. 10) uses
//! V (p_i + p_j) / (2 ρ0 ρ̂_i ρ̂_j) ∇W, WCSPH the variational form V (p_i/ρ̂_i² + p_j/ρ̂_j²) / ρ0 ∇W
//! (Monaghan 1992), which conserves energy. With B = ρ0 k / 2 the two agree at equal densities.
//! They differ where neighbours' densities differ, as at a free surface: a surface particle i
//! (ρ̂_i < 1, p_i = 0) is pushed by p_j / (2 ρ̂_i ρ̂_j), which carries its own 1/ρ̂_i; the
//! symmetric form's p_j / ρ̂_j² does not. Müller's pair forces are not the gradient of an
//! energy, so they can do net work over an oscillation.
//!
//! Reference: a conservation law. With static walls, gravity and viscosity, no energy enters
//! the fluid, so water left to settle must lose its kinetic energy. The symmetric form does;
//! the Müller form, at the same equation of state, time step, viscosity and walls, does not.

use integration_tests::tank_with_block_at;
use sph::prelude::*;

/// Largest kinetic energy per particle (J) over seconds 5–10 of a 4 × 4 × 4 block left to
/// settle in a closed tank (stability case 11's set-up: r = 1 cm, fluid at the walls' rest
/// gap, fixed 1 ms steps), with kinematic viscosity 0.001 m²/s.
fn late_kinetic_energy(solver: SolverSettings) -> f64 {
    let r = 0.01;
    let d = 2.0 * r;
    let gap = sph::sampling::WALL_REST_GAP * d;
    let width = 3.0 * d + 2.0 * gap;
    let dt = 1.0e-3;
    let settings = SimulationSettings {
        particle_radius: r,
        solver,
        kinematic_viscosity: 1.0e-3,
        time_step: TimeStepMode::Fixed { dt },
        ..Default::default()
    };
    let size = Vec3::new(width, 8.0 * d, width);
    let mut world = tank_with_block_at(settings, size, Vec3::splat(gap), [4, 4, 4]);
    let mass = world.settings().particle_mass() as f64;
    let mut late_max = 0.0f64;
    for step in 1..=10_000 {
        world.step(dt);
        if step > 5_000 {
            let ke: f64 = world
                .velocities()
                .iter()
                .map(|v| 0.5 * mass * v.length_squared() as f64)
                .sum();
            late_max = late_max.max(ke / world.len() as f64);
        }
    }
    assert_eq!(world.len(), 64, "no particle lost");
    late_max
}

#[test]
fn the_muller_2003_force_form_keeps_resting_water_moving_where_the_symmetric_form_rests() {
    // stability case 11's speed of sound: c = 10 v_ref, v_ref = sqrt(2 g · 8 cm)
    let c = 10.0 * (2.0f32 * 9.81 * 0.08).sqrt();
    let k = c * c;
    let rho0 = 1000.0;
    // case 11's bound: ½ m (1 cm/s)² per particle
    let bound = 0.5 * (rho0 as f64 * 0.02f64.powi(3)) * 0.01f64.powi(2);
    let muller = late_kinetic_energy(SolverSettings::Muller2003 {
        gas_constant: k,
        negative_pressure: false,
    });
    // the same equation of state, as stiff as Müller's at equal densities, and twice as stiff
    let symmetric: Vec<f64> = [0.5, 1.0]
        .into_iter()
        .map(|f| {
            late_kinetic_energy(SolverSettings::Wcsph {
                stiffness: f * rho0 * k,
                exponent: 1.0,
            })
        })
        .collect();
    eprintln!(
        "KE per particle over 5–10 s: Müller 2003 {muller:.2e} J, symmetric form (B = ρ0 k/2, \
         ρ0 k) {:.2e} / {:.2e} J, bound {bound:.1e} J",
        symmetric[0], symmetric[1]
    );
    for ke in &symmetric {
        assert!(*ke < bound, "symmetric form does not settle: {ke:.2e} J");
    }
    // measured: about 1e-3 J (0.5 m/s rms) against 1e-13 J
    assert!(
        muller > 100.0 * bound,
        "Müller 2003 settles now ({muller:.2e} J): stability case 11 may pass; update the \
         known failure and this diagnosis"
    );
}
