//! # The teapot app
//!
//! Water poured from a teapot into a cup on a table in a small room, simulated with
//! [`bevy_sph`] and drawn as a water surface (or as particles: V), with the controls of the course report it started
//! from, and an egui inspector for every parameter. A second scene, the report's small box,
//! is for watching the fluid while gravity turns.
//!
//! | module | what it holds |
//! | --- | --- |
//! | [`cli`] | the command line |
//! | [`scenes`] | the two scenes, loading and resetting them |
//! | [`controls`] | the key map and its actions |
//! | [`camera`] | the orbit camera (mouse, W/S) |
//! | [`inspector`] | the egui inspector and the help overlay |
//! | [`effects_panel`] | the inspector's Effects section |
//! | [`history`] | live figures: step history, real-time factor, cost |
//! | [`capture`] | screenshots and PNG sequences |
//! | [`headless`] | `--headless`: a scene without window or GPU, measured, one JSON line |

pub mod accuracy_panel;
pub mod camera;
pub mod capture;
pub mod cli;
pub mod controls;
pub mod effects_panel;
pub mod headless;
pub mod history;
pub mod inspector;
pub mod scenes;

use bevy::diagnostic::FrameTimeDiagnosticsPlugin;
use bevy::prelude::*;
use bevy_sph::prelude::*;
use cli::Options;

/// Most simulated time one frame may catch up on (s); beyond it the simulation runs slower
/// than real time (the inspector shows the real-time factor).
pub const MAX_CATCH_UP: f64 = 0.05;

/// Everything of the app but the window: scenes, controls, camera, inspector, history and
/// capture, on top of `DefaultPlugins` added by the caller.
pub struct TeapotAppPlugin(pub Options);

impl Plugin for TeapotAppPlugin {
    fn build(&self, app: &mut App) {
        let o = &self.0;
        app.insert_resource(ClearColor(Color::srgb(0.12, 0.13, 0.15)))
            .insert_resource(GlobalAmbientLight {
                brightness: 180.0,
                ..default()
            })
            .add_plugins(scenes::ScenesPlugin {
                initial: o.scene,
                overrides: scenes::SceneOverrides {
                    particles: o.particles,
                    solver: o.solver,
                    backend: o.backend,
                    scene_file: o.scene_file.as_ref().map(|p| scene_file_asset_path(p)),
                },
            })
            .add_plugins((
                SphPlugins::default(),
                FrameTimeDiagnosticsPlugin::default(),
                bevy_egui::EguiPlugin::default(),
                controls::ControlsPlugin,
                camera::CameraPlugin,
                history::HistoryPlugin,
                accuracy_panel::AccuracyPanelPlugin,
                inspector::InspectorPlugin,
                capture::CapturePlugin(capture::Capture {
                    screenshot: o.screenshot.clone(),
                    record: o.record.clone(),
                    frames: o.frames,
                    frame: 0,
                    saved: 0,
                    warmup_seconds: o.warmup_seconds.unwrap_or(0.0),
                    scene: o.scene,
                }),
            ))
            // a slow machine gets slow motion, not a frozen window: at most three fixed
            // steps (1/20 s) of catch-up per frame
            .insert_resource(Time::<Virtual>::from_max_delta(
                std::time::Duration::from_secs_f64(MAX_CATCH_UP),
            ))
            .insert_resource(camera::InitialRender(o.render))
            .insert_resource(SphRenderSettings {
                speed_range: 1.5,
                ..default()
            });
    }
}

/// Where the assets are: `BEVY_ASSET_ROOT/assets` if that is set (Bevy's own rule), else the
/// workspace's `assets/` when it exists (a `cargo run` from the clone), else `assets/` next to
/// the working directory.
pub fn asset_dir() -> String {
    if std::env::var_os("BEVY_ASSET_ROOT").is_some() {
        return "assets".into();
    }
    let workspace = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    if std::path::Path::new(workspace).join("models").is_dir() {
        workspace.into()
    } else {
        "assets".into()
    }
}

/// The asset source that holds the folder of `--scene-file`.
pub const SCENE_FILE_SOURCE: &str = "scene_file";

/// The asset path of a `--scene-file` (in the [`SCENE_FILE_SOURCE`] source, which is its
/// folder: so it hot-reloads like any asset).
pub fn scene_file_asset_path(path: &std::path::Path) -> String {
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    format!("{SCENE_FILE_SOURCE}://{name}")
}

/// Registers the folder of a `--scene-file` (relative to the working directory) as the
/// [`SCENE_FILE_SOURCE`] asset source (before `AssetPlugin` is added).
pub fn register_scene_file_source(app: &mut App, path: &std::path::Path) {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    // a path on the command line is relative to the working directory; Bevy's file reader
    // would resolve it from the executable's (or the manifest's) folder
    let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    app.register_asset_source(
        SCENE_FILE_SOURCE,
        bevy::asset::io::AssetSourceBuilder::platform_default(&dir.to_string_lossy(), None),
    );
}

/// The app as `cargo run --release` starts it: a 1280 × 720 window and [`TeapotAppPlugin`].
pub fn app(options: Options) -> App {
    let mut app = App::new();
    if let Some(path) = &options.scene_file {
        register_scene_file_source(&mut app, path);
    }
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "bevy_sph: teapot".into(),
                    resolution: (1280, 720).into(),
                    ..default()
                }),
                ..default()
            })
            .set(AssetPlugin {
                file_path: asset_dir(),
                ..default()
            }),
    )
    .add_plugins(TeapotAppPlugin(options));
    app
}
