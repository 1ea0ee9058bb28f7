//! What every case measures: the containment regions, the monitor that watches a run, and a
//! run's outcome.

use super::*;

/// Where a particle is relative to a case's containment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Region {
    /// Contained.
    Inside,
    /// On the far side of a wall.
    Outside,
    /// Neither (above a cup's rim, say): crossing through here is not a leak.
    Neutral,
}

/// Watches a run: leaks, non-finite values, density error, speeds, and what the step guards did.
pub(super) struct Monitor {
    pub(super) v_ref: f32,
    pub(super) measure_from: f64,
    /// Speed is measured from this time on (0 but in case 11, which watches a settled state).
    pub(super) speed_from: f64,
    /// The containment is closed: a particle the domain or a kill volume removed got out.
    pub(super) closed: bool,
    pub(super) epoch: u32,
    pub(super) last_seen: Vec<u32>,
    pub(super) last_region: Vec<Region>,
    pub(super) leaked: Vec<bool>,
    pub(super) leaks: usize,
    pub(super) non_finite_seen: usize,
    pub(super) quarantined: usize,
    pub(super) expected_quarantine: usize,
    /// A case's own density bound (per cent), where the solver's does not apply.
    pub(super) density_bound_pct: Option<f32>,
    /// The particles the density is measured over, where not all of them (a case's own
    /// choice; measured from the particles' densities once per frame instead of every
    /// substep).
    pub(super) density_over: Option<Box<dyn Fn(Vec3) -> bool + Send>>,
    pub(super) density_avg: f32,
    pub(super) density_peak: f32,
    pub(super) max_speed: f32,
    pub(super) window_speed: f32,
    pub(super) substeps: u64,
    pub(super) cfl_clamped: u64,
    pub(super) splits: u64,
    pub(super) viscosity_limited: u64,
    pub(super) too_soft: u64,
    pub(super) solver_capped: u64,
    pub(super) pressure_clamped: u64,
    pub(super) pressure_iterations: u64,
    pub(super) removed: u64,
    pub(super) emitted: u64,
    pub(super) dropped: f64,
    pub(super) failures: Vec<String>,
    pub(super) notes: Vec<String>,
}

impl Monitor {
    pub(super) fn closed(v_ref: f32) -> Self {
        Self {
            closed: true,
            ..Self::new(v_ref)
        }
    }

    pub(super) fn new(v_ref: f32) -> Self {
        Self {
            v_ref,
            measure_from: 0.0,
            speed_from: 0.0,
            closed: false,
            epoch: 0,
            last_seen: Vec::new(),
            last_region: Vec::new(),
            leaked: Vec::new(),
            leaks: 0,
            non_finite_seen: 0,
            quarantined: 0,
            expected_quarantine: 0,
            density_bound_pct: None,
            density_over: None,
            density_avg: 0.0,
            density_peak: 0.0,
            max_speed: 0.0,
            window_speed: 0.0,
            substeps: 0,
            cfl_clamped: 0,
            splits: 0,
            viscosity_limited: 0,
            too_soft: 0,
            solver_capped: 0,
            pressure_clamped: 0,
            pressure_iterations: 0,
            removed: 0,
            emitted: 0,
            dropped: 0.0,
            failures: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Records a frame and classifies every particle with `region`.
    pub(super) fn observe(
        &mut self,
        world: &FluidWorld,
        frame: &FrameStats,
        region: impl Fn(Vec3) -> Region,
    ) {
        self.substeps += frame.substeps as u64;
        self.cfl_clamped += frame.cfl_clamped as u64;
        self.splits += frame.fixed_step_splits as u64;
        self.viscosity_limited += frame.viscosity_limited as u64;
        self.too_soft += frame.too_soft as u64;
        self.solver_capped += frame.solver_capped as u64;
        self.pressure_clamped += frame.pressure_clamped as u64;
        self.pressure_iterations += frame.pressure_iterations as u64;
        self.removed += frame.removed as u64;
        self.emitted += frame.emitted as u64;
        self.dropped += frame.dropped;
        self.quarantined += frame.non_finite;
        self.window_speed = self.window_speed.max(frame.max_speed);
        if world.time() >= self.measure_from {
            let (avg, peak) = match &self.density_over {
                None => (frame.density_error_avg_peak, frame.density_error_max_peak),
                Some(over) => {
                    let (mut sum, mut peak, mut n) = (0.0f64, 0.0f32, 0usize);
                    for (x, rho) in world.positions().iter().zip(world.densities()) {
                        if over(*x) {
                            sum += f64::from((rho - 1.0).max(0.0));
                            peak = peak.max(rho - 1.0);
                            n += 1;
                        }
                    }
                    ((sum / n.max(1) as f64) as f32, peak)
                }
            };
            self.density_avg = self.density_avg.max(avg);
            self.density_peak = self.density_peak.max(peak);
        }
        if world.time() >= self.speed_from {
            self.max_speed = self.max_speed.max(frame.max_speed);
        }
        let p = &world.particles;
        self.non_finite_seen += p
            .position
            .iter()
            .zip(&p.velocity)
            .filter(|(x, v)| !(x.is_finite() && v.is_finite()))
            .count();
        self.non_finite_seen += world.densities().iter().filter(|d| !d.is_finite()).count();
        self.non_finite_seen += world.pressures().iter().filter(|d| !d.is_finite()).count();
        self.epoch += 1;
        for (x, &id) in p.position.iter().zip(&p.id) {
            let id = id as usize;
            if id >= self.last_region.len() {
                self.last_region.resize(id + 1, Region::Neutral);
                self.leaked.resize(id + 1, false);
                self.last_seen.resize(id + 1, 0);
            }
            self.last_seen[id] = self.epoch;
            let now = region(*x);
            if now == Region::Neutral {
                self.last_region[id] = now;
                continue;
            }
            if now == Region::Outside && self.last_region[id] == Region::Inside && !self.leaked[id]
            {
                self.leaked[id] = true;
                self.leaks += 1;
            }
            self.last_region[id] = now;
        }
        // particles gone since the last frame: in a closed container only a particle that got
        // out can meet the domain's edge (or a kill volume outside); quarantined ones are not
        // leaks
        let mut vanished = 0;
        for (id, seen) in self.last_seen.iter().enumerate() {
            if *seen + 1 == self.epoch && !self.leaked[id] {
                vanished += 1;
            }
        }
        if self.closed && vanished > frame.non_finite {
            for (id, seen) in self.last_seen.iter().enumerate() {
                if *seen + 1 == self.epoch {
                    self.leaked[id] = true;
                }
            }
            self.leaks += vanished - frame.non_finite;
        }
    }

    /// Registers the particles present before the first frame (so that a particle lost in the
    /// first frame is counted) without recording a frame.
    pub(super) fn begin(&mut self, world: &FluidWorld, region: impl Fn(Vec3) -> Region) {
        self.observe(world, &FrameStats::default(), region);
    }

    /// The host removed particles on purpose: they are not leaks.
    pub(super) fn host_removed(&mut self) {
        self.epoch += 1;
    }

    /// Largest speed since the last call.
    pub(super) fn take_window_speed(&mut self) -> f32 {
        std::mem::take(&mut self.window_speed)
    }

    /// Stops watching these particles (stable ids) for leaks: their side of a wall is
    /// ambiguous (the wall landed on them).
    pub(super) fn exempt_from_leaks(&mut self, ids: impl IntoIterator<Item = u32>) {
        for id in ids {
            if let Some(l) = self.leaked.get_mut(id as usize) {
                *l = true;
            }
        }
    }

    /// Forgets where the particles were (after the containment itself jumped).
    pub(super) fn reset_regions(&mut self) {
        self.last_region
            .iter_mut()
            .for_each(|r| *r = Region::Neutral);
    }

    pub(super) fn check(&mut self, ok: bool, what: impl Into<String>) {
        if !ok {
            self.failures.push(what.into());
        }
    }

    pub(super) fn note(&mut self, what: impl Into<String>) {
        self.notes.push(what.into());
    }
}

/// A finished run: the monitor and the world's final counters.
pub(super) struct Outcome {
    pub(super) monitor: Monitor,
    pub(super) steps: u64,
    pub(super) simulated: f64,
}

impl Outcome {
    pub(super) fn new(monitor: Monitor, world: &FluidWorld) -> Self {
        Self {
            monitor,
            steps: world.step_count(),
            simulated: world.time(),
        }
    }

    pub(super) fn finish(self, case: &'static str, solver: SolverKind, wall_s: f64) -> CaseResult {
        let mut m = self.monitor;
        let bounds = Bounds {
            density_error_pct: m.density_bound_pct.unwrap_or(solver.density_bound_pct()),
            speed: SPEED_BOUND_FACTOR * m.v_ref,
        };
        let density_pct = 100.0 * m.density_avg;
        let unexpected = m.quarantined.abs_diff(m.expected_quarantine);
        let non_finite = m.non_finite_seen + unexpected;
        let mut failures = Vec::new();
        if m.leaks > 0 {
            failures.push(format!("{} particles went through a wall", m.leaks));
        }
        if m.non_finite_seen > 0 {
            failures.push(format!("{} non-finite values seen", m.non_finite_seen));
        }
        if m.quarantined != m.expected_quarantine {
            failures.push(format!(
                "{} particles quarantined, expected {}",
                m.quarantined, m.expected_quarantine
            ));
        }
        if density_pct.is_nan() || density_pct > bounds.density_error_pct {
            failures.push(format!(
                "mean density error {density_pct:.3} % > {} %",
                bounds.density_error_pct
            ));
        }
        if m.max_speed.is_nan() || m.max_speed > bounds.speed {
            failures.push(format!(
                "max speed {:.2} m/s > {:.2} m/s",
                m.max_speed, bounds.speed
            ));
        }
        failures.append(&mut m.failures);
        let mut notes = m.notes.clone();
        let guards: Vec<String> = [
            ("CFL-clamped", m.cfl_clamped as f64),
            ("fixed-step splits", m.splits as f64),
            ("viscosity-limited", m.viscosity_limited as f64),
            ("solver at its cap", m.solver_capped as f64),
            ("separation-speed clamps", m.pressure_clamped as f64),
            ("too soft (v > c/10)", m.too_soft as f64),
        ]
        .iter()
        .filter(|(_, n)| *n > 0.0)
        .map(|(what, n)| format!("{what} {n}"))
        .collect();
        if !guards.is_empty() {
            notes.push(format!("guards: {}", guards.join(", ")));
        }
        if m.dropped > 0.0 {
            notes.push(format!("{:.3} s dropped at max_substeps", m.dropped));
        }
        if m.removed > 0 {
            notes.push(format!("{} removed (domain / kill volumes)", m.removed));
        }
        if m.quarantined > 0 {
            notes.push(format!("{} quarantined", m.quarantined));
        }
        CaseResult {
            case,
            solver: solver.name(),
            passed: failures.is_empty(),
            leaks: m.leaks,
            non_finite,
            quarantined: m.quarantined,
            max_density_error_pct: density_pct,
            peak_density_error_pct: 100.0 * m.density_peak,
            max_speed: m.max_speed,
            bounds,
            steps: self.steps,
            simulated_s: self.simulated,
            wall_s,
            failures,
            notes: notes.join("; "),
        }
    }
}
