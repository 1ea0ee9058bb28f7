//! A tank of water at rest, on the GPU and on the CPU from the same start: DFSPH settles both
//! to the requested density error, and the GPU's pressure grows with depth as ρ g
//! (hydrostatics, the analytic reference), like the CPU's.

mod common;
use common::*;
use sph::prelude::*;
use sph_gpu::GpuWorld;

/// Least-squares slope and intercept of p(y) over the inner particles away from the walls,
/// the bottom layer and the surface (as `tests/tests/hydrostatic.rs` fits it).
fn pressure_fit(pos: &[Vec3], p: &[f32], size: Vec3, d: f32) -> (f64, f64) {
    let top = pos.iter().map(|x| x.y).fold(f32::MIN, f32::max);
    let bottom = pos.iter().map(|x| x.y).fold(f32::MAX, f32::min);
    let (mut n, mut sy, mut sp, mut syy, mut syp) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    for (x, &pi) in pos.iter().zip(p) {
        let inner =
            x.x > 2.5 * d && x.x < size.x - 2.5 * d && x.z > 2.5 * d && x.z < size.z - 2.5 * d;
        if inner && x.y > bottom + 1.5 * d && x.y < top - 1.5 * d {
            let (y, pi) = (x.y as f64, pi as f64);
            n += 1.0;
            sy += y;
            sp += pi;
            syy += y * y;
            syp += y * pi;
        }
    }
    let slope = (n * syp - sy * sp) / (n * syy - sy * sy);
    (slope, (sp - slope * sy) / n)
}

#[test]
fn hydrostatic_tank_gpu_settles_like_the_cpu_and_dp_dy_is_rho_g() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let tolerance_pct = 0.05;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: dfsph(tolerance_pct, 0.1),
        ..Default::default()
    };
    // 8 x 12 x 8 particles two spacings from the side walls of a tank 11 spacings wide, on
    // the floor at the walls' rest gap (no fall: the water starts nearly at rest)
    let size = Vec3::new(11.0 * d, 20.0 * d, 11.0 * d);
    let first = Vec3::new(2.0 * d, sph::sampling::WALL_REST_GAP * d, 2.0 * d);
    let mut cpu = tank_with_block_at(settings, size, first, [8, 12, 8]);
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let n0 = cpu.len();
    let (settle, samples, every) = (300, 100, 1);
    let (mut err_gpu, mut err_cpu) = (Vec::new(), Vec::new());
    let (mut slopes, mut cpu_slopes, mut tops, mut cpu_tops) = (vec![], vec![], vec![], vec![]);
    let t = std::time::Instant::now();
    for k in 0..settle + samples * every {
        err_gpu.push(gpu.step(0.004).expect("GPU step").density_error_avg);
        err_cpu.push(cpu.step(0.004).density_error_avg);
        if k >= settle && (k - settle) % every == every - 1 {
            let state = gpu.read_state().expect("read-back");
            assert!(state.positions.iter().all(|p| p.is_finite()));
            slopes.push(-pressure_fit(&state.positions, &state.pressures, size, d).0);
            cpu_slopes.push(-pressure_fit(cpu.positions(), cpu.pressures(), size, d).0);
            tops.push(mean_height(&state.positions));
            cpu_tops.push(mean_height(cpu.positions()));
        }
    }
    let secs = t.elapsed().as_secs_f64();
    assert_eq!(gpu.len(), n0, "no particle lost on the GPU");
    let steps = err_gpu.len();
    let tail_gpu = mean(&err_gpu[steps - 100..]);
    let tail_cpu = mean(&err_cpu[steps - 100..]);
    let avg = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let (slope, cpu_slope) = (avg(&slopes), avg(&cpu_slopes));
    let (top, cpu_top) = (mean(&tops), mean(&cpu_tops));
    let rho_g = 1000.0 * 9.81;
    eprintln!(
        "{n0} particles, {steps} steps ({:.1} ms/step GPU and CPU together): mean density error \
         (last 100) GPU {:.4} % CPU {:.4} %; dp/dy GPU {slope:.0} CPU {cpu_slope:.0} Pa/m \
         (ρg {rho_g:.0}; GPU samples {:.0}–{:.0}); mean height GPU {top:.4} m CPU {cpu_top:.4} m",
        secs * 1e3 / steps as f64,
        tail_gpu * 100.0,
        tail_cpu * 100.0,
        slopes.iter().copied().fold(f64::MAX, f64::min),
        slopes.iter().copied().fold(f64::MIN, f64::max),
    );
    assert!(
        tail_gpu * 100.0 <= tolerance_pct,
        "GPU mean density error {:.4} % above {tolerance_pct} %",
        tail_gpu * 100.0
    );
    // at 0.05 % the pressure is not converged, and `tests/tests/hydrostatic.rs` allows 25 %
    // there. The fit is averaged over every one of the last 100 steps: on lavapipe the GPU's
    // sums run in no fixed order, single steps read 0.71–1.51 ρg and an average of 5 steps 20
    // apart once read 1.256 ρg. Measured over 6 runs: 1.077–1.126 ρg, the CPU's Jacobi DFSPH
    // 1.105 ρg.
    assert!(
        (slope / rho_g - 1.0).abs() < 0.25,
        "GPU dp/dy {slope:.0} Pa/m is not ρg = {rho_g:.0} within 25 %"
    );
    // and the CPU backend's, from the same start, within 10 % (measured 0.975–1.020)
    assert!(
        (slope / cpu_slope - 1.0).abs() < 0.1,
        "GPU dp/dy {slope:.0} Pa/m, CPU {cpu_slope:.0} Pa/m"
    );
    // the block spreads over the floor alike: the GPU's mean particle height is the CPU's
    // within 5 % (measured: 0.1809 m on the GPU and with the CPU's Jacobi DFSPH, 0.1865 m with
    // its conjugate-gradient DFSPH, which the GPU does not run)
    assert!(
        (top / cpu_top - 1.0).abs() < 0.05,
        "mean height GPU {top:.4} m, CPU {cpu_top:.4} m"
    );
}

/// Mean height of the particles (m): half the water's depth for a resting column.
fn mean_height(points: &[Vec3]) -> f32 {
    points.iter().map(|p| p.y).sum::<f32>() / points.len() as f32
}

#[test]
fn wcsph_tank_on_the_gpu_keeps_its_density_like_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let r = 0.02;
    let d = 2.0 * r;
    let settings = SimulationSettings {
        particle_radius: r,
        solver: SolverSettings::WCSPH_DEFAULT,
        ..Default::default()
    };
    let size = Vec3::new(11.0 * d, 20.0 * d, 11.0 * d);
    let mut cpu = tank_with_block(settings, size, [8, 10, 8]);
    let mut gpu = GpuWorld::from_world(&ctx, &cpu).expect("GPU world");
    let n0 = cpu.len();
    let frames = 30;
    let (mut g_err, mut c_err) = (Vec::new(), Vec::new());
    for _ in 0..frames {
        let g = gpu.advance(1.0 / 60.0).expect("GPU frame");
        let c = cpu.advance(1.0 / 60.0);
        assert_eq!(g.non_finite, 0);
        g_err.push(g.last.density_error_avg);
        c_err.push(c.last.density_error_avg);
        assert_eq!(
            g.substeps, c.substeps,
            "the same CFL substeps (acoustic bound)"
        );
    }
    let (g, c) = (mean(&g_err[10..]), mean(&c_err[10..]));
    eprintln!(
        "WCSPH mean density error GPU {:.3} % CPU {:.3} %",
        g * 100.0,
        c * 100.0
    );
    assert_eq!(gpu.len(), n0);
    assert!(g < 0.02, "WCSPH on the GPU compresses {:.2} %", g * 100.0);
    assert!(
        (g - c).abs() < 0.3 * c.max(1e-4) + 5e-4,
        "GPU {g} vs CPU {c}"
    );
}
