//! [`SphPlugin`], [`SphPlugins`] and the system sets of a step of the fluid.

use crate::clock::{Sph, advance_clock, sph_clock_advanced};
use crate::collider::{
    SphColliderHierarchyFailed, SphCollidersReady, build_hierarchy_colliders, sync_colliders,
    watch_hierarchy_loads,
};
use crate::diagnostics::SphDiagnosticsPlugin;
use crate::effects::{SphEffects, apply_effects};
use crate::emitter::{sync_emitters, sync_kill_volumes};
use crate::fluid::FluidParticles;
use crate::scene_file::{
    LoadSphScene, SphSceneAsset, SphSceneFailed, SphSceneFile, SphSceneLoaded, SphSceneLoader,
    apply_scene_files,
};
use crate::settings::{SphGravity, SphSettings};
use bevy::app::PluginGroupBuilder;
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;
use sph::effects::EffectSpec;

/// The phases of a step of the fluid, chained in this order in the plugin's schedule
/// ([`FixedUpdate`] unless [`SphPlugins::new`] names another).
///
/// | set | what runs |
/// | --- | --- |
/// | `First` | nothing of the plugin's: for a game's systems that must run before everything |
/// | `Prepare` | the clock `Time<Sph>` advances (or not, if paused); scene files ([`LoadSphScene`]) apply; changed [`SphSettings`], [`SphGravity`] and [`SphEffects`] apply; glTF collider hierarchies that failed to load are reported |
/// | `SyncColliders` | [`SphCollider`](crate::SphCollider) entities → the core's boundary sets and analytic colliders, at their transforms *now* (their `Transform`s composed up the hierarchy, not last frame's `GlobalTransform`) |
/// | `Emit` | [`FluidEmitter`](crate::FluidEmitter) and [`FluidKillVolume`](crate::FluidKillVolume) entities → the core's emitters and kill volumes |
/// | `Step` | the core's step by the clock's delta (CFL substeps), if the clock advanced, on the CPU or on the GPU ([`crate::gpu`]: Bevy's render device, [`SphSettings::backend`]) |
/// | `Writeback` | statistics → Bevy diagnostics ([`SphDiagnosticsPlugin`]) |
/// | `Last` | nothing of the plugin's: for a game's systems that read the step's result |
///
/// A system that moves a collider or an emitter in the same schedule, ordered
/// `.before(SphSystems::SyncColliders)` (or in `First`), is seen by the step of that run.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SphSystems {
    /// Before everything of the plugin's.
    First,
    /// The clock, scene files, settings and effects.
    Prepare,
    /// Collider components → core boundary sets and analytic colliders.
    SyncColliders,
    /// Emitter and kill-volume components → core emitters and kill volumes.
    Emit,
    /// The core's step: CFL substeps that fill the clock's delta.
    Step,
    /// Statistics → diagnostics.
    Writeback,
    /// After everything of the plugin's.
    Last,
}

/// The fluid simulation: settings, effects, the [`FluidParticles`] resource, the clock
/// `Time<Sph>`, the systems of a step and, with `AssetPlugin`, scene files
/// ([`SphSceneAsset`]). Usually added through [`SphPlugins`], which hands it the schedule.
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
    pub fn with_effects(
        mut self,
        effects: impl IntoIterator<Item = impl Into<EffectSpec>>,
    ) -> Self {
        self.effects = Some(SphEffects::new(effects.into_iter().map(Into::into)));
        self
    }

    /// Declares no effects at all (the default is [`SphEffects::game_water`]).
    pub fn without_effects(mut self) -> Self {
        self.effects = Some(SphEffects::none());
        self
    }

    /// Declares one more effect (replacing one of the same kind) beside the default ones or
    /// those declared before.
    pub fn with_effect(mut self, effect: impl Into<EffectSpec>) -> Self {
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
            .register_type::<Time<Sph>>()
            .register_type::<crate::SphCollider>()
            .register_type::<crate::SphColliderHierarchy>()
            .register_type::<crate::FluidEmitter>()
            .register_type::<crate::FluidKillVolume>()
            .register_type::<SphEffects>()
            .init_resource::<SphSettings>()
            .init_resource::<SphGravity>()
            .add_message::<SphCollidersReady>()
            .add_message::<SphColliderHierarchyFailed>()
            .add_message::<LoadSphScene>()
            .add_message::<SphSceneLoaded>()
            .add_message::<SphSceneFailed>()
            .init_resource::<SphSceneFile>()
            .add_observer(build_hierarchy_colliders);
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
        app.init_resource::<Time<Sph>>().configure_sets(
            self.schedule,
            (
                SphSystems::First,
                SphSystems::Prepare,
                SphSystems::SyncColliders,
                SphSystems::Emit,
                SphSystems::Step,
                SphSystems::Writeback,
                SphSystems::Last,
            )
                .chain(),
        );
        app.add_systems(
            self.schedule,
            (
                (advance_clock, apply_settings, apply_effects)
                    .chain()
                    .in_set(SphSystems::Prepare),
                watch_hierarchy_loads.in_set(SphSystems::Prepare),
                sync_colliders.in_set(SphSystems::SyncColliders),
                (sync_emitters, sync_kill_volumes).in_set(SphSystems::Emit),
                step_fluid
                    .run_if(sph_clock_advanced)
                    .in_set(SphSystems::Step),
            ),
        );
    }

    fn finish(&self, app: &mut App) {
        // scene files need the asset server (absent in a bare MinimalPlugins app)
        if app.world().contains_resource::<AssetServer>() {
            app.init_asset::<SphSceneAsset>()
                .init_asset_loader::<SphSceneLoader>()
                .add_systems(
                    self.schedule,
                    apply_scene_files
                        .after(advance_clock)
                        .before(apply_settings)
                        .in_set(SphSystems::Prepare),
                );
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
            if fluid.settings_error() != Some(&e) {
                warn!("bevy_sph: settings refused: {e}");
            }
            fluid.set_settings_error(Some(e));
        }
    }
}

/// Bevy's render device in the main world, when the app has one (feature `render`).
#[cfg(feature = "render")]
#[derive(bevy::ecs::system::SystemParam)]
struct RenderDeviceParam<'w> {
    device: Option<Res<'w, bevy::render::renderer::RenderDevice>>,
    queue: Option<Res<'w, bevy::render::renderer::RenderQueue>>,
    info: Option<Res<'w, bevy::render::renderer::RenderAdapterInfo>>,
}

/// Advances the fluid by the clock's delta (run only when `Time<Sph>` advanced) on the
/// backend [`SphSettings::backend`] selects ([`crate::gpu`]).
#[cfg(feature = "render")]
fn step_fluid(clock: Res<Time<Sph>>, mut fluid: ResMut<FluidParticles>, render: RenderDeviceParam) {
    let device = || {
        crate::gpu::render_device(
            render.device.as_deref(),
            render.queue.as_deref(),
            render.info.as_deref(),
        )
    };
    fluid.advance_on_backend(device, clock.delta_secs());
}

/// Advances the fluid by the clock's delta (run only when `Time<Sph>` advanced); without the
/// `render` feature there is no device, so `backend: gpu` reports that and runs on the CPU.
#[cfg(not(feature = "render"))]
fn step_fluid(clock: Res<Time<Sph>>, mut fluid: ResMut<FluidParticles>) {
    let device = || Err(crate::gpu::no_render_device());
    fluid.advance_on_backend(device, clock.delta_secs());
}

/// All of bevy_sph's plugins, each running in the same schedule: [`SphPlugin`],
/// [`SphDiagnosticsPlugin`] and, with the `render` feature, `SphRenderPlugin`.
///
/// `SphPlugins::default()` steps the fluid in [`FixedUpdate`]; [`SphPlugins::new`] takes
/// another schedule and hands it to every member. Disable or replace a member with
/// `SphPlugins::default().build().disable::<SphRenderPlugin>()`.
#[derive(Debug, Clone)]
pub struct SphPlugins {
    /// The simulation plugin, which holds the schedule and the declared effects.
    plugin: SphPlugin,
}

impl Default for SphPlugins {
    fn default() -> Self {
        Self::new(FixedUpdate)
    }
}

impl SphPlugins {
    /// The plugins, stepping the fluid in `schedule` (each run advances it by the schedule's
    /// delta time).
    pub fn new(schedule: impl ScheduleLabel) -> Self {
        Self {
            plugin: SphPlugin::new(schedule),
        }
    }

    /// Declares the effects the fluid runs ([`SphPlugin::with_effects`]).
    pub fn with_effects(self, effects: impl IntoIterator<Item = impl Into<EffectSpec>>) -> Self {
        Self {
            plugin: self.plugin.with_effects(effects),
        }
    }

    /// Declares no effects at all ([`SphPlugin::without_effects`]).
    pub fn without_effects(self) -> Self {
        Self {
            plugin: self.plugin.without_effects(),
        }
    }

    /// Declares one more effect ([`SphPlugin::with_effect`]).
    pub fn with_effect(self, effect: impl Into<EffectSpec>) -> Self {
        Self {
            plugin: self.plugin.with_effect(effect),
        }
    }
}

impl PluginGroup for SphPlugins {
    fn build(self) -> PluginGroupBuilder {
        let group = PluginGroupBuilder::start::<Self>()
            .add(SphDiagnosticsPlugin::new(self.plugin.schedule))
            .add(self.plugin);
        #[cfg(feature = "render")]
        let group = group.add(crate::render::SphRenderPlugin);
        group
    }
}
