//! The orbit camera, with the report's mouse and keys: left drag rotates the view, right drag
//! pans, `W` / `S` move nearer / farther (the mouse wheel too). The pointer over an egui panel
//! does not move the camera.

use crate::scenes::{ActiveScene, CameraHome, SceneKind, camera_home};
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use bevy_sph::{FluidRender, FluidRenderMode, FluidSurface};

/// Radians per pixel of drag.
const ROTATE_PER_PIXEL: f32 = 0.006;
/// Distance change per second while W or S is held (fraction of the distance).
const DOLLY_PER_SECOND: f32 = 1.2;

/// A camera orbiting `focus`.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Point looked at.
    pub focus: Vec3,
    /// Distance from it (m).
    pub distance: f32,
    /// Turn about +Y (rad).
    pub yaw: f32,
    /// Elevation (rad, negative looks down), within ±89°.
    pub pitch: f32,
}

impl From<CameraHome> for OrbitCamera {
    fn from(h: CameraHome) -> Self {
        Self {
            focus: h.focus,
            distance: h.distance,
            yaw: h.yaw,
            pitch: h.pitch,
        }
    }
}

impl OrbitCamera {
    /// The camera's transform.
    pub fn transform(&self) -> Transform {
        let rotation = Quat::from_euler(EulerRot::YXZ, self.yaw, self.pitch, 0.0);
        let position = self.focus + rotation * Vec3::new(0.0, 0.0, self.distance);
        Transform::from_translation(position).with_rotation(rotation)
    }

    /// Turns by a drag of `delta` pixels.
    pub fn rotate(&mut self, delta: Vec2) {
        self.yaw -= delta.x * ROTATE_PER_PIXEL;
        let limit = 89f32.to_radians();
        self.pitch = (self.pitch - delta.y * ROTATE_PER_PIXEL).clamp(-limit, limit);
    }

    /// Moves the focus by a drag of `delta` pixels in a view `height` pixels high, so the
    /// point under the cursor stays under it (at the focus distance).
    pub fn pan(&mut self, delta: Vec2, height: f32, fov_y: f32) {
        let t = self.transform();
        let per_pixel = 2.0 * self.distance * (fov_y / 2.0).tan() / height.max(1.0);
        self.focus += (-t.right() * delta.x + t.up() * delta.y) * per_pixel;
    }

    /// Multiplies the distance by `factor`, within 5 cm and 20 m.
    pub fn dolly(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(0.05, 20.0);
    }
}

/// Spawns and drives the camera.
pub struct CameraPlugin;

impl Plugin for CameraPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Startup, spawn_camera).add_systems(
            Update,
            (
                go_home,
                (
                    drag.run_if(pointer_is_free),
                    dolly_keys.run_if(crate::controls::keyboard_is_free),
                ),
                apply_orbit,
            )
                .chain(),
        );
    }
}

/// False while the pointer is over an egui panel (or egui uses a drag).
pub fn pointer_is_free(egui: Option<Res<bevy_egui::input::EguiWantsInput>>) -> bool {
    egui.is_none_or(|e| !e.wants_any_pointer_input())
}

/// How the camera draws the water when it is spawned (`--render`; V switches it later).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InitialRender(pub FluidRenderMode);

fn spawn_camera(
    mut commands: Commands,
    scene: Res<ActiveScene>,
    render: Option<Res<InitialRender>>,
) {
    let orbit = OrbitCamera::from(camera_home(scene.kind));
    let fluid = FluidRender {
        mode: render.map_or_else(default, |r| r.0),
        surface: scene_surface(scene.kind),
    };
    commands.spawn((Camera3d::default(), fluid, orbit.transform(), orbit));
}

/// The water surface of each scene: the box holds ten times the water of the cup (and is seen
/// from farther), so its thickness counts for less absorption.
pub fn scene_surface(kind: SceneKind) -> FluidSurface {
    match kind {
        SceneKind::Teapot => FluidSurface::default(),
        SceneKind::Box => FluidSurface {
            thickness_scale: 5.0,
            ..default()
        },
    }
}

/// A scene load puts the camera at that scene's home, with that scene's water surface.
fn go_home(
    scene: Res<ActiveScene>,
    mut cameras: Query<(&mut OrbitCamera, Option<&mut FluidRender>)>,
) {
    if scene.is_changed() {
        for (mut c, fluid) in &mut cameras {
            *c = OrbitCamera::from(camera_home(scene.kind));
            if let Some(mut f) = fluid {
                f.surface = scene_surface(scene.kind);
            }
        }
    }
}

fn drag(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    windows: Query<&Window>,
    mut cameras: Query<(&mut OrbitCamera, &Projection)>,
) {
    let height = windows.iter().next().map_or(720.0, |w| w.height());
    for (mut c, projection) in &mut cameras {
        if buttons.pressed(MouseButton::Left) {
            c.rotate(motion.delta);
        } else if buttons.pressed(MouseButton::Right) {
            let fov = match projection {
                Projection::Perspective(p) => p.fov,
                _ => std::f32::consts::FRAC_PI_4,
            };
            c.pan(motion.delta, height, fov);
        }
        let lines = match scroll.unit {
            MouseScrollUnit::Line => scroll.delta.y,
            MouseScrollUnit::Pixel => scroll.delta.y / 40.0,
        };
        if lines != 0.0 {
            c.dolly(0.9f32.powf(lines));
        }
    }
}

fn dolly_keys(
    keys: Res<ButtonInput<KeyCode>>,
    time: Res<Time>,
    mut cameras: Query<&mut OrbitCamera>,
) {
    let mut direction = 0.0;
    if keys.pressed(KeyCode::KeyW) {
        direction -= 1.0;
    }
    if keys.pressed(KeyCode::KeyS) {
        direction += 1.0;
    }
    if direction != 0.0 {
        let factor = (DOLLY_PER_SECOND * direction * time.delta_secs()).exp();
        for mut c in &mut cameras {
            c.dolly(factor);
        }
    }
}

fn apply_orbit(mut cameras: Query<(&OrbitCamera, &mut Transform), Changed<OrbitCamera>>) {
    for (c, mut t) in &mut cameras {
        *t = c.transform();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orbit() -> OrbitCamera {
        OrbitCamera {
            focus: Vec3::new(0.0, 1.0, 0.0),
            distance: 2.0,
            yaw: 0.3,
            pitch: -0.4,
        }
    }

    #[test]
    fn the_camera_looks_at_its_focus_from_its_distance() {
        let c = orbit();
        let t = c.transform();
        assert!((t.translation.distance(c.focus) - 2.0).abs() < 1e-5);
        let to_focus = (c.focus - t.translation).normalize();
        assert!(t.forward().dot(to_focus) > 0.9999);
    }

    #[test]
    fn rotating_keeps_the_distance_and_clamps_the_pitch() {
        let mut c = orbit();
        c.rotate(Vec2::new(100.0, -10_000.0));
        assert!(c.pitch <= 89f32.to_radians() + 1e-6);
        assert!((c.transform().translation.distance(c.focus) - 2.0).abs() < 1e-5);
    }

    #[test]
    fn panning_moves_the_focus_in_the_view_plane() {
        let mut c = orbit();
        let before = c.transform();
        c.pan(Vec2::new(50.0, 0.0), 720.0, std::f32::consts::FRAC_PI_4);
        let moved = c.focus - Vec3::new(0.0, 1.0, 0.0);
        assert!(
            moved.dot(before.forward().as_vec3()).abs() < 1e-5,
            "stays in the plane"
        );
        assert!(
            moved.dot(before.right().as_vec3()) < 0.0,
            "drag right moves the view left"
        );
    }

    #[test]
    fn dolly_stays_in_range() {
        let mut c = orbit();
        c.dolly(1e-6);
        assert_eq!(c.distance, 0.05);
        c.dolly(1e9);
        assert_eq!(c.distance, 20.0);
    }
}
