//! The cluster path, run for real: `scripts/cluster/slurm-dataset.sh` submits the dataset as a
//! Slurm job array, merges the shards and checks them byte-identical to the one-machine run;
//! and a task requeued mid-shard resumes it (`--resume`) to the bytes of an uninterrupted run.
//!
//! The runs are `#[ignore]`d: they need a Slurm controller, or root and apt-get so that the
//! script can install and start a single-node one (packages, munged, slurmctld, slurmd), which
//! a plain `cargo test` must not do behind the user's back. `.ci/run` brings Slurm up and runs
//! them with `cargo test --release --test cluster -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scripts/cluster/slurm-dataset.sh"
);
const BIN: &str = env!("CARGO_BIN_EXE_elastoss");
/// 3 levels: 3^6 = 729 throws of the paper's arm, a few seconds.
const LEVELS: &str = "0.5,0.1,-0.3";

/// One script at a time: a first run may install and start Slurm, which must not race.
static SLURM: Mutex<()> = Mutex::new(());

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_script(args: &[&str]) -> Output {
    let _one = SLURM
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    Command::new("bash")
        .arg(SCRIPT)
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A stand-in for the binary: `body` (shell, with the real binary in `$REAL`) runs first, then
/// the real binary.
fn wrapper(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("elastoss-wrapper");
    let script = format!("#!/bin/bash\nREAL=\"{BIN}\"\n{body}\nexec \"$REAL\" \"$@\"\n");
    std::fs::write(&path, script).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path
}

#[test]
#[ignore = "needs Slurm (sbatch), or root and apt-get to install it; .ci/run runs it with --ignored"]
fn slurm_job_array_merges_to_the_one_machine_dataset() {
    let dir = scratch("slurm");
    let work = dir.join("work");
    let work_arg = work.to_str().unwrap();
    let out = run_script(&[
        "--shards",
        "4",
        "--levels",
        LEVELS,
        "--bin",
        BIN,
        "--workdir",
        work_arg,
    ]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(
        out.status.success(),
        "the script failed:\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("identical: 729 rows, merged from 4 shards"),
        "{stdout}"
    );
    assert!(stdout.contains("wall time: job array "), "{stdout}");
    // Not only the script's word: every shard came from the array, and the files agree.
    let mut shard_rows = 0;
    for k in 0..4 {
        let shard = std::fs::read_to_string(work.join(format!("shards/part{k}.csv"))).unwrap();
        let rows = shard.lines().count() - 1;
        assert!(rows > 0, "shard {k} is empty");
        shard_rows += rows;
        let log = std::fs::read_to_string(work.join(format!("logs/part{k}.out"))).unwrap();
        assert!(
            log.contains(&format!("part{k}.csv")),
            "task {k}'s log: {log}"
        );
    }
    assert_eq!(shard_rows, 729);
    let merged = std::fs::read(work.join("merged.csv")).unwrap();
    let single = std::fs::read(work.join("single.csv")).unwrap();
    assert_eq!(text(&merged).lines().count(), 730, "header + 729 rows");
    assert!(merged == single, "merged.csv and single.csv differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs Slurm (sbatch), or root and apt-get to install it; .ci/run runs it with --ignored"]
fn slurm_script_fails_when_a_task_fails() {
    let dir = scratch("slurm-task-fails");
    let bin = wrapper(
        &dir,
        r#"case " $* " in *" --shard 2/"*) echo "injected failure of shard 2" >&2; exit 1;; esac"#,
    );
    let work = dir.join("work");
    let out = run_script(&[
        "--shards",
        "4",
        "--levels",
        LEVELS,
        "--bin",
        bin.to_str().unwrap(),
        "--workdir",
        work.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("task 2 of job"), "{stderr}");
    assert!(stderr.contains("injected failure of shard 2"), "{stderr}");
    assert!(
        !stderr.contains("task 0 of job"),
        "only task 2 failed: {stderr}"
    );
    assert!(
        !work.join("merged.csv").exists(),
        "no merge after a failed task"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "needs Slurm (sbatch), or root and apt-get to install it; .ci/run runs it with --ignored"]
fn slurm_script_fails_when_the_datasets_differ() {
    let dir = scratch("slurm-mismatch");
    // The one-machine run (no --shard) gets one row fewer, at the end: the comparison must see it.
    let bin = wrapper(
        &dir,
        r#"if [ "$1" = dataset ] && [[ " $* " != *" --shard "* ]]; then
    "$REAL" "$@" || exit; sed -i '$d' "$3"; exit 0
fi"#,
    );
    let work = dir.join("work");
    let out = run_script(&[
        "--shards",
        "3",
        "--levels",
        "0.5,-0.5",
        "--bin",
        bin.to_str().unwrap(),
        "--workdir",
        work.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("MISMATCH"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Flags are checked before Slurm is touched, so this runs everywhere.
#[test]
fn slurm_script_refuses_bad_flags_before_touching_slurm() {
    for (args, field) in [
        (&["--shards", "0"][..], "--shards"),
        (&["--threads", "x"][..], "--threads"),
        (&["--timeout", "-1"][..], "--timeout"),
        (&["--nodes", "2"][..], "--nodes"),
    ] {
        let out = Command::new("bash")
            .arg(SCRIPT)
            .args(args)
            .output()
            .unwrap();
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(field), "{args:?}: {stderr}");
        assert!(!stderr.contains("Slurm up"), "{args:?}: {stderr}");
    }
}

fn scontrol(args: &[&str]) {
    let out = Command::new("scontrol").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "scontrol {args:?}: {}",
        text(&out.stderr)
    );
}

/// What `--resume` is for: a task that Slurm requeues mid-shard (preemption, a lost node)
/// continues from the rows it had written, to the bytes of an uninterrupted run.
#[test]
#[ignore = "needs Slurm (sbatch), or root and apt-get to install it; .ci/run runs it with --ignored"]
fn a_requeued_slurm_task_resumes_its_shard() {
    let _one = SLURM
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let setup = Command::new("bash")
        .args([SCRIPT, "--setup-only"])
        .output()
        .unwrap();
    assert!(setup.status.success(), "{}", text(&setup.stderr));
    let dir = scratch("slurm-requeue");
    // 4 levels, shard 0 of 2: about 2000 rows, long enough (about 15 s on one core) to requeue.
    let levels = "0.5,0.3,0.1,-0.3";
    let batch = dir.join("shard.sbatch");
    std::fs::write(
        &batch,
        format!(
            "#!/bin/bash\n#SBATCH --array=0-0 --cpus-per-task=1 --chdir={dir} --output={dir}/task.out\n\
             exec \"{BIN}\" dataset --out part$SLURM_ARRAY_TASK_ID.csv --shard $SLURM_ARRAY_TASK_ID/2 \
             --threads 1 --resume --levels {levels}\n",
            dir = dir.display()
        ),
    )
    .unwrap();
    let submitted = Command::new("sbatch")
        .arg("--parsable")
        .arg(&batch)
        .output()
        .unwrap();
    assert!(submitted.status.success(), "{}", text(&submitted.stderr));
    let job = text(&submitted.stdout).trim().to_string();
    let task = format!("{job}_0");
    let deadline = Instant::now() + Duration::from_secs(600);
    let partial = dir.join("part0.csv.partial");
    // Requeued once some rows are written (the header is the first line).
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < 50 {
        assert!(Instant::now() < deadline, "task {task} wrote no rows");
        std::thread::sleep(Duration::from_millis(200));
    }
    scontrol(&["requeue", &task]);
    // Slurm holds a requeued job for about 2 minutes (its begin time); start it now instead,
    // once it is pending again (an update while it is still completing is overwritten).
    let state = || {
        let out = Command::new("squeue")
            .args(["-h", "-j", &task, "-o", "%T"])
            .output()
            .unwrap();
        text(&out.stdout).trim().to_string()
    };
    while state() != "PENDING" {
        assert!(
            Instant::now() < deadline,
            "task {task} not pending after the requeue"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    scontrol(&["update", &format!("jobid={task}"), "StartTime=now"]);
    loop {
        let queue = Command::new("squeue")
            .args(["-h", "-j", &job])
            .output()
            .unwrap();
        if text(&queue.stdout).trim().is_empty() {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "task {task} still queued after 600 s"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    // The second run's log: it finished the shard, computing only what the first had not.
    let log = std::fs::read_to_string(dir.join("task.out")).unwrap();
    let (rows, computed): (usize, usize) = log
        .lines()
        .find_map(|line| {
            let (rows, rest) = line.split_once(" rows in part0.csv (")?;
            let computed = rest.split(' ').next()?;
            Some((rows.trim().parse().ok()?, computed.parse().ok()?))
        })
        .unwrap_or_else(|| panic!("no end line in the task's log: {log}"));
    assert!(computed < rows, "the requeued task started over: {log}");
    let direct = dir.join("direct.csv");
    let out = Command::new(BIN)
        .args([
            "dataset",
            "--out",
            direct.to_str().unwrap(),
            "--shard",
            "0/2",
        ])
        .args(["--threads", "2", "--levels", levels])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let resumed = std::fs::read(dir.join("part0.csv")).unwrap();
    assert!(
        resumed == std::fs::read(&direct).unwrap(),
        "the resumed shard differs"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
