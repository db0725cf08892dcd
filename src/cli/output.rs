//! Writing results: JSON summaries to a file or stdout.

use crate::error::Error;
use std::io::Write;
use std::path::Path;

/// Writes `value` as pretty JSON to `path` (`-` for stdout). A file is written beside
/// its destination and renamed, so it is complete or absent.
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Internal(format!("cannot encode JSON: {e}")))?;
    if path == Path::new("-") {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{text}").map_err(|e| Error::Internal(format!("stdout: {e}")))?;
        return Ok(());
    }
    let tmp = path.with_extension("json.tmp");
    let io = |e: std::io::Error| Error::Usage(format!("{}: cannot write: {e}", path.display()));
    std::fs::write(&tmp, format!("{text}\n")).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
