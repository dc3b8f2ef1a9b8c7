//! Kill tests: every long command (dataset, train, train --sweep, reproduce, learn, video,
//! record) run on a tiny input and killed with SIGINT or SIGKILL at seeded random moments,
//! many times. After each kill:
//!
//! - the inputs are byte-equal to what they were;
//! - each output of a single file (or a file and its sidecar) is either the previous one,
//!   byte-equal, or complete: what an uninterrupted run makes (see [`same`]); both files of a
//!   pair from the same run, unless a resumable partial file is there to finish the job;
//! - every file in an output folder is complete (it parses, or equals the uninterrupted
//!   run's), never half-written;
//! - nothing else is left but a resumable partial file (`D.csv.partial`) and, after a kill
//!   that gave the process no chance (SIGKILL, or SIGINT before the handler is installed), the
//!   lock and temporary files the next run takes over;
//!
//! and the command run again (with --resume where it has one, --force where the output exists
//! already) succeeds with what an uninterrupted run makes, the folder holding exactly the
//! same files: no temporary file is left.
//!
//! "What an uninterrupted run makes": the same bytes, except the wall times the products
//! record (training seconds, solve milliseconds, and the digests and stage keys of the files
//! holding them): see [`normalized`]. A recording holds its own random id and wall-clock
//! times, so a complete one is one that decodes to the end with its footers.
//!
//! The moment of each kill is uniform over 1.2 times the uninterrupted run's duration.
//! `ELASTOSS_KILL_SEED` sets the seed (printed with any failure; a failure names the trial's
//! seed, which replays it with `ELASTOSS_KILL_TRIALS=1`), `ELASTOSS_KILL_TRIALS` the kills per
//! command (100 by default, half SIGINT, half SIGKILL).

mod common;
use common::env_number;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_elastoss");
const FAST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fast.json");

/// Kills per command unless `ELASTOSS_KILL_TRIALS` says otherwise.
const DEFAULT_TRIALS: usize = 100;
/// The seed of a run unless `ELASTOSS_KILL_SEED` says otherwise.
const DEFAULT_SEED: u64 = 0x6b11_1ed0;

/// Every file under `dir`, by its path relative to `dir`, with its bytes.
type Snapshot = BTreeMap<String, Vec<u8>>;

fn snapshot(dir: &Path) -> Snapshot {
    fn walk(root: &Path, dir: &Path, out: &mut Snapshot) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let entry = entry.unwrap();
            let path = entry.path();
            if entry.file_type().unwrap().is_dir() {
                walk(root, &path, out);
            } else {
                let name = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                // A file may go between the listing and the read (a rename by a writer that
                // is not ours to wait for does not happen here: the process has ended).
                out.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    let mut out = Snapshot::new();
    walk(dir, dir, &mut out);
    out
}

/// Whether a JSON key holds a wall time (or a digest of a file that holds one), or what this
/// run did rather than what it made (`reused`: a resumed run reuses the stages done before).
fn timed_key(key: &str) -> bool {
    key == "reused"
        || key.contains("seconds")
        || key.ends_with("_ms")
        || key.contains("_ms_")
        || key == "digest"
        || key == "key"
        || key.ends_with("_digest")
}

fn zero_timed(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(map) => {
            for (key, v) in map.iter_mut() {
                if timed_key(key) {
                    *v = serde_json::Value::Null;
                } else {
                    zero_timed(v);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(zero_timed),
        _ => {}
    }
}

/// Figures that plot wall times (solve times): compared as complete PNGs of the same size.
const TIMED_FIGURES: &[&str] = &["solve_times.png"];

/// A PNG's width and height, if `bytes` is a complete PNG (signature, header, end chunk).
fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let complete = bytes.starts_with(b"\x89PNG\r\n\x1a\n")
        && bytes.len() > 33
        && &bytes[12..16] == b"IHDR"
        && bytes.ends_with(b"IEND\xaeB`\x82");
    complete.then(|| {
        let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
        (word(16), word(20))
    })
}

/// What of a file must be the same from run to run: the bytes, but for the wall times in
/// JSON (nulled, [`timed_key`]) and Markdown (numbers and digests masked, a stage reused
/// read as computed).
fn normalized(name: &str, bytes: &[u8]) -> Vec<u8> {
    if name.ends_with(".json") {
        if let Ok(mut value) = serde_json::from_slice::<serde_json::Value>(bytes) {
            zero_timed(&mut value);
            return value.to_string().into_bytes();
        }
    }
    if name.ends_with(".md") {
        let text = String::from_utf8_lossy(bytes);
        let mut out = String::new();
        let mut rest = text.as_ref();
        while let Some(at) = rest.find("fnv1a64:") {
            out.push_str(&rest[..at + 8]);
            rest = rest[at + 8..].trim_start_matches(|c: char| c.is_ascii_hexdigit());
        }
        out.push_str(rest);
        // A report's table says which stages this run computed and which it reused ("reused
        // (time of the run that computed it)").
        let out: String = out
            .lines()
            .map(|line| match line.find("| reused") {
                Some(at) => {
                    let end = line[at + 1..].find('|').map_or(line.len(), |e| at + 1 + e);
                    format!("{}| computed {}\n", &line[..at], &line[end..])
                }
                None => format!("{line}\n"),
            })
            .collect();
        // Each number (digits and the points between them) as one '#': 1.86 ms and 14.119 ms
        // read the same.
        let mut masked = String::new();
        for c in out.chars() {
            let numeric = c.is_ascii_digit() || (c == '.' && masked.ends_with('#'));
            if !numeric {
                masked.push(c);
            } else if !masked.ends_with('#') {
                masked.push('#');
            }
        }
        return masked.into_bytes();
    }
    bytes.to_vec()
}

/// Whether `got` is the file `name` as an uninterrupted run makes it (`want`).
fn same(name: &str, got: &[u8], want: &[u8]) -> bool {
    let base = name.rsplit('/').next().unwrap_or(name);
    if TIMED_FIGURES.contains(&base) {
        return png_size(got).is_some() && png_size(got) == png_size(want);
    }
    if name.ends_with(".rrd") {
        return rrd::complete(got) && rrd::complete(want);
    }
    normalized(name, got) == normalized(name, want)
}

#[cfg(feature = "recording")]
mod rrd {
    /// Whether `bytes` is a recording that decodes to its end, with a footer for each store.
    pub fn complete(bytes: &[u8]) -> bool {
        let mut decoder = re_log_encoding::DecoderApp::decode_lazy(std::io::Cursor::new(bytes));
        let mut messages = 0;
        for msg in decoder.by_ref() {
            if msg.is_err() {
                return false;
            }
            messages += 1;
        }
        messages > 0 && decoder.rrd_manifests().is_ok_and(|m| m.len() >= 2)
    }
}

#[cfg(not(feature = "recording"))]
mod rrd {
    pub fn complete(_: &[u8]) -> bool {
        unreachable!("no recordings without the recording feature")
    }
}

/// Whether `name` is left for the next run to take over: a lock or a temporary file of a
/// process that had no chance to remove it.
fn takeover_leftover(name: &str) -> bool {
    let base = name.rsplit('/').next().unwrap_or(name);
    base.ends_with(".lock") || (base.starts_with('.') && base.contains(".tmp-"))
}

/// The flags of the run after a kill, given the folder as the kill left it.
type Rerun = Box<dyn Fn(&Path) -> Vec<String> + Sync>;

/// One long command on a tiny input.
struct Job {
    name: &'static str,
    /// The command's arguments, run in the trial's folder.
    args: Vec<String>,
    /// Puts the inputs (and a previous output) into a trial's folder.
    setup: Box<dyn Fn(&Path) + Sync>,
    /// Outputs of single files, each group (a file and its sidecar) made by one run.
    files: Vec<Vec<&'static str>>,
    /// An output folder, if the command writes one.
    folder: Option<&'static str>,
    /// Names (suffixes) an interrupted run may leave to resume from.
    resumable: Vec<&'static str>,
    /// Flags of the run after a kill, given the folder as the kill left it.
    rerun: Rerun,
}

/// What an uninterrupted run makes, and how long it takes.
struct Reference {
    after: Snapshot,
    seconds: f64,
}

fn run_to_end(job: &Job, dir: &Path, extra: &[String]) -> Result<(), String> {
    let out = Command::new(BIN)
        .args(&job.args)
        .args(extra)
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`elastoss {} {}` failed ({}): {}",
            job.args.join(" "),
            extra.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .filter(|l| !l.contains('\r') && !l.contains('['))
                .collect::<Vec<_>>()
                .join(" | ")
        ))
    }
}

fn reference(job: &Job, base: &Path) -> Reference {
    let dir = base.join("reference");
    std::fs::create_dir_all(&dir).unwrap();
    (job.setup)(&dir);
    let started = Instant::now();
    run_to_end(job, &dir, &[]).unwrap();
    let seconds = started.elapsed().as_secs_f64();
    let after = snapshot(&dir);
    // The products do not depend on the run beyond what `same` leaves out.
    let again = base.join("reference-again");
    std::fs::create_dir_all(&again).unwrap();
    (job.setup)(&again);
    run_to_end(job, &again, &[]).unwrap();
    let second = snapshot(&again);
    assert_eq!(
        after.keys().collect::<Vec<_>>(),
        second.keys().collect::<Vec<_>>(),
        "{}: two uninterrupted runs make other files",
        job.name
    );
    for (name, bytes) in &after {
        assert!(
            same(name, &second[name], bytes),
            "{}: two uninterrupted runs make another {name}",
            job.name
        );
    }
    std::fs::remove_dir_all(&again).unwrap();
    Reference { after, seconds }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Signal {
    Int,
    Kill,
}

/// Checks the folder as the kill left it; `hard`: the process had no chance to clean up.
fn check_after_kill(
    job: &Job,
    before: &Snapshot,
    now: &Snapshot,
    reference: &Reference,
    hard: bool,
) -> Result<(), String> {
    let after = &reference.after;
    let resumable = |name: &str| job.resumable.iter().any(|suffix| name.ends_with(suffix));
    let partial_left = now.keys().any(|n| resumable(n));
    let outputs: Vec<&str> = job.files.iter().flatten().copied().collect();
    let in_folder = |name: &str| {
        job.folder
            .is_some_and(|f| name.starts_with(&format!("{f}/")))
    };
    // Inputs untouched.
    for (name, bytes) in before {
        if outputs.contains(&name.as_str()) || in_folder(name) {
            continue;
        }
        if now.get(name) != Some(bytes) {
            return Err(format!("the input {name} changed"));
        }
    }
    // Each single-file output: the previous state or complete, a group from one run.
    for group in &job.files {
        let previous = group.iter().all(|n| now.get(*n) == before.get(*n));
        let complete = group.iter().all(|n| match (now.get(*n), after.get(*n)) {
            (Some(got), Some(want)) => same(n, got, want),
            (None, None) => true,
            _ => false,
        });
        let each_whole = group.iter().all(|n| {
            now.get(*n) == before.get(*n)
                || matches!((now.get(*n), after.get(*n)), (Some(g), Some(w)) if same(n, g, w))
        });
        if !(previous || complete || (partial_left && each_whole)) {
            let state: Vec<String> = group
                .iter()
                .map(|n| {
                    let what = match (now.get(*n), before.get(*n), after.get(*n)) {
                        (None, _, _) => "absent",
                        (Some(g), Some(b), _) if g == b => "previous",
                        (Some(g), _, Some(w)) if same(n, g, w) => "new",
                        _ => "corrupt",
                    };
                    format!("{n} {what}")
                })
                .collect();
            return Err(format!("outputs lost or corrupted: {}", state.join(", ")));
        }
    }
    // Every file in an output folder is whole.
    for (name, bytes) in now.iter().filter(|(n, _)| in_folder(n)) {
        if resumable(name) || (hard && takeover_leftover(name)) {
            continue;
        }
        let whole = match after.get(name) {
            _ if name.ends_with(".json") => {
                serde_json::from_slice::<serde_json::Value>(bytes).is_ok()
            }
            _ if name.ends_with(".png") => png_size(bytes).is_some(),
            Some(want) => same(name, bytes, want),
            None => false,
        };
        if !whole {
            return Err(format!("{name} is not whole ({} bytes)", bytes.len()));
        }
    }
    // Nothing else.
    for name in now.keys() {
        let known = before.contains_key(name) || after.contains_key(name);
        let allowed = known || resumable(name) || (hard && takeover_leftover(name));
        if !allowed {
            return Err(format!("{name} is left behind"));
        }
    }
    Ok(())
}

fn trial(
    job: &Job,
    reference: &Reference,
    base: &Path,
    seed: u64,
    signal: Signal,
) -> Result<(), String> {
    let mut rng = StdRng::seed_from_u64(seed);
    let dir = base.join(format!("trial-{seed:x}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    (job.setup)(&dir);
    let before = snapshot(&dir);
    let delay = Duration::from_secs_f64(rng.random_range(0.0..1.2) * reference.seconds);
    let stderr = base.join(format!("stderr-{seed:x}"));
    let mut child = Command::new(BIN)
        .args(&job.args)
        .current_dir(&dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    match signal {
        Signal::Int => {
            // Delivered whether or not the process has ended (then it is a zombie: no harm).
            Command::new("kill")
                .args(["-s", "INT", &child.id().to_string()])
                .stderr(Stdio::null())
                .status()
                .unwrap();
        }
        Signal::Kill => {
            let _ = child.kill();
        }
    }
    let status = child.wait().unwrap();
    let said = std::fs::read_to_string(&stderr).unwrap_or_default();
    let last_line = said
        .rsplit(['\n', '\r'])
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .to_string();
    let _ = std::fs::remove_file(&stderr);
    let hard = match (signal, status.code(), status.signal()) {
        (_, Some(0), _) => false,
        (Signal::Int, Some(130), _) => false,
        (Signal::Int, None, Some(2)) => true,
        (Signal::Kill, None, Some(9)) => true,
        _ => {
            return Err(format!(
                "after {signal:?} at {:.3} s: exit {status}, '{last_line}'",
                delay.as_secs_f64()
            ))
        }
    };
    let context = |e: String| {
        format!(
            "after {signal:?} at {:.3} s (exit {status}, '{last_line}'): {e}",
            delay.as_secs_f64()
        )
    };
    check_after_kill(job, &before, &snapshot(&dir), reference, hard).map_err(context)?;
    let extra = (job.rerun)(&dir);
    run_to_end(job, &dir, &extra).map_err(context)?;
    let now = snapshot(&dir);
    if now.keys().ne(reference.after.keys()) {
        return Err(context(format!(
            "the run again leaves {:?}, an uninterrupted run {:?}",
            now.keys().collect::<Vec<_>>(),
            reference.after.keys().collect::<Vec<_>>()
        )));
    }
    for (name, bytes) in &now {
        if !same(name, bytes, &reference.after[name]) {
            return Err(context(format!(
                "after the run again, {name} differs from an uninterrupted run's"
            )));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    Ok(())
}

/// Runs `trials` kills spread over `jobs` (variants of one command), half SIGINT, half
/// SIGKILL; returns the kills made.
fn kill_many(command: &str, jobs: &[Job], trials: usize, default_seed: u64) -> usize {
    let seed = env_number("ELASTOSS_KILL_SEED").unwrap_or(default_seed);
    let base = common::scratch_in_memory("kill", command);
    let started = Instant::now();
    let mut kills = 0;
    for (j, job) in jobs.iter().enumerate() {
        let job_base = base.join(job.name);
        std::fs::create_dir_all(&job_base).unwrap();
        let reference = reference(job, &job_base);
        let count = trials / jobs.len() + usize::from(j < trials % jobs.len());
        for k in 0..count {
            let trial_seed = seed
                .wrapping_add((j as u64) << 32)
                .wrapping_add((k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            let signal = if k % 2 == 0 {
                Signal::Int
            } else {
                Signal::Kill
            };
            if let Err(problem) = trial(job, &reference, &job_base, trial_seed, signal) {
                panic!(
                    "{}: trial {k}, seed {trial_seed:#x} (ELASTOSS_KILL_SEED={trial_seed:#x} \
                     ELASTOSS_KILL_TRIALS=1 replays it{}; run seed {seed:#x}): {problem}; its \
                     folder is {}",
                    job.name,
                    if signal == Signal::Int {
                        ""
                    } else {
                        ", as a SIGINT: the first trial's signal"
                    },
                    job_base.join(format!("trial-{trial_seed:x}")).display()
                );
            }
            kills += 1;
        }
    }
    eprintln!(
        "kill {command}: {kills} kills in {:.1} s, 0 outputs lost",
        started.elapsed().as_secs_f64()
    );
    std::fs::remove_dir_all(&base).unwrap();
    kills
}

fn trials() -> usize {
    env_number("ELASTOSS_KILL_TRIALS").map_or(DEFAULT_TRIALS, |n| n as usize)
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// A dataset of the fast arm made once per test, copied into each trial's folder.
fn dataset_input(name: &str, levels: &str) -> PathBuf {
    let dir = common::scratch_in_memory("kill", &format!("{name}-input"));
    let out = Command::new(BIN)
        .args([
            "dataset",
            "--scenario",
            FAST,
            "--threads",
            "1",
            "--out",
            "d.csv",
        ])
        .args(["--levels", levels])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn copy_files(from: &Path, names: &[&str], to: &Path) {
    for name in names {
        std::fs::copy(from.join(name), to.join(name)).unwrap();
    }
}

/// `extra` and --force when `out` exists already in `dir` (a model that was complete when
/// the kill came is not replaced without it).
fn force_if_there(dir: &Path, out: &str) -> Vec<String> {
    if dir.join(out).exists() {
        strings(&["--force"])
    } else {
        Vec::new()
    }
}

#[test]
fn dataset_killed_keeps_the_old_file_or_resumes_to_the_same_bytes() {
    let previous = dataset_input("dataset-previous", "0.5,-0.5");
    let base = strings(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        "0.5,0,-0.5",
        "--threads",
        "1",
        "--out",
        "d.csv",
    ]);
    let fresh = Job {
        name: "dataset",
        args: base.clone(),
        setup: Box::new(|_| {}),
        files: vec![vec!["d.csv", "d.csv.json"]],
        folder: None,
        resumable: vec![".partial", ".partial.json"],
        rerun: Box::new(|_| strings(&["--resume"])),
    };
    let prev = previous.clone();
    let replacing = Job {
        name: "dataset-force",
        args: [base, strings(&["--force"])].concat(),
        setup: Box::new(move |dir| copy_files(&prev, &["d.csv", "d.csv.json"], dir)),
        files: vec![vec!["d.csv", "d.csv.json"]],
        folder: None,
        resumable: vec![".partial", ".partial.json"],
        rerun: Box::new(|_| strings(&["--resume"])),
    };
    let kills = kill_many("dataset", &[fresh, replacing], trials(), DEFAULT_SEED);
    assert_eq!(kills, trials());
    std::fs::remove_dir_all(&previous).unwrap();
}

fn train_jobs(name: &'static str, extra: &[&str], outputs: Vec<&'static str>) -> Vec<Job> {
    let input = dataset_input(name, "0.5,0,-0.5");
    let previous_model = {
        let out = Command::new(BIN)
            .args([
                "train",
                "--data",
                "d.csv",
                "--out",
                "old.json",
                "--max-epochs",
                "3",
            ])
            .current_dir(&input)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read(input.join("old.json")).unwrap()
    };
    let args = [
        strings(&["train", "--data", "d.csv", "--out", "m.json"]),
        strings(extra),
    ]
    .concat();
    let (a, b) = (input.clone(), input.clone());
    let fresh = Job {
        name,
        args: args.clone(),
        setup: Box::new(move |dir| copy_files(&a, &["d.csv", "d.csv.json"], dir)),
        files: outputs.iter().map(|o| vec![*o]).collect(),
        folder: None,
        resumable: vec![],
        rerun: Box::new(|dir| force_if_there(dir, "m.json")),
    };
    let replacing = Job {
        name: if extra.contains(&"--sweep") {
            "train-sweep-force"
        } else {
            "train-force"
        },
        args: [args, strings(&["--force"])].concat(),
        setup: Box::new(move |dir| {
            copy_files(&b, &["d.csv", "d.csv.json"], dir);
            std::fs::write(dir.join("m.json"), &previous_model).unwrap();
        }),
        files: outputs.iter().map(|o| vec![*o]).collect(),
        folder: None,
        resumable: vec![],
        rerun: Box::new(|_| Vec::new()),
    };
    vec![fresh, replacing]
}

#[test]
fn train_killed_keeps_the_old_model_or_makes_the_same_one_again() {
    let jobs = train_jobs(
        "train",
        &["--max-epochs", "400", "--patience", "400"],
        vec!["m.json"],
    );
    assert_eq!(
        kill_many("train", &jobs, trials(), DEFAULT_SEED + 1),
        trials()
    );
}

#[test]
fn the_sweep_killed_keeps_the_old_model_or_makes_the_same_one_again() {
    let jobs = train_jobs(
        "train-sweep",
        &["--sweep", "--max-epochs", "20", "--patience", "20"],
        vec!["m.json", "m.sweep.json", "m.sweep.png"],
    );
    assert_eq!(
        kill_many("train-sweep", &jobs, trials(), DEFAULT_SEED + 2),
        trials()
    );
}

#[test]
fn reproduce_killed_resumes_to_the_same_report() {
    let job = Job {
        name: "reproduce",
        args: strings(&[
            "reproduce",
            "--scenario",
            FAST,
            "--out",
            "run",
            "--levels",
            "0.5,0,-0.5",
            "--max-epochs",
            "20",
            "--patience",
            "20",
            "--goals",
            "5",
            "--members",
            "2",
            "--threads",
            "1",
        ]),
        setup: Box::new(|_| {}),
        files: vec![],
        folder: Some("run"),
        resumable: vec![".partial", ".partial.json"],
        rerun: Box::new(|_| Vec::new()),
    };
    assert_eq!(
        kill_many("reproduce", &[job], trials(), DEFAULT_SEED + 3),
        trials()
    );
}

#[test]
fn learn_killed_resumes_to_the_same_thrower() {
    let job = Job {
        name: "learn",
        args: strings(&[
            "learn",
            "--scenario",
            FAST,
            "--out",
            "run",
            "--levels",
            "0.5,0,-0.5",
            "--max-epochs",
            "20",
            "--patience",
            "20",
            "--goals",
            "5",
            "--members",
            "1",
            "--aimed-throws",
            "30",
            "--threads",
            "1",
        ]),
        setup: Box::new(|_| {}),
        files: vec![],
        folder: Some("run"),
        resumable: vec![".partial", ".partial.json"],
        // --resume continues an earlier run; before arm.json there is none to continue.
        rerun: Box::new(|dir| {
            if dir.join("run/arm.json").exists() {
                strings(&["--resume"])
            } else {
                Vec::new()
            }
        }),
    };
    assert_eq!(
        kill_many("learn", &[job], trials(), DEFAULT_SEED + 4),
        trials()
    );
}

/// A quick product (a video, a recording) over a previous one: kept or replaced whole.
#[cfg(any(feature = "video", feature = "recording"))]
fn quick_job(name: &'static str, args: &[&str], out: &'static str, previous: Vec<u8>) -> Job {
    Job {
        name,
        args: strings(args),
        setup: Box::new(move |dir| std::fs::write(dir.join(out), &previous).unwrap()),
        files: vec![vec![out]],
        folder: None,
        resumable: vec![],
        rerun: Box::new(|_| Vec::new()),
    }
}

/// The output of `args` run once in a scratch folder.
#[cfg(any(feature = "video", feature = "recording"))]
fn made_once(name: &str, args: &[&str], out: &str) -> Vec<u8> {
    let dir = common::scratch_in_memory("kill", &format!("{name}-previous"));
    let done = Command::new(BIN)
        .args(args)
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let bytes = std::fs::read(dir.join(out)).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    bytes
}

#[cfg(feature = "video")]
#[test]
fn a_video_killed_keeps_the_old_file_or_is_made_whole() {
    let small = ["--size", "32x24", "--fps", "5", "--slowmo", "1"];
    let previous = made_once(
        "video",
        &[
            &["video", "--targets", "0.5,0", "--out", "v.mp4"][..],
            &small,
        ]
        .concat(),
        "v.mp4",
    );
    let mp4 = quick_job(
        "video",
        &[
            &["video", "--targets", "0.3,0.3", "--out", "v.mp4"][..],
            &small,
        ]
        .concat(),
        "v.mp4",
        previous,
    );
    let gif = quick_job(
        "video-gif",
        &[
            &["video", "--targets", "0.3,0.3", "--gif", "--out", "v.gif"][..],
            &small,
        ]
        .concat(),
        "v.gif",
        b"an older GIF".to_vec(),
    );
    assert_eq!(
        kill_many("video", &[mp4, gif], trials(), DEFAULT_SEED + 5),
        trials()
    );
}

#[cfg(feature = "recording")]
#[test]
fn a_recording_killed_keeps_the_old_file_or_is_made_whole() {
    let previous = made_once(
        "record",
        &[
            "record",
            "--tau",
            "0.3,0.2,0.1,0,0,0",
            "--out",
            "r.rrd",
            "--rate",
            "10",
        ],
        "r.rrd",
    );
    let one = quick_job(
        "record",
        &[
            "record",
            "--tau",
            "0.3,0.2,0.1,0,0,0",
            "--out",
            "r.rrd",
            "--rate",
            "240",
        ],
        "r.rrd",
        previous.clone(),
    );
    let session = quick_job(
        "record-session",
        &[
            "record",
            "--targets",
            "0.3,0.3;0.5,0;0.2,0.4",
            "--out",
            "r.rrd",
            "--rate",
            "120",
        ],
        "r.rrd",
        previous,
    );
    assert_eq!(
        kill_many("record", &[one, session], trials(), DEFAULT_SEED + 6),
        trials()
    );
}
