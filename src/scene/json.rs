//! Reading JSON with errors that name the file, the field path and the reason.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// Reads and deserialises the JSON file at `path`.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_json(path, &text)
}

/// Deserialises `text`, the contents of `path`. A syntax error gives its line and column; a
/// data error (unknown field, wrong type, number out of range) gives the field path.
pub fn parse_json<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut deserializer).map_err(|e| {
        let field = e.path().to_string();
        classify(path, field, e.into_inner())
    })?;
    deserializer
        .end()
        .map_err(|e| classify(path, String::new(), e))?;
    Ok(value)
}

fn classify(path: &Path, field: String, inner: serde_json::Error) -> Error {
    {
        match inner.classify() {
            serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
                let mut reason = strip_location(&inner.to_string());
                let field = field.trim_end_matches(".?").trim_end_matches('?');
                if !field.is_empty() && field != "." {
                    reason = format!("{reason} (in {field})");
                }
                Error::Syntax {
                    path: path.to_path_buf(),
                    line: inner.line(),
                    column: inner.column(),
                    reason,
                }
            }
            serde_json::error::Category::Data | serde_json::error::Category::Io => {
                let field = if field == "." {
                    "(top level)".to_string()
                } else {
                    field
                };
                Error::field(
                    path,
                    field,
                    format!(
                        "{} (line {}, column {})",
                        strip_location(&inner.to_string()),
                        inner.line(),
                        inner.column()
                    ),
                )
            }
        }
    }
}

/// serde_json appends " at line L column C" to its messages; the location is reported in a
/// field of its own.
fn strip_location(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}
