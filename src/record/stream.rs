//! Where a recording goes: an .rrd file (written under a temporary name and renamed once its
//! footer is written), a running viewer, or both.

use crate::files::AtomicFile;
use crate::{Error, Result};
use re_log_encoding::{CrateVersion, EncodingOptions};
use re_sdk::log::LogMsg;
use re_sdk::sink::{GrpcSink, LogSink, SinkFlushError};
use re_sdk::{RecordingStream, RecordingStreamBuilder};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The .rrd file being written: each message encoded (as re_sdk's `FileSink` does, same
/// header, compression and footer) straight into an [`AtomicFile`], on the caller's thread.
///
/// Not `FileSink`: its writer thread reports a failed write only in a log line, so on a full
/// disk `record` reported success and left a truncated recording, and its temporary file had
/// one fixed name (`R.rrd.tmp`), left behind by a kill and shared by two runs at once. Here
/// the first failure is kept and returned by [`Stream::finish`], and the file appears only
/// complete and synced.
struct RrdFile {
    encoder: Option<re_log_encoding::Encoder<AtomicFile>>,
    /// The first failure; later messages are dropped.
    error: Option<String>,
}

impl RrdFile {
    fn create(out: &Path) -> Result<RrdFile> {
        let file = AtomicFile::create(out)?;
        let encoder = re_log_encoding::Encoder::new_eager(
            CrateVersion::LOCAL,
            EncodingOptions::PROTOBUF_COMPRESSED,
            file,
        )
        .map_err(|e| Error::new(format!("cannot write {}: {}", out.display(), one_line(e))))?;
        Ok(RrdFile {
            encoder: Some(encoder),
            error: None,
        })
    }

    fn append(&mut self, msg: &LogMsg) {
        if self.error.is_some() {
            return;
        }
        if let Some(encoder) = self.encoder.as_mut() {
            if let Err(e) = encoder.append(msg) {
                self.error = Some(one_line(e));
            }
        }
    }

    /// Writes the footer, syncs the file and renames it onto its name.
    fn commit(&mut self, out: &Path) -> Result<()> {
        let failed =
            |reason: String| Error::new(format!("cannot write {}: {reason}", out.display()));
        if let Some(reason) = self.error.take() {
            return Err(failed(reason));
        }
        let mut encoder = self.encoder.take().ok_or_else(|| failed("closed".into()))?;
        encoder.finish().map_err(|e| failed(one_line(e)))?;
        let file = encoder.into_inner().map_err(|e| failed(one_line(e)))?;
        file.commit()
    }
}

/// The sink of an [`RrdFile`] shared with the [`Stream`] that commits it.
struct RrdSink(Arc<Mutex<RrdFile>>);

impl LogSink for RrdSink {
    fn send(&self, msg: LogMsg) {
        if let Ok(mut file) = self.0.lock() {
            file.append(&msg);
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> std::result::Result<(), SinkFlushError> {
        match self.0.lock() {
            Ok(file) => match &file.error {
                Some(reason) => Err(SinkFlushError::failed(reason.clone())),
                None => Ok(()),
            },
            Err(_) => Err(SinkFlushError::failed("the file's writer panicked")),
        }
    }
}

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
    /// The file being written and its name, if any.
    file: Option<(Arc<Mutex<RrdFile>>, PathBuf)>,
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
        // The temporary file goes with the RrdFile on any failure below.
        if let Some(out) = out {
            let rrd = Arc::new(Mutex::new(RrdFile::create(out)?));
            sinks.push(Box::new(RrdSink(Arc::clone(&rrd))));
            file = Some((rrd, out.to_path_buf()));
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
    /// Returns the file's path, if there is one. On failure no file is left (the previous
    /// one, if any, stays).
    pub fn finish(mut self) -> Result<Option<PathBuf>> {
        let rec = self.rec.take().expect("finish is called once");
        rec.flush_with_timeout(FLUSH_TIMEOUT).map_err(|e| {
            let target = match (&self.live, &self.file) {
                (Some(url), _) => format!("the viewer at {url}"),
                (None, Some((_, out))) => out.display().to_string(),
                (None, None) => "the recording".to_string(),
            };
            Error::new(format!("cannot write to {target}: {}", one_line(e)))
        })?;
        // Every message is in the sinks once flushed; the live one ends with the stream.
        drop(rec);
        match self.file.take() {
            None => Ok(None),
            Some((rrd, out)) => {
                let mut rrd = rrd.lock().map_err(|_| {
                    Error::new(format!("cannot write {}: a writer panicked", out.display()))
                })?;
                rrd.commit(&out)?;
                Ok(Some(out))
            }
        }
    }
}

impl Drop for Stream {
    /// A recording given up half-way leaves no file behind (the RrdFile's temporary file is
    /// removed when it is dropped, with the stream's sink).
    fn drop(&mut self) {
        drop(self.rec.take());
        if let Some((rrd, _)) = self.file.take() {
            if let Ok(mut rrd) = rrd.lock() {
                drop(rrd.encoder.take().and_then(|e| e.into_inner().ok()));
            }
        }
    }
}
