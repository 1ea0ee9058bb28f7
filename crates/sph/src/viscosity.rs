//! Non-pressure accelerations: gravity and viscosity.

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
    let h = kernel.support_radius();
    let model = if nu == 0.0 {
        ViscosityModel::None
    } else {
        model
    };
    match model {
        ViscosityModel::None => acceleration.iter_mut().for_each(|a| *a = gravity),
        ViscosityModel::Standard => {
            // 2 (d + 2) ν Σ_j V/ρ̂_j (v_ij·x_ij)/(|x_ij|² + 0.01 h²) ∇W_ij, d = 3
            let scale = 10.0 * nu * volume;
            let eps = 0.01 * h * h;
            neighbors.par_update(acceleration, |i, fluid, _b, a| {
                let (xi, vi) = (position[i], velocity[i]);
                let mut sum = Vec3::ZERO;
                for n in fluid {
                    let j = n.index as usize;
                    let x_ij = xi - position[j];
                    let v_ij = vi - velocity[j];
                    sum += n.grad * (v_ij.dot(x_ij) / ((x_ij.length_squared() + eps) * density[j]));
                }
                *a = gravity + sum * scale;
                0.0
            });
        }
        ViscosityModel::MullerLaplacian => {
            // (ν/ρ̂_i) Σ_j V (v_j − v_i)/ρ̂_j ∇²W(r_ij): the report's eq. 9 divided by ρ_i
            neighbors.par_update(acceleration, |i, fluid, _b, a| {
                let (xi, vi) = (position[i], velocity[i]);
                let mut sum = Vec3::ZERO;
                for n in fluid {
                    let j = n.index as usize;
                    let r = (xi - position[j]).length();
                    sum += (velocity[j] - vi) * (kernel.laplacian(r) / density[j]);
                }
                *a = gravity + sum * (nu * volume / density[i]);
                0.0
            });
        }
    }
}
