//! Reads every generated model back with the `gltf` crate (an independent reader that
//! validates the document): names, accessors, bounds, indices and normals; then the teapot's
//! parts, its `spout_tip` marker and the checked-in files.

use assetgen::{all_models, glb::write_glb, teapot::dims};
use glam::{Quat, Vec3};
use gltf::{Gltf, Semantic, buffer::Source};

fn parse(name: &str, bytes: &[u8]) -> Gltf {
    Gltf::from_slice(bytes).unwrap_or_else(|e| panic!("{name}: not valid glTF: {e}"))
}

fn vec3(v: &gltf::json::Value) -> Vec3 {
    let a: Vec<f32> = v
        .as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number") as f32)
        .collect();
    assert_eq!(a.len(), 3);
    Vec3::new(a[0], a[1], a[2])
}

/// Positions of every meshed node, by node name.
fn positions(g: &Gltf, node: &str) -> Vec<Vec3> {
    let n = g
        .nodes()
        .find(|n| n.name() == Some(node))
        .unwrap_or_else(|| panic!("no node {node}"));
    let mesh = n.mesh().expect("mesh");
    let p = mesh.primitives().next().expect("primitive");
    let r = p.reader(|b| match b.source() {
        Source::Bin => g.blob.as_deref(),
        Source::Uri(_) => None,
    });
    r.read_positions()
        .expect("positions")
        .map(Vec3::from)
        .collect()
}

#[test]
fn every_model_reads_back_as_valid_gltf() {
    for (name, nodes) in all_models() {
        let bytes = write_glb(&nodes);
        let g = parse(name, &bytes);
        assert_eq!(g.nodes().count(), nodes.len(), "{name}");
        let scene = g.default_scene().expect("default scene");
        assert_eq!(scene.nodes().count(), nodes.len(), "{name}");
        for (gn, n) in g.nodes().zip(&nodes) {
            assert_eq!(gn.name(), Some(n.name.as_str()), "{name}");
            let (t, r, s) = gn.transform().decomposed();
            assert_eq!(Vec3::from(t), n.translation, "{name}/{}", n.name);
            assert!((Quat::from_array(r).length() - 1.0).abs() < 1e-5);
            assert_eq!(s, [1.0; 3]);
            let Some(mesh) = &n.mesh else {
                assert!(gn.mesh().is_none(), "{name}/{}: marker has a mesh", n.name);
                continue;
            };
            let gm = gn.mesh().expect("mesh");
            assert_eq!(gm.name(), Some(n.name.as_str()));
            let prims: Vec<_> = gm.primitives().collect();
            assert_eq!(prims.len(), 1);
            let p = &prims[0];
            assert_eq!(p.mode(), gltf::mesh::Mode::Triangles);
            assert!(p.material().index().is_some());
            let pos = p.get(&Semantic::Positions).expect("POSITION");
            let nor = p.get(&Semantic::Normals).expect("NORMAL");
            let idx = p.indices().expect("indices");
            assert_eq!(pos.count(), mesh.positions.len());
            assert_eq!(nor.count(), pos.count());
            assert_eq!(idx.count(), mesh.indices.len());
            assert_eq!(idx.count() % 3, 0);
            let (lo, hi) = (
                vec3(&pos.min().expect("POSITION min")),
                vec3(&pos.max().expect("POSITION max")),
            );

            let r = p.reader(|b| match b.source() {
                Source::Bin => g.blob.as_deref(),
                Source::Uri(_) => None,
            });
            let ps: Vec<Vec3> = r
                .read_positions()
                .expect("positions")
                .map(Vec3::from)
                .collect();
            let (dlo, dhi) = ps.iter().fold(
                (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(a, b), p| (a.min(*p), b.max(*p)),
            );
            assert_eq!((lo, hi), (dlo, dhi), "{name}/{}: bounds", n.name);
            assert_eq!(ps, mesh.positions);
            for v in r.read_normals().expect("normals") {
                let l = Vec3::from(v).length();
                assert!(
                    (l - 1.0).abs() < 1e-4,
                    "{name}/{}: normal length {l}",
                    n.name
                );
            }
            let is: Vec<u32> = r.read_indices().expect("indices").into_u32().collect();
            assert!(is.iter().all(|&i| (i as usize) < ps.len()));
        }
    }
}

#[test]
fn teapot_has_its_parts_and_a_spout_tip_marker() {
    let (_, nodes) = all_models()
        .into_iter()
        .find(|(n, _)| *n == "teapot.glb")
        .expect("teapot.glb is registered");
    let g = parse("teapot.glb", &write_glb(&nodes));
    for part in ["teapot_body", "teapot_lid", "teapot_spout", "teapot_handle"] {
        assert!(!positions(&g, part).is_empty(), "{part}");
    }
    let tip = g
        .nodes()
        .find(|n| n.name() == Some("spout_tip"))
        .expect("spout_tip");
    assert!(tip.mesh().is_none());
    let (t, r, _) = tip.transform().decomposed();
    let (t, r) = (Vec3::from(t), Quat::from_array(r));
    let (pos, dir) = assetgen::teapot_spout_tip();
    assert!((t - pos).length() < 1e-6);
    // the marker's forward (−Z) is the outflow direction, its up (+Y) as near up as it can be
    assert!(
        (r * Vec3::NEG_Z - dir).length() < 1e-5,
        "{:?}",
        r * Vec3::NEG_Z
    );
    assert!((r * Vec3::Y).y > 0.5);
    assert!((dir.length() - 1.0).abs() < 1e-6);

    // where the spout tip is: 0.17–0.2 m from the axis, toward +X, above the rim
    let axis_distance = Vec3::new(pos.x, 0.0, pos.z).length();
    assert!((0.17..=0.2).contains(&axis_distance), "{axis_distance}");
    assert!(pos.x > 0.17 && pos.z.abs() < 1e-6);
    assert!(pos.y > dims::RIM_HEIGHT + 0.01, "tip at y = {}", pos.y);
    // the water leaves outward, between horizontal and 60° upward
    assert!(dir.x > 0.5 && dir.z.abs() < 1e-6, "{dir}");
    let elevation = dir.y.asin().to_degrees();
    assert!((-5.0..=60.0).contains(&elevation), "{elevation}°");

    // overall size: base on y = 0, body radius ~0.085, ~0.15 tall
    let body = positions(&g, "teapot_body");
    let radius = body
        .iter()
        .map(|p| Vec3::new(p.x, 0.0, p.z).length())
        .fold(0.0, f32::max);
    assert!((0.08..=0.09).contains(&radius), "{radius}");
    let all: Vec<Vec3> = ["teapot_body", "teapot_lid", "teapot_spout", "teapot_handle"]
        .iter()
        .flat_map(|n| positions(&g, n))
        .collect();
    let (lo, hi) = all
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.y), b.max(p.y)));
    assert!(lo.abs() < 1e-6, "base at {lo}");
    assert!((hi - 0.15).abs() < 0.01, "height {hi}");
    // the spout points to +X, the handle to −X
    let spout_x = positions(&g, "teapot_spout")
        .iter()
        .map(|p| p.x)
        .fold(f32::MIN, f32::max);
    let handle_x = positions(&g, "teapot_handle")
        .iter()
        .map(|p| p.x)
        .fold(f32::MAX, f32::min);
    assert!(spout_x > 0.17 && handle_x < -0.1, "{spout_x} {handle_x}");
}

#[test]
fn output_is_byte_identical_across_runs_and_matches_the_checked_in_files() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models");
    for ((name, a), (_, b)) in all_models().into_iter().zip(all_models()) {
        let bytes = write_glb(&a);
        assert_eq!(bytes, write_glb(&b), "{name}: not deterministic");
        let on_disk = std::fs::read(dir.join(name))
            .unwrap_or_else(|e| panic!("assets/models/{name}: {e} (run `cargo run -p assetgen`)"));
        assert!(
            on_disk == bytes,
            "assets/models/{name} is stale: run `cargo run -p assetgen`"
        );
    }
}

#[test]
fn two_runs_of_the_generator_write_the_same_bytes() {
    let base = std::env::temp_dir().join(format!("assetgen-runs-{}", std::process::id()));
    let run = |sub: &str| {
        let dir = base.join(sub);
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_assetgen"))
            .arg(&dir)
            .stdout(std::process::Stdio::null())
            .status()
            .expect("run assetgen");
        assert!(status.success());
        dir
    };
    let (a, b) = (run("a"), run("b"));
    for (name, _) in all_models() {
        let (x, y) = (
            std::fs::read(a.join(name)).expect("first run"),
            std::fs::read(b.join(name)).expect("second run"),
        );
        assert!(x == y, "{name} differs between runs");
    }
    std::fs::remove_dir_all(&base).ok();
}
