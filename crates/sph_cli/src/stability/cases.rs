//! The cases, one function each (listed in [`super::cases`]).

use super::*;

/// 1: a column 0.6 m tall collapses along a 1.2 m tank and slams into the far wall.
pub(super) fn tall_dam_break(solver: SolverKind) -> Outcome {
    let r = 0.015;
    let d = 2.0 * r;
    let height = 0.6;
    // Ritter's front speed 2√(gH) bounds the flow
    let v_ref = 2.0 * (G * height).sqrt();
    let size = Vec3::new(1.2, 0.8, 0.18);
    let mut world = tank_world(settings(solver, r, v_ref), size);
    let n = add_block(&mut world, Vec3::splat(2.0 * d), [6, 20, 3], Vec3::ZERO);
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    let mut front_hit = false;
    m.begin(&world, &region);
    while world.time() < 1.2 {
        let f = world.advance(1.0 / 240.0);
        m.observe(&world, &f, &region);
        front_hit |= world.positions().iter().any(|p| p.x > size.x - 2.0 * d);
    }
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.check(front_hit, "the front never reached the far wall");
    m.note(format!("{n} particles, H = {height} m"));
    Outcome::new(m, &world)
}

/// 2: a 3 m/s stream from 0.5 m above the floor into a cup with single-layer walls.
pub(super) fn stream_into_cup(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    let drop = 0.5;
    let speed = 3.0;
    let v_ref = (speed * speed + 2.0 * G * drop).sqrt();
    let cup = CupShape::TEST;
    let mut s = settings(solver, r, v_ref);
    s.max_particles = 1500;
    s.domain = Aabb::new(Vec3::new(-0.5, -0.3, -0.5), Vec3::new(0.5, 0.7, 0.5));
    let mut world = FluidWorld::new(s).expect("valid settings");
    world.add_boundary(BoundarySet::new(
        "cup",
        BoundaryMotion::Static,
        cup.sample(d),
        Pose::default(),
    ));
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.0, drop, 0.0),
        direction: Vec3::NEG_Y,
        radius: 0.02,
        speed,
        rate: None,
        enabled: true,
    });
    let mut m = Monitor::new(v_ref);
    let region = move |p: Vec3| cup.region(p, d);
    run_until(&mut world, &mut m, 0.7, 1.0 / 480.0, &region);
    let held = world
        .positions()
        .iter()
        .filter(|p| region(**p) == Region::Inside)
        .count();
    m.check(held > 100, format!("only {held} particles in the cup"));
    m.note(format!(
        "{} emitted, {held} in the cup at the end",
        world.emitters[0].emitted
    ));
    Outcome::new(m, &world)
}

/// The cup of water of cases 3a and 3b: a kinematic cup, filled, settled for 0.4 s.
pub(super) struct CupOfWater {
    pub(super) world: FluidWorld,
    pub(super) id: BoundaryId,
    pub(super) cup: CupShape,
    pub(super) d: f32,
    pub(super) n: usize,
}

impl CupOfWater {
    pub(super) fn new(solver: SolverKind, v_ref: f32) -> Self {
        let r = 0.01;
        let d = 2.0 * r;
        let cup = CupShape::TEST;
        let mut s = settings(solver, r, v_ref);
        s.domain = Aabb::new(Vec3::new(-0.5, -0.3, -0.5), Vec3::new(2.0, 0.7, 0.5));
        let mut world = FluidWorld::new(s).expect("valid settings");
        let id = world.add_boundary(BoundarySet::new(
            "cup",
            BoundaryMotion::Kinematic,
            cup.sample(d),
            Pose::default(),
        ));
        let n = world.add_particles(cup.fill(d, 0.8).into_iter().map(|p| (p, Vec3::ZERO)));
        Self {
            world,
            id,
            cup,
            d,
            n,
        }
    }

    /// Region of a world point relative to the cup where it is now.
    pub(super) fn region(&self) -> impl Fn(Vec3) -> Region + use<> {
        let pose = self.world.boundaries.get(self.id).expect("cup").pose;
        let (cup, d) = (self.cup, self.d);
        move |p: Vec3| cup.region(pose.rotation.inverse() * (p - pose.translation), d)
    }

    pub(super) fn in_cup(&self) -> usize {
        let region = self.region();
        self.world
            .positions()
            .iter()
            .filter(|p| region(**p) == Region::Inside)
            .count()
    }

    pub(super) fn run(&mut self, m: &mut Monitor, until: f64) {
        if m.epoch == 0 {
            m.begin(&self.world, self.region());
        }
        while self.world.time() < until - 1e-9 {
            let f = self.world.advance(1.0 / 480.0);
            let region = self.region();
            m.observe(&self.world, &f, region);
        }
    }

    pub(super) fn cup_mut(&mut self) -> &mut BoundarySet {
        self.world.boundaries.get_mut(self.id).expect("cup")
    }
}

/// 3a: water in the kinematic cup; the cup starts at 2 m/s, stops dead, is teleported with its
/// water, then teleported away alone (the water is left in the air and falls).
pub(super) fn jerked_cup(solver: SolverKind) -> Outcome {
    let jerk = 2.0;
    // a wall at speed u reflects water at up to 2u
    let v_ref = 2.0 * jerk;
    let mut c = CupOfWater::new(solver, v_ref);
    let mut m = Monitor::new(v_ref);
    let n = c.n;
    let mut speeds = Vec::new();
    c.run(&mut m, 0.4);
    let settled = c.in_cup();
    speeds.push(("settle", m.take_window_speed()));
    // jerk: 0 → 2 m/s in one step
    c.cup_mut().linear_velocity = Vec3::X * jerk;
    c.run(&mut m, 0.5);
    speeds.push(("jerk", m.take_window_speed()));
    // stop dead
    c.cup_mut().linear_velocity = Vec3::ZERO;
    c.run(&mut m, 0.9);
    speeds.push(("stop", m.take_window_speed()));
    let before = c.in_cup();
    // teleport cup and water together 0.3 m sideways: it must inject no energy (one frame of
    // gravity and viscosity changes the energy by well under 5 %)
    let (ke_before, _) = energy_and_centre(&c.world);
    let offset = Vec3::X * 0.3;
    c.cup_mut().pose.translation += offset;
    for p in c.world.particles.position.iter_mut() {
        *p += offset;
    }
    let f = c.world.advance(1.0 / 480.0);
    m.observe(&c.world, &f, c.region());
    let (ke_after, _) = energy_and_centre(&c.world);
    m.check(
        ke_after <= 1.05 * ke_before + 1e-9,
        format!("teleport with the water: kinetic energy {ke_before:.2e} → {ke_after:.2e} J"),
    );
    c.run(&mut m, 1.0);
    speeds.push(("teleport with water", m.take_window_speed()));
    // teleport the cup alone 0.5 m away: the water it leaves behind is not a leak
    c.cup_mut().pose.translation += Vec3::X * 0.5;
    m.reset_regions();
    c.run(&mut m, 1.3);
    speeds.push(("teleport alone", m.take_window_speed()));
    m.check(
        settled == n,
        format!(
            "{} of {n} particles left the cup while it rested",
            n - settled
        ),
    );
    let speeds: Vec<String> = speeds
        .iter()
        .map(|(what, v)| format!("{what} {v:.2}"))
        .collect();
    m.note(format!(
        "{n} particles, {before} in the cup after the stop; kinetic energy per particle across \
         the teleport with the water {ke_before:.2e} → {ke_after:.2e} J; max speed by phase \
         (m/s): {}",
        speeds.join(", ")
    ));
    Outcome::new(m, &c.world)
}

/// 3b: the kinematic cup of water teleported alone by one particle diameter: its wall lands in
/// the water. Particles the wall jumps over are outside from then on (not leaks).
pub(super) fn cup_teleported_into_water(solver: SolverKind) -> Outcome {
    // nothing moves before the jump; the overlap is resolved by pressure
    let v_ref = (2.0 * G * CupShape::TEST.height).sqrt();
    let mut c = CupOfWater::new(solver, v_ref);
    c.world.guards.max_separation_speed = v_ref;
    let mut m = Monitor::new(v_ref);
    // the host puts the wall into the water: density is measured once that is resolved
    m.measure_from = 0.5;
    c.run(&mut m, 0.4);
    let before = c.in_cup();
    let d = c.d;
    c.cup_mut().pose.translation += Vec3::X * d;
    m.reset_regions();
    let jumped = c.in_cup();
    // particles the wall landed on (within half a spacing of its layer) may be pushed to
    // either side: they are not watched for leaks
    let pose = c.world.boundaries.get(c.id).expect("cup").pose;
    let radius = c.cup.radius;
    let straddling: Vec<u32> = c
        .world
        .positions()
        .iter()
        .zip(&c.world.particles.id)
        .filter(|(x, _)| {
            let local = pose.rotation.inverse() * (**x - pose.translation);
            let radial = (local.x * local.x + local.z * local.z).sqrt();
            (radial - radius).abs() < 0.5 * d
        })
        .map(|(_, id)| *id)
        .collect();
    m.exempt_from_leaks(straddling.iter().copied());
    c.run(&mut m, 0.8);
    let after = c.in_cup();
    m.check(after > 0, "the cup lost all its water");
    m.note(format!(
        "{} particles; in the cup: {before} before, {jumped} right after the jump ({} in the \
         wall, not watched for leaks), {after} at the end; density measured from 0.5 s",
        c.n,
        straddling.len()
    ));
    Outcome::new(m, &c.world)
}

/// 4: a closed box whose gravity flips by 180° every 0.2 s for 5 s.
pub(super) fn gravity_flips(solver: SolverKind) -> Outcome {
    let (mut world, mut m, n) = block_in_tank(solver);
    let region = in_box(SMALL_TANK);
    let mut flips = 0;
    while world.time() < 5.0 - 1e-9 {
        let next = (flips + 1) as f64 * 0.2;
        run_until(&mut world, &mut m, next.min(5.0), 1.0 / 240.0, &region);
        let mut s = *world.settings();
        s.gravity = -s.gravity;
        world.set_settings(s).expect("valid settings");
        flips += 1;
    }
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.note(format!("{n} particles, {flips} flips"));
    Outcome::new(m, &world)
}

/// 5: a block of fluid spawned overlapping a sphere of boundary particles.
pub(super) fn spawn_overlapping(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    let size = Vec3::new(0.4, 0.36, 0.24);
    let v_ref = (2.0 * G * 0.2).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    world.guards.max_separation_speed = v_ref;
    let centre = Vec3::new(0.2, 0.12, 0.12);
    let radius = 0.07;
    let sphere = sampling::sphere_surface(centre, radius, d).expect("sphere");
    world.add_boundary(BoundarySet::new(
        "ball",
        BoundaryMotion::Static,
        sphere,
        Pose::default(),
    ));
    let n = add_block(&mut world, Vec3::splat(2.0 * d), [16, 10, 8], Vec3::ZERO);
    let overlapping = world
        .positions()
        .iter()
        .filter(|p| ((**p - centre).length() - radius).abs() < d)
        .count();
    let trapped = world
        .positions()
        .iter()
        .filter(|p| (**p - centre).length() < radius - d)
        .count();
    let mut m = Monitor::closed(v_ref);
    // the overlap is the set-up: density is measured once it has been resolved, and over the
    // fluid outside the ball: the ball is a closed shell, and the fluid spawned inside it
    // (the lattice put ~180 particles where ~115 fit at rest density, a spacing from the
    // shell) can only reach rest density by going through the shell
    m.measure_from = 0.3;
    m.density_over = Some(Box::new(move |p: Vec3| (p - centre).length() > radius));
    let region = in_box(size);
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &region);
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    let inside_after = world
        .positions()
        .iter()
        .filter(|p| (**p - centre).length() < radius - d)
        .count();
    let (shut_in, shut_in_compression) = world
        .positions()
        .iter()
        .zip(world.densities())
        .filter(|(p, _)| (**p - centre).length() <= radius)
        .fold((0usize, 0.0f32), |(n, e), (_, rho)| {
            (n + 1, e + (rho - 1.0).max(0.0))
        });
    m.note(format!(
        "{n} particles, {overlapping} within a diameter of the ball's surface at the start, \
         {trapped} more than a diameter inside it ({inside_after} at the end); density \
         measured from 0.3 s over the fluid outside the ball; at the end {shut_in} particles \
         are shut in the ball at a mean compression of {:.1} %",
        100.0 * shut_in_compression / shut_in.max(1) as f32
    ));
    Outcome::new(m, &world)
}

/// 6: a thousand particles at one point in a closed box.
pub(super) fn thousand_at_a_point(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let size = Vec3::new(0.4, 0.4, 0.4);
    let v_ref = (2.0 * G * size.y).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    world.guards.max_separation_speed = v_ref;
    let p = Vec3::new(0.2, 0.2, 0.2);
    let n = world.add_particles((0..1000).map(|_| (p, Vec3::ZERO)));
    let mut m = Monitor::closed(v_ref);
    m.measure_from = 0.5;
    let region = in_box(size);
    run_until(&mut world, &mut m, 1.5, 1.0 / 240.0, &region);
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.note("density measured from 0.5 s");
    Outcome::new(m, &world)
}

/// 7a: one particle falls into a box.
pub(super) fn one_particle(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let size = Vec3::splat(0.2);
    let v_ref = (2.0 * G * size.y).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    world.add_particle(Vec3::new(0.1, 0.15, 0.1), Vec3::ZERO);
    let mut m = Monitor::closed(v_ref);
    if solver != SolverKind::Dfsph {
        // a lone particle meeting a wall at v stores its kinetic energy as compression:
        // ½ v² = ½ c² e², so e = v/c = 1/10 at v_ref (c = 10 v_ref); the mean over one
        // particle is that particle's compression
        m.density_bound_pct = Some(100.0 * SPEED_BOUND_FACTOR * v_ref / (10.0 * v_ref));
    }
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &in_box(size));
    m.check(world.len() == 1, format!("{} particles left", world.len()));
    if let Some(p) = world.positions().first() {
        m.note(format!("rests at y = {:.4} m", p.y));
    }
    Outcome::new(m, &world)
}

/// 7b: a box and no particles.
pub(super) fn no_particles(solver: SolverKind) -> Outcome {
    let size = Vec3::splat(0.2);
    let mut world = tank_world(settings(solver, 0.01, 1.0), size);
    let mut m = Monitor::closed(1.0);
    run_until(&mut world, &mut m, 0.5, 1.0 / 60.0, &in_box(size));
    m.check(world.is_empty(), "particles appeared");
    m.check(m.substeps > 0, "no substeps");
    let last = *world.last_stats();
    m.check(
        last.density_error_avg == 0.0 && last.max_speed == 0.0 && last.kinetic_energy == 0.0,
        format!("empty world reports {last:?}"),
    );
    Outcome::new(m, &world)
}

/// 7c: all particles removed mid-run, once by the host and once by a kill volume.
pub(super) fn all_removed(solver: SolverKind) -> Outcome {
    let (mut world, mut m, n) = block_in_tank(solver);
    let region = in_box(SMALL_TANK);
    run_until(&mut world, &mut m, 0.3, 1.0 / 240.0, &region);
    world.clear_fluid();
    m.host_removed();
    run_until(&mut world, &mut m, 0.4, 1.0 / 240.0, &region);
    m.check(world.is_empty(), "clear_fluid left particles");
    let again = add_resting_block(&mut world);
    run_until(&mut world, &mut m, 0.7, 1.0 / 240.0, &region);
    world.kill_volumes.push(KillVolume {
        region: Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)),
    });
    // the kill volume covers the box: its removals are not leaks
    m.closed = false;
    let removed_before = m.removed;
    run_until(&mut world, &mut m, 0.8, 1.0 / 240.0, &region);
    let killed = (m.removed - removed_before) as usize;
    m.check(world.is_empty(), "the kill volume left particles");
    m.check(
        killed == again,
        format!("the kill volume removed {killed} of {again}"),
    );
    m.check(m.removed as usize == again, "removed at other times");
    m.note(format!("{n} cleared by the host, {again} by a kill volume"));
    Outcome::new(m, &world)
}

/// 7d: particles added mid-run: a block at 5 m/s into a resting one. The first substep after
/// the addition must already respect the new speed (CFL).
pub(super) fn added_mid_run(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    let size = Vec3::new(0.3, 0.4, 0.14);
    let speed = 5.0;
    let v_ref = (speed * speed + 2.0 * G * size.y).sqrt();
    let mut world = tank_world(settings(solver, r, v_ref), size);
    let region = in_box(size);
    let mut m = Monitor::closed(v_ref);
    let n = add_block(&mut world, Vec3::splat(2.0 * d), [10, 4, 4], Vec3::ZERO);
    run_until(&mut world, &mut m, 0.4, 1.0 / 240.0, &region);
    let added = add_block(
        &mut world,
        Vec3::new(2.0 * d, 0.25, 2.0 * d),
        [10, 3, 4],
        Vec3::NEG_Y * speed,
    );
    // one frame of exactly one CFL step's worth of the old state
    let f = world.advance(1.0 / 240.0);
    m.observe(&world, &f, &region);
    let cfl = match world.settings().time_step {
        TimeStepMode::Cfl { cfl, .. } => cfl,
        TimeStepMode::Fixed { .. } => 1.0,
    };
    let allowed = cfl * d / speed;
    m.check(
        f.dt_max <= allowed * 1.0001,
        format!(
            "first substep after adding {speed} m/s particles was {:.2e} s > CFL {allowed:.2e} s",
            f.dt_max
        ),
    );
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &region);
    m.check(
        world.len() == n + added,
        format!("{} of {} particles left", world.len(), n + added),
    );
    m.note(format!(
        "{n} resting + {added} added at {speed} m/s; first substep {:.2e} s (CFL bound {allowed:.2e} s)",
        f.dt_max
    ));
    Outcome::new(m, &world)
}

/// A resting block in a box for the step-guard cases.
pub(super) fn guard_world(
    solver: SolverSettings,
    time_step: TimeStepMode,
) -> (FluidWorld, Vec3, usize) {
    let r = 0.01;
    let d = 2.0 * r;
    let size = SMALL_TANK;
    let s = SimulationSettings {
        particle_radius: r,
        solver,
        time_step,
        ..Default::default()
    };
    let mut world = tank_world(s, size);
    let n = add_block(
        &mut world,
        Vec3::splat(2.0 * d),
        [6, 6, 4],
        Vec3::new(1.0, 0.0, 0.0),
    );
    (world, size, n)
}

/// 8a: fixed steps of 0.1 s, far beyond every bound: each is split, and the splits are reported.
pub(super) fn dt_far_beyond(solver: SolverKind) -> Outcome {
    let size_y = 0.3;
    let v_ref = (1.0 + 2.0 * G * size_y).sqrt();
    let (mut world, size, n) = guard_world(solver.settings(v_ref), TimeStepMode::Fixed { dt: 0.1 });
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    let mut fixed_steps = 0u64;
    m.begin(&world, &region);
    while world.time() < 1.0 - 1e-9 {
        let before = world.time();
        let f = world.advance(0.1);
        m.observe(&world, &f, &region);
        if world.time() > before {
            fixed_steps += 1;
        }
    }
    m.check(
        m.splits == fixed_steps,
        format!("{} of {fixed_steps} fixed steps split", m.splits),
    );
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.note(format!(
        "{fixed_steps} fixed steps of 0.1 s in {} substeps",
        m.substeps
    ));
    Outcome::new(m, &world)
}

/// 8b: the solver's stiffness far beyond the stable range for the CFL bounds: a speed of sound
/// 100 times the rule (10⁴ × the stiffness) for Müller 2003 and WCSPH, so that the CFL wants
/// steps below dt_min (clamped, reported); DFSPH, which has no stiffness, with a tolerance it
/// cannot reach (10⁻⁶ %) in 5 iterations (capped, reported).
pub(super) fn stiffness_far_beyond(solver: SolverKind) -> Outcome {
    let size_y = 0.3;
    let v_ref = (1.0 + 2.0 * G * size_y).sqrt();
    let solver_settings = match solver.settings(v_ref) {
        SolverSettings::Muller2003 {
            gas_constant,
            negative_pressure,
        } => SolverSettings::Muller2003 {
            gas_constant: gas_constant * 1.0e4,
            negative_pressure,
        },
        SolverSettings::Wcsph {
            stiffness,
            exponent,
        } => SolverSettings::Wcsph {
            stiffness: stiffness * 1.0e4,
            exponent,
        },
        SolverSettings::Dfsph { .. } => SolverSettings::Dfsph {
            max_density_error_pct: 1.0e-6,
            min_iterations: 2,
            max_iterations: 5,
            divergence_solve: true,
            max_divergence_error_pct: 1.0e-6,
            max_divergence_iterations: 5,
            warm_start: true,
        },
    };
    let (mut world, size, n) = guard_world(
        solver_settings,
        TimeStepMode::Cfl {
            cfl: 0.4,
            dt_min: 1.0e-5,
            dt_max: 5.0e-3,
        },
    );
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    run_until(&mut world, &mut m, 0.25, 1.0 / 240.0, &region);
    match solver {
        SolverKind::Dfsph => {
            m.check(
                m.solver_capped > 0,
                "no substep reported at the iteration cap",
            );
            m.check(
                m.pressure_iterations <= 5 * m.substeps,
                format!(
                    "{} density iterations in {} substeps: more than the cap of 5",
                    m.pressure_iterations, m.substeps
                ),
            );
            m.note(format!(
                "{} of {} substeps at the cap of 5 iterations",
                m.solver_capped, m.substeps
            ));
        }
        _ => m.check(
            m.cfl_clamped == m.substeps,
            format!(
                "{} of {} substeps reported clamped",
                m.cfl_clamped, m.substeps
            ),
        ),
    }
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    Outcome::new(m, &world)
}

/// 9: an emitter into a closed box at its budget for two minutes of simulated time.
pub(super) fn emitter_at_budget(solver: SolverKind) -> Outcome {
    let r = 0.03;
    let budget = 60;
    let size = Vec3::new(0.36, 0.36, 0.36);
    let speed = 0.5;
    let v_ref = (speed * speed + 2.0 * G * size.y).sqrt();
    let mut s = settings(solver, r, v_ref);
    s.max_particles = budget;
    let mut world = tank_world(s, size);
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.18, 0.25, 0.18),
        direction: Vec3::NEG_Y,
        radius: 0.06,
        speed,
        rate: None,
        enabled: true,
    });
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    let mut most = 0;
    let mut full_at = None;
    m.begin(&world, &region);
    while world.time() < 120.0 - 1e-9 {
        let f = world.advance(1.0 / 60.0);
        m.observe(&world, &f, &region);
        most = most.max(world.len());
        if full_at.is_none() && world.len() == budget {
            full_at = Some(world.time());
        }
    }
    m.check(
        most <= budget,
        format!("{most} particles > budget {budget}"),
    );
    m.check(
        world.len() == budget,
        format!("{} particles at the end", world.len()),
    );
    m.check(
        world.emitters[0].emitted as usize == budget,
        format!("emitted {}", world.emitters[0].emitted),
    );
    m.check(world.budget_left() == 0, "budget left at the end");
    m.note(format!(
        "budget {budget} reached at {:.2} s, held to 120 s; most seen {most}",
        full_at.unwrap_or(f64::NAN)
    ));
    Outcome::new(m, &world)
}

/// 10: a stream onto a plate in an open scene; the water runs off and is recycled by a kill
/// volume (one side) and the domain (the other). The particle arrays stop growing.
pub(super) fn open_scene_recycles(solver: SolverKind) -> Outcome {
    let r = 0.02;
    let d = 2.0 * r;
    let budget = 300;
    let drop = 0.3;
    let speed = 1.0;
    let v_ref = (speed * speed + 2.0 * G * (drop + 0.5)).sqrt();
    let mut s = settings(solver, r, v_ref);
    s.max_particles = budget;
    s.domain = Aabb::new(Vec3::new(-1.0, -0.5, -1.0), Vec3::new(1.0, 1.0, 1.0));
    let mut world = FluidWorld::new(s).expect("valid settings");
    let plate = sampling::box_surface(
        Vec3::new(-0.15, -0.04, -0.15),
        Vec3::new(0.15, 0.0, 0.15),
        d,
    )
    .expect("plate");
    world.add_boundary(BoundarySet::new(
        "plate",
        BoundaryMotion::Static,
        plate,
        Pose::default(),
    ));
    world.kill_volumes.push(KillVolume {
        region: Aabb::new(Vec3::new(-1.0, -0.4, -1.0), Vec3::new(0.0, -0.3, 1.0)),
    });
    world.add_emitter(NozzleEmitter {
        position: Vec3::new(0.05, drop, 0.0),
        direction: Vec3::NEG_Y,
        radius: 0.04,
        speed,
        rate: None,
        enabled: true,
    });
    let mut m = Monitor::new(v_ref);
    // the plate is a solid: a particle inside it went through its surface
    let region = |p: Vec3| {
        if p.x.abs() < 0.15 - 1e-4 && p.z.abs() < 0.15 - 1e-4 && p.y < -1e-4 && p.y > -0.04 + 1e-4 {
            Region::Outside
        } else if p.y > 0.0 {
            Region::Inside
        } else {
            Region::Neutral
        }
    };
    run_until(&mut world, &mut m, 1.0, 1.0 / 120.0, &region);
    let capacity = |w: &FluidWorld| {
        let p = &w.particles;
        [
            p.position.capacity(),
            p.velocity.capacity(),
            p.carried().capacity(),
            p.id.capacity(),
        ]
    };
    // arrays swap buffers with their scratch when sorted, so the capacity of one array may
    // alternate between two buffers: bounded means the largest seen does not grow
    let largest = |w: &FluidWorld| capacity(w).into_iter().max().unwrap_or(0);
    let mut warm = 0;
    while world.time() < 4.0 - 1e-9 {
        let f = world.advance(1.0 / 120.0);
        m.observe(&world, &f, region);
        warm = warm.max(largest(&world));
    }
    let removed_warm = m.removed;
    let mut most = 0;
    let mut later = 0;
    while world.time() < 10.0 - 1e-9 {
        let f = world.advance(1.0 / 120.0);
        m.observe(&world, &f, region);
        most = most.max(world.len());
        later = later.max(largest(&world));
    }
    m.check(
        later <= warm,
        format!("array capacity grew from {warm} (warm-up) to {later}"),
    );
    m.check(
        most <= budget,
        format!("{most} particles > budget {budget}"),
    );
    let emitted = world.emitters[0].emitted;
    m.check(
        emitted == world.len() as u64 + m.removed,
        format!(
            "emitted {emitted} ≠ {} present + {} removed",
            world.len(),
            m.removed
        ),
    );
    m.check(
        m.removed >= 2 * budget as u64,
        format!("only {} removed: not recycled", m.removed),
    );
    m.check(
        m.removed > removed_warm,
        "nothing was recycled after the warm-up",
    );
    m.note(format!(
        "{emitted} emitted through a budget of {budget}, {} recycled; largest array capacity \
         {warm} in 1–4 s, {later} in 4–10 s",
        m.removed
    ));
    Outcome::new(m, &world)
}

/// 11: resting water for 100 000 fixed steps: kinetic energy near zero, no drift, no creep.
pub(super) fn resting_100k_steps(solver: SolverKind) -> Outcome {
    let r = 0.01;
    let d = 2.0 * r;
    // 4 × 4 columns, 4 layers deep (8 cm), the outer ones at the walls' rest gap
    let gap = sampling::WALL_REST_GAP * d;
    let width = 3.0 * d + 2.0 * gap;
    let size = Vec3::new(width, 8.0 * d, width);
    let depth = 4.0 * d;
    let v_ref = (2.0 * G * depth).sqrt();
    let dt = 1.0e-3;
    let s = SimulationSettings {
        time_step: TimeStepMode::Fixed { dt },
        ..settings(solver, r, v_ref)
    };
    let mut world = tank_world(s, size);
    let n = add_block(&mut world, Vec3::splat(gap), [4, 4, 4], Vec3::ZERO);
    let mut m = Monitor::closed(v_ref);
    let region = in_box(size);
    // settle 10 s, then watch the remaining 90 000 steps
    let steps = 100_000u64;
    let settle = 10_000u64;
    m.measure_from = settle as f64 * dt as f64 - 1e-6;
    m.speed_from = m.measure_from;
    m.begin(&world, &region);
    while world.step_count() < settle {
        let f = world.advance(dt);
        m.observe(&world, &f, &region);
    }
    let (_, c0) = energy_and_centre(&world);
    let (mut ke_max, mut drift_max) = (0.0f64, 0.0f32);
    let mut checked = 0u64;
    while world.step_count() < steps {
        let f = world.advance(dt);
        checked += 1;
        if checked.is_multiple_of(50) {
            m.observe(&world, &f, &region);
            let (ke, c) = energy_and_centre(&world);
            ke_max = ke_max.max(ke);
            drift_max = drift_max.max((c - c0).length());
        } else {
            m.observe(&world, &f, |_| Region::Neutral);
        }
    }
    // bounds: a particle of mass m at speed 1 cm/s has ½ m (0.01)² J; the centre of mass may
    // move by at most 1 % of a spacing over the last 90 s
    let mass = world.settings().particle_mass() as f64;
    let ke_bound = 0.5 * mass * 0.01f64.powi(2);
    let drift_bound = 0.01 * d;
    m.check(
        ke_max <= ke_bound,
        format!("kinetic energy per particle {ke_max:.2e} J > {ke_bound:.2e} J"),
    );
    m.check(
        drift_max <= drift_bound,
        format!("centre of mass drifted {drift_max:.2e} m > {drift_bound:.2e} m"),
    );
    m.check(
        world.len() == n,
        format!("{} of {n} particles left", world.len()),
    );
    m.check(world.step_count() == steps, "step count");
    m.note(format!(
        "{n} particles, {steps} steps of {dt} s; after 10 s: KE/particle ≤ {ke_max:.2e} J \
         (bound {ke_bound:.1e}), centre-of-mass drift ≤ {drift_max:.2e} m (bound {drift_bound:.0e})"
    ));
    Outcome::new(m, &world)
}

/// 12: a NaN velocity, then an infinite position, injected into single particles: each is
/// quarantined and reported, the rest go on.
pub(super) fn non_finite_injected(solver: SolverKind) -> Outcome {
    let (mut world, mut m, n) = block_in_tank(solver);
    let region = in_box(SMALL_TANK);
    run_until(&mut world, &mut m, 0.3, 1.0 / 240.0, &region);
    world.particles.velocity[17] = Vec3::new(f32::NAN, 0.0, 0.0);
    let f = world.advance(1.0 / 240.0);
    m.observe(&world, &f, &region);
    m.check(
        f.non_finite == 1 && world.len() == n - 1,
        format!(
            "NaN velocity: {} quarantined, {} of {n} left",
            f.non_finite,
            world.len()
        ),
    );
    run_until(&mut world, &mut m, 0.5, 1.0 / 240.0, &region);
    world.particles.position[3].y = f32::INFINITY;
    let f = world.advance(1.0 / 240.0);
    m.observe(&world, &f, &region);
    m.check(
        f.non_finite == 1 && world.len() == n - 2,
        format!(
            "infinite position: {} quarantined, {} of {n} left",
            f.non_finite,
            world.len()
        ),
    );
    m.expected_quarantine = 2;
    run_until(&mut world, &mut m, 1.0, 1.0 / 240.0, &region);
    m.check(world.len() == n - 2, format!("{} of {n} left", world.len()));
    m.note(format!("{n} particles, 2 injected"));
    Outcome::new(m, &world)
}
