//! A small, deterministic glTF 2.0 binary (`.glb`) writer: named nodes, one triangle mesh
//! each (positions, normals, indices) and a plain PBR material.

use glam::{Quat, Vec3};
use serde_json::{Value, json};

/// An indexed triangle mesh with per-vertex normals.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex normals (unit).
    pub normals: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

impl TriMesh {
    /// Appends another mesh.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// The mesh moved by `offset`.
    pub fn translated(mut self, offset: Vec3) -> Self {
        self.positions.iter_mut().for_each(|p| *p += offset);
        self
    }

    /// Sets smooth normals: the area-weighted mean of the adjacent face normals.
    pub fn smooth_normals(&mut self) {
        let mut n = vec![Vec3::ZERO; self.positions.len()];
        for t in self.indices.chunks_exact(3) {
            let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
            let face = (self.positions[b] - self.positions[a])
                .cross(self.positions[c] - self.positions[a]);
            for i in [a, b, c] {
                n[i] += face;
            }
        }
        self.normals = n.into_iter().map(|v| v.normalize_or(Vec3::Y)).collect();
    }

    /// Triangle count.
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }
}

/// A node of the scene: a name, an optional mesh with its material colour, and a placement.
///
/// A node without a mesh is a marker: a named frame (e.g. where an emitter goes).
#[derive(Debug, Clone)]
pub struct Node {
    /// Node (and mesh) name.
    pub name: String,
    /// Geometry in the node's frame; `None` for a marker.
    pub mesh: Option<TriMesh>,
    /// Base colour, linear RGBA (unused by a marker).
    pub color: [f32; 4],
    /// Metallic factor (unused by a marker).
    pub metallic: f32,
    /// Roughness factor (unused by a marker).
    pub roughness: f32,
    /// Translation of the node in the scene (written only when not zero).
    pub translation: Vec3,
    /// Rotation of the node in the scene (written only when not the identity).
    pub rotation: Quat,
}

impl Node {
    /// A node with a mesh and a dielectric material, at the origin.
    pub fn with_mesh(name: &str, mesh: TriMesh, color: [f32; 4], roughness: f32) -> Self {
        Node {
            name: name.into(),
            mesh: Some(mesh),
            color,
            metallic: 0.0,
            roughness,
            translation: Vec3::ZERO,
            rotation: Quat::IDENTITY,
        }
    }

    /// A node without a mesh, placed at `translation` and turned by `rotation`.
    pub fn marker(name: &str, translation: Vec3, rotation: Quat) -> Self {
        Node {
            name: name.into(),
            mesh: None,
            color: [1.0; 4],
            metallic: 0.0,
            roughness: 1.0,
            translation,
            rotation,
        }
    }

    /// Triangle count of the node's mesh (0 for a marker).
    pub fn triangles(&self) -> usize {
        self.mesh.as_ref().map_or(0, TriMesh::triangles)
    }
}

fn pad(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

/// Writes the nodes as a single-scene glb.
pub fn write_glb(nodes: &[Node]) -> Vec<u8> {
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut meshes, mut materials, mut gltf_nodes) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut view = |bin: &mut Vec<u8>, data: &[u8], target: u32| -> usize {
        pad(bin, 0);
        let offset = bin.len();
        bin.extend_from_slice(data);
        views.push(
            json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len(), "target": target}),
        );
        views.len() - 1
    };
    for node in nodes {
        let mut gltf_node = json!({"name": node.name});
        if node.translation != Vec3::ZERO {
            gltf_node["translation"] = json!(node.translation.to_array());
        }
        if node.rotation != Quat::IDENTITY {
            gltf_node["rotation"] = json!(node.rotation.to_array());
        }
        let Some(m) = &node.mesh else {
            gltf_nodes.push(gltf_node);
            continue;
        };
        // meshes and materials are numbered by the nodes that have a mesh
        let i = meshes.len();
        let pos: Vec<u8> = m
            .positions
            .iter()
            .flat_map(|p| p.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let nor: Vec<u8> = m
            .normals
            .iter()
            .flat_map(|p| p.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let idx: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let (lo, hi) = m.positions.iter().fold(
            (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let vp = view(&mut bin, &pos, 34962);
        let vn = view(&mut bin, &nor, 34962);
        let vi = view(&mut bin, &idx, 34963);
        let a = accessors.len();
        accessors.push(json!({"bufferView": vp, "componentType": 5126, "count": m.positions.len(), "type": "VEC3",
            "min": lo.to_array(), "max": hi.to_array()}));
        accessors.push(json!({"bufferView": vn, "componentType": 5126, "count": m.normals.len(), "type": "VEC3"}));
        accessors.push(json!({"bufferView": vi, "componentType": 5125, "count": m.indices.len(), "type": "SCALAR"}));
        materials.push(json!({"name": format!("{}_material", node.name),
            "pbrMetallicRoughness": {"baseColorFactor": node.color, "metallicFactor": node.metallic, "roughnessFactor": node.roughness}}));
        meshes.push(json!({"name": node.name, "primitives": [{"attributes": {"POSITION": a, "NORMAL": a + 1},
            "indices": a + 2, "material": i, "mode": 4}]}));
        gltf_node["mesh"] = json!(i);
        gltf_nodes.push(gltf_node);
    }
    pad(&mut bin, 0);
    let doc: Value = json!({
        "asset": {"version": "2.0", "generator": "bevy_sph assetgen"},
        "scene": 0,
        "scenes": [{"name": "Scene", "nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": gltf_nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    let mut text = serde_json::to_vec(&doc).expect("json");
    pad(&mut text, b' ');
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}
