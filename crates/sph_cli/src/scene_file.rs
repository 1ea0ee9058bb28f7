//! Reading scene files (RON or JSON, chosen by extension) with errors that name the file, the
//! position in it and the field.

use sph::scene::Scene;
use std::path::Path;

/// Parses scene text; `format` is "ron" or "json". Errors carry the line and column.
pub fn parse_scene(text: &str, format: &str) -> Result<Scene, String> {
    let scene: Scene = match format {
        "ron" => ron::from_str(text).map_err(|e| {
            format!(
                "line {}, column {}: {}",
                e.span.start.line, e.span.start.col, e.code
            )
        })?,
        "json" => serde_json::from_str(text)
            .map_err(|e| format!("line {}, column {}: {e}", e.line(), e.column()))?,
        other => {
            return Err(format!(
                "unknown scene format `{other}` (use .ron or .json)"
            ));
        }
    };
    scene.validate().map_err(|e| e.to_string())?;
    Ok(scene)
}

/// Reads and validates a scene file.
pub fn load_scene(path: &Path) -> Result<Scene, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let format = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    parse_scene(&text, &format).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_field_and_position() {
        let e = parse_scene("(settings: (particle_radius: -0.1))", "ron").unwrap_err();
        assert!(e.contains("settings.particle_radius"), "{e}");
        let e = parse_scene("(settings: (particle_radus: 0.1))", "ron").unwrap_err();
        assert!(e.contains("particle_radus") && e.contains("line 1"), "{e}");
        let e = parse_scene(
            r#"{"fluid_blocks": [{"min": [0,0,0], "max": [1e4, 1e4, 1e4]}]}"#,
            "json",
        )
        .unwrap_err();
        assert!(
            e.contains("fluid_blocks") && e.contains("max_particles"),
            "{e}"
        );
        let e = parse_scene("{", "json").unwrap_err();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn bundled_scenes_parse_and_build() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) == Some("ron") {
                let scene = load_scene(&path).unwrap();
                let world = scene.build().unwrap();
                assert!(
                    !world.is_empty() || !scene.emitters.is_empty(),
                    "{}",
                    path.display()
                );
                n += 1;
            }
        }
        assert!(n >= 2);
    }
}
