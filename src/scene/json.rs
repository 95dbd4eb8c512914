//! Reading JSON with errors that name the file, the field path and the reason.
//!
//! serde's messages speak Rust (`expected f64`, `untagged enum LumpEntry`); they are put in
//! the words of the file format here, and a JSON number that cannot be a finite `f64` (NaN
//! or infinity written as a string, or an exponent beyond the range) is said to be so.

use std::path::Path;

use serde::de::{DeserializeOwned, IgnoredAny};

use crate::error::{Error, Result};

/// Reads and deserialises the JSON file at `path`.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_json(path, &text)
}

/// Deserialises `text`, the contents of `path`, which must hold a JSON object (every file
/// format of mountsim is one). A syntax error gives its line and column; a data error
/// (unknown field, wrong type, number out of range) gives the field path, and its line and
/// column.
pub fn parse_json<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    // Every file format is an object; serde would also read a struct from an array, by
    // position, which no one means.
    match text.trim_start().chars().next() {
        None => {
            return Err(Error::Syntax {
                path: path.to_path_buf(),
                line: 1,
                column: 1,
                reason: "the file is empty (expected a JSON object)".to_string(),
            })
        }
        Some('[') => {
            return Err(Error::field(
                path,
                "(top level)",
                "expected a JSON object `{...}`, found an array",
            ))
        }
        Some(_) => {}
    }
    let mut deserializer = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut deserializer).map_err(|e| {
        let field = e.path().to_string();
        classify(path, text, field, e.into_inner())
    })?;
    deserializer
        .end()
        .map_err(|e| classify(path, text, String::new(), e))?;
    Ok(value)
}

fn classify(path: &Path, text: &str, field: String, inner: serde_json::Error) -> Error {
    let field = field
        .trim_end_matches(".?")
        .trim_end_matches('?')
        .to_string();
    let field = if field.is_empty() || field == "." {
        "(top level)".to_string()
    } else {
        field
    };
    let message = strip_location(&inner.to_string());
    let (line, column) = one_based(text, inner.line(), inner.column());
    let location = format!("(line {line}, column {column})");
    match inner.classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
            // The typed parse also reports, as syntax, what well-formed JSON can hold but the
            // format cannot: an object of two keys where one kind is chosen by its single
            // key, an array longer than a vector, a number beyond the range of f64 (which
            // well-formedness does not limit). Only text that is not well-formed JSON is a
            // syntax error, with its line and column in front.
            if serde_json::from_str::<IgnoredAny>(text).is_ok() {
                let reason = match message.as_str() {
                    "expected value" => {
                        "must be an object of exactly one key, the kind it is (found more keys)"
                            .to_string()
                    }
                    "trailing characters" => "has more elements than it can hold".to_string(),
                    other => plain_words(other),
                };
                return Error::field(path, field, format!("{reason} {location}"));
            }
            let mut reason = plain_words(&message);
            if field == "(top level)" {
                if message == "trailing characters" {
                    reason = "more text after the end of the top-level object".to_string();
                }
            } else {
                reason = format!("{reason} (in {field})");
            }
            Error::Syntax {
                path: path.to_path_buf(),
                line,
                column,
                reason,
            }
        }
        serde_json::error::Category::Data | serde_json::error::Category::Io => {
            Error::field(path, field, format!("{} {location}", plain_words(&message)))
        }
    }
}

/// serde_json reports column 0 when it stopped on a line break: the character it stopped
/// on is then the break at the end of the line before, which is reported as one past that
/// line's last character.
fn one_based(text: &str, line: usize, column: usize) -> (usize, usize) {
    if column > 0 || line <= 1 {
        return (line, column.max(1));
    }
    let previous = text.lines().nth(line - 2).unwrap_or("");
    (line - 1, previous.chars().count() + 1)
}

/// serde_json appends " at line L column C" to its messages; the location is reported in a
/// field of its own.
fn strip_location(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

/// serde's Rust words in the file format's.
fn plain_words(message: &str) -> String {
    if message.starts_with("data did not match any variant of untagged enum LumpEntry") {
        return "expected an element count (a whole number of at least 1) or \"rigid\"".to_string();
    }
    if message == "number out of range" {
        return "number out of range (beyond the largest finite number, about 1.8e308)".to_string();
    }
    // `invalid type: string "NaN", expected f64`: JSON has no NaN or infinity.
    if let Some(rest) = message.strip_prefix("invalid type: string \"") {
        if let Some(quoted) = rest.strip_suffix("\", expected f64") {
            if quoted.trim().parse::<f64>().is_ok_and(|v| !v.is_finite()) {
                return format!(
                    "expected a finite number, found the string \"{quoted}\" (JSON numbers are never NaN or infinite)"
                );
            }
        }
    }
    let mut out = message.replace("EOF while parsing", "end of file while parsing");
    for (rust, plain) in [
        ("expected f64", "expected a number"),
        ("expected usize", "expected a non-negative whole number"),
    ] {
        if let Some(stem) = out.strip_suffix(rust) {
            out = format!("{stem}{plain}");
        }
    }
    if let Some(i) = out.find("expected struct ") {
        out = format!("{}expected an object", &out[..i]);
    }
    out
}
