//! Where a recording goes: an .rrd file (written under a temporary name and renamed once its
//! footer is written), a running viewer, or both.

use crate::files::{self, with_suffix};
use crate::{Error, Result};
use re_sdk::sink::{FileSink, GrpcSink, LogSink};
use re_sdk::{RecordingStream, RecordingStreamBuilder};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A live viewer to stream to, besides (or instead of) the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Live {
    /// A running viewer: `host:port`, or a full `rerun+http://host:port/proxy` URL.
    Connect(String),
    /// Start a viewer (the `rerun` executable on PATH) and stream to it.
    Spawn,
}

/// The viewer's default address (`rerun` listens there unless told otherwise).
pub const DEFAULT_VIEWER_ADDR: &str = "127.0.0.1:9876";

/// How long to wait for the sinks at the end: a live viewer that does not answer fails the
/// recording rather than hanging the command.
const FLUSH_TIMEOUT: Duration = Duration::from_secs(20);

/// An open recording stream.
pub struct Stream {
    rec: Option<RecordingStream>,
    /// (temporary name, final name) of the file, if any.
    file: Option<(PathBuf, PathBuf)>,
    live: Option<String>,
}

fn viewer_url(addr: &str) -> String {
    if addr.contains("://") {
        addr.to_string()
    } else {
        format!("rerun+http://{addr}/proxy")
    }
}

/// Whether an executable called `name` is on PATH.
fn on_path(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|dir| {
            let candidate = dir.join(name);
            candidate.is_file()
                && std::fs::metadata(&candidate)
                    .map(|m| std::os::unix::fs::PermissionsExt::mode(&m.permissions()) & 0o111 != 0)
                    .unwrap_or(false)
        })
    })
}

/// Whether the Rerun viewer (`rerun`) is on PATH.
pub fn viewer_on_path() -> bool {
    on_path("rerun")
}

fn one_line(text: impl std::fmt::Display) -> String {
    text.to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

impl Stream {
    /// Opens the sinks. At least one of `out` and `live` must be given.
    pub fn open(name: &str, out: Option<&Path>, live: Option<&Live>) -> Result<Stream> {
        if out.is_none() && live.is_none() {
            return Err(Error::new(
                "a recording needs a file (`out`) or a live viewer (`live`)",
            ));
        }
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        let mut file = None;
        // Removes the temporary file on any failure below (FileSink::new creates it before
        // writing its header, which fails on a full disk).
        let mut cleanup = files::RemoveOnDrop::default();
        if let Some(out) = out {
            files::check_replaceable(out)?;
            let tmp = with_suffix(out, ".tmp");
            cleanup = files::RemoveOnDrop::new(&tmp);
            let sink = FileSink::new(&tmp).map_err(|e| {
                Error::new(format!("cannot write {}: {}", tmp.display(), one_line(e)))
            })?;
            sinks.push(Box::new(sink));
            file = Some((tmp, out.to_path_buf()));
        }
        let live_url = match live {
            None => None,
            Some(Live::Connect(addr)) => Some(viewer_url(addr)),
            Some(Live::Spawn) => {
                if !on_path("rerun") {
                    return Err(Error::new(
                        "live: no `rerun` viewer on PATH (`pip install rerun-sdk==0.36.*` provides it)",
                    ));
                }
                let spawned = re_sdk::spawn(&re_sdk::SpawnOptions::default())
                    .map_err(|e| Error::new(format!("live: {}", one_line(e))))?;
                Some(format!("rerun+http://127.0.0.1:{}/proxy", spawned.port))
            }
        };
        if let Some(url) = &live_url {
            let uri = url.parse().map_err(|e| {
                Error::new(format!(
                    "live: '{url}' is not a viewer address: {}",
                    one_line(e)
                ))
            })?;
            sinks.push(Box::new(GrpcSink::new(uri)));
        }
        let rec = RecordingStreamBuilder::new("elastoss")
            // The RERUN environment variable must not silently turn the recording off.
            .enabled(true)
            .recording_name(name)
            .set_sinks(sinks)
            .map_err(|e| Error::new(format!("cannot open the recording: {}", one_line(e))))?;
        cleanup.keep();
        Ok(Stream {
            rec: Some(rec),
            file,
            live: live_url,
        })
    }

    /// The stream to log to.
    pub fn rec(&self) -> &RecordingStream {
        self.rec.as_ref().expect("the stream is open until finish")
    }

    /// Flushes every sink, writes the file's footer, and moves the file to its name.
    /// Returns the file's path, if there is one.
    pub fn finish(mut self) -> Result<Option<PathBuf>> {
        let rec = self.rec.take().expect("finish is called once");
        rec.flush_with_timeout(FLUSH_TIMEOUT).map_err(|e| {
            let target = match (&self.live, &self.file) {
                (Some(url), _) => format!("the viewer at {url}"),
                (None, Some((tmp, _))) => tmp.display().to_string(),
                (None, None) => "the recording".to_string(),
            };
            Error::new(format!("cannot write to {target}: {}", one_line(e)))
        })?;
        // Drops the file sink, whose writer thread then writes the footer and exits: the
        // file is complete once this returns.
        rec.finalize_deferred_sinks();
        drop(rec);
        match self.file.take() {
            None => Ok(None),
            Some((tmp, out)) => {
                let renamed = files::check_replaceable(&out).and_then(|()| {
                    std::fs::rename(&tmp, &out).map_err(|e| Error::io("rename into", &out, e))
                });
                if renamed.is_err() {
                    let _ = std::fs::remove_file(&tmp);
                }
                renamed?;
                Ok(Some(out))
            }
        }
    }
}

impl Drop for Stream {
    /// A recording given up half-way leaves no file behind.
    fn drop(&mut self) {
        if let Some(rec) = self.rec.take() {
            rec.finalize_deferred_sinks();
        }
        if let Some((tmp, _)) = self.file.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}
