//! `--screenshot PATH --frames N` (render N frames, save the window, exit) and
//! `--record DIR` (save every frame as a numbered PNG). While capturing, every frame advances
//! the simulation by exactly 1/60 s, so a capture shows the same thing on any machine.
//!
//! `--warmup-seconds S` comes first: once the scene is ready (every collider sampled, the
//! emitter attached), each frame advances the simulation by [`WARMUP_FRAME_S`] (30 fixed
//! steps of 1/60 s) until the fluid's clock reads S, and only then are frames counted. The
//! fixed steps are the same as without a warm-up, only fewer frames are drawn meanwhile.

use crate::scenes::SceneKind;
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured, save_to_disk};
use bevy::time::TimeUpdateStrategy;
use bevy_sph::Sph;
use std::path::PathBuf;
use std::time::Duration;

/// Frames a screenshot waits for when `--frames` is not given.
pub const DEFAULT_SCREENSHOT_FRAMES: u32 = 240;

/// What to capture.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct Capture {
    /// Save the window to this PNG after `frames` frames, then exit.
    pub screenshot: Option<PathBuf>,
    /// Save every frame into this directory.
    pub record: Option<PathBuf>,
    /// Frames to render (screenshot: before the shot; record: in total, then exit).
    pub frames: Option<u32>,
    /// Frames rendered so far.
    pub frame: u32,
    /// Frames of the recording written to disk so far.
    pub saved: u32,
    /// Simulated seconds to run, in large steps, before the first counted frame (0: none).
    pub warmup_seconds: f64,
    /// The scene the app opens (its readiness starts the warm-up).
    pub scene: SceneKind,
}

/// Simulated seconds one frame advances while warming up (30 fixed steps of 1/60 s).
pub const WARMUP_FRAME_S: f64 = 0.5;

/// The capture's frame step (s).
const FRAME_S: f64 = 1.0 / 60.0;

/// Captures frames.
pub struct CapturePlugin(pub Capture);

impl Plugin for CapturePlugin {
    fn build(&self, app: &mut App) {
        let c = self.0.clone();
        if c.screenshot.is_none() && c.record.is_none() {
            return;
        }
        if let Some(dir) = &c.record
            && let Err(e) = std::fs::create_dir_all(dir)
        {
            error!("teapot: cannot create {}: {e}", dir.display());
        }
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            FRAME_S,
        )))
        .insert_resource(Time::<Fixed>::from_hz(60.0))
        .insert_resource(WarmUp {
            done: c.warmup_seconds <= 0.0,
        })
        .insert_resource(c)
        .add_systems(
            Last,
            (
                warm_up.run_if(|w: Res<WarmUp>| !w.done),
                capture.run_if(|w: Res<WarmUp>| w.done),
            )
                .chain(),
        );
    }
}

/// Whether the warm-up is over (frames are counted from then on).
#[derive(Resource, Debug, Clone, Copy)]
struct WarmUp {
    done: bool,
}

/// Sets the next frame's time step: [`WARMUP_FRAME_S`] (or what is left) once the scene is
/// ready, 1/60 s before; back to 1/60 s and the app's catch-up limit when the fluid's clock
/// has reached the warm-up.
fn warm_up(world: &mut World) {
    let (target, scene) = {
        let c = world.resource::<Capture>();
        (c.warmup_seconds, c.scene)
    };
    let elapsed = world.resource::<Time<Sph>>().elapsed_secs_f64();
    let left = target - elapsed;
    let step = if left <= FRAME_S * 0.5 {
        info!("teapot: warmed up, {elapsed:.2} s simulated");
        world.resource_mut::<WarmUp>().done = true;
        None
    } else if crate::headless::scene_ready_in(world, scene) {
        // whole fixed steps, so the clock lands on the target
        let steps = (left.min(WARMUP_FRAME_S) / FRAME_S).round().max(1.0);
        Some(steps * FRAME_S)
    } else {
        None
    };
    let (delta, max_delta) = match step {
        Some(s) => (s, s),
        None => (FRAME_S, crate::MAX_CATCH_UP),
    };
    world.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        delta,
    )));
    world
        .resource_mut::<Time<Virtual>>()
        .set_max_delta(Duration::from_secs_f64(max_delta));
}

fn capture(mut commands: Commands, mut c: ResMut<Capture>, mut exit: MessageWriter<AppExit>) {
    c.frame += 1;
    let frame = c.frame;
    if let Some(dir) = c.record.clone() {
        let limit = c.frames.filter(|_| c.screenshot.is_none());
        if limit.is_none_or(|n| frame <= n) {
            let path = dir.join(format!("frame_{frame:05}.png"));
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path))
                .observe(|_: On<ScreenshotCaptured>, mut c: ResMut<Capture>| c.saved += 1);
        }
        // screenshots arrive a few frames late: exit once the last one is on disk
        if let Some(n) = limit {
            if c.saved >= n {
                info!("teapot: recorded {n} frames into {}", dir.display());
                exit.write(AppExit::Success);
            } else if frame > n + 300 {
                error!("teapot: only {} of {n} frames were recorded", c.saved);
                exit.write(AppExit::error());
            }
        }
    }
    if let Some(path) = c.screenshot.clone() {
        let n = c.frames.unwrap_or(DEFAULT_SCREENSHOT_FRAMES);
        if frame == n {
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path))
                .observe(check_not_blank);
        }
        if frame > n + 120 {
            error!("teapot: the screenshot was not captured within 120 frames");
            exit.write(AppExit::error());
        }
    }
}

/// Below this spread of brightness (standard deviation, 0–255) a screenshot counts as blank.
pub const BLANK_SPREAD: f32 = 4.0;

/// Standard deviation of the brightness (mean of the first three channels, 0–255) of pixels
/// of `bytes_per_pixel` bytes; 0 for a uniform image.
pub fn brightness_spread(data: &[u8], bytes_per_pixel: usize) -> f32 {
    if bytes_per_pixel < 3 || data.len() < bytes_per_pixel {
        return 0.0;
    }
    let (mut sum, mut sum2, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for px in data.chunks_exact(bytes_per_pixel) {
        let v = (px[0] as f64 + px[1] as f64 + px[2] as f64) / 3.0;
        sum += v;
        sum2 += v * v;
        n += 1.0;
    }
    let mean = sum / n;
    ((sum2 / n - mean * mean).max(0.0)).sqrt() as f32
}

/// Exits after the screenshot: with an error (code 3) if it is blank.
fn check_not_blank(shot: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>) {
    let image = &shot.image;
    let bytes_per_pixel = image
        .texture_descriptor
        .format
        .block_copy_size(None)
        .unwrap_or(4) as usize;
    let spread = image
        .data
        .as_deref()
        .map_or(0.0, |d| brightness_spread(d, bytes_per_pixel));
    if spread < BLANK_SPREAD {
        error!("teapot: the screenshot is blank (brightness spread {spread:.2} < {BLANK_SPREAD})");
        exit.write(AppExit::from_code(3));
    } else {
        info!("teapot: screenshot brightness spread {spread:.1} (not blank)");
        exit.write(AppExit::Success);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_images_are_blank_and_scenes_are_not() {
        let grey = vec![90u8; 64 * 4];
        assert_eq!(brightness_spread(&grey, 4), 0.0);
        let mut scene = grey.clone();
        for (i, px) in scene.chunks_exact_mut(4).enumerate() {
            if i % 3 == 0 {
                px[..3].copy_from_slice(&[230, 200, 180]);
            }
        }
        assert!(brightness_spread(&scene, 4) > BLANK_SPREAD);
        assert_eq!(brightness_spread(&[], 4), 0.0);
    }
}
