//! What the GPU backend does not implement is refused by name before anything is uploaded
//! (no device needed for these checks).

use sph::prelude::*;
use sph_gpu::{GpuError, check_supported};

fn world_with(settings: SimulationSettings) -> FluidWorld {
    let mut w = FluidWorld::new(settings).expect("valid settings");
    w.fill_block(&FluidBlock {
        min: Vec3::ZERO,
        max: Vec3::splat(0.2),
        velocity: Vec3::ZERO,
    });
    w
}

#[test]
fn a_supported_scene_passes() {
    assert_eq!(
        check_supported(&world_with(SimulationSettings::default())),
        Ok(())
    );
    let wcsph = SimulationSettings {
        solver: SolverSettings::WCSPH_DEFAULT,
        kernel: KernelKind::WendlandC2,
        ..Default::default()
    };
    assert_eq!(check_supported(&world_with(wcsph)), Ok(()));
}

#[test]
fn a_standard_viscosity_effect_runs_and_another_model_is_refused() {
    let mut w = world_with(SimulationSettings::default());
    w.add_effect(EffectSpec::Viscosity {
        model: ViscosityModel::Standard,
        kinematic_viscosity: 1.0e-3,
    })
    .expect("valid effect");
    assert_eq!(check_supported(&w), Ok(()));
    let mut w = world_with(SimulationSettings::default());
    w.add_effect(EffectSpec::Viscosity {
        model: ViscosityModel::MullerLaplacian,
        kinematic_viscosity: 1.0e-3,
    })
    .expect("valid effect");
    assert_eq!(
        check_supported(&w),
        Err(GpuError::UnsupportedEffect("Viscosity".into()))
    );
}

#[test]
fn game_water_runs_on_the_gpu() {
    let mut w = world_with(SimulationSettings::default());
    w.set_effects(EffectSpec::GAME_WATER.to_vec())
        .expect("valid effects");
    assert_eq!(check_supported(&w), Ok(()));
    let mut w = world_with(SimulationSettings::default());
    w.add_effect(EffectSpec::Xsph { factor: 0.05 })
        .expect("valid effect");
    assert_eq!(check_supported(&w), Ok(()), "XSPH");
    // adhesion alone, and surface tension without adhesion
    for (sigma, adhesion) in [(0.0, 0.5), (0.0728, 0.0)] {
        let mut w = world_with(SimulationSettings::default());
        w.add_effect(EffectSpec::SurfaceTension {
            surface_tension: sigma,
            adhesion,
        })
        .expect("valid effect");
        assert_eq!(check_supported(&w), Ok(()));
    }
}

#[test]
fn effects_the_gpu_does_not_run_are_refused_by_name_unless_switched_off() {
    let unsupported = [
        EffectKind::ImplicitViscosity,
        EffectKind::VorticityConfinement,
    ];
    for kind in unsupported {
        let mut w = world_with(SimulationSettings::default());
        w.set_effects(vec![EffectSpec::GAME_WATER[1], EffectSpec::typical(kind)])
            .expect("valid effects");
        let err = check_supported(&w).unwrap_err();
        assert_eq!(err, GpuError::UnsupportedEffect(kind.name().into()));
        assert!(err.to_string().contains(kind.name()), "{err}");
        // switched off it does nothing on the CPU either
        let mut w = world_with(SimulationSettings::default());
        w.add_effect(EffectSpec::typical(kind).switched_off())
            .expect("valid effect");
        assert_eq!(check_supported(&w), Ok(()), "{kind:?} switched off");
    }
}

#[test]
fn solvers_kernels_viscosity_models_and_colliders_are_refused_by_name() {
    let muller = SimulationSettings {
        solver: SolverSettings::MULLER_DEFAULT,
        ..Default::default()
    };
    assert_eq!(
        check_supported(&world_with(muller)),
        Err(GpuError::UnsupportedSolver("Muller2003"))
    );
    let kernel = SimulationSettings {
        kernel: KernelKind::Muller2003,
        ..Default::default()
    };
    let e = check_supported(&world_with(kernel)).unwrap_err();
    assert!(e.to_string().contains("Müller 2003 kernel"), "{e}");
    let visc = SimulationSettings {
        viscosity: ViscosityModel::MullerLaplacian,
        ..Default::default()
    };
    let e = check_supported(&world_with(visc)).unwrap_err();
    assert!(e.to_string().contains("MullerLaplacian"), "{e}");
    let mut w = world_with(SimulationSettings::default());
    w.add_collider(Collider::sphere(Vec3::splat(0.5), 0.1));
    let e = check_supported(&w).unwrap_err();
    assert!(e.to_string().contains("analytic colliders"), "{e}");
}
