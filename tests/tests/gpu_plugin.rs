//! The plugin's backend switch, headless: `backend: gpu` without a render device reports it
//! and keeps every particle on the CPU; with a device (Bevy's resources made from a headless
//! wgpu device, lavapipe in CI) the fluid runs on the GPU and agrees with the CPU; an effect
//! the GPU does not implement sends it back to the CPU with the same particles.

use bevy::prelude::*;
use bevy::render::renderer::{RenderAdapterInfo, RenderDevice, RenderQueue, WgpuWrapper};
use bevy::time::TimeUpdateStrategy;
use bevy_sph::core::emitter::FluidBlock;
use bevy_sph::gpu::sph_gpu::GpuContext;
use bevy_sph::prelude::*;
use bevy_sph::{Backend, ViscosityModel};
use std::sync::Arc;
use std::time::Duration;

const HZ: f64 = 60.0;
const R: f32 = 0.02;

/// A headless app, a closed tank and a resting block of fluid; `device` inserts Bevy's render
/// resources made from a headless wgpu device.
fn tank_app(backend: Backend, device: Option<&GpuContext>) -> (App, usize) {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / HZ,
        )))
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(SphSettings {
            particle_radius: R,
            kinematic_viscosity: 1.0e-3,
            viscosity: ViscosityModel::Standard,
            backend,
            ..default()
        });
    if let Some(ctx) = device {
        app.insert_resource(RenderDevice::from(ctx.device().clone()))
            .insert_resource(RenderQueue(Arc::new(WgpuWrapper::new(ctx.queue().clone()))))
            .insert_resource(RenderAdapterInfo(WgpuWrapper::new(
                ctx.adapter_info().clone(),
            )));
    }
    // no opt-in effects (the GPU runs the settings' standard viscosity, not the effects of
    // the default game water)
    app.insert_resource(SphEffects::none())
        .add_plugins(SphPlugins::default().build().disable::<SphRenderPlugin>());
    app.world_mut().spawn((
        SphCollider::tank(Vec3::new(0.2, 0.3, 0.2), 0.04),
        Transform::default(),
    ));
    let block = FluidBlock {
        min: Vec3::new(-0.18, -0.28, -0.18),
        max: Vec3::new(0.18, -0.12, 0.18),
        velocity: Vec3::ZERO,
    };
    let n = app
        .world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .fill_block(&block);
    app.update();
    (app, n)
}

fn fluid(app: &App) -> &FluidParticles {
    app.world().resource::<FluidParticles>()
}

fn run(app: &mut App, updates: usize) {
    for _ in 0..updates {
        app.update();
    }
}

/// The device, or `None` if `SPH_SKIP_GPU_TESTS=1` asks to skip (as `crates/sph_gpu/tests`).
fn device() -> Option<GpuContext> {
    if std::env::var("SPH_SKIP_GPU_TESTS").is_ok_and(|v| v == "1") {
        eprintln!("SPH_SKIP_GPU_TESTS=1: GPU test skipped");
        return None;
    }
    Some(GpuContext::headless().unwrap_or_else(|e| {
        panic!("{e}\n(install mesa-vulkan-drivers, or set SPH_SKIP_GPU_TESTS=1)")
    }))
}

#[test]
fn gpu_without_a_render_device_reports_it_and_keeps_every_particle_on_the_cpu() {
    let (mut app, n) = tank_app(Backend::Gpu, None);
    run(&mut app, 20);
    let f = fluid(&app);
    let error = f.backend_error().expect("the refusal is kept");
    assert!(error.contains("RenderDevice"), "{error}");
    assert_eq!(f.backend().requested, Backend::Gpu);
    assert_eq!(f.backend().choice.backend, Backend::Cpu);
    assert!(f.gpu_world().is_none());
    assert_eq!((f.len(), f.positions().len()), (n, n), "every particle");
    assert!(f.last_frame().substeps > 0, "the CPU keeps stepping");
    assert!(f.time() > 0.3, "{} s simulated", f.time());
    // auto without a device is no error: the CPU, with the reason
    let (mut auto, _) = tank_app(Backend::Auto, None);
    run(&mut auto, 2);
    let f = fluid(&auto);
    assert!(f.backend_error().is_none());
    assert_eq!(f.backend().choice.backend, Backend::Cpu);
    assert!(f.backend().choice.reason.contains("RenderDevice"));
}

#[test]
fn gpu_on_bevys_device_agrees_with_the_cpu_and_falls_back_with_every_particle() {
    let Some(ctx) = device() else { return };
    let (mut gpu, n) = tank_app(Backend::Gpu, Some(&ctx));
    let (mut cpu, n_cpu) = tank_app(Backend::Cpu, None);
    assert_eq!(n, n_cpu);
    run(&mut gpu, 30);
    run(&mut cpu, 30);
    let (g, c) = (fluid(&gpu), fluid(&cpu));
    assert_eq!(g.backend_error(), None);
    assert_eq!(
        g.backend().choice.backend,
        Backend::Gpu,
        "{}",
        g.backend().choice
    );
    assert!(g.backend().choice.adapter.is_some());
    assert_eq!(
        (g.len(), g.positions().len()),
        (n, n),
        "every particle on the GPU"
    );
    assert_eq!(g.readback_latency(), 1);
    let (tg, tc) = (g.time(), c.time());
    assert!(
        (tg - tc).abs() < 1e-6,
        "simulated time GPU {tg} s, CPU {tc} s"
    );
    // same physics: the block settles to the same density and height
    let rho_gpu = g
        .gpu_world()
        .expect("running")
        .densities()
        .expect("read-back");
    let mean = |x: &[f32]| x.iter().sum::<f32>() / x.len() as f32;
    let (rg, rc) = (mean(&rho_gpu), mean(c.world().densities()));
    let height = |p: &[Vec3]| p.iter().map(|p| p.y).sum::<f32>() / p.len() as f32;
    let (hg, hc) = (height(g.positions()), height(c.positions()));
    eprintln!("mean ρ/ρ0 GPU {rg:.4} CPU {rc:.4}; mean height GPU {hg:.4} m CPU {hc:.4} m");
    // the block has fallen 0.16 m and still sloshes: 2 % of ρ0 between the backends
    assert!((rg - rc).abs() < 0.02, "mean density GPU {rg} CPU {rc}");
    assert!(
        (hg - hc).abs() < 0.05 * 0.3,
        "mean height GPU {hg} CPU {hc}"
    );
    // an effect the GPU does not implement: refused by name, the CPU takes the same particles
    gpu.world_mut()
        .resource_mut::<SphEffects>()
        .set(EffectSpec::VorticityConfinement { strength: 0.05 });
    run(&mut gpu, 3);
    let g = fluid(&gpu);
    let error = g.backend_error().expect("refused");
    assert!(error.contains("VorticityConfinement"), "{error}");
    assert_eq!(g.backend().choice.backend, Backend::Cpu);
    assert!(g.gpu_world().is_none());
    assert_eq!((g.len(), g.world().len()), (n, n), "no particle lost");
    let inside = Vec3::new(0.21, 0.31, 0.21);
    let positions = g.world().positions();
    assert!(
        positions.iter().all(|p| p.abs().cmplt(inside).all()),
        "in the tank"
    );
}

/// A program's own force, which the GPU backend does not run.
struct Updraft;

impl bevy_sph::core::effects::custom::CustomForce for Updraft {
    fn name(&self) -> &str {
        "updraft"
    }
    fn accelerate(
        &mut self,
        _state: &bevy_sph::core::effects::custom::ForceState<'_>,
        acceleration: &mut [Vec3],
    ) {
        for a in acceleration {
            a.y += 1.0;
        }
    }
}

#[test]
fn a_custom_force_added_on_the_gpu_is_refused_by_name_and_runs_on_the_cpu() {
    let Some(ctx) = device() else { return };
    let (mut app, n) = tank_app(Backend::Gpu, Some(&ctx));
    run(&mut app, 3);
    assert_eq!(fluid(&app).backend().choice.backend, Backend::Gpu);
    app.world_mut()
        .resource_mut::<FluidParticles>()
        .world_mut()
        .add_custom_force(Updraft)
        .unwrap();
    run(&mut app, 3);
    let f = fluid(&app);
    let error = f.backend_error().expect("refused");
    assert!(error.contains("updraft"), "{error}");
    assert_eq!(f.backend().choice.backend, Backend::Cpu);
    assert_eq!(f.len(), n, "no particle lost");
    // it runs there, timed under its name
    assert!(f.world().custom_forces()[0].1 > 0.0);
}
