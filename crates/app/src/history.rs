//! Live figures of the simulation: a short history of every fixed step (cost, substeps,
//! density error) and the real-time factor, for the inspector's numbers and plot.

use bevy::prelude::*;
use bevy_sph::prelude::*;
use std::collections::VecDeque;

/// Fixed steps kept in the history.
pub const HISTORY_LEN: usize = 300;

/// One fixed step's figures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepSample {
    /// Real time when it ran (s since start).
    pub at: f64,
    /// Simulated time it advanced (s).
    pub simulated: f64,
    /// Wall time of its substeps (ms).
    pub step_ms: f64,
    /// Substeps.
    pub substeps: u32,
    /// Mean compression at its last substep (%).
    pub density_error_pct: f32,
    /// Largest compression at its last substep (%).
    pub max_density_error_pct: f32,
    /// Pressure iterations over its substeps.
    pub pressure_iterations: u32,
    /// Fluid particles after it.
    pub particles: usize,
}

/// The last [`HISTORY_LEN`] fixed steps that advanced the fluid.
#[derive(Resource, Debug, Default, Clone)]
pub struct StepHistory {
    /// Oldest first.
    pub samples: VecDeque<StepSample>,
}

impl StepHistory {
    /// Adds a sample, dropping the oldest beyond [`HISTORY_LEN`].
    pub fn push(&mut self, s: StepSample) {
        if self.samples.len() == HISTORY_LEN {
            self.samples.pop_front();
        }
        self.samples.push_back(s);
    }

    /// The newest sample.
    pub fn last(&self) -> Option<&StepSample> {
        self.samples.back()
    }

    /// Simulated seconds per real second over the samples of the last `window` real seconds
    /// before `now`; `None` without two samples in it.
    pub fn real_time_factor(&self, now: f64, window: f64) -> Option<f64> {
        let recent: Vec<&StepSample> = self
            .samples
            .iter()
            .filter(|s| s.at >= now - window)
            .collect();
        if recent.len() < 2 {
            return None;
        }
        let span = now - recent[0].at;
        if span <= 0.0 {
            return None;
        }
        // the first sample's time was spent before the window opened
        let simulated: f64 = recent[1..].iter().map(|s| s.simulated).sum();
        Some(simulated / span)
    }

    /// Median wall cost per simulated second (s/s) over the history: what this setting costs.
    pub fn cost_per_simulated_second(&self) -> Option<f64> {
        let mut c: Vec<f64> = self
            .samples
            .iter()
            .filter(|s| s.simulated > 0.0)
            .map(|s| s.step_ms * 1e-3 / s.simulated)
            .collect();
        if c.is_empty() {
            return None;
        }
        c.sort_by(f64::total_cmp);
        Some(c[c.len() / 2])
    }
}

/// Records a sample after every fixed step that advanced the fluid.
pub struct HistoryPlugin;

impl Plugin for HistoryPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<StepHistory>()
            .add_systems(FixedUpdate, record.after(SphSystems::Writeback));
    }
}

pub(crate) fn record(
    fluid: Res<FluidParticles>,
    clock: Res<Time<Sph>>,
    real: Res<Time<Real>>,
    mut history: ResMut<StepHistory>,
    mut last_steps: Local<u64>,
) {
    if clock.steps_taken() == *last_steps {
        return; // paused: nothing ran
    }
    *last_steps = clock.steps_taken();
    let f = fluid.last_frame();
    history.push(StepSample {
        at: real.elapsed_secs_f64(),
        simulated: f.simulated,
        step_ms: f.times.total_ms(),
        substeps: f.substeps,
        density_error_pct: f.last.density_error_avg * 100.0,
        max_density_error_pct: f.last.density_error_max * 100.0,
        pressure_iterations: f.pressure_iterations,
        particles: fluid.len(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(at: f64, simulated: f64, step_ms: f64) -> StepSample {
        StepSample {
            at,
            simulated,
            step_ms,
            ..default()
        }
    }

    #[test]
    fn history_is_bounded() {
        let mut h = StepHistory::default();
        for i in 0..(HISTORY_LEN + 50) {
            h.push(sample(i as f64, 0.01, 1.0));
        }
        assert_eq!(h.samples.len(), HISTORY_LEN);
        assert_eq!(h.samples[0].at, 50.0);
    }

    #[test]
    fn real_time_factor_is_simulated_over_real_time() {
        let mut h = StepHistory::default();
        // 1/60 s simulated every 1/30 s of real time: half real time
        for i in 0..100 {
            h.push(sample(i as f64 / 30.0, 1.0 / 60.0, 5.0));
        }
        let now = 99.0 / 30.0;
        let rtf = h.real_time_factor(now, 1.0).unwrap();
        assert!((rtf - 0.5).abs() < 0.02, "{rtf}");
        assert_eq!(StepHistory::default().real_time_factor(1.0, 1.0), None);
    }

    #[test]
    fn cost_is_the_median_wall_time_per_simulated_second() {
        let mut h = StepHistory::default();
        for ms in [10.0, 20.0, 30.0] {
            h.push(sample(0.0, 0.01, ms));
        }
        h.push(sample(0.0, 0.0, 1e6)); // a paused step does not count
        assert!((h.cost_per_simulated_second().unwrap() - 2.0).abs() < 1e-9);
    }
}
