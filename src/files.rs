//! Files appear only complete: written under a temporary name, then renamed. And the
//! project's own JSON files are read back with their format tag checked.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// `path` with `suffix` appended to its name: `D.csv` + `.partial` -> `D.csv.partial`.
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Writes `contents` to `path` through a temporary file beside it (`.NAME.tmp-PID`, synced)
/// and a rename; a failed write removes the temporary file.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<()> {
    use std::io::Write;
    let name = path
        .file_name()
        .ok_or_else(|| Error::new(format!("{}: not a file path", path.display())))?;
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(contents).and_then(|_| f.sync_all()))
        .map_err(|e| Error::io("write", &tmp, e))
        .and_then(|_| std::fs::rename(&tmp, path).map_err(|e| Error::io("write", path, e)));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Reads the text file `path` and parses it with `parse`; a parse error is prefixed with the
/// file's path ("PATH: field: reason").
pub fn read_parsed<T>(path: &Path, parse: impl FnOnce(&str) -> Result<T>) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("read", path, e))?;
    parse(&text).map_err(|e| Error::new(format!("{}: {e}", path.display())))
}

/// Reads one of the project's JSON files (a `format`-tagged object): parsed into `T`, then its
/// tag (`format_of`) compared with `expected_format`. Errors name the file, what it should be
/// (`what`, e.g. "dataset sidecar") and the tag found.
pub fn read_tagged_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
    expected_format: &str,
    format_of: impl Fn(&T) -> &str,
) -> Result<T> {
    read_parsed(path, |text| {
        let value: T =
            serde_json::from_str(text).map_err(|e| Error::new(format!("not a {what}: {e}")))?;
        let format = format_of(&value);
        if format != expected_format {
            return Err(Error::new(format!(
                "format: expected \"{expected_format}\", got \"{format}\""
            )));
        }
        Ok(value)
    })
}
