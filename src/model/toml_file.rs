//! Reading a TOML file into a serde type with an error that names the file, the line
//! and column, and the field path.

use crate::error::{Error, InputError, Result};
use serde::de::DeserializeOwned;
use std::path::Path;

pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        Error::input(
            &path.display().to_string(),
            "",
            format!("cannot read file: {e}"),
        )
    })
}

/// Parses `text` (the contents of `file`) into `T`, rejecting unknown fields where `T`
/// says so.
pub fn parse<T: DeserializeOwned>(file: &str, text: &str) -> Result<T> {
    let de = toml::de::Deserializer::parse(text).map_err(|e| toml_error(file, text, "", &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        toml_error(file, text, &path, e.inner())
    })
}

fn toml_error(file: &str, text: &str, path: &str, e: &toml::de::Error) -> Error {
    let location = e.span().map(|s| line_col(text, s.start));
    Error::Input(InputError {
        file: file.to_string(),
        location,
        path: path.to_string(),
        message: e.message().to_string(),
    })
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}
