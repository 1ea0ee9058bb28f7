//! Temporary stand-in (replaced by the full sampler).
#![allow(missing_docs)]
use glam::Vec3;
#[derive(Debug)]
pub enum SamplingError {}
pub fn box_container(
    min: Vec3,
    max: Vec3,
    d: f32,
    _layers: u32,
) -> Result<Vec<Vec3>, SamplingError> {
    let n = ((max - min) / d).round().as_ivec3();
    let mut out = Vec::new();
    for i in 0..=n.x {
        for j in 0..=n.y {
            for k in 0..=n.z {
                if i == 0 || j == 0 || k == 0 || i == n.x || j == n.y || k == n.z {
                    out.push(min + Vec3::new(i as f32, j as f32, k as f32) * d);
                }
            }
        }
    }
    Ok(out)
}
