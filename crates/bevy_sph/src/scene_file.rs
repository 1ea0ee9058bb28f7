//! Scene files through the asset server: [`SphSceneAsset`] (a core
//! [`Scene`] in RON, the format of `assets/scenes/*.ron`), its loader, and
//! [`LoadSphScene`], which replaces the running fluid by a file's.
//!
//! A file that does not parse or validate never replaces anything: the error names the file and
//! the field, the running scene stays exactly as it was, and a hot-reloaded broken edit keeps
//! the last good scene.

use crate::effects::SphEffects;
use crate::fluid::FluidParticles;
use crate::settings::{SphGravity, SphSettings};
use bevy::asset::io::Reader;
use bevy::asset::{AssetLoadError, AssetLoadFailedEvent, AssetLoader, LoadContext};
use bevy::prelude::*;
use sph::error::ValidationError;
use sph::scene::Scene;
use sph::world::FluidWorld;

/// A scene file: the core's [`Scene`] and the world built from it (built and checked when the
/// file is loaded, off the main thread).
///
/// Registered for the extension `.sph.ron`; load other names (such as the bundled
/// `scenes/box.ron`) by type: `assets.load::<SphSceneAsset>("scenes/box.ron")`.
#[derive(Asset, TypePath, Debug, Clone)]
pub struct SphSceneAsset {
    scene: Scene,
    world: FluidWorld,
    path: String,
}

impl SphSceneAsset {
    /// Parses RON scene text and builds its world; `path` is the error's file, the error's path
    /// the field (`settings.particle_radius`, `boundaries[0].shape.radius`).
    pub fn from_ron(text: &str, path: &str) -> Result<Self, ValidationError> {
        let scene: Scene = ron::from_str(text).map_err(|e| {
            ValidationError::new(
                ron_field(&e.code).unwrap_or_default(),
                format!(
                    "line {}, column {}: {}",
                    e.span.start.line, e.span.start.col, e.code
                ),
            )
            .in_file(path)
        })?;
        let world = scene.build().map_err(|e| e.in_file(path))?;
        Ok(Self {
            scene,
            world,
            path: path.into(),
        })
    }

    /// The scene as the file describes it.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The world it builds: fluid, boundaries, colliders, emitters, kill volumes, effects.
    pub fn world(&self) -> &FluidWorld {
        &self.world
    }

    /// The asset path it was loaded from.
    pub fn path(&self) -> &str {
        &self.path
    }
}

/// The field a RON error is about, when it names one.
fn ron_field(e: &ron::Error) -> Option<String> {
    match e {
        ron::Error::NoSuchStructField { found, .. } => Some(found.clone()),
        ron::Error::MissingStructField { field, .. }
        | ron::Error::DuplicateStructField { field, .. } => Some((*field).to_string()),
        _ => None,
    }
}

/// Loads [`SphSceneAsset`]s from RON.
#[derive(Default, TypePath)]
pub struct SphSceneLoader;

impl AssetLoader for SphSceneLoader {
    type Asset = SphSceneAsset;
    type Settings = ();
    type Error = ValidationError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<SphSceneAsset, ValidationError> {
        let path = load_context.path().to_string();
        let refuse = |reason: String| ValidationError::whole(reason).in_file(path.clone());
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|e| refuse(format!("cannot read: {e}")))?;
        let text =
            std::str::from_utf8(&bytes).map_err(|e| refuse(format!("not UTF-8 text: {e}")))?;
        SphSceneAsset::from_ron(text, &path)
    }

    fn extensions(&self) -> &[&str] {
        &["sph.ron"]
    }
}

/// Replaces the fluid by a scene file's once it has loaded (and again whenever the file is
/// reloaded and still valid): particles, settings ([`SphSettings`], [`SphGravity`]), effects
/// ([`SphEffects`]), boundaries, analytic colliders, emitters and kill volumes. Collider,
/// emitter and kill-volume entities stay and are added to the new world.
#[derive(Message, Debug, Clone, PartialEq)]
pub struct LoadSphScene(pub Handle<SphSceneAsset>);

/// Sent when a scene file has replaced the fluid.
#[derive(Message, Debug, Clone, PartialEq)]
pub struct SphSceneLoaded {
    /// The file.
    pub path: String,
    /// Fluid particles it starts with.
    pub particles: usize,
}

/// Sent when the scene file asked for could not be applied; the running scene stays.
#[derive(Message, Debug, Clone, PartialEq)]
pub struct SphSceneFailed {
    /// What went wrong, naming the file and the field.
    pub error: ValidationError,
}

/// The scene file last asked for with [`LoadSphScene`].
#[derive(Resource, Debug, Default)]
pub struct SphSceneFile {
    handle: Option<Handle<SphSceneAsset>>,
    pending: bool,
}

impl SphSceneFile {
    /// Its handle, if one was asked for.
    pub fn handle(&self) -> Option<&Handle<SphSceneAsset>> {
        self.handle.as_ref()
    }

    /// True while it waits to be applied (loading, or refused until a good version loads).
    pub fn is_pending(&self) -> bool {
        self.pending
    }
}

/// The error of a failed load, as the loader reported it if it was ours.
fn failure(event: &AssetLoadFailedEvent<SphSceneAsset>) -> ValidationError {
    if let AssetLoadError::AssetLoaderError(e) = &event.error
        && let Some(ours) = e.error().downcast_ref::<ValidationError>()
    {
        return ours.clone();
    }
    ValidationError::whole(event.error.to_string()).in_file(event.path.to_string())
}

/// The resources a scene replaces, and the reports.
#[derive(bevy::ecs::system::SystemParam)]
pub(crate) struct SceneTargets<'w> {
    fluid: ResMut<'w, FluidParticles>,
    settings: ResMut<'w, SphSettings>,
    gravity: ResMut<'w, SphGravity>,
    effects: ResMut<'w, SphEffects>,
    loaded: MessageWriter<'w, SphSceneLoaded>,
    failed: MessageWriter<'w, SphSceneFailed>,
}

/// Applies the requested scene file once it is loaded, re-applies it when a good version is
/// reloaded, and reports the files that fail.
pub(crate) fn apply_scene_files(
    mut requests: MessageReader<LoadSphScene>,
    mut asset_events: MessageReader<AssetEvent<SphSceneAsset>>,
    mut failures: MessageReader<AssetLoadFailedEvent<SphSceneAsset>>,
    mut file: ResMut<SphSceneFile>,
    scenes: Res<Assets<SphSceneAsset>>,
    mut targets: SceneTargets,
) {
    if let Some(LoadSphScene(handle)) = requests.read().last() {
        file.handle = Some(handle.clone());
        file.pending = true;
    }
    let Some(id) = file.handle.as_ref().map(Handle::id) else {
        return;
    };
    for event in asset_events.read() {
        if let AssetEvent::LoadedWithDependencies { id: e } | AssetEvent::Modified { id: e } = event
            && *e == id
        {
            file.pending = true;
        }
    }
    for event in failures.read().filter(|f| f.id == id) {
        let error = failure(event);
        error!("bevy_sph: scene file refused, the running scene stays: {error}");
        targets.fluid.set_scene_error(Some(error.clone()));
        targets.failed.write(SphSceneFailed { error });
    }
    if !file.pending {
        return;
    }
    let Some(asset) = scenes.get(id) else {
        return;
    };
    file.pending = false;
    let world = asset.world.clone();
    let settings = SphSettings {
        max_separation_speed: world.guards.max_separation_speed,
        ..SphSettings::from_core(world.settings())
    };
    let gravity = world.settings().gravity;
    let effects = SphEffects::from_core(world.effects());
    let particles = world.len();
    targets.fluid.replace_world(world);
    *targets.settings = settings;
    targets.gravity.0 = gravity;
    *targets.effects = effects;
    info!(
        "bevy_sph: scene file {} applied ({particles} particles)",
        asset.path
    );
    targets.loaded.write(SphSceneLoaded {
        path: asset.path.clone(),
        particles,
    });
}
