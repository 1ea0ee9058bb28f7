//! Writes the glTF models of the teapot scene deterministically: `cargo run -p assetgen`
//! regenerates `assets/models/*.glb`.

pub mod curve;
pub mod glb;
pub mod models;
pub mod shapes;
pub mod teapot;

/// Every model: file name and nodes.
pub fn all_models() -> Vec<(&'static str, Vec<glb::Node>)> {
    vec![
        ("cup.glb", models::cup()),
        ("table.glb", models::table()),
        ("room.glb", models::room()),
        ("teapot.glb", teapot::teapot()),
    ]
}

/// Where the teapot's spout opens and which way water leaves it, teapot upright at the
/// origin (base on y = 0, spout toward +X): the centre of the opening and the unit outflow
/// direction. The `spout_tip` node of `teapot.glb` carries the same frame (its −Z axis).
pub fn teapot_spout_tip() -> (glam::Vec3, glam::Vec3) {
    teapot::spout_tip()
}

/// Inner radius of the spout's opening (m).
pub const TEAPOT_SPOUT_INNER_RADIUS: f32 = teapot::dims::SPOUT_TIP_INNER_RADIUS;

#[cfg(test)]
mod tests {
    use super::*;
    use shapes::signed_volume;

    #[test]
    fn closed_parts_face_outward_and_files_are_deterministic() {
        for (name, nodes) in all_models() {
            for n in &nodes {
                let Some(mesh) = &n.mesh else { continue };
                assert!(signed_volume(mesh) > 0.0, "{name}/{}: inside out", n.name);
                assert_eq!(mesh.positions.len(), mesh.normals.len());
                assert!(
                    mesh.indices
                        .iter()
                        .all(|&i| (i as usize) < mesh.positions.len())
                );
            }
            assert_eq!(glb::write_glb(&nodes), glb::write_glb(&nodes));
        }
    }

    #[test]
    fn cup_holds_its_inner_volume() {
        use models::cup_dims::*;
        let body = models::cup()[0].mesh.clone().expect("cup body mesh");
        // the solid's volume is the outer cylinder minus the cavity (rounded corners aside)
        let outer = std::f32::consts::PI * (INNER_RADIUS + WALL).powi(2) * (INNER_HEIGHT + BOTTOM);
        let cavity = std::f32::consts::PI * INNER_RADIUS.powi(2) * INNER_HEIGHT;
        let v = signed_volume(&body);
        assert!(
            (v - (outer - cavity)).abs() < 0.1 * (outer - cavity),
            "{v} vs {}",
            outer - cavity
        );
    }
}
