//! Files: nothing a command does loses what the user had.
//!
//! - Outputs are checked before any work ([`check_output`]): never one of the command's
//!   inputs, never a device, FIFO or directory, and a long-lived product is not replaced
//!   unless the caller allows it (a refusal of kind [`ErrorKind::Exists`]).
//! - Files appear only complete ([`AtomicFile`], [`write_atomically`]): written under a
//!   temporary name beside the target, synced, then renamed; any failure (write, sync,
//!   rename) removes the temporary file, so only the previous state remains.
//! - One writer per output ([`Lock`]): an advisory lock held for the whole run.
//! - The project's own JSON files are read back with their path in every error
//!   ([`read_parsed`]) and their format tag checked ([`read_tagged_json`]); messages are one
//!   line ([`one_line`]).

use crate::{Error, ErrorKind, Result};
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The largest JSON file [`read_parsed`] reads (256 MiB): the shipped model is 330 kB, and a
/// file read whole and parsed takes a few times its size in memory.
pub const MAX_JSON_FILE_BYTES: u64 = 256 << 20;

/// `path` with `suffix` appended to its name: `D.csv` + `.partial` -> `D.csv.partial`.
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// `text` on one line: control characters (newlines, tabs, escapes) written as escapes
/// (`\n`, `\u{1b}`), so that a message quoting a file's content stays one line.
pub fn one_line(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A piece of a file's content for a message: on one line and at most 40 characters
/// (longer ones cut with "...").
pub fn excerpt(text: &str) -> String {
    const MAX_CHARS: usize = 40;
    let mut short: String = text.chars().take(MAX_CHARS).collect();
    if short.len() < text.len() {
        short.push_str("...");
    }
    one_line(&short)
}

// ---- output checks ----

/// What an output is worth, for [`check_output`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Product {
    /// Costly to make again (a dataset, a model, an inverse model): an existing file is not
    /// replaced unless the caller allows it.
    LongLived,
    /// Quick to make again (a figure, a recording, a video): an existing regular file is
    /// replaced, atomically.
    Quick,
    /// A folder of outputs (a `learn` or `reproduce` run): must be a folder if it exists, and
    /// an existing non-empty folder is not written into unless the caller allows it. (A
    /// caller that resumes its own folder recognises it first, e.g. by its manifest.)
    Folder,
}

/// Checks, before any work, that writing `path` loses nothing:
///
/// - `path` is not one of `inputs` (the same canonical path, or the same file through a
///   symbolic or hard link: same device and inode): error kind [`ErrorKind::Invalid`];
/// - an existing `path` is a regular file, or a symbolic link to one (the link is replaced),
///   for [`Product::Folder`] a folder; never a device, FIFO, socket or (for files) a
///   directory, also through a symbolic link: [`ErrorKind::Invalid`];
/// - an existing [`Product::LongLived`] file or non-empty [`Product::Folder`] is refused
///   unless `force`: [`ErrorKind::Exists`], which a caller can turn into an offer ("pass
///   --force to replace it"); the message names the file and the reason only.
///
/// `inputs` are every file the command reads, sidecars included (a dataset `D.csv` is read
/// with `D.csv.json`); a command writing several files (a dataset and its sidecar) checks
/// each. Inputs that do not exist are ignored (reading them fails on its own).
pub fn check_output(path: &Path, inputs: &[&Path], kind: Product, force: bool) -> Result<()> {
    check_not_input(path, inputs)?;
    match kind {
        Product::Folder => check_folder(path)?,
        Product::LongLived | Product::Quick => check_replaceable(path)?,
    }
    let exists = match kind {
        Product::Quick => false,
        Product::LongLived => std::fs::metadata(path).is_ok(),
        Product::Folder => std::fs::read_dir(path).is_ok_and(|mut d| d.next().is_some()),
    };
    if exists && !force {
        let what = match kind {
            Product::Folder => "is a folder with files in it already",
            _ => "exists already",
        };
        return Err(Error::of_kind(
            ErrorKind::Exists,
            format!("{}: {what}; it is not replaced", path.display()),
        ));
    }
    Ok(())
}

/// Refuses `path` when it is one of `inputs`: the same canonical path, or the same file
/// (device and inode) through a symbolic or hard link.
pub fn check_not_input(path: &Path, inputs: &[&Path]) -> Result<()> {
    let Ok(output) = std::fs::metadata(path) else {
        // Absent (or a dangling link): not a file that anything reads.
        return Ok(());
    };
    let canonical = std::fs::canonicalize(path).ok();
    for input in inputs {
        let Ok(read) = std::fs::metadata(input) else {
            continue;
        };
        let same_path = canonical.is_some() && canonical == std::fs::canonicalize(input).ok();
        if same_path || same_file(&output, &read) {
            let how = if same_path && path == *input {
                String::new()
            } else {
                format!(" ({}, through a link or another path)", input.display())
            };
            return Err(Error::invalid(
                path.display(),
                format!("is also an input of this command{how}; it is not overwritten"),
            ));
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_file(_: &std::fs::Metadata, _: &std::fs::Metadata) -> bool {
    // The canonical path comparison is all there is.
    false
}

/// What kind of file `meta` (of a file that is not a regular one) describes, for messages.
fn describe(meta: &std::fs::Metadata) -> &'static str {
    let kind = meta.file_type();
    if kind.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// Refuses to replace `path` when it exists and is not a regular file: a device (writing
/// `/dev/full` would rename over the device node), a FIFO, a socket, a directory, or a
/// symbolic link to one of those. Absent paths and dangling links pass; a link to a regular
/// file passes too (renaming replaces the link, not the file it points to).
pub fn check_replaceable(path: &Path) -> Result<()> {
    let Ok(link) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    if link.file_type().is_file() {
        return Ok(());
    }
    let through_link = link.file_type().is_symlink();
    let target = if through_link {
        match std::fs::metadata(path) {
            Ok(target) => target,
            Err(_) => return Ok(()),
        }
    } else {
        link
    };
    if target.file_type().is_file() {
        return Ok(());
    }
    let what = describe(&target);
    let what = if through_link {
        format!("is a symbolic link to {what}")
    } else {
        format!("is {what}")
    };
    Err(Error::invalid(
        path.display(),
        format!("{what}, not a regular file; it is not replaced"),
    ))
}

/// Refuses a folder output that exists and is not a folder (a file, a device, a link to
/// one).
fn check_folder(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => {
            let what = if meta.is_file() {
                "a file"
            } else {
                describe(&meta)
            };
            Err(Error::invalid(
                path.display(),
                format!("is {what}, not a folder; it is not replaced"),
            ))
        }
        Err(_) => Ok(()),
    }
}

// ---- atomic writes ----

/// A temporary path beside `path`, unique within the process and across processes:
/// `DIR/.NAME.tmp-PID-N`.
pub fn temporary_path(path: &Path) -> Result<PathBuf> {
    static SERIAL: AtomicUsize = AtomicUsize::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| Error::invalid(path.display(), "not a file path"))?;
    let serial = SERIAL.fetch_add(1, Ordering::Relaxed);
    Ok(path.with_file_name(format!(
        ".{}.tmp-{}-{serial}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Removes a file when dropped, unless [`RemoveOnDrop::keep`] was called: the cleanup of a
/// temporary file on every early return.
#[derive(Debug, Default)]
pub struct RemoveOnDrop(Option<PathBuf>);

impl RemoveOnDrop {
    /// Removes `path` on drop.
    pub fn new(path: impl Into<PathBuf>) -> RemoveOnDrop {
        RemoveOnDrop(Some(path.into()))
    }

    /// Keeps the file after all; returns its path.
    pub fn keep(mut self) -> Option<PathBuf> {
        self.0.take()
    }
}

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        if let Some(path) = self.0.take() {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// A file being written under a temporary name beside its target ([`temporary_path`]);
/// [`AtomicFile::commit`] syncs it and renames it onto the target. Dropped without a
/// commit, or on any failure, the temporary file is removed: the target keeps its previous
/// state (absent or the old file).
#[derive(Debug)]
pub struct AtomicFile {
    file: Option<std::io::BufWriter<File>>,
    synced: bool,
    tmp: RemoveOnDrop,
    tmp_path: PathBuf,
    path: PathBuf,
}

impl AtomicFile {
    /// Starts writing `path`; refuses a target that is not a regular file
    /// ([`check_replaceable`]). Temporary files of `path` left by writers that were killed
    /// are removed first ([`remove_stale_temporaries`]).
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let (file, tmp_path, tmp) = create_temporary(path, "")?;
        Ok(AtomicFile {
            file: Some(std::io::BufWriter::new(file)),
            synced: false,
            tmp,
            tmp_path,
            path: path.to_path_buf(),
        })
    }

    /// The target.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `bytes`; an error names the target.
    pub fn write_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        self.write_all(bytes)
            .map_err(|e| Error::io("write", &self.path, e))
    }

    /// Flushes the file and syncs it to the disk (a full disk shows here at the latest),
    /// before [`AtomicFile::commit`] or anything that must only happen once the content is
    /// safe.
    pub fn sync(&mut self) -> Result<()> {
        let writer = self.file.as_mut().expect("the file is open until commit");
        writer
            .flush()
            .and_then(|()| writer.get_ref().sync_all())
            .map_err(|e| Error::io("write", &self.path, e))?;
        self.synced = true;
        Ok(())
    }

    /// Flushes and syncs the file (unless [`AtomicFile::sync`] did and nothing was written
    /// since), then renames it onto the target (and syncs the folder, so that the rename
    /// survives a power cut). On failure nothing is left but the target's previous state.
    pub fn commit(mut self) -> Result<()> {
        if !self.synced {
            self.sync()?;
        }
        // Checked again: the target may have changed since `create`.
        check_replaceable(&self.path)?;
        // Renamed while still open and locked, so that no cleaner takes it for a leftover.
        std::fs::rename(&self.tmp_path, &self.path)
            .map_err(|e| Error::io("write", &self.path, e))?;
        self.tmp.keep();
        drop(self.file.take());
        sync_parent(&self.path);
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.synced = false;
        self.file.as_mut().expect("open until commit").write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("open until commit").flush()
    }
}

/// Creates a temporary file for `path` ([`temporary_path`], then `suffix`), locked so that
/// [`remove_stale_temporaries`] leaves it alone, after removing the stale ones; refuses a
/// target that is not a regular file. The file is removed when the returned guard drops.
fn create_temporary(path: &Path, suffix: &str) -> Result<(File, PathBuf, RemoveOnDrop)> {
    check_replaceable(path)?;
    remove_stale_temporaries(path);
    // A cleaner of another run may remove the new file between its creation and its lock
    // (it looked unused): then take another name.
    for _ in 0..100 {
        let tmp_path = with_suffix(&temporary_path(path)?, suffix);
        // create_new: never through a link or over a file of another run.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp_path)
            // Named by its target: the temporary name is no business of the user's.
            .map_err(|e| Error::io("write", path, e))?;
        let tmp = RemoveOnDrop::new(&tmp_path);
        // Held until the rename: the file is in use, whoever looks.
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => continue,
            Err(std::fs::TryLockError::Error(e)) if locks_unsupported(&e) => {}
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(Error::io("lock", &tmp_path, e));
            }
        }
        if still_at(&file, &tmp_path) {
            return Ok((file, tmp_path, tmp));
        }
    }
    Err(Error::new(format!(
        "{}: cannot create a temporary file beside it (they keep being removed)",
        path.display()
    )))
}

/// Writes `path` through a writer that only takes a path (an image encoder that opens the
/// file itself): `write` gets a temporary path beside `path` ending in `suffix` (e.g. ".png",
/// for an encoder that picks the format from the extension); the file is then synced and
/// renamed onto `path`. As with [`AtomicFile`]: complete or not at all, no temporary file
/// left on failure, and one left by a killed run removed by the next.
pub fn write_by_path(
    path: &Path,
    suffix: &str,
    write: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let (file, tmp_path, tmp) = create_temporary(path, suffix)?;
    write(&tmp_path)?;
    // The writer replaced or truncated the file; whichever, the data is synced by name.
    File::open(&tmp_path)
        .and_then(|written| written.sync_all())
        .map_err(|e| Error::io("write", path, e))?;
    check_replaceable(path)?;
    std::fs::rename(&tmp_path, path).map_err(|e| Error::io("write", path, e))?;
    tmp.keep();
    drop(file);
    sync_parent(path);
    Ok(())
}

/// Removes the temporary files of `path` ([`temporary_path`]: `.NAME.tmp-PID-N` beside it)
/// that no writer holds: those of runs killed before their rename. A writer holds its
/// temporary file locked ([`AtomicFile`]), on this machine or another one sharing the file
/// system, so a file that can be locked is nobody's. Best effort: on a file system without
/// locks nothing is removed.
pub fn remove_stale_temporaries(path: &Path) {
    let (Some(name), parent) = (path.file_name(), parent_of(path)) else {
        return;
    };
    let prefix = format!(".{}.tmp-", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        if !entry.file_name().to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let stale = entry.path();
        let Ok(file) = File::open(&stale) else {
            continue;
        };
        if file.try_lock().is_ok() && still_at(&file, &stale) {
            let _ = std::fs::remove_file(&stale);
        }
    }
}

/// The folder of `path` ("." for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Syncs the folder of `path` (best effort: some file systems cannot).
fn sync_parent(path: &Path) {
    if let Ok(dir) = File::open(parent_of(path)) {
        let _ = dir.sync_all();
    }
}

/// Writes `contents` to `path` through an [`AtomicFile`]: complete or not at all, never
/// over a non-regular file, no temporary file left on failure.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_bytes(contents)?;
    file.commit()
}

// ---- one writer per output ----

/// An exclusive advisory lock (`flock`) for writing one output, held until dropped.
///
/// The lock is taken on `TARGET.lock` beside the target, which holds the holder's process
/// id, so that a second writer is refused at once with the other process named. The kernel
/// releases the lock when its process ends, however it ends: the lock file a crashed run
/// leaves behind does not block the next run. Dropping the lock removes the file.
#[derive(Debug)]
pub struct Lock {
    /// The locked file (None on a file system without locks).
    file: Option<File>,
    path: PathBuf,
}

impl Lock {
    /// Takes the lock for writing `target`, or refuses at once ("D.csv is being written by
    /// process 1234") when another writer holds it. On a file system that has no locks, the
    /// lock is not taken and the work goes on.
    pub fn exclusive(target: &Path) -> Result<Lock> {
        let path = with_suffix(target, ".lock");
        // A holder that ends between our open and our try_lock removes the file it locked:
        // a lock on that (unlinked) file protects nothing, so take it again on the new one.
        for _ in 0..100 {
            let file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| Error::io("create", &path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let holder = std::fs::read_to_string(&path)
                        .ok()
                        .and_then(|text| text.trim().parse::<u32>().ok())
                        .map_or_else(|| "another process".to_string(), |p| format!("process {p}"));
                    return Err(Error::new(format!(
                        "{} is being written by {holder} (it holds {})",
                        target.display(),
                        path.display()
                    )));
                }
                Err(std::fs::TryLockError::Error(e)) if locks_unsupported(&e) => {
                    return Ok(Lock { file: None, path });
                }
                Err(std::fs::TryLockError::Error(e)) => {
                    return Err(Error::io("lock", &path, e));
                }
            }
            if !still_at(&file, &path) {
                continue;
            }
            let mut file = file;
            file.set_len(0)
                .and_then(|()| writeln!(file, "{}", std::process::id()))
                .map_err(|e| Error::io("write", &path, e))?;
            return Ok(Lock {
                file: Some(file),
                path,
            });
        }
        Err(Error::new(format!(
            "{}: cannot take the lock {} (it keeps being replaced)",
            target.display(),
            path.display()
        )))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Removed while still held; the next writer's `still_at` check makes this safe.
        if let Some(file) = self.file.take() {
            if still_at(&file, &self.path) {
                let _ = std::fs::remove_file(&self.path);
            }
            drop(file);
        }
    }
}

/// Whether the open `file` is still the one at `path` (not unlinked or replaced).
fn still_at(file: &File, path: &Path) -> bool {
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(open), Ok(named)) => {
            #[cfg(unix)]
            {
                same_file(&open, &named)
            }
            #[cfg(not(unix))]
            {
                let _ = (open, named);
                true
            }
        }
        _ => false,
    }
}

/// Errors of a file system without advisory locks (some network and FUSE file systems).
fn locks_unsupported(e: &std::io::Error) -> bool {
    const ENOLCK: i32 = 37;
    const EOPNOTSUPP: i32 = 95;
    e.kind() == std::io::ErrorKind::Unsupported
        || matches!(e.raw_os_error(), Some(ENOLCK | EOPNOTSUPP))
}

// ---- reading ----

/// Reads the text file `path`, refusing one larger than `max_bytes` (and so a device that
/// never ends, such as `/dev/zero`) with `why` the limit is what it is.
pub fn read_text(path: &Path, max_bytes: u64, why: &str) -> Result<String> {
    let file = File::open(path).map_err(|e| Error::io("read", path, e))?;
    let mut bytes = Vec::new();
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io("read", path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(Error::invalid(
            path.display(),
            format!("is larger than the limit of {max_bytes} bytes ({why})"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        Error::invalid(
            format!("{}:{line}", path.display()),
            format!("not UTF-8 text (byte {at})"),
        )
    })
}

/// Reads the text file `path` (at most [`MAX_JSON_FILE_BYTES`]) and parses it with `parse`;
/// a parse error is prefixed with the file's path ("PATH: field: reason"), its kind kept,
/// and put on one line.
pub fn read_parsed<T>(path: &Path, parse: impl FnOnce(&str) -> Result<T>) -> Result<T> {
    let text = read_text(
        path,
        MAX_JSON_FILE_BYTES,
        "the project's JSON files are read whole",
    )?;
    parse(&text).map_err(|e| {
        let kind = e.kind();
        Error::of_kind(
            kind,
            format!("{}: {}", path.display(), one_line(e.message())),
        )
    })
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
                "format: expected \"{expected_format}\", got \"{}\"",
                excerpt(format)
            )));
        }
        Ok(value)
    })
}
