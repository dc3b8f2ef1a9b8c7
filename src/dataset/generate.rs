//! Generating a grid (or one shard of it) on all cores, resumable after any interruption.
//!
//! Rows are computed in parallel and appended to `D.csv.partial` strictly in grid order, so
//! at any moment the partial file is a prefix of the final one (a kill can cut at most the
//! last line, which a resume drops). `D.csv.partial.json` records what is being generated, so
//! a resume continues only the same job. When every row is in, the sidecar is written and
//! the partial file renamed to `D.csv`.

use super::{
    format_row, mirror_row, publish, simulate_rows, Checksum, Grid, Row, Shard, Sidecar,
    CRATE_VERSION, HEADER, SIDECAR_FORMAT,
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
    /// Of those, the rows thrown (the others are their mirror images).
    pub thrown: usize,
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
    // The job's rows, ascending: whole groups of mirror images (all of them without a shard).
    let job_rows: Vec<usize> = match options.shard {
        Some(shard) => shard.rows(&grid).collect(),
        None => (0..grid.len()).collect(),
    };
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
            let rows = job_rows.len();
            return Ok(GenerateReport {
                rows,
                computed: 0,
                thrown: 0,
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
    if done > job_rows.len() {
        return Err(Error::new(format!(
            "{} has {done} rows, more than the job's {}",
            partial.display(),
            job_rows.len()
        )));
    }

    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&partial)
        .map_err(|e| Error::io("open", &partial, e))?;
    let mut writer = std::io::BufWriter::new(file);
    let (written, thrown) = compute_in_order(
        scenario,
        &grid,
        &job_rows,
        done,
        options.threads.max(1),
        stop,
        &mut writer,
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
    if total_done < job_rows.len() {
        return Err(Error::interrupted(format!(
            "interrupted after {total_done} of {} rows, kept in {}; run again with `resume` to continue",
            job_rows.len(),
            partial.display()
        )));
    }

    let sidecar = Sidecar {
        format: SIDECAR_FORMAT.to_string(),
        crate_version: CRATE_VERSION.to_string(),
        scenario: scenario.clone(),
        levels: options.levels.clone(),
        grid_rows: grid.len(),
        first_row: job_rows.first().copied().unwrap_or(0),
        rows: job_rows.len(),
        shard: options.shard,
        checksum: checksum_of_rows(&partial)?,
    };
    publish(&options.out, &sidecar, || {
        std::fs::rename(&partial, &options.out)
            .map_err(|e| Error::io("rename into", &options.out, e))
    })?;
    let _ = std::fs::remove_file(&partial_job);
    Ok(GenerateReport {
        rows: job_rows.len(),
        computed: written,
        thrown,
        seconds: start.elapsed().as_secs_f64(),
        path: options.out.clone(),
    })
}

enum RunError {
    Io(std::io::Error),
    Row(Error),
}

/// Where a grid row comes from: thrown, or the mirror image of an earlier row of the same run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    Thrown,
    Mirror {
        of: usize,
        flip_a: bool,
        flip_b: bool,
    },
}

/// The rows of `rows` that are mirror images of one another ([`Grid::mirror`]): the first of
/// each such group in `rows` is thrown and the others are its mirrored rows ([`mirror_row`]),
/// a quarter of the throws on a grid whose levels are symmetric, as the paper's. Returns the
/// row's source and the last row of its group in `rows` (after which its source's row is no
/// longer needed).
fn source_of(grid: &Grid, rows: &std::ops::Range<usize>, index: usize) -> (Source, usize) {
    let mut source = (index, false, false);
    let mut last = index;
    for (flip_a, flip_b) in super::MIRROR_IMAGES {
        if let Some(mirror) = grid
            .mirror(index, flip_a, flip_b)
            .filter(|m| rows.contains(m))
        {
            if mirror < source.0 {
                source = (mirror, flip_a, flip_b);
            }
            last = last.max(mirror);
        }
    }
    let source = match source {
        (of, _, _) if of == index => Source::Thrown,
        (of, flip_a, flip_b) => Source::Mirror { of, flip_a, flip_b },
    };
    (source, last)
}

/// Computes the job's grid rows `job_rows[done..]` (ascending; those before are done) on
/// `threads` workers and writes their lines to `out` in grid order as they complete (so `out`
/// always holds a prefix of the rows), flushing at most every 100 ms. Only the first row of
/// each mirror group is thrown ([`source_of`]); the thrown rows are kept until their group's
/// last row is written. The progress bar counts the throws (the time), not the rows; the rows
/// done before count as the throws they took. Returns the numbers of rows written and thrown;
/// stops early when `stop` is raised.
#[allow(clippy::too_many_arguments)]
fn compute_in_order(
    scenario: &Scenario,
    grid: &Grid,
    job_rows: &[usize],
    done: usize,
    threads: usize,
    stop: &AtomicBool,
    out: &mut impl Write,
) -> std::result::Result<(usize, usize), RunError> {
    // A job holds whole groups, so a group's rows lie at or after its first row, and the rows
    // of this run at or after its first: within those, each group's first is thrown (a resumed
    // run throws again a group's first that was written before).
    let (before, rows) = job_rows.split_at(done);
    let end = grid.len();
    let thrown_in = |rows: &[usize], from: usize| {
        rows.iter()
            .copied()
            .filter(|&index| source_of(grid, &(from..end), index).0 == Source::Thrown)
            .collect::<Vec<usize>>()
    };
    let first = rows.first().copied().unwrap_or(end);
    let thrown = thrown_in(rows, first);
    let thrown_before = thrown_in(before, before.first().copied().unwrap_or(end)).len();
    let mut progress = Progress::new(
        "dataset",
        "throws",
        (thrown_before + thrown.len()) as u64,
        thrown_before as u64,
    );
    let mut throws_done = 0;
    // Thrown rows go to the workers a batch at a time: the throws of a batch share one
    // batched rod.
    let batch = RodBatch::throws();
    let batch_rows = |b: usize| &thrown[b * batch..((b + 1) * batch).min(thrown.len())];
    let failed = |index: usize, e: &Error| {
        RunError::Row(Error::new(format!(
            "row {index} (tau {:?}): {e}",
            grid.tau(index)
        )))
    };
    // Thrown rows whose group has rows still to write.
    let mut kept: std::collections::HashMap<usize, Result<Row>> = Default::default();
    // The position in `rows` of the next row to write.
    let mut next = 0;
    let mut line = String::with_capacity(480);
    let mut last_flush = Instant::now();
    let mut written = 0;
    let result = crate::parallel::for_each_ordered(
        0..thrown.len().div_ceil(batch),
        threads,
        stop,
        || (),
        |_, b| {
            let taus: Vec<_> = batch_rows(b).iter().map(|&index| grid.tau(index)).collect();
            simulate_rows(scenario, &taus)
        },
        |b, simulated| {
            throws_done += simulated.len();
            kept.extend(batch_rows(b).iter().copied().zip(simulated));
            // Every row before the next batch's first is now thrown or a mirror of one.
            let until = thrown.get((b + 1) * batch).copied().unwrap_or(end);
            while next < rows.len() && rows[next] < until {
                let index = rows[next];
                let (source, last) = source_of(grid, &(first..end), index);
                let of = match source {
                    Source::Thrown => index,
                    Source::Mirror { of, .. } => of,
                };
                let row = match &kept[&of] {
                    Ok(row) => match source {
                        Source::Thrown => *row,
                        Source::Mirror { flip_a, flip_b, .. } => mirror_row(row, flip_a, flip_b),
                    },
                    Err(e) => return Err(failed(index, e)),
                };
                if last == index {
                    kept.remove(&of);
                }
                line.clear();
                format_row(&row, &mut line);
                out.write_all(line.as_bytes()).map_err(RunError::Io)?;
                written += 1;
                next += 1;
            }
            if last_flush.elapsed() > Duration::from_millis(100) {
                out.flush().map_err(RunError::Io)?;
                last_flush = Instant::now();
            }
            progress.update((thrown_before + throws_done) as u64);
            Ok(())
        },
    );
    progress.finish((thrown_before + throws_done) as u64);
    result.map(|_| (written, throws_done))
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
