//! What is not declared costs nothing: an effect that is absent (or declared with zero
//! coefficients) runs no pass over the particles (its time is exactly zero) and holds no
//! buffer; one that is declared runs (its time is above zero) and, if it needs buffers, holds
//! them until it is removed. The per-effect times are those of `PhaseTimes::effect_ms`.

use glam::Vec3;
use integration_tests::{dfsph, tank_with_block};
use sph::effects::{EffectKind, EffectSpec};
use sph::prelude::*;

fn world(viscosity: ViscosityModel) -> FluidWorld {
    let settings = SimulationSettings {
        particle_radius: 0.02,
        viscosity,
        solver: dfsph(0.05, 0.1),
        ..Default::default()
    };
    tank_with_block(settings, Vec3::new(0.6, 0.5, 0.4), [8, 6, 6])
}

/// Runs steps; returns the summed per-effect times (ms) and the implicit solve's iterations.
fn run(world: &mut FluidWorld, steps: usize) -> ([f64; sph::effects::EFFECT_KINDS], u32) {
    let mut times = sph::stats::PhaseTimes::default();
    let mut iterations = 0;
    for _ in 0..steps {
        let s = world.step(0.002);
        times.accumulate(&s.times);
        iterations += s.viscosity_iterations;
    }
    (times.effect_ms, iterations)
}

/// Every effect kind with parameters that make it run.
fn all_effects() -> Vec<EffectSpec> {
    EffectKind::ALL.map(EffectSpec::typical).to_vec()
}

#[test]
fn with_nothing_declared_no_effect_runs_and_no_buffer_exists() {
    let mut w = world(ViscosityModel::None);
    assert!(w.effects().is_empty());
    let (times, iterations) = run(&mut w, 20);
    assert_eq!(times, [0.0; sph::effects::EFFECT_KINDS], "no effect time");
    assert_eq!(iterations, 0);
    assert_eq!(w.effect_memory_bytes(), 0);
    assert_eq!(w.base_viscosity(), None);
    assert!(w.step_limits(0.4).viscous.is_infinite(), "no viscous bound");
}

#[test]
fn the_settings_viscosity_is_the_only_effect_of_a_default_world() {
    let mut w = world(ViscosityModel::Standard);
    let (times, _) = run(&mut w, 10);
    for kind in EffectKind::ALL {
        assert_eq!(
            times[kind.index()] > 0.0,
            kind == EffectKind::Viscosity,
            "{kind:?}: {} ms",
            times[kind.index()]
        );
    }
    assert_eq!(
        w.effect_memory_bytes(),
        0,
        "explicit viscosity needs no buffer"
    );
}

#[test]
fn each_effect_runs_alone_when_declared_and_leaves_nothing_when_removed() {
    for spec in all_effects() {
        let kind = spec.kind();
        let mut w = world(ViscosityModel::None);
        w.add_effect(spec).unwrap();
        // the block falls freely for 0.13 s (uniform velocities: nothing for the implicit
        // solve to do), then lands
        let (times, iterations) = run(&mut w, 100);
        for other in EffectKind::ALL {
            assert_eq!(
                times[other.index()] > 0.0,
                other == kind,
                "{kind:?} declared, {other:?} took {} ms",
                times[other.index()]
            );
        }
        assert_eq!(iterations > 0, kind == EffectKind::ImplicitViscosity);
        let needs_buffers = matches!(
            kind,
            EffectKind::ImplicitViscosity
                | EffectKind::SurfaceTension
                | EffectKind::VorticityConfinement
        );
        let bytes = w.effect_memory_bytes();
        assert_eq!(bytes > 0, needs_buffers, "{kind:?}: {bytes} bytes");
        if needs_buffers {
            // a buffer is a few values per particle, not more
            assert!(bytes <= 160 * w.len(), "{kind:?}: {bytes} bytes");
        }
        assert_eq!(w.remove_effect(kind), Some(spec));
        assert_eq!(
            w.effect_memory_bytes(),
            0,
            "{kind:?} removed: buffers freed"
        );
        let (times, _) = run(&mut w, 2);
        assert_eq!(times, [0.0; sph::effects::EFFECT_KINDS], "{kind:?} removed");
    }
}

#[test]
fn an_effect_declared_with_zero_coefficients_is_off_and_costs_nothing() {
    let off: Vec<EffectSpec> = all_effects()
        .into_iter()
        .filter(|e| e.kind() != EffectKind::Viscosity)
        .map(EffectSpec::switched_off)
        .collect();
    // the settings' viscosity is on, but a declared bulk viscosity replaces it, even at zero
    let mut w = world(ViscosityModel::Standard);
    w.set_effects(off.clone()).unwrap();
    assert_eq!(w.effects(), &off[..]);
    assert_eq!(w.base_viscosity(), None);
    let (times, iterations) = run(&mut w, 10);
    assert_eq!(times, [0.0; sph::effects::EFFECT_KINDS]);
    assert_eq!(iterations, 0);
    assert_eq!(w.effect_memory_bytes(), 0);
}

#[test]
fn explicit_effects_bound_the_step_and_the_implicit_one_does_not() {
    let d: f32 = 0.04;
    let mut w = world(ViscosityModel::None);
    w.add_effect(EffectSpec::BoundaryFriction {
        kinematic_viscosity: 0.01,
    })
    .unwrap();
    let bound = sph::world::VISCOUS_NUMBER * d * d / 0.01;
    assert!((w.step_limits(0.4).viscous / bound - 1.0).abs() < 1e-5);
    w.add_effect(EffectSpec::Viscosity {
        model: ViscosityModel::Standard,
        kinematic_viscosity: 0.05,
    })
    .unwrap();
    let bound = sph::world::VISCOUS_NUMBER * d * d / 0.05;
    assert!((w.step_limits(0.4).viscous / bound - 1.0).abs() < 1e-5);
    // a second bulk viscosity is refused, and nothing changes
    let e = w
        .add_effect(EffectSpec::ImplicitViscosity {
            kinematic_viscosity: 1.0,
            boundary_viscosity: 0.0,
            tolerance: 1.0e-3,
            max_iterations: 100,
        })
        .unwrap_err();
    assert_eq!(e.path, "effects[2]");
    assert_eq!(w.effects().len(), 2);
    w.remove_effect(EffectKind::Viscosity);
    w.remove_effect(EffectKind::BoundaryFriction);
    w.add_effect(EffectSpec::ImplicitViscosity {
        kinematic_viscosity: 1.0,
        boundary_viscosity: 0.0,
        tolerance: 1.0e-3,
        max_iterations: 100,
    })
    .unwrap();
    assert!(w.step_limits(0.4).viscous.is_infinite());
}
