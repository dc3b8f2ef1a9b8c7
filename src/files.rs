//! Files appear only complete: written under a temporary name, then renamed.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// `path` with `suffix` appended to its name: `D.csv` + `.partial` -> `D.csv.partial`.
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Writes `contents` to `path` through `path.tmp` and a rename.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<()> {
    let tmp = with_suffix(path, ".tmp");
    std::fs::write(&tmp, contents).map_err(|e| Error::io("write", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io("rename into", path, e))
}
