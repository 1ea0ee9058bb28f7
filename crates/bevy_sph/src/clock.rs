//! The fluid's clock, `Time<Sph>`: pause, single step and slow motion, as a Bevy clock.
//!
//! Like Bevy's `Time<Virtual>` and avian's `Time<Physics>`, the fluid keeps its own time. Each
//! run of the plugin's schedule advances `Time<Sph>` by that schedule's delta (times
//! [`SphTime::relative_speed`]), unless the clock is paused; a paused clock still takes the
//! steps asked for with [`SphTime::step_once`]. The fluid is stepped by exactly the clock's
//! delta, and `Time<Sph>::elapsed` is the simulated time.
//!
//! ```
//! use bevy::prelude::*;
//! use bevy_sph::prelude::*;
//!
//! fn keys(keys: Res<ButtonInput<KeyCode>>, mut clock: ResMut<Time<Sph>>) {
//!     if keys.just_pressed(KeyCode::Space) {
//!         clock.toggle_pause();
//!     }
//!     if keys.just_pressed(KeyCode::KeyN) && clock.is_paused() {
//!         clock.step_once();
//!     }
//!     if keys.just_pressed(KeyCode::KeyM) {
//!         clock.set_relative_speed(0.25); // slow motion: a quarter of the schedule's time
//!     }
//! }
//! ```

use bevy::prelude::*;
use std::time::Duration;

/// The context of the fluid's clock `Time<Sph>` (read and change it through [`SphTime`]).
#[derive(Debug, Clone, Copy, PartialEq, Reflect)]
pub struct Sph {
    paused: bool,
    pending_steps: u32,
    relative_speed: f64,
    steps_taken: u64,
}

impl Default for Sph {
    fn default() -> Self {
        Self {
            paused: false,
            pending_steps: 0,
            relative_speed: 1.0,
            steps_taken: 0,
        }
    }
}

/// Pause, single step and speed of the fluid's clock, `Time<Sph>`.
pub trait SphTime {
    /// Stops the fluid (the plugin's systems still apply settings and effects).
    fn pause(&mut self);
    /// Lets the fluid run again.
    fn unpause(&mut self);
    /// Pauses a running clock or resumes a paused one.
    fn toggle_pause(&mut self);
    /// True while paused.
    fn is_paused(&self) -> bool;
    /// While paused, takes exactly one more step (one run of the schedule).
    fn step_once(&mut self);
    /// Single steps asked for and not yet taken.
    fn pending_steps(&self) -> u32;
    /// Steps the fluid has taken (runs of the schedule in which it advanced).
    fn steps_taken(&self) -> u64;
    /// Simulated time per unit of the schedule's time (1 by default).
    fn relative_speed(&self) -> f64;
    /// Sets the simulated time per unit of the schedule's time; a value that is not a finite
    /// number ≥ 0 is ignored (and logged).
    fn set_relative_speed(&mut self, speed: f64);
}

impl SphTime for Time<Sph> {
    fn pause(&mut self) {
        self.context_mut().paused = true;
    }

    fn unpause(&mut self) {
        self.context_mut().paused = false;
    }

    fn toggle_pause(&mut self) {
        let c = self.context_mut();
        c.paused = !c.paused;
    }

    fn is_paused(&self) -> bool {
        self.context().paused
    }

    fn step_once(&mut self) {
        self.context_mut().pending_steps += 1;
    }

    fn pending_steps(&self) -> u32 {
        self.context().pending_steps
    }

    fn steps_taken(&self) -> u64 {
        self.context().steps_taken
    }

    fn relative_speed(&self) -> f64 {
        self.context().relative_speed
    }

    fn set_relative_speed(&mut self, speed: f64) {
        if speed.is_finite() && speed >= 0.0 {
            self.context_mut().relative_speed = speed;
        } else {
            warn!("bevy_sph: Time<Sph> relative speed {speed} refused (a finite number ≥ 0)");
        }
    }
}

/// Advances `Time<Sph>` by the schedule's delta unless paused (a pending single step runs
/// even while paused). The step runs only if this gave the clock a non-zero delta.
pub(crate) fn advance_clock(time: Res<Time>, mut clock: ResMut<Time<Sph>>) {
    let c = *clock.context();
    let runs = !c.paused || c.pending_steps > 0;
    let delta = if runs {
        time.delta().mul_f64(c.relative_speed)
    } else {
        Duration::ZERO
    };
    if runs && c.paused {
        clock.context_mut().pending_steps -= 1;
    }
    if !delta.is_zero() {
        clock.context_mut().steps_taken += 1;
    }
    clock.advance_by(delta);
}

/// Run condition: the fluid's clock advanced in this run of the schedule.
pub fn sph_clock_advanced(clock: Option<Res<Time<Sph>>>) -> bool {
    clock.is_some_and(|c| !c.delta().is_zero())
}
