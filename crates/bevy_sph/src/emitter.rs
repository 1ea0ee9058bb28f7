//! Emitter and kill-volume components.

use crate::collider::{HierarchyItem, current_global_transform};
use crate::fluid::FluidParticles;
use bevy::prelude::*;
use sph::emitter::{KillVolume, NozzleEmitter};
use sph::settings::Aabb;

/// A nozzle: the entity's transform is the opening, the stream leaves along its forward
/// direction (local −Z). Emission respects the particle budget
/// ([`crate::SphSettings::max_particles`]).
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct FluidEmitter {
    /// Particles per second at most; `None` is a full stream at rest density.
    pub rate: Option<f32>,
    /// Exit speed (m/s).
    pub speed: f32,
    /// Radius of the opening (m).
    pub radius: f32,
    /// Emitting or not.
    pub enabled: bool,
}

impl Default for FluidEmitter {
    fn default() -> Self {
        Self {
            rate: None,
            speed: 1.0,
            radius: 0.03,
            enabled: true,
        }
    }
}

/// Removes every fluid particle inside the box of these half extents around the entity
/// (axis-aligned; the entity's rotation is ignored). Removed particles free the budget.
#[derive(Component, Reflect, Debug, Clone, Copy, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct FluidKillVolume {
    /// Half extents of the box (m).
    pub half_extents: Vec3,
}

/// Keeps the core's emitters in step with the [`FluidEmitter`] entities.
pub(crate) fn sync_emitters(
    mut fluid: ResMut<FluidParticles>,
    emitters: Query<(Entity, &FluidEmitter)>,
    hierarchy: Query<HierarchyItem>,
    mut removed: RemovedComponents<FluidEmitter>,
) {
    for entity in removed.read() {
        if let Some(slot) = fluid.emitter_slots.remove(&entity) {
            let emitters = &mut fluid.world_mut().emitters;
            let last = emitters.len() - 1;
            emitters.swap_remove(slot);
            // the emitter that was last now sits in `slot`
            if let Some(s) = fluid.emitter_slots.values_mut().find(|s| **s == last) {
                *s = slot;
            }
        }
    }
    for (entity, emitter) in &emitters {
        let transform = current_global_transform(entity, &hierarchy);
        let (_, rotation, translation) = transform.to_scale_rotation_translation();
        let nozzle = NozzleEmitter {
            position: translation,
            direction: rotation * Vec3::NEG_Z,
            radius: emitter.radius,
            speed: emitter.speed,
            rate: emitter.rate,
            enabled: emitter.enabled,
        };
        match fluid.emitter_slots.get(&entity) {
            Some(&slot) => fluid.core_mut().emitters[slot].emitter = nozzle,
            None => {
                if let Err(e) = nozzle.validate("FluidEmitter") {
                    warn_once!("bevy_sph: emitter {entity} refused: {e}");
                    continue;
                }
                let slot = fluid.world_mut().add_emitter(nozzle);
                fluid.emitter_slots.insert(entity, slot);
            }
        }
    }
}

/// Rebuilds the core's kill volumes: the scene file's, then the [`FluidKillVolume`] entities'.
pub(crate) fn sync_kill_volumes(
    mut fluid: ResMut<FluidParticles>,
    volumes: Query<(Entity, &FluidKillVolume)>,
    hierarchy: Query<HierarchyItem>,
) {
    let (world, _, scene_kill_volumes) = fluid.world_and_scene();
    world.kill_volumes.clear();
    world.kill_volumes.extend_from_slice(scene_kill_volumes);
    for (entity, v) in &volumes {
        let t = current_global_transform(entity, &hierarchy);
        let (scale, _, centre) = t.to_scale_rotation_translation();
        let half = v.half_extents * scale.abs();
        world.kill_volumes.push(KillVolume {
            region: Aabb::new(centre - half, centre + half),
        });
    }
}
