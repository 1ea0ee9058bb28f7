//! Writes the glTF models of the teapot scene deterministically: `cargo run -p assetgen`
//! regenerates `assets/models/*.glb`.

pub mod glb;
pub mod models;
pub mod shapes;

/// Every model: file name and nodes.
pub fn all_models() -> Vec<(&'static str, Vec<glb::Node>)> {
    vec![
        ("cup.glb", models::cup()),
        ("table.glb", models::table()),
        ("room.glb", models::room()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use shapes::signed_volume;

    #[test]
    fn closed_parts_face_outward_and_files_are_deterministic() {
        for (name, nodes) in all_models() {
            for n in &nodes {
                assert!(
                    signed_volume(&n.mesh) > 0.0,
                    "{name}/{}: inside out",
                    n.name
                );
                assert_eq!(n.mesh.positions.len(), n.mesh.normals.len());
                assert!(
                    n.mesh
                        .indices
                        .iter()
                        .all(|&i| (i as usize) < n.mesh.positions.len())
                );
            }
            assert_eq!(glb::write_glb(&nodes), glb::write_glb(&nodes));
        }
    }

    #[test]
    fn cup_holds_its_inner_volume() {
        use models::cup_dims::*;
        let body = &models::cup()[0].mesh;
        // the solid's volume is the outer cylinder minus the cavity (rounded corners aside)
        let outer = std::f32::consts::PI * (INNER_RADIUS + WALL).powi(2) * (INNER_HEIGHT + BOTTOM);
        let cavity = std::f32::consts::PI * INNER_RADIUS.powi(2) * INNER_HEIGHT;
        let v = signed_volume(body);
        assert!(
            (v - (outer - cavity)).abs() < 0.1 * (outer - cavity),
            "{v} vs {}",
            outer - cavity
        );
    }
}
