//! Generating a grid (or one shard of it) on all cores, resumable after any interruption.
//!
//! Rows are computed in parallel and appended to `D.csv.partial` strictly in grid order, so
//! at any moment the partial file is a prefix of the final one (a kill can cut at most the
//! last line, which a resume drops). `D.csv.partial.json` records what is being generated, so
//! a resume continues only the same job. When every row is in, the sidecar is written and
//! the partial file renamed to `D.csv`.

use super::{
    format_row, publish, simulate_rows, Checksum, Grid, Shard, Sidecar, CRATE_VERSION, HEADER,
    SIDECAR_FORMAT,
};
use crate::files::{self, with_suffix, write_atomically};
use crate::progress::Progress;
use crate::rod::RodBatch;
use crate::scenario::Scenario;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// What to generate.
#[derive(Debug, Clone)]
pub struct GenerateOptions {
    /// The final CSV path.
    pub out: PathBuf,
    pub levels: Vec<f64>,
    pub shard: Option<Shard>,
    /// Continue an interrupted run of the same job.
    pub resume: bool,
    /// Replace a complete dataset of another job at `out` (without it, refused: the dataset
    /// took minutes of work; the same job's finished file is reported done with `resume`).
    pub replace: bool,
    /// Worker threads (at least 1).
    pub threads: usize,
}

/// What a finished run did.
#[derive(Debug, Clone, Serialize)]
pub struct GenerateReport {
    pub rows: usize,
    /// Rows computed by this run (the rest came from the resumed partial file).
    pub computed: usize,
    pub seconds: f64,
    pub path: PathBuf,
}

/// The job a partial file belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PartialJob {
    scenario: Scenario,
    levels: Vec<f64>,
    shard: Option<Shard>,
    crate_version: String,
}

/// Generates the dataset; stops early (keeping every finished row) when `stop` is set.
pub fn generate(
    scenario: &Scenario,
    options: &GenerateOptions,
    stop: &AtomicBool,
) -> Result<GenerateReport> {
    let start = Instant::now();
    let grid = Grid::new(options.levels.clone(), scenario.actuation.tau_bound)?;
    let range = options.shard.map_or(0..grid.len(), |s| s.range(grid.len()));
    let job = PartialJob {
        scenario: scenario.clone(),
        levels: options.levels.clone(),
        shard: options.shard,
        crate_version: CRATE_VERSION.to_string(),
    };
    let partial = with_suffix(&options.out, ".partial");
    let partial_job = with_suffix(&options.out, ".partial.json");
    // The folder of a shard (`shards/part3.csv`) need not exist yet.
    if let Some(parent) = options.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| Error::io("create", parent, e))?;
    }
    // One writer for the whole run (a second one is refused at once, naming this process).
    files::check_replaceable(&options.out)?;
    let _lock = files::Lock::exclusive(&options.out)?;

    let done = if partial.exists() {
        if !options.resume {
            return Err(Error::new(format!(
                "{} is left from an interrupted run: pass `resume` to continue it, or delete it",
                partial.display()
            )));
        }
        check_same_job(&partial_job, &job)?;
        keep_complete_rows(&partial)?
    } else {
        if options.resume && finished_same_job(&options.out, &job) {
            let rows = range.len();
            return Ok(GenerateReport {
                rows,
                computed: 0,
                seconds: start.elapsed().as_secs_f64(),
                path: options.out.clone(),
            });
        }
        if options.out.exists() && !options.replace {
            return Err(Error::of_kind(
                crate::ErrorKind::Exists,
                format!(
                    "{}: a dataset exists already{}; it is not replaced",
                    options.out.display(),
                    if finished_same_job(&options.out, &job) {
                        " (of this same job: `resume` reports it done)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let text = serde_json::to_string_pretty(&job).expect("a job serialises");
        write_atomically(&partial_job, text.as_bytes())?;
        if let Err(e) = std::fs::write(&partial, format!("{HEADER}\n")) {
            // Nothing to resume yet: leave nothing.
            let _ = std::fs::remove_file(&partial);
            let _ = std::fs::remove_file(&partial_job);
            return Err(Error::io("write", &partial, e));
        }
        0
    };
    if done > range.len() {
        return Err(Error::new(format!(
            "{} has {done} rows, more than the job's {}",
            partial.display(),
            range.len()
        )));
    }

    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&partial)
        .map_err(|e| Error::io("open", &partial, e))?;
    let mut writer = std::io::BufWriter::new(file);
    let first = range.start + done;
    let mut progress = Progress::new("dataset", "rows", range.len() as u64, done as u64);
    let written = compute_in_order(
        scenario,
        &grid,
        first..range.end,
        options.threads.max(1),
        stop,
        &mut writer,
        &mut progress,
        done,
    )
    .map_err(|e| match e {
        RunError::Io(err) => Error::io("write", &partial, err),
        RunError::Row(err) => err,
    })?;
    writer
        .flush()
        .map_err(|e| Error::io("write", &partial, e))?;
    writer
        .get_ref()
        .sync_all()
        .map_err(|e| Error::io("sync", &partial, e))?;
    drop(writer);
    let total_done = done + written;
    if total_done < range.len() {
        progress.finish(total_done as u64);
        return Err(Error::interrupted(format!(
            "interrupted after {total_done} of {} rows, kept in {}; run again with `resume` to continue",
            range.len(),
            partial.display()
        )));
    }
    progress.finish(total_done as u64);

    let sidecar = Sidecar {
        format: SIDECAR_FORMAT.to_string(),
        crate_version: CRATE_VERSION.to_string(),
        scenario: scenario.clone(),
        levels: options.levels.clone(),
        grid_rows: grid.len(),
        first_row: range.start,
        rows: range.len(),
        shard: options.shard,
        checksum: checksum_of_rows(&partial)?,
    };
    publish(&options.out, &sidecar, || {
        std::fs::rename(&partial, &options.out)
            .map_err(|e| Error::io("rename into", &options.out, e))
    })?;
    let _ = std::fs::remove_file(&partial_job);
    Ok(GenerateReport {
        rows: range.len(),
        computed: written,
        seconds: start.elapsed().as_secs_f64(),
        path: options.out.clone(),
    })
}

enum RunError {
    Io(std::io::Error),
    Row(Error),
}

/// Computes grid rows `rows` on `threads` workers and writes their lines to `out` in grid
/// order as they complete (so `out` always holds a prefix of the rows), flushing at most every
/// 100 ms. Returns the number of rows written; stops early when `stop` is raised.
#[allow(clippy::too_many_arguments)]
fn compute_in_order(
    scenario: &Scenario,
    grid: &Grid,
    rows: std::ops::Range<usize>,
    threads: usize,
    stop: &AtomicBool,
    out: &mut impl Write,
    progress: &mut Progress,
    done_before: usize,
) -> std::result::Result<usize, RunError> {
    // Rows go to the workers a batch at a time: the throws of a batch share one batched rod.
    let batch = RodBatch::throws();
    let batch_rows =
        |b: usize| rows.start + b * batch..(rows.start + (b + 1) * batch).min(rows.end);
    let mut last_flush = Instant::now();
    let mut written = 0;
    crate::parallel::for_each_ordered(
        0..rows.len().div_ceil(batch),
        threads,
        stop,
        || (),
        |_, b| {
            let taus: Vec<_> = batch_rows(b).map(|index| grid.tau(index)).collect();
            let simulated = simulate_rows(scenario, &taus);
            batch_rows(b)
                .zip(taus)
                .zip(simulated)
                .map(|((index, tau), row)| {
                    row.map(|row| {
                        let mut line = String::with_capacity(480);
                        format_row(&row, &mut line);
                        line
                    })
                    .map_err(|e| Error::new(format!("row {index} (tau {tau:?}): {e}")))
                })
                .collect::<Vec<_>>()
        },
        |_, lines| {
            for line in lines {
                out.write_all(line.map_err(RunError::Row)?.as_bytes())
                    .map_err(RunError::Io)?;
                written += 1;
            }
            if last_flush.elapsed() > Duration::from_millis(100) {
                out.flush().map_err(RunError::Io)?;
                last_flush = Instant::now();
            }
            progress.update((done_before + written) as u64);
            Ok(())
        },
    )
    .map(|_| written)
}

/// Refuses to resume a partial file made by a different job.
fn check_same_job(partial_job: &Path, job: &PartialJob) -> Result<()> {
    let text =
        std::fs::read_to_string(partial_job).map_err(|e| Error::io("read", partial_job, e))?;
    let theirs: PartialJob = serde_json::from_str(&text)
        .map_err(|e| Error::new(format!("{}: unreadable ({e})", partial_job.display())))?;
    let what = if theirs.scenario != job.scenario {
        Some(format!(
            "scenario '{}' (a different scenario)",
            theirs.scenario.name
        ))
    } else if theirs.levels != job.levels {
        Some(format!("levels {:?}", theirs.levels))
    } else if theirs.shard != job.shard {
        Some(format!("shard {:?}", theirs.shard))
    } else if theirs.crate_version != job.crate_version {
        Some(format!("elastoss {}", theirs.crate_version))
    } else {
        None
    };
    match what {
        Some(what) => Err(Error::new(format!(
            "resume: the interrupted run was made with {what}, not these options'; delete {} to start over",
            partial_job.display()
        ))),
        None => Ok(()),
    }
}

/// Whether `out` is already the finished result of this job.
fn finished_same_job(out: &Path, job: &PartialJob) -> bool {
    match Sidecar::load(out) {
        Ok(s) => {
            s.scenario == job.scenario
                && s.levels == job.levels
                && s.shard == job.shard
                && out.exists()
        }
        Err(_) => false,
    }
}

/// Checks the partial file's header, drops a cut-off last line, and counts the rows.
fn keep_complete_rows(partial: &Path) -> Result<usize> {
    let bytes = std::fs::read(partial).map_err(|e| Error::io("read", partial, e))?;
    let header = format!("{HEADER}\n");
    if !bytes.starts_with(header.as_bytes()) {
        return Err(Error::new(format!(
            "{}: not an elastoss dataset",
            partial.display()
        )));
    }
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if complete < bytes.len() {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(partial)
            .map_err(|e| Error::io("open", partial, e))?;
        file.set_len(complete as u64)
            .map_err(|e| Error::io("truncate", partial, e))?;
    }
    Ok(bytes[header.len()..complete]
        .iter()
        .filter(|&&b| b == b'\n')
        .count())
}

/// The checksum of the data rows of a CSV file.
fn checksum_of_rows(path: &Path) -> Result<String> {
    let file = std::fs::File::open(path).map_err(|e| Error::io("read", path, e))?;
    let mut reader = std::io::BufReader::new(file);
    let mut checksum = Checksum::default();
    let mut line = Vec::new();
    let mut first = true;
    loop {
        line.clear();
        let n = reader
            .read_until(b'\n', &mut line)
            .map_err(|e| Error::io("read", path, e))?;
        if n == 0 {
            break;
        }
        if !first {
            checksum.update(&line);
        }
        first = false;
    }
    Ok(checksum.label())
}
