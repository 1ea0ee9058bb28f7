//! `cargo run -p assetgen [DIR]`: writes the models into DIR (default `assets/models`).

use std::path::PathBuf;

use assetgen::glb;

fn main() {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/models"));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("assetgen: cannot create {}: {e}", dir.display());
        std::process::exit(1);
    }
    for (name, nodes) in assetgen::all_models() {
        let path = dir.join(name);
        let bytes = assetgen::glb::write_glb(&nodes);
        if let Err(e) = std::fs::write(&path, &bytes) {
            eprintln!("assetgen: cannot write {}: {e}", path.display());
            std::process::exit(1);
        }
        let tris: usize = nodes.iter().map(glb::Node::triangles).sum();
        println!(
            "{}: {} nodes, {tris} triangles, {} bytes",
            path.display(),
            nodes.len(),
            bytes.len()
        );
    }
}
