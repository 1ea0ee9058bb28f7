//! The one error type for refused input: settings, scenes, colliders, sampling, presets, meshes.
//!
//! Every check in the workspace that refuses what a user gave answers with a
//! [`ValidationError`]: the path of the bad value in the vocabulary of the input the user wrote
//! (`settings.particle_radius`, `boundaries[0].shape.radius`, `density0` in a peers-format spec),
//! why it was refused, and the file it came from when one is known. A caller that embeds one input
//! in a larger one prefixes the path ([`ValidationError::within`]); a caller whose input names the
//! same quantity differently renames it ([`ValidationError::renamed`]).
//!
//! ```
//! use sph::error::ValidationError;
//! let e = ValidationError::new("radius", "must be > 0 (got -1)")
//!     .within("boundaries[2].shape")
//!     .in_file("scenes/cup.ron");
//! assert_eq!(e.path, "boundaries[2].shape.radius");
//! assert_eq!(e.to_string(), "scenes/cup.ron: `boundaries[2].shape.radius`: must be > 0 (got -1)");
//! ```

use std::fmt;

/// Input that was refused: where, why, and from which file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ValidationError {
    /// Path of the bad value as the user wrote it: dotted fields and `[i]` indices
    /// (`solver.max_density_error_pct`, `boundaries[0].shape.radius`). Empty when the error is
    /// about the input as a whole (a syntax error, an empty file).
    pub path: String,
    /// What is wrong with it, with the offending value where there is one.
    pub reason: String,
    /// The file or asset the input came from, when known.
    pub file: Option<String>,
}

impl ValidationError {
    /// An error about the value at `path`, saying what is wrong.
    pub fn new(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            reason: reason.into(),
            file: None,
        }
    }

    /// An error about the input as a whole (no path), such as a syntax error.
    pub fn whole(reason: impl Into<String>) -> Self {
        Self::new(String::new(), reason)
    }

    /// The same error seen from an enclosing input: `prefix` is the path of this input inside
    /// it (`"settings"`, `"boundaries[3]"`); an index path (`"[2]"`) joins without a dot.
    pub fn within(mut self, prefix: &str) -> Self {
        if prefix.is_empty() {
            return self;
        }
        self.path = if self.path.is_empty() {
            prefix.to_string()
        } else if self.path.starts_with('[') {
            format!("{prefix}{}", self.path)
        } else {
            format!("{prefix}.{}", self.path)
        };
        self
    }

    /// The same error in another vocabulary: `rename` maps a path to the name the user's
    /// input gives it. It is asked for the whole path first, then for the leading field (the
    /// part before the first `.` or `[`, the rest kept); paths it does not know (`None`) stay.
    pub fn renamed(mut self, rename: impl Fn(&str) -> Option<&'static str>) -> Self {
        if let Some(name) = rename(&self.path) {
            self.path = name.to_string();
            return self;
        }
        let split = self.path.find(['.', '[']).unwrap_or(self.path.len());
        if let Some(name) = rename(&self.path[..split]) {
            self.path = format!("{name}{}", &self.path[split..]);
        }
        self
    }

    /// The same error, naming the file the input came from.
    pub fn in_file(mut self, file: impl Into<String>) -> Self {
        self.file = Some(file.into());
        self
    }
}

impl fmt::Display for ValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}: ")?;
        }
        if self.path.is_empty() {
            write!(f, "{}", self.reason)
        } else {
            write!(f, "`{}`: {}", self.path, self.reason)
        }
    }
}

impl std::error::Error for ValidationError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_join_as_written() {
        let e = ValidationError::new("[3]", "not finite").within("positions");
        assert_eq!(e.path, "positions[3]");
        let e = ValidationError::whole("empty").within("settings");
        assert_eq!(e.path, "settings");
        let e = ValidationError::new("x", "bad").within("");
        assert_eq!(e.path, "x");
    }

    #[test]
    fn renaming_touches_only_the_leading_field() {
        let rename = |f: &str| match f {
            "rest_density" => Some("density0"),
            "solver" => Some("pressure"),
            "solver.stiffness" => Some("wcsph_stiffness"),
            _ => None,
        };
        assert_eq!(
            ValidationError::new("solver.stiffness", "r")
                .renamed(rename)
                .path,
            "wcsph_stiffness"
        );
        assert_eq!(
            ValidationError::new("rest_density", "r")
                .renamed(rename)
                .path,
            "density0"
        );
        assert_eq!(
            ValidationError::new("solver.max_iterations", "r")
                .renamed(rename)
                .path,
            "pressure.max_iterations"
        );
        assert_eq!(
            ValidationError::new("gravity", "r").renamed(rename).path,
            "gravity"
        );
    }

    #[test]
    fn display_names_file_path_and_reason() {
        let e = ValidationError::whole("line 3: expected `)`").in_file("a.ron");
        assert_eq!(e.to_string(), "a.ron: line 3: expected `)`");
        let e = ValidationError::new("dt", "must be > 0");
        assert_eq!(e.to_string(), "`dt`: must be > 0");
    }
}
