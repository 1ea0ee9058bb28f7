//! Vorticity confinement (`sph::effects::vorticity`) and boundary friction
//! (`sph::effects::boundary_friction`), against the same scene without them:
//!
//! - a vortex in a closed tank loses angular momentum and kinetic energy (to the walls, to
//!   viscosity and to numerical dissipation); confinement gives part of them back: more of
//!   both after 0.5 s than without, and no more than it started with;
//! - a sheet of water sliding on a floor keeps its speed on Akinci boundaries, which have no
//!   friction; with boundary friction it slows down, the more so the larger ν_b, and so it
//!   does with the implicit viscosity's wall term.

use glam::Vec3;
use integration_tests::dfsph;
use sph::boundary::{BoundaryMotion, BoundarySet, Pose};
use sph::effects::EffectSpec;
use sph::emitter::lattice;
use sph::prelude::*;

const R: f32 = 0.01;
const D: f32 = 2.0 * R;

/// Angular momentum about the vortex axis (kg m²/s).
fn angular_momentum(world: &FluidWorld, centre: Vec3) -> f64 {
    let m = world.settings().particle_mass() as f64;
    world
        .positions()
        .iter()
        .zip(world.velocities())
        .map(|(p, v)| {
            let x = *p - centre;
            m * (x.z * v.x - x.x * v.z) as f64
        })
        .sum()
}

/// Kinetic energy and angular momentum after 0.5 s over their values after the first frame,
/// for a Lamb–Oseen vortex (v_θ = U (1 − e^(−r²/c²)) c/r, c = 4 spacings, U = 0.5 m/s) about
/// the y axis in a closed tank, zero gravity.
fn vortex_kept(effects: Vec<EffectSpec>) -> (f64, f64) {
    let settings = SimulationSettings {
        particle_radius: R,
        gravity: Vec3::ZERO,
        viscosity: ViscosityModel::Standard,
        kinematic_viscosity: 1.0e-3,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).unwrap();
    let size = Vec3::new(24.0 * D, 8.0 * D, 24.0 * D);
    let walls = sph::sampling::box_container(Vec3::ZERO, size, D, 2).unwrap();
    world.add_boundary(BoundarySet::new(
        "tank",
        BoundaryMotion::Static,
        walls,
        Pose::default(),
    ));
    let centre = Vec3::new(12.0 * D, 0.0, 12.0 * D);
    let (core, speed) = (4.0 * D, 0.5);
    // two spacings from every wall (see integration_tests::tank_with_block)
    let block = lattice(Vec3::splat(2.0 * D), [21, 5, 21], D);
    world.add_particles(block.into_iter().map(|p| {
        let x = p - centre;
        let rho = (x.x * x.x + x.z * x.z).sqrt().max(1.0e-6);
        let v = speed * (1.0 - (-(rho * rho) / (core * core)).exp()) * core / rho;
        (p, Vec3::new(x.z, 0.0, -x.x) / rho * v)
    }));
    world.set_effects(effects).unwrap();
    let mut first = None;
    for _ in 0..30 {
        let frame = world.advance(1.0 / 60.0);
        assert_eq!(frame.non_finite, 0);
        first.get_or_insert((frame.last.kinetic_energy, angular_momentum(&world, centre)));
    }
    let (e0, l0) = first.unwrap();
    (
        world.last_stats().kinetic_energy / e0,
        angular_momentum(&world, centre) / l0,
    )
}

#[test]
fn vorticity_confinement_keeps_a_vortex_turning() {
    let eps = 0.3;
    let (e_without, l_without) = vortex_kept(vec![]);
    let (e_with, l_with) = vortex_kept(vec![EffectSpec::VorticityConfinement { strength: eps }]);
    println!(
        "after 0.5 s, kept: kinetic energy {e_without:.3} without, {e_with:.3} with \
         confinement (ε = {eps} m/s); angular momentum {l_without:.3} without, {l_with:.3} with"
    );
    assert!(l_without < 0.9, "the vortex should slow down: {l_without}");
    assert!(l_with > l_without + 0.05, "{l_with} vs {l_without}");
    assert!(e_with > e_without + 0.03, "{e_with} vs {e_without}");
    // it gives back, it does not spin up
    assert!(l_with < 1.0 && e_with < 1.0, "{l_with} {e_with}");
}

/// Mean x-velocity after 0.4 s of a sheet (3 layers, 10 × 10) sliding at 1 m/s on a floor of
/// boundary particles, under gravity.
fn sliding_speed(friction: Option<EffectSpec>) -> f32 {
    let settings = SimulationSettings {
        particle_radius: R,
        viscosity: ViscosityModel::Standard,
        kinematic_viscosity: 1.0e-3,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    let mut world = FluidWorld::new(settings).unwrap();
    let floor =
        sph::sampling::box_surface(Vec3::new(-0.2, -2.0 * D, -0.2), Vec3::new(1.2, 0.0, 0.4), D)
            .unwrap();
    world.add_boundary(BoundarySet::new(
        "floor",
        BoundaryMotion::Static,
        floor,
        Pose::default(),
    ));
    let sheet = lattice(Vec3::new(0.0, D, 0.0), [10, 3, 10], D);
    world.add_particles(sheet.into_iter().map(|p| (p, Vec3::X)));
    if let Some(effect) = friction {
        world.add_effect(effect).unwrap();
    }
    for _ in 0..24 {
        let frame = world.advance(1.0 / 60.0);
        assert_eq!(frame.non_finite, 0);
    }
    world.velocities().iter().map(|v| v.x).sum::<f32>() / world.len() as f32
}

#[test]
fn boundary_friction_slows_a_sheet_sliding_on_a_floor() {
    let friction = |nu| {
        Some(EffectSpec::BoundaryFriction {
            kinematic_viscosity: nu,
        })
    };
    let free = sliding_speed(None);
    let light = sliding_speed(friction(2.0e-4));
    let heavy = sliding_speed(friction(2.0e-3));
    // the implicit viscosity's wall term (the fluid's own viscosity as in the scene)
    let implicit = sliding_speed(Some(EffectSpec::ImplicitViscosity {
        kinematic_viscosity: 1.0e-3,
        boundary_viscosity: 2.0e-3,
        tolerance: 1.0e-3,
        max_iterations: 100,
    }));
    println!(
        "mean speed after 0.4 s from 1 m/s: no friction {free:.3}, ν_b = 0.0002 {light:.3}, \
         ν_b = 0.002 {heavy:.3} m/s; implicit viscosity with ν_b = 0.002 {implicit:.3} m/s"
    );
    assert!(free > 0.9, "Akinci boundaries alone are slippery: {free}");
    assert!(light < free - 0.05, "{light} vs {free}");
    assert!(heavy < light - 0.05, "{heavy} vs {light}");
    assert!(heavy > -0.05, "friction must not reverse the flow: {heavy}");
    assert!(
        implicit < free - 0.3 && implicit > -0.05,
        "implicit wall viscosity: {implicit} vs {free}"
    );
}
