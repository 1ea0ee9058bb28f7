//! The key map: the report's keys (Space, O, `[`, `]`; W/S and the mouse are in
//! [`crate::camera`]) and ours (R, N, Tab, 1, 2, V, H).
//!
//! Presses are read once per frame in `Update` and turned into [`Action`] messages, then
//! applied to resources that the fixed-timestep systems read. So one press is one action
//! however many fixed steps a frame runs (zero or several): reading `just_pressed` inside
//! `FixedUpdate` would drop presses in frames without a fixed step and repeat them in frames
//! with two.

use crate::scenes::{LoadScene, SceneKind};
use bevy::prelude::*;
use bevy_sph::prelude::*;

/// Angle one press of `[` or `]` turns gravity by (degrees).
pub const GRAVITY_STEP_DEGREES: f32 = 15.0;

/// What a key does.
#[derive(Message, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Start / pause the simulation (Space).
    TogglePause,
    /// Turn the water flow on / off (O).
    ToggleFlow,
    /// Turn gravity anticlockwise on screen (`[`).
    GravityLeft,
    /// Turn gravity clockwise on screen (`]`).
    GravityRight,
    /// Restart the scene with the current settings (R).
    Reset,
    /// One fixed step while paused (N).
    StepOnce,
    /// Show / hide the inspector (Tab).
    ToggleInspector,
    /// Open a scene (1, 2).
    Scene(SceneKind),
    /// Draw the water as a surface / as particles (V): toggles every [`FluidRender`] camera.
    ToggleRender,
    /// Show / hide the help overlay (H).
    ToggleHelp,
}

/// One row of the key map.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    /// The physical key.
    pub key: KeyCode,
    /// How the key is written in the help.
    pub label: &'static str,
    /// What it does.
    pub action: Action,
    /// The help text.
    pub help: &'static str,
}

/// Every key with a discrete action.
pub const KEYMAP: &[Binding] = &[
    Binding {
        key: KeyCode::Space,
        label: "Space",
        action: Action::TogglePause,
        help: "start / pause the simulation",
    },
    Binding {
        key: KeyCode::KeyO,
        label: "O",
        action: Action::ToggleFlow,
        help: "turn the water flow on / off",
    },
    Binding {
        key: KeyCode::BracketLeft,
        label: "[",
        action: Action::GravityLeft,
        help: "turn gravity 15° anticlockwise (on screen)",
    },
    Binding {
        key: KeyCode::BracketRight,
        label: "]",
        action: Action::GravityRight,
        help: "turn gravity 15° clockwise (on screen)",
    },
    Binding {
        key: KeyCode::KeyR,
        label: "R",
        action: Action::Reset,
        help: "restart the scene (applies the particle radius)",
    },
    Binding {
        key: KeyCode::KeyN,
        label: "N",
        action: Action::StepOnce,
        help: "one step while paused",
    },
    Binding {
        key: KeyCode::Tab,
        label: "Tab",
        action: Action::ToggleInspector,
        help: "show / hide the inspector",
    },
    Binding {
        key: KeyCode::Digit1,
        label: "1",
        action: Action::Scene(SceneKind::Teapot),
        help: "scene: teapot pouring into a cup",
    },
    Binding {
        key: KeyCode::Digit2,
        label: "2",
        action: Action::Scene(SceneKind::Box),
        help: "scene: the small box",
    },
    Binding {
        key: KeyCode::KeyV,
        label: "V",
        action: Action::ToggleRender,
        help: "draw the water as a surface / as particles",
    },
    Binding {
        key: KeyCode::KeyH,
        label: "H",
        action: Action::ToggleHelp,
        help: "show / hide this help",
    },
];

/// Continuous controls, listed in the help (handled by [`crate::camera`]).
pub const POINTER_HELP: &[(&str, &str)] = &[
    ("left drag", "rotate the view"),
    ("right drag", "pan"),
    ("W / S", "move nearer / farther (also the mouse wheel)"),
];

/// What the panels show.
#[derive(Resource, Debug, Clone, PartialEq, Eq)]
pub struct UiState {
    /// The inspector is open.
    pub inspector: bool,
    /// The help overlay is open.
    pub help: bool,
}

impl Default for UiState {
    fn default() -> Self {
        Self {
            inspector: true,
            help: false,
        }
    }
}

/// Counts of applied actions (for tests and the status line).
#[derive(Resource, Debug, Default, Clone, PartialEq, Eq)]
pub struct ActionLog {
    /// Every action applied, in order.
    pub applied: Vec<Action>,
}

/// Reads keys, applies actions.
pub struct ControlsPlugin;

impl Plugin for ControlsPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<Action>()
            .add_message::<LoadScene>()
            .init_resource::<UiState>()
            .init_resource::<ActionLog>()
            .add_systems(
                Update,
                (read_keys.run_if(keyboard_is_free), apply_actions)
                    .chain()
                    .in_set(ControlsSystems),
            );
    }
}

/// The systems that read keys and apply their actions (in `Update`).
#[derive(SystemSet, Debug, Clone, PartialEq, Eq, Hash)]
pub struct ControlsSystems;

/// False while egui is typing into a field (then keys belong to egui).
pub fn keyboard_is_free(egui: Option<Res<bevy_egui::input::EguiWantsInput>>) -> bool {
    egui.is_none_or(|e| !e.wants_any_keyboard_input())
}

fn read_keys(keys: Res<ButtonInput<KeyCode>>, mut actions: MessageWriter<Action>) {
    for b in KEYMAP {
        if keys.just_pressed(b.key) {
            actions.write(b.action);
        }
    }
}

/// Gravity turned by `degrees` about the view direction's part perpendicular to gravity: the
/// turn is exactly `degrees`, and as close to the screen plane as a turn of that size can be
/// (exactly in it when the view is perpendicular to gravity). Looking along gravity, the turn
/// is about an arbitrary horizontal axis.
pub fn rotate_gravity(gravity: Vec3, view_forward: Vec3, degrees: f32) -> Vec3 {
    let Some(down) = gravity.try_normalize() else {
        return gravity;
    };
    let forward = view_forward.try_normalize().unwrap_or(Vec3::NEG_Z);
    let axis = (forward - down * forward.dot(down))
        .try_normalize()
        .unwrap_or_else(|| down.any_orthonormal_vector());
    Quat::from_axis_angle(axis, degrees.to_radians()) * gravity
}

#[allow(clippy::too_many_arguments)]
fn apply_actions(
    mut actions: MessageReader<Action>,
    mut clock: ResMut<Time<Sph>>,
    mut gravity: ResMut<SphGravity>,
    mut emitters: Query<&mut FluidEmitter>,
    camera: Query<&GlobalTransform, With<Camera3d>>,
    mut ui: ResMut<UiState>,
    mut load: MessageWriter<LoadScene>,
    scene: Option<Res<crate::scenes::ActiveScene>>,
    mut log: ResMut<ActionLog>,
    mut fluid_views: Query<&mut FluidRender>,
) {
    for &action in actions.read() {
        match action {
            Action::TogglePause => clock.toggle_pause(),
            Action::StepOnce => {
                if clock.is_paused() {
                    clock.step_once();
                }
            }
            Action::ToggleFlow => {
                for mut e in &mut emitters {
                    e.enabled = !e.enabled;
                }
            }
            Action::GravityLeft | Action::GravityRight => {
                let forward = camera
                    .iter()
                    .next()
                    .map_or(Vec3::NEG_Z, |t| t.forward().as_vec3());
                // looking along `forward`, a positive turn about it is clockwise on screen
                let sign = if action == Action::GravityRight {
                    1.0
                } else {
                    -1.0
                };
                gravity.0 = rotate_gravity(gravity.0, forward, sign * GRAVITY_STEP_DEGREES);
            }
            Action::Reset => {
                if let Some(s) = &scene {
                    load.write(LoadScene {
                        kind: s.kind,
                        keep_settings: true,
                    });
                }
            }
            Action::Scene(kind) => {
                load.write(LoadScene {
                    kind,
                    keep_settings: false,
                });
            }
            Action::ToggleInspector => ui.inspector = !ui.inspector,
            Action::ToggleHelp => ui.help = !ui.help,
            Action::ToggleRender => {
                for mut view in &mut fluid_views {
                    view.mode = view.mode.toggled();
                }
            }
        }
        log.applied.push(action);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_is_bound_once() {
        for (i, a) in KEYMAP.iter().enumerate() {
            for b in &KEYMAP[i + 1..] {
                assert_ne!(a.key, b.key, "{} bound twice", a.label);
                assert_ne!(a.action, b.action, "{:?} on two keys", a.action);
            }
        }
    }

    #[test]
    fn gravity_turns_in_the_screen_plane_and_keeps_its_length() {
        let g = Vec3::new(0.0, -9.81, 0.0);
        // camera looking along −Z: the screen plane is XY; clockwise moves "down" to "left"
        let right = rotate_gravity(g, Vec3::NEG_Z, 90.0);
        assert!(
            (right - Vec3::new(-9.81, 0.0, 0.0)).length() < 1e-4,
            "{right}"
        );
        let back = rotate_gravity(right, Vec3::NEG_Z, -90.0);
        assert!((back - g).length() < 1e-4);
        let turned = rotate_gravity(g, Vec3::new(1.0, -0.5, 0.3), 15.0);
        assert!((turned.length() - 9.81).abs() < 1e-4);
        assert!((turned.angle_between(g).to_degrees() - 15.0).abs() < 0.5);
    }
}
