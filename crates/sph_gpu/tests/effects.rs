//! The opt-in effects the GPU runs besides the viscosity (surface tension with adhesion,
//! boundary friction and XSPH; `EffectSpec::GAME_WATER` declares the first two), against the
//! CPU backend:
//!
//! 1. one step, particle by particle: the acceleration each effect adds is the CPU's;
//! 2. a cube of water in zero gravity rounds off under surface tension as on the CPU, without
//!    net momentum (cohesion and the curvature term are antisymmetric in each pair);
//! 3. a block sliding on a floor slows down under wall friction as on the CPU.

mod common;
use common::*;
use sph::emitter::lattice;
use sph::prelude::*;
use sph_gpu::{GpuContext, GpuWorld};
use std::collections::HashMap;

/// Particle radius of every scene (m): h = 1 cm, small enough for water's surface tension to
/// shape a cube of a few centimetres within a tenth of a second.
const R: f32 = 0.0025;

/// Velocities by particle id.
fn by_id(ids: &[u32], v: &[Vec3]) -> HashMap<u32, Vec3> {
    ids.iter().copied().zip(v.iter().copied()).collect()
}

fn cpu_velocities(w: &FluidWorld) -> HashMap<u32, Vec3> {
    by_id(&w.particles.id, w.velocities())
}

fn gpu_velocities(g: &GpuWorld) -> HashMap<u32, Vec3> {
    let s = g.read_state().expect("read-back");
    by_id(&s.ids, &s.velocities)
}

/// (v after one step with `effects`) − (v after one step without), per particle id, divided
/// by dt: the acceleration the effects add, on both backends. WCSPH with a negligible
/// stiffness, so no pressure solve answers the effects within the step.
fn effect_accelerations(
    ctx: &GpuContext,
    base: &FluidWorld,
    effects: &[EffectSpec],
    dt: f32,
) -> (HashMap<u32, Vec3>, HashMap<u32, Vec3>) {
    let mut with = base.clone();
    with.set_effects(effects.to_vec()).expect("valid effects");
    let mut gpu_with = GpuWorld::from_world(ctx, &with).expect("GPU world");
    let mut gpu_without = GpuWorld::from_world(ctx, base).expect("GPU world");
    let mut without = base.clone();
    // the explicit effects bound the step as on the CPU (the friction's ν_b included)
    let (g, c) = (
        gpu_with.step_limits(1.0).viscous,
        with.step_limits(1.0).viscous,
    );
    assert!(
        g == c || (g / c - 1.0).abs() < 1.0e-6,
        "viscous step bound GPU {g} s, CPU {c} s"
    );
    // and a fixed step is split at the same Courant numbers
    let (g, c) = (
        gpu_with.fixed_split_limits().advective,
        with.fixed_split_limits().advective,
    );
    assert!(
        (g / c - 1.0).abs() < 1.0e-5,
        "fixed-step split GPU {g} s, CPU {c} s"
    );
    gpu_with.step(dt).expect("GPU step");
    gpu_without.step(dt).expect("GPU step");
    with.step(dt);
    without.step(dt);
    let diff = |a: HashMap<u32, Vec3>, b: HashMap<u32, Vec3>| {
        a.iter()
            .map(|(id, v)| (*id, (*v - b[id]) / dt))
            .collect::<HashMap<_, _>>()
    };
    (
        diff(gpu_velocities(&gpu_with), gpu_velocities(&gpu_without)),
        diff(cpu_velocities(&with), cpu_velocities(&without)),
    )
}

#[test]
fn effect_accelerations_match_the_cpu_particle_by_particle() {
    let Some(ctx) = gpu() else { return };
    let settings = SimulationSettings {
        particle_radius: R,
        kinematic_viscosity: 0.0,
        solver: SolverSettings::Wcsph {
            stiffness: 1.0e-6,
            exponent: 7.0,
        },
        ..Default::default()
    };
    let d = settings.spacing();
    let size = Vec3::new(14.0 * d, 10.0 * d, 14.0 * d);
    let first = Vec3::new(2.0 * d, sph::sampling::WALL_REST_GAP * d, 2.0 * d);
    // sliding along x, sheared in y, wavy in z: every term sees relative velocities
    let flow = |p: Vec3| Vec3::new(0.1 + 4.0 * p.y, 0.0, 0.05 * (80.0 * p.x).sin());
    let block =
        sph_test_support::tank::tank_with_moving_block(settings, size, first, [10, 5, 10], flow);
    // the same with a clump at half the spacing inside: those particles have more neighbours
    // than a list holds, and their sums walk the grid
    let mut clumped = block.clone();
    let clump = lattice(Vec3::new(5.25 * d, 2.0 * d, 5.25 * d), [4, 4, 4], 0.5 * d);
    clumped.add_particles(clump.into_iter().map(|p| (p, flow(p))));
    let tension = EffectSpec::SurfaceTension {
        surface_tension: 0.0728,
        adhesion: 0.0,
    };
    let adhesion = EffectSpec::SurfaceTension {
        surface_tension: 0.0,
        adhesion: 0.5,
    };
    let friction = EffectSpec::BoundaryFriction {
        kinematic_viscosity: 1.0e-3,
    };
    let xsph = EffectSpec::Xsph { factor: 0.05 };
    let mut everything = EffectSpec::GAME_WATER.to_vec();
    everything.push(xsph);
    let cases: [(&str, &FluidWorld, Vec<EffectSpec>); 6] = [
        ("surface tension", &block, vec![tension]),
        ("adhesion", &block, vec![adhesion]),
        ("boundary friction", &block, vec![friction]),
        ("XSPH", &block, vec![xsph]),
        ("game water", &block, EffectSpec::GAME_WATER.to_vec()),
        ("game water and XSPH, grid walk", &clumped, everything),
    ];
    for (name, world, effects) in cases {
        let (gpu, cpu) = effect_accelerations(&ctx, world, &effects, 0.001);
        assert_eq!(gpu.len(), world.len(), "{name}: no particle lost");
        let (mut diff2, mut ref2, mut worst, mut largest) = (0.0f64, 0.0f64, 0.0f32, 0.0f32);
        let (mut total, mut acting) = (Vec3::ZERO, 0);
        for (id, c) in &cpu {
            let g = gpu[id];
            assert!(g.is_finite(), "{name}: particle {id} not finite on the GPU");
            diff2 += (g - *c).length_squared() as f64;
            ref2 += c.length_squared() as f64;
            worst = worst.max((g - *c).length());
            largest = largest.max(c.length());
            total += g;
            acting += usize::from(c.length() > 1.0e-3);
        }
        let rel = (diff2 / ref2).sqrt();
        eprintln!(
            "{name}: {} particles, {acting} with |a| > 1 mm/s², largest |a| {largest:.4} m/s², \
             GPU − CPU: L2 {rel:.2e} relative, worst {worst:.2e} m/s²; |GPU Σa| {:.2e}",
            cpu.len(),
            total.length()
        );
        // the effect acts: on the surface layers at least
        assert!(acting >= 100, "{name}: only {acting} particles feel it");
        // the same sums in another order in f32
        assert!(
            rel < 2.0e-3,
            "{name}: GPU differs from the CPU by {rel:.2e} (L2)"
        );
        assert!(
            worst < 1.0e-2 * largest,
            "{name}: worst particle off by {worst:.2e} m/s² (largest {largest:.3})"
        );
    }
}

/// Shape of a drop: radius of gyration about the centroid, mean distance of the farthest 2 %
/// of the particles from it (the cube's corners) and the particles with fewer than 20
/// neighbours within h (the surface; 26 inside a cubic lattice at h = 2 spacings).
#[derive(Debug, Clone, Copy)]
struct Shape {
    gyration: f32,
    reach: f32,
    surface: usize,
}

fn shape(points: &[Vec3], h: f32) -> Shape {
    let n = points.len();
    let c = points.iter().copied().sum::<Vec3>() / n as f32;
    let mut dist: Vec<f32> = points.iter().map(|p| p.distance(c)).collect();
    let gyration = (dist.iter().map(|r| r * r).sum::<f32>() / n as f32).sqrt();
    dist.sort_by(|a, b| b.total_cmp(a));
    let top = (n / 50).max(1);
    let reach = dist[..top].iter().sum::<f32>() / top as f32;
    let h2 = h * h;
    let surface = points
        .iter()
        .filter(|p| {
            points
                .iter()
                .filter(|q| (**p - **q).length_squared() < h2)
                .count()
                - 1
                < 20
        })
        .count();
    Shape {
        gyration,
        reach,
        surface,
    }
}

#[test]
fn a_cube_in_zero_gravity_rounds_off_like_on_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let settings = SimulationSettings {
        particle_radius: R,
        gravity: Vec3::ZERO,
        kinematic_viscosity: 0.0,
        solver: dfsph(0.1, 0.1),
        ..Default::default()
    };
    let (d, h) = (settings.spacing(), settings.support_radius());
    let mut cpu = FluidWorld::new(settings).expect("valid settings");
    cpu.add_particles(
        lattice(Vec3::splat(0.1), [12, 12, 12], d)
            .into_iter()
            .map(|p| (p, Vec3::ZERO)),
    );
    let mut still = cpu.clone();
    cpu.set_effects(EffectSpec::GAME_WATER.to_vec())
        .expect("valid effects");
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let n0 = cpu.len();
    let start = shape(cpu.positions(), h);
    let (dt, samples, every) = (0.002, 6, 10);
    let t = std::time::Instant::now();
    let mut last = (start, start);
    for k in 1..=samples {
        for _ in 0..every {
            gpu.step(dt).expect("GPU step");
            cpu.step(dt);
            still.step(dt);
        }
        let state = gpu.read_state().expect("read-back");
        let (g, c, s) = (
            shape(&state.positions, h),
            shape(cpu.positions(), h),
            shape(still.positions(), h),
        );
        let momentum = state.velocities.iter().copied().sum::<Vec3>();
        let speed: f32 = state.velocities.iter().map(|v| v.length()).sum();
        let drift = momentum.length() / speed.max(1e-30);
        eprintln!(
            "t = {:.3} s: GPU {g:?}, CPU {c:?}, CPU without effects {s:?}; GPU |Σv|/Σ|v| \
             {drift:.2e}",
            (k * every) as f32 * dt
        );
        assert!(
            state.positions.iter().all(|p| p.is_finite()) && state.positions.len() == n0,
            "every GPU particle finite and kept"
        );
        // the shape follows the CPU's within 5 % of how far the corners have come in so far
        // (and 0.1 mm), the radius of gyration within 0.1 %, the surface layer within 10 %
        // of the cube's (measured on lavapipe: 1e-8 m, 1e-6 and 0 particles)
        let rounded = start.reach - c.reach;
        assert!(
            (g.reach - c.reach).abs() < (0.05 * rounded).max(1.0e-4),
            "corners GPU {:.5} m, CPU {:.5} m (from {:.5} m)",
            g.reach,
            c.reach,
            start.reach
        );
        assert!(
            (g.gyration / c.gyration - 1.0).abs() < 1.0e-3,
            "radius of gyration GPU {:.6} m, CPU {:.6} m",
            g.gyration,
            c.gyration
        );
        assert!(
            g.surface.abs_diff(c.surface) <= start.surface / 10,
            "surface particles GPU {}, CPU {}",
            g.surface,
            c.surface
        );
        // cohesion, curvature and pressure are antisymmetric in each pair: no net momentum
        // (measured: 1e-4 to 1e-3 of Σ|v|, f32 sums of 1728 particles)
        assert!(
            drift < 1.0e-2,
            "net momentum {drift:.2e} of Σ|v| on the GPU"
        );
        last = (c, s);
    }
    let (c, s) = last;
    eprintln!("start {start:?}; {:.1} s", t.elapsed().as_secs_f64());
    // surface tension did round it (the corners came in by 2.4 mm, measured), and without it
    // the cube stays a cube: agreeing within the bands above means the GPU ran it
    assert!(
        start.reach - c.reach > 1.5e-3,
        "the CPU's corners moved {:.5} m only",
        start.reach - c.reach
    );
    assert!(
        (s.reach - start.reach).abs() < 2.0e-4,
        "without effects the corners moved {:.5} m",
        s.reach - start.reach
    );
}

#[test]
fn a_block_sliding_on_a_floor_slows_down_like_on_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let settings = SimulationSettings {
        particle_radius: R,
        kinematic_viscosity: 0.0,
        solver: dfsph(0.1, 0.1),
        ..Default::default()
    };
    let d = settings.spacing();
    let size = Vec3::new(30.0 * d, 10.0 * d, 12.0 * d);
    let gap = sph::sampling::WALL_REST_GAP * d;
    let v0 = 0.2;
    let mut cpu = sph_test_support::tank::tank_with_moving_block(
        settings,
        size,
        Vec3::new(3.0 * d, gap, gap),
        [10, 4, 10],
        |_| Vec3::new(v0, 0.0, 0.0),
    );
    let mut slippery = cpu.clone();
    cpu.set_effects(EffectSpec::GAME_WATER.to_vec())
        .expect("valid effects");
    slippery
        .set_effects(EffectSpec::GAME_WATER[..2].to_vec())
        .expect("valid effects");
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let mut gpu_slippery = GpuWorld::from_world(&ctx, &slippery).expect("GPU world");
    let n0 = cpu.len();
    let mean_vx = |v: &[Vec3]| v.iter().map(|v| v.x).sum::<f32>() / v.len() as f32;
    let (dt, samples, every) = (0.002, 5, 10);
    let t = std::time::Instant::now();
    let mut last = (v0, v0);
    for k in 1..=samples {
        for _ in 0..every {
            gpu.step(dt).expect("GPU step");
            gpu_slippery.step(dt).expect("GPU step");
            cpu.step(dt);
        }
        let (g, s, c) = (
            mean_vx(&gpu.velocities().expect("read-back")),
            mean_vx(&gpu_slippery.velocities().expect("read-back")),
            mean_vx(cpu.velocities()),
        );
        eprintln!(
            "t = {:.3} s: mean v_x GPU {g:.5} CPU {c:.5} GPU without friction {s:.5} m/s",
            (k * every) as f32 * dt
        );
        // within 2 % of the start speed of the CPU (measured on lavapipe: 1e-5 m/s)
        assert!(
            (g - c).abs() < 0.02 * v0,
            "mean v_x GPU {g:.5} m/s, CPU {c:.5} m/s"
        );
        last = (c, s);
    }
    eprintln!("{:.1} s", t.elapsed().as_secs_f64());
    let x = gpu.positions().expect("read-back");
    assert!(x.iter().all(|p| p.is_finite()), "every GPU particle finite");
    assert_eq!(gpu.len(), n0, "no particle lost on the GPU");
    // the walls did brake it (measured: 0.2 → 0.066 m/s in 0.1 s with friction, 0.206
    // without): the friction is far beyond the band above
    let (c, s) = last;
    assert!(c < 0.5 * v0, "the CPU's block kept {c:.4} m/s");
    assert!(
        s - c > 5.0 * 0.02 * v0,
        "without friction {s:.4} m/s, with {c:.4} m/s"
    );
}
