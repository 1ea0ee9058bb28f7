//! Non-pressure accelerations: gravity and viscosity (the settings' viscosity; the formulas
//! live in [`crate::effects::viscosity`], with the other opt-in effects).

use crate::effects::viscosity::add_viscosity;
use crate::kernel::Kernel;
use crate::neighbors::NeighborLists;
use crate::settings::ViscosityModel;
use glam::Vec3;

/// Writes gravity plus viscosity into `acceleration` for every particle.
#[allow(clippy::too_many_arguments)]
pub fn non_pressure_accelerations<K: Kernel>(
    kernel: &K,
    model: ViscosityModel,
    nu: f32,
    gravity: Vec3,
    volume: f32,
    position: &[Vec3],
    velocity: &[Vec3],
    density: &[f32],
    neighbors: &NeighborLists,
    acceleration: &mut [Vec3],
) {
    acceleration.iter_mut().for_each(|a| *a = gravity);
    add_viscosity(
        kernel,
        model,
        nu,
        volume,
        position,
        velocity,
        density,
        neighbors,
        acceleration,
    );
}
