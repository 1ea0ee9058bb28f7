//! [`SphPlugin`], [`SphPlugins`] and the system sets of a fixed step.

use crate::collider::{
    SphColliderHierarchyFailed, SphCollidersReady, build_hierarchy_colliders, sync_colliders,
    watch_hierarchy_loads,
};
use crate::diagnostics::{SphDiagnosticsPlugin, record_diagnostics, record_effect_diagnostics};
use crate::effects::{SphEffect, SphEffects, apply_effects};
use crate::emitter::{sync_emitters, sync_kill_volumes};
use crate::fluid::FluidParticles;
use crate::scene_file::{
    LoadSphScene, SphSceneAsset, SphSceneFailed, SphSceneFile, SphSceneLoaded, SphSceneLoader,
    SphSceneSystems, apply_scene_files,
};
use crate::settings::{SphGravity, SphSettings, SphStepping};
use bevy::app::PluginGroupBuilder;
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;

/// The phases of a fixed step, chained in this order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SphSystems {
    /// Settings, effects ([`SphEffects`]), collider transforms and shapes → core boundary sets
    /// and analytic colliders.
    SyncColliders,
    /// Emitter and kill-volume components → core emitters and kill volumes.
    Emit,
    /// The core's step: CFL substeps that fill the fixed step.
    Step,
    /// Statistics → diagnostics.
    Writeback,
}

/// The fluid simulation: settings, effects, the [`FluidParticles`] resource, the systems of a
/// step and, with `AssetPlugin`, scene files ([`SphSceneAsset`]).
#[derive(Debug, Clone)]
pub struct SphPlugin {
    schedule: InternedScheduleLabel,
    effects: Option<SphEffects>,
}

impl Default for SphPlugin {
    fn default() -> Self {
        Self::new(FixedUpdate)
    }
}

impl SphPlugin {
    /// Runs the simulation in `schedule` (default [`FixedUpdate`]); each run of the schedule
    /// advances the fluid by that schedule's delta time.
    pub fn new(schedule: impl ScheduleLabel) -> Self {
        Self {
            schedule: schedule.intern(),
            effects: None,
        }
    }

    /// Declares the effects the fluid runs (see [`SphEffects`]); they replace an
    /// [`SphEffects`] resource inserted before the plugin. Without this, and without such a
    /// resource, no effect runs.
    pub fn with_effects(mut self, effects: impl IntoIterator<Item = impl Into<SphEffect>>) -> Self {
        self.effects = Some(SphEffects::new(effects.into_iter().map(Into::into)));
        self
    }

    /// Declares one more effect (replacing one of the same kind).
    pub fn with_effect(mut self, effect: impl Into<SphEffect>) -> Self {
        self.effects
            .get_or_insert_with(SphEffects::default)
            .set(effect.into());
        self
    }
}

impl Plugin for SphPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<SphSettings>()
            .register_type::<SphGravity>()
            .register_type::<SphStepping>()
            .register_type::<crate::SphCollider>()
            .register_type::<crate::SphColliderHierarchy>()
            .register_type::<crate::FluidEmitter>()
            .register_type::<crate::FluidKillVolume>()
            .register_type::<SphEffects>()
            .init_resource::<SphSettings>()
            .init_resource::<SphGravity>()
            .init_resource::<SphStepping>()
            .add_message::<SphCollidersReady>()
            .add_message::<SphColliderHierarchyFailed>()
            .add_message::<LoadSphScene>()
            .add_message::<SphSceneLoaded>()
            .add_message::<SphSceneFailed>()
            .init_resource::<SphSceneFile>()
            .add_observer(build_hierarchy_colliders)
            .add_systems(Update, watch_hierarchy_loads);
        // The fluid is made from the settings present now; settings inserted later are applied
        // at the first fixed step (while there are no particles even the radius can change).
        if !app.world().contains_resource::<FluidParticles>() {
            let settings = app.world().resource::<SphSettings>().clone();
            let gravity = app.world().resource::<SphGravity>().0;
            let mut fluid = FluidParticles::new(settings.to_core(gravity)).unwrap_or_else(|e| {
                error!("bevy_sph: SphSettings refused ({e}); using the defaults");
                FluidParticles::new(SphSettings::default().to_core(SphGravity::default().0))
                    .expect("default settings are valid")
            });
            match settings.guards().validate("") {
                Ok(()) => fluid.world_mut().guards = settings.guards(),
                Err(e) => error!("bevy_sph: SphSettings refused ({e}); default step guards"),
            }
            app.insert_resource(fluid);
        }
        match &self.effects {
            Some(effects) => {
                app.insert_resource(effects.clone());
            }
            None => {
                app.init_resource::<SphEffects>();
            }
        }
        // declared effects run from the first step (a refused list is reported by
        // `apply_effects` at the first fixed step)
        let effects = app.world().resource::<SphEffects>().to_core();
        let mut fluid = app.world_mut().resource_mut::<FluidParticles>();
        if fluid.world().effects().is_empty() {
            let _ = fluid.world_mut().set_effects(effects);
        }
        app.configure_sets(
            self.schedule,
            (
                SphSystems::SyncColliders,
                SphSystems::Emit,
                SphSystems::Step,
                SphSystems::Writeback,
            )
                .chain(),
        );
        app.add_systems(
            self.schedule,
            (
                (apply_settings, apply_effects, sync_colliders)
                    .chain()
                    .in_set(SphSystems::SyncColliders),
                (sync_emitters, sync_kill_volumes).in_set(SphSystems::Emit),
                step_fluid.in_set(SphSystems::Step),
            ),
        );
        app.add_systems(
            self.schedule,
            (record_diagnostics, record_effect_diagnostics)
                .run_if(resource_exists::<bevy::diagnostic::DiagnosticsStore>)
                .in_set(SphSystems::Writeback),
        );
    }

    fn finish(&self, app: &mut App) {
        // scene files need the asset server (absent in a bare MinimalPlugins app)
        if app.world().contains_resource::<AssetServer>() {
            app.init_asset::<SphSceneAsset>()
                .init_asset_loader::<SphSceneLoader>()
                .add_systems(Update, apply_scene_files.in_set(SphSceneSystems));
        }
    }
}

/// Applies changed [`SphSettings`] / [`SphGravity`]; refused values keep the old ones.
fn apply_settings(
    settings: Res<SphSettings>,
    gravity: Res<SphGravity>,
    mut fluid: ResMut<FluidParticles>,
) {
    let pending = fluid.settings_error().is_some();
    if !(settings.is_changed() || gravity.is_changed() || pending) {
        return;
    }
    let core = settings.to_core(gravity.0);
    let guards = settings.guards();
    if *fluid.world().settings() == core && fluid.world().guards == guards {
        fluid.set_settings_error(None);
        return;
    }
    // both or neither: a refused guard keeps the old settings too
    let result = guards.validate("").and_then(|()| {
        if *fluid.world().settings() != core {
            fluid.world_mut().set_settings(core)?;
        }
        fluid.world_mut().guards = guards;
        Ok(())
    });
    match result {
        Ok(()) => fluid.set_settings_error(None),
        Err(e) => {
            let message = e.to_string();
            if fluid.settings_error() != Some(message.as_str()) {
                warn!("bevy_sph: settings refused: {message}");
            }
            fluid.set_settings_error(Some(message));
        }
    }
}

/// Advances the fluid by the schedule's delta time, unless paused.
fn step_fluid(
    time: Res<Time>,
    mut stepping: ResMut<SphStepping>,
    mut fluid: ResMut<FluidParticles>,
) {
    if !stepping.take_step() {
        return;
    }
    let dt = time.delta_secs();
    if dt <= 0.0 {
        return;
    }
    let frame = fluid.world_mut().advance(dt);
    fluid.set_last_frame(frame);
    stepping.steps_taken += 1;
}

/// All of bevy_sph's plugins: [`SphPlugin`], [`SphDiagnosticsPlugin`] and, with the `render`
/// feature, `SphRenderPlugin`. Disable or replace one with
/// `SphPlugins.build().disable::<SphRenderPlugin>()`.
pub struct SphPlugins;

impl PluginGroup for SphPlugins {
    fn build(self) -> PluginGroupBuilder {
        let group = PluginGroupBuilder::start::<Self>()
            .add(SphDiagnosticsPlugin)
            .add(SphPlugin::default());
        #[cfg(feature = "render")]
        let group = group.add(crate::render::SphRenderPlugin);
        group
    }
}
