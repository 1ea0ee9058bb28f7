//! The switch `backend: cpu | gpu | auto`: which backend each request gets on the test
//! machine's adapter, and why.

mod common;

use sph::prelude::*;
use sph::settings::Backend;
use sph_gpu::{GpuError, check_limits, select_backend, select_backend_on};

fn small_tank() -> FluidWorld {
    let settings = SimulationSettings {
        particle_radius: 0.02,
        ..Default::default()
    };
    common::tank_with_block(settings, Vec3::new(0.4, 0.4, 0.4), [4, 4, 4])
}

#[test]
fn cpu_is_chosen_without_a_device() {
    let (choice, ctx) = select_backend(Backend::Cpu, &small_tank()).expect("cpu never fails");
    assert_eq!(choice.backend, Backend::Cpu);
    assert!(choice.adapter.is_none() && ctx.is_none());
    assert_eq!(choice.reason, "asked for the CPU");
    let none = GpuError::NoAdapter("no render device".into());
    let auto = select_backend_on(Backend::Auto, Err(&none), &small_tank()).unwrap();
    assert_eq!(auto.backend, Backend::Cpu);
    assert!(auto.reason.contains("no render device"), "{}", auto.reason);
    let gpu = select_backend_on(Backend::Gpu, Err(&none), &small_tank());
    assert_eq!(gpu, Err(none));
}

#[test]
fn auto_passes_over_a_software_adapter_and_gpu_takes_it() {
    let Some(ctx) = common::gpu() else { return };
    let world = small_tank();
    let auto = select_backend_on(Backend::Auto, Ok(&ctx), &world).unwrap();
    assert_eq!(auto.adapter.as_deref(), Some(ctx.describe().as_str()));
    if ctx.is_software() {
        assert_eq!(auto.backend, Backend::Cpu, "{auto}");
        assert!(auto.reason.starts_with("software adapter"), "{auto}");
    } else {
        assert_eq!(auto.backend, Backend::Gpu, "{auto}");
    }
    let gpu = select_backend_on(Backend::Gpu, Ok(&ctx), &world).unwrap();
    assert_eq!(gpu.backend, Backend::Gpu, "{gpu}");
    assert_eq!(
        gpu.reason.contains("software adapter"),
        ctx.is_software(),
        "{gpu}"
    );
    // the headless selection hands the device over only for a GPU choice
    let (choice, device) = select_backend(Backend::Gpu, &world).unwrap();
    assert!(choice.is_gpu() && device.is_some());
}

#[test]
fn an_unsupported_effect_is_refused_by_name_and_auto_takes_the_cpu() {
    let Some(ctx) = common::gpu() else { return };
    let mut world = small_tank();
    world
        .add_effect(EffectSpec::VorticityConfinement { strength: 0.05 })
        .expect("valid effect");
    let gpu = select_backend_on(Backend::Gpu, Ok(&ctx), &world);
    assert_eq!(
        gpu,
        Err(GpuError::UnsupportedEffect("VorticityConfinement".into()))
    );
    let auto = select_backend_on(Backend::Auto, Ok(&ctx), &world).unwrap();
    assert_eq!(auto.backend, Backend::Cpu);
    assert!(auto.reason.contains("VorticityConfinement"), "{auto}");
}

#[test]
fn a_budget_beyond_the_storage_binding_is_refused_naming_the_limit() {
    let Some(ctx) = common::gpu() else { return };
    let allowed = ctx.limits().max_storage_buffer_binding_size;
    // 16 bytes of positions per particle of the budget: one more than fits
    let budget = (allowed / 16 + 1) as usize;
    if budget > sph::settings::MAX_PARTICLE_BUDGET {
        eprintln!("the device's storage binding holds the largest budget: nothing to refuse");
        return;
    }
    let mut world = small_tank();
    let mut settings = *world.settings();
    settings.max_particles = budget;
    world.set_settings(settings).expect("a valid budget");
    world.add_emitter(NozzleEmitter::default());
    let e = check_limits(&ctx, &world).unwrap_err();
    assert!(
        matches!(e, GpuError::LimitExceeded { limit: "max_storage_buffer_binding_size", particles, .. } if particles == budget),
        "{e}"
    );
    assert_eq!(
        select_backend_on(Backend::Gpu, Ok(&ctx), &world),
        Err(e.clone())
    );
    let auto = select_backend_on(Backend::Auto, Ok(&ctx), &world).unwrap();
    assert_eq!(auto.backend, Backend::Cpu);
    assert!(
        auto.reason.contains("max_storage_buffer_binding_size"),
        "{auto}"
    );
}
