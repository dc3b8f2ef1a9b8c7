//! Files appear only complete: written under a temporary name, then renamed.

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
