//! Reading and writing scenario files, with errors that point at the line, the column and
//! the field.

use std::path::Path;

use super::Scenario;

/// Why a scenario could not be read or built.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file name ends in neither `.json` nor `.ron`.
    #[error("{file}: unknown scenario format (expected a .json or .ron file)")]
    UnknownFormat {
        /// The file.
        file: String,
    },
    /// The text is malformed, has an unknown or missing field, a wrong type, or a value
    /// out of range.
    #[error("{file}:{line}:{column}: field `{field}`: {message}")]
    Parse {
        /// The file (or `<json>` / `<ron>` for text without one).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The path of the field, e.g. `bodies[2].shape.cuboid.half_extents`
        /// (`.` for the top level).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The scenario parsed but could not be built into a world.
    #[error("scenario `{scenario}`: {field}: {source}")]
    Build {
        /// The scenario's name.
        scenario: String,
        /// The offending part, e.g. ``bodies[3] (`beam`)`` or `gains`.
        field: String,
        /// What is wrong.
        #[source]
        source: BuildError,
    },
}

/// Why a parsed scenario could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// Its gains are invalid.
    #[error(transparent)]
    Gains(#[from] hyperguide_field::ParameterError),
    /// The guidance refused its settings or a body.
    #[error(transparent)]
    Guidance(#[from] crate::GuidanceError),
    /// The convex hull is not solid: fewer than four finite points, or all in one plane.
    #[error("degenerate convex hull: it needs at least four finite points, not all in one plane")]
    DegenerateHull,
}

impl Scenario {
    /// Reads a scenario from a `.json` or `.ron` file.
    ///
    /// # Errors
    /// [`ScenarioError::Io`], [`ScenarioError::UnknownFormat`], or
    /// [`ScenarioError::Parse`] naming the file, line, column and field.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_file_text(&text, &file)
    }

    /// Reads a scenario from the text of `file`, as JSON or RON by its extension (as a
    /// bevy asset loader has it).
    ///
    /// # Errors
    /// [`ScenarioError::UnknownFormat`], or [`ScenarioError::Parse`] naming `file`, the
    /// line, column and field.
    pub fn from_file_text(text: &str, file: &str) -> Result<Self, ScenarioError> {
        match Path::new(file).extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Self::parse_json(text, file),
            Some(e) if e.eq_ignore_ascii_case("ron") => Self::parse_ron(text, file),
            _ => Err(ScenarioError::UnknownFormat {
                file: file.to_owned(),
            }),
        }
    }

    /// Reads a scenario from JSON text.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`], with `<json>` as the file.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        Self::parse_json(text, "<json>")
    }

    /// Reads a scenario from RON text.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`], with `<ron>` as the file.
    pub fn from_ron(text: &str) -> Result<Self, ScenarioError> {
        Self::parse_ron(text, "<ron>")
    }

    /// The scenario as pretty JSON.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serializes to JSON")
    }

    /// The scenario as pretty RON.
    #[must_use]
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("a scenario always serializes to RON")
    }

    fn parse_json(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let scenario: Self = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            ScenarioError::Parse {
                file: file.to_owned(),
                line: inner.line(),
                column: inner.column(),
                field,
                message: strip_position(&inner.to_string()),
            }
        })?;
        de.end().map_err(|e| ScenarioError::Parse {
            file: file.to_owned(),
            line: e.line(),
            column: e.column(),
            field: ".".to_owned(),
            message: strip_position(&e.to_string()),
        })?;
        Ok(scenario)
    }

    fn parse_ron(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let spanned = |e: ron::error::SpannedError, field: String| ScenarioError::Parse {
            file: file.to_owned(),
            line: e.position.line,
            column: e.position.col,
            field,
            message: e.code.to_string(),
        };
        let mut de = ron::Deserializer::from_str(text).map_err(|e| spanned(e, ".".into()))?;
        let scenario: Self = match serde_path_to_error::deserialize(&mut de) {
            Ok(scenario) => scenario,
            Err(e) => {
                let field = e.path().to_string();
                return Err(spanned(de.span_error(e.into_inner()), field));
            }
        };
        de.end()
            .map_err(|e| spanned(de.span_error(e), ".".into()))?;
        Ok(scenario)
    }
}

/// serde_json appends " at line L column C" to its messages; the error already has both.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message.to_owned(),
    }
}
