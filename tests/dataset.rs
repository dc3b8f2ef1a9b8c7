//! The dataset: order, content, resume after interruption, shards and merge, refusals.
//! A coarse scenario (`tests/data/fast.json`, 10 elements, dt = 1e-4 s) keeps grids quick.

use elastoss::actuation::Actuation;
use elastoss::dataset::{self, Dataset, GenerateOptions, RowParts, Shard, HEADER};
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, Extent};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

const FAST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fast.json");

fn fast() -> Scenario {
    Scenario::load(FAST.as_ref()).unwrap()
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn generate(out: &Path, levels: &[f64], shard: Option<Shard>) -> dataset::GenerateReport {
    let options = GenerateOptions {
        replace: false,
        out: out.to_path_buf(),
        levels: levels.to_vec(),
        shard,
        resume: false,
        threads: 2,
    };
    dataset::generate(&fast(), &options, &AtomicBool::new(false)).unwrap()
}

fn elastoss(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(args)
        .output()
        .unwrap()
}

const LEVELS: [f64; 3] = [0.5, 0.1, -0.3];

#[test]
fn rows_follow_the_grid_with_mirrored_run_up() {
    let dir = scratch("order");
    let out = dir.join("d.csv");
    let report = generate(&out, &LEVELS, None);
    assert_eq!(report.rows, 729);
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().next(), Some(HEADER));
    let data = Dataset::load(&out).unwrap();
    assert_eq!(data.rows.len(), 729);
    for (index, row) in data.rows.iter().enumerate() {
        // Lexicographic: a1 is the most significant digit, b3 the least.
        let digits: Vec<usize> = (0..6)
            .map(|k| index / 3usize.pow(5 - k as u32) % 3)
            .collect();
        let tau: Vec<f64> = digits.iter().map(|&d| LEVELS[d]).collect();
        assert_eq!(row.tau().to_vec(), tau, "row {index}");
        for k in 0..6 {
            assert_eq!(row[k], -row[6 + k], "tau_ru = -tau in row {index}");
        }
    }
    let sidecar = data.sidecar.expect("a sidecar");
    assert_eq!(sidecar.levels, LEVELS.to_vec());
    assert_eq!(sidecar.scenario, fast());
    assert_eq!(sidecar.checksum, data.checksum);
}

#[test]
fn the_bytes_do_not_depend_on_the_threads() {
    let dir = scratch("threads");
    let mut files = Vec::new();
    for threads in [1, 4] {
        let out = dir.join(format!("d{threads}.csv"));
        let options = GenerateOptions {
            replace: false,
            out: out.clone(),
            levels: LEVELS.to_vec(),
            shard: None,
            resume: false,
            threads,
        };
        let report = dataset::generate(&fast(), &options, &AtomicBool::new(false)).unwrap();
        assert_eq!((report.rows, report.computed), (729, 729));
        files.push((
            std::fs::read(&out).unwrap(),
            std::fs::read(dataset::sidecar_path(&out)).unwrap(),
        ));
    }
    assert!(
        files[0] == files[1],
        "1 and 4 threads wrote different files"
    );
}

#[test]
fn a_stopped_run_keeps_a_prefix_and_resumes_to_the_same_file() {
    let dir = scratch("stopped");
    let whole = dir.join("whole.csv");
    generate(&whole, &LEVELS, None);
    let out = dir.join("d.csv");
    let mut options = GenerateOptions {
        replace: false,
        out: out.clone(),
        levels: LEVELS.to_vec(),
        shard: None,
        resume: false,
        threads: 3,
    };
    // Raised before the start: nothing is computed, the partial file is the header alone.
    let e = dataset::generate(&fast(), &options, &AtomicBool::new(true)).unwrap_err();
    assert!(e.is_interrupted(), "{e}");
    let partial = elastoss::files::with_suffix(&out, ".partial");
    assert_eq!(
        std::fs::read_to_string(&partial).unwrap(),
        format!("{HEADER}\n")
    );
    options.resume = true;
    let report = dataset::generate(&fast(), &options, &AtomicBool::new(false)).unwrap();
    assert_eq!(report.computed, 729);
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&whole).unwrap());
}

#[test]
fn a_row_equals_the_single_throw_of_its_actuation() {
    let dir = scratch("row");
    let out = dir.join("d.csv");
    generate(&out, &[0.5, -0.5], None);
    let data = Dataset::load(&out).unwrap();
    for index in [0, 21, 63] {
        let row = &data.rows[index];
        let outcome = throw(&fast(), &Actuation::mirrored(row.tau()), Extent::ToEnd).unwrap();
        assert_eq!(
            row.landing(),
            outcome.landing_point_m,
            "row {index}: bit-exact landing"
        );
        assert_eq!(row.tip_end(), outcome.tip_end_m.unwrap());
        assert_eq!(&row[15..18], &outcome.release.position_m[..]);
        assert_eq!(&row[18..21], &outcome.release.velocity_m_s[..]);
    }
}

/// Starts `elastoss dataset` on `out`, and interrupts it (SIGINT or SIGKILL) once its
/// partial file holds at least `rows` rows. Returns the process's stderr.
fn start_and_interrupt(out: &Path, levels: &str, signal: &str, rows: usize) -> String {
    let mut child = Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args([
            "dataset",
            "--scenario",
            FAST,
            "--levels",
            levels,
            "--threads",
            "1",
            "--out",
        ])
        .arg(out)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let partial = elastoss::files::with_suffix(out, ".partial");
    let start = Instant::now();
    loop {
        let lines = std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count());
        if lines > rows {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run makes progress"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was interrupted"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    assert!(
        !output.status.success(),
        "an interrupted run does not report success"
    );
    assert!(!out.exists(), "the final file appears only complete");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn an_interrupted_run_resumes_to_the_same_file() {
    let dir = scratch("resume");
    let levels = "0.5,0.3,0.1,-0.1";
    let whole = dir.join("whole.csv");
    assert!(elastoss(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        levels,
        "--out",
        whole.to_str().unwrap()
    ])
    .status
    .success());

    let out = dir.join("d.csv");
    // Ctrl-C: the run stops at a safe point and says how to continue.
    let stderr = start_and_interrupt(&out, levels, "-INT", 200);
    assert!(stderr.contains("interrupted after"), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    // Without --resume the partial file is not thrown away.
    let refused = elastoss(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        levels,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&refused.stderr).contains("pass --resume to continue it"));
    // A resume with other levels is refused.
    let other = elastoss(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        "0.5,0.3",
        "--resume",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!other.status.success());
    assert!(String::from_utf8_lossy(&other.stderr)
        .contains("--resume: the interrupted run was made with levels"));
    // ... and so is one with another scenario.
    let other = elastoss(&[
        "dataset",
        "--levels",
        levels,
        "--resume",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&other.stderr).contains("a different scenario"));

    // A kill mid-run, then a resume, continues and cuts nothing twice.
    let mut resumed = Command::new(env!("CARGO_BIN_EXE_elastoss"));
    resumed
        .args([
            "dataset",
            "--scenario",
            FAST,
            "--levels",
            levels,
            "--resume",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out);
    let partial = elastoss::files::with_suffix(&out, ".partial");
    let before = std::fs::read_to_string(&partial).unwrap().lines().count();
    let mut child = resumed.stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < before + 200 {
        assert!(start.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // Simulate a kill in the middle of writing a line.
    let mut bytes = std::fs::read(&partial).unwrap();
    bytes.extend_from_slice(b"0.5,0.5,0.");
    std::fs::write(&partial, bytes).unwrap();

    let done = elastoss(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        levels,
        "--resume",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&done.stdout).unwrap();
    assert_eq!(report["rows"], 4096);
    assert!(
        report["computed"].as_u64().unwrap() < 4096,
        "the resume reused finished rows"
    );
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(&whole).unwrap(),
        "same bytes as an uninterrupted run"
    );
    assert!(!partial.exists());
    let a = Dataset::load(&out).unwrap();
    let b = Dataset::load(&whole).unwrap();
    assert_eq!(a.sidecar.unwrap().checksum, b.sidecar.unwrap().checksum);
}

#[test]
fn shards_merge_into_the_whole_and_merge_refuses_bad_sets() {
    let dir = scratch("shards");
    let whole = dir.join("whole.csv");
    generate(&whole, &LEVELS, None);
    let shard = |k: usize| {
        let path = dir.join(format!("part{k}.csv"));
        generate(&path, &LEVELS, Some(Shard { index: k, count: 3 }));
        path
    };
    let parts: Vec<PathBuf> = (0..3).map(shard).collect();
    let merged = dir.join("merged.csv");
    // Given in any order, the shards join in grid order.
    let rows = dataset::merge(
        &merged,
        &[parts[2].clone(), parts[0].clone(), parts[1].clone()],
    )
    .unwrap();
    assert_eq!(rows, 729);
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&whole).unwrap()
    );
    let (m, w) = (
        Dataset::load(&merged).unwrap(),
        Dataset::load(&whole).unwrap(),
    );
    assert_eq!(m.sidecar.unwrap().checksum, w.sidecar.unwrap().checksum);

    let refusal = |shards: &[PathBuf]| {
        dataset::merge(&dir.join("bad.csv"), shards)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        refusal(&[parts[0].clone(), parts[2].clone()]),
        "shard 1/3 is missing (only 2 of 3 given)"
    );
    let twice = refusal(&[parts[0].clone(), parts[1].clone(), parts[1].clone()]);
    assert!(twice.starts_with("shard 1/3 is given twice"), "{twice}");
    let other = dir.join("other.csv");
    generate(
        &other,
        &[0.5, 0.1, -0.5],
        Some(Shard { index: 1, count: 3 }),
    );
    let mismatch = refusal(&[parts[0].clone(), other.clone(), parts[2].clone()]);
    assert!(
        mismatch.contains("not a shard of the same dataset as")
            && mismatch.contains("(the levels differ)"),
        "{mismatch}"
    );
    assert!(refusal(std::slice::from_ref(&whole)).contains("is not a shard"));
    // A shard whose rows were altered no longer matches its sidecar.
    let text = std::fs::read_to_string(&parts[1])
        .unwrap()
        .replacen("-1.5,", "-1.4,", 1);
    std::fs::write(&parts[1], text).unwrap();
    let tampered = refusal(&parts);
    assert!(
        tampered.contains("its rows do not match its sidecar"),
        "{tampered}"
    );
    assert!(
        !dir.join("bad.csv").exists(),
        "a refused merge writes nothing"
    );
}

#[test]
fn bad_dataset_flags_are_refused() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["dataset", "--out", "x.csv", "--shard", "3/3"],
            "--shard: '3/3' is not K/N with 0 <= K < N",
        ),
        (
            &["dataset", "--out", "x.csv", "--levels", "0.5,0.7"],
            "--levels: 0.7 is outside the bound [-0.5, 0.5]",
        ),
        (
            &["dataset", "--out", "x.csv", "--levels", "0.5,0.5"],
            "--levels: 0.5 is given twice",
        ),
        (
            &["dataset", "--out", "x.csv", "--levels", "0.5,a"],
            "--levels: 'a' is not a number",
        ),
        (
            &["dataset", "--out", "x.csv", "--threads", "0"],
            "--threads: must be at least 1",
        ),
        (&["dataset"], "--out: required by `elastoss dataset`"),
    ];
    for (args, expected) in cases {
        let output = elastoss(args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success());
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(expected), "expected {expected}: {stderr}");
    }
}

/// A shard's folder is made when missing (a job array writes `shards/partK.csv` from a fresh
/// working directory), and the shard equals the same rows of the whole grid.
#[test]
fn a_missing_output_folder_is_made() {
    let dir = scratch("missing-folder");
    let shard = Shard::new(1, 3).unwrap();
    let part = generate(&dir.join("shards/deeper/part1.csv"), &LEVELS, Some(shard));
    let whole = generate(&dir.join("whole.csv"), &LEVELS, None);
    let rows = |path: &Path| -> Vec<String> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .skip(1)
            .map(str::to_string)
            .collect()
    };
    let grid = dataset::Grid::new(LEVELS.to_vec(), fast().actuation.tau_bound).unwrap();
    let whole_rows = rows(&whole.path);
    let expected: Vec<String> = shard.rows(&grid).map(|i| whole_rows[i].clone()).collect();
    assert!(!expected.is_empty());
    assert_eq!(rows(&part.path), expected);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The rows of `levels`' grid thrown one batch at a time, none mirrored: the reference.
fn thrown_rows(scenario: &Scenario, levels: &[f64]) -> Vec<dataset::Row> {
    let grid = dataset::Grid::new(levels.to_vec(), scenario.actuation.tau_bound).unwrap();
    let taus: Vec<_> = (0..grid.len()).map(|index| grid.tau(index)).collect();
    dataset::simulate_rows(scenario, &taus)
        .into_iter()
        .map(Result::unwrap)
        .collect()
}

#[test]
fn mirrored_rows_equal_their_own_throws_bit_for_bit() {
    // 0.5 and -0.5 mirror each other, 0.1 has no mirror, and 0 would mirror to -0: three
    // kinds of rows (mirrored in a, in b, in both, or thrown) in one grid, whole and in shards
    // whose groups straddle the shards' bounds, and resumed from a partial file.
    let dir = scratch("mirrors");
    for levels in [&[0.5, -0.5, 0.1][..], &[0.3, 0.0, -0.3]] {
        let expected = thrown_rows(&fast(), levels);
        let out = dir.join("whole.csv");
        let _ = std::fs::remove_file(&out);
        let report = generate(&out, levels, None);
        // Of the 27 a triples, the 8 of two mirrored levels pair up: 23 kinds, and as many b.
        assert_eq!((report.computed, report.thrown), (729, 23 * 23));
        let rows = Dataset::load(&out).unwrap().rows;
        assert_eq!(rows.len(), expected.len());
        for (index, (row, thrown)) in rows.iter().zip(&expected).enumerate() {
            let bits = |r: &dataset::Row| r.map(f64::to_bits);
            assert_eq!(bits(row), bits(thrown), "levels {levels:?}, row {index}");
        }
        // Shards hold whole groups: together they throw what one machine throws.
        let grid = dataset::Grid::new(levels.to_vec(), fast().actuation.tau_bound).unwrap();
        let mut thrown = 0;
        for k in 0..3 {
            let part = dir.join(format!("part{k}.csv"));
            let _ = std::fs::remove_file(&part);
            let report = generate(&part, levels, Some(Shard::new(k, 3).unwrap()));
            let indices: Vec<usize> = Shard::new(k, 3).unwrap().rows(&grid).collect();
            assert_eq!(report.rows, indices.len());
            thrown += report.thrown;
            let rows = Dataset::load(&part).unwrap().rows;
            let wanted: Vec<dataset::Row> = indices.iter().map(|&i| expected[i]).collect();
            assert!(rows == wanted, "levels {levels:?}, shard {k} of 3");
        }
        assert_eq!(thrown, 23 * 23, "levels {levels:?}");
        // A shard resumed from a prefix of its rows (groups begun before the cut are thrown
        // again for their rows after it) comes to the same bytes.
        let part = dir.join("part1.csv");
        let resumed = dir.join("resumed.csv");
        let _ = std::fs::remove_file(&resumed);
        let mut options = GenerateOptions {
            replace: false,
            out: resumed.clone(),
            levels: levels.to_vec(),
            shard: Some(Shard::new(1, 3).unwrap()),
            resume: false,
            threads: 2,
        };
        let e = dataset::generate(&fast(), &options, &AtomicBool::new(true)).unwrap_err();
        assert!(e.is_interrupted(), "{e}");
        let text = std::fs::read_to_string(&part).unwrap();
        let prefix: String = text
            .lines()
            .skip(1)
            .take(100)
            .map(|l| format!("{l}\n"))
            .collect();
        let partial = elastoss::files::with_suffix(&resumed, ".partial");
        let mut file = std::fs::OpenOptions::new()
            .append(true)
            .open(&partial)
            .unwrap();
        std::io::Write::write_all(&mut file, prefix.as_bytes()).unwrap();
        drop(file);
        options.resume = true;
        let report = dataset::generate(&fast(), &options, &AtomicBool::new(false)).unwrap();
        assert_eq!(report.computed, report.rows - 100);
        assert!(
            std::fs::read(&resumed).unwrap() == text.as_bytes(),
            "levels {levels:?}"
        );
        // Their rows interleave in the grid: merged, the whole grid's bytes.
        let merged = dir.join("merged.csv");
        let _ = std::fs::remove_file(&merged);
        let parts: Vec<PathBuf> = (0..3).map(|k| dir.join(format!("part{k}.csv"))).collect();
        assert_eq!(dataset::merge(&merged, &parts).unwrap(), 729);
        assert!(
            std::fs::read(&merged).unwrap() == std::fs::read(&out).unwrap(),
            "levels {levels:?}"
        );
    }
}

#[test]
fn a_throw_with_its_torques_negated_is_its_mirror_image_bit_for_bit() {
    // Random forward sets (not the grid's), on the paper's arm and on another one.
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let long_soft = Scenario::load(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/scenarios/long-soft.json"
        )
        .as_ref(),
    )
    .unwrap();
    for scenario in [Scenario::paper(), long_soft] {
        let bound = scenario.actuation.tau_bound;
        let taus: Vec<[f64; 6]> = (0..4)
            .map(|_| std::array::from_fn(|_| rng.random_range(-bound..bound)))
            .collect();
        let flips = [(false, false), (true, false), (false, true), (true, true)];
        let flipped: Vec<[f64; 6]> = taus
            .iter()
            .flat_map(|tau| {
                flips.map(|(a, b)| {
                    std::array::from_fn(|k| {
                        if (k < 3 && a) || (k >= 3 && b) {
                            -tau[k]
                        } else {
                            tau[k]
                        }
                    })
                })
            })
            .collect();
        let rows: Vec<_> = dataset::simulate_rows(&scenario, &flipped)
            .into_iter()
            .map(Result::unwrap)
            .collect();
        for (t, group) in rows.chunks(4).enumerate() {
            for (row, (a, b)) in group.iter().zip(flips) {
                let bits = |r: &dataset::Row| r.map(f64::to_bits);
                assert_eq!(
                    bits(&dataset::mirror_row(&group[0], a, b)),
                    bits(row),
                    "{}: tau {:?} with a negated {a}, b negated {b}",
                    scenario.name,
                    taus[t]
                );
            }
            // Not trivially so: the mirrors land elsewhere.
            assert_ne!(group[0][12..14], group[3][12..14]);
        }
    }
}
