//! What the plugin tests that load glTF files share: a headless app with the asset server.

use bevy::gltf::GltfPlugin;
use bevy::mesh::MeshPlugin;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy::world_serialization::WorldSerializationPlugin;
use std::time::Duration;

/// A headless app that loads assets (glTF included) from `asset_dir` and advances exactly one
/// 60 Hz fixed step per update.
pub fn headless_asset_app(asset_dir: impl Into<String>) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: asset_dir.into(),
            ..default()
        },
        TransformPlugin,
        MeshPlugin,
        ImagePlugin::default(),
        WorldSerializationPlugin,
        GltfPlugin::default(),
    ))
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )))
    .insert_resource(Time::<Fixed>::from_hz(60.0));
    app
}
