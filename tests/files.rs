//! The file layer: outputs that are inputs, non-regular targets and existing products are
//! refused; a failed write leaves nothing behind; one writer per output.

mod common;
use common::listing;

use elastoss::dataset::{self, Dataset, GenerateOptions};
use elastoss::files::{self, check_output, AtomicFile, Lock, Product};
use elastoss::scenario::Scenario;
use elastoss::ErrorKind;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

const FAST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fast.json");

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn assert_one_line(message: &str) {
    assert!(
        !message.is_empty() && !message.contains('\n'),
        "not one line: {message:?}"
    );
}

fn mkfifo(path: &Path) {
    let status = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(status.success(), "mkfifo {}", path.display());
}

#[test]
fn an_output_that_is_an_input_is_refused_through_links() {
    let dir = scratch("input");
    let data = dir.join("keep.csv");
    std::fs::write(&data, "rows\n").unwrap();
    let symlink = dir.join("link.csv");
    std::os::unix::fs::symlink(&data, &symlink).unwrap();
    let hard = dir.join("hard.csv");
    std::fs::hard_link(&data, &hard).unwrap();
    let dotted = dir.join(".").join("keep.csv");
    for out in [&data, &symlink, &hard, &dotted] {
        for kind in [Product::LongLived, Product::Quick] {
            // Even with force: replacing an input is never what was meant.
            let err = check_output(out, &[&data], kind, true).unwrap_err();
            assert_eq!(err.kind(), ErrorKind::Invalid, "{err}");
            assert!(err.message().contains("is also an input"), "{err}");
            assert!(
                err.message().starts_with(&out.display().to_string()),
                "{err}"
            );
            assert_one_line(err.message());
        }
    }
    // An input given through the link is found too.
    assert!(check_output(&data, &[&symlink], Product::Quick, true).is_err());
    // Another file is fine.
    let other = dir.join("other.csv");
    check_output(&other, &[&data], Product::LongLived, false).unwrap();
    assert_eq!(std::fs::read_to_string(&data).unwrap(), "rows\n");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn non_regular_targets_are_refused() {
    let dir = scratch("non-regular");
    let fifo = dir.join("pipe.csv");
    mkfifo(&fifo);
    let folder = dir.join("folder.csv");
    std::fs::create_dir(&folder).unwrap();
    let to_folder = dir.join("to-folder.csv");
    std::os::unix::fs::symlink(&folder, &to_folder).unwrap();
    let cases: [(&Path, &str); 5] = [
        (Path::new("/dev/null"), "a character device"),
        (Path::new("/dev/full"), "a character device"),
        (&fifo, "a FIFO"),
        (&folder, "is a directory"),
        (&to_folder, "a symbolic link to a directory"),
    ];
    for (target, what) in cases {
        for kind in [Product::LongLived, Product::Quick] {
            let err = check_output(target, &[], kind, true).unwrap_err();
            assert_eq!(err.kind(), ErrorKind::Invalid, "{err}");
            assert!(err.message().contains(what), "{what}: {err}");
            assert!(err.message().contains("not a regular file"), "{err}");
            assert_one_line(err.message());
        }
        // The writer refuses them too, and leaves nothing.
        let err = files::write_atomically(target, b"data").unwrap_err();
        assert!(err.message().contains(what), "{err}");
    }
    use std::os::unix::fs::FileTypeExt;
    let null = std::fs::metadata("/dev/null").unwrap().file_type();
    assert!(null.is_char_device(), "/dev/null is still a device");
    assert_eq!(
        listing(&dir),
        ["folder.csv", "pipe.csv", "to-folder.csv"],
        "no temporary file left"
    );
    // A dangling link and a link to a regular file may be replaced (the link is).
    let dangling = dir.join("dangling.csv");
    std::os::unix::fs::symlink(dir.join("nowhere"), &dangling).unwrap();
    check_output(&dangling, &[], Product::LongLived, false).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_existing_long_lived_product_needs_force() {
    let dir = scratch("exists");
    let model = dir.join("model.json");
    check_output(&model, &[], Product::LongLived, false).unwrap();
    std::fs::write(&model, "{}").unwrap();
    let err = check_output(&model, &[], Product::LongLived, false).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Exists, "{err}");
    assert!(err.message().starts_with(&model.display().to_string()));
    assert!(err.message().contains("exists already"), "{err}");
    assert!(
        !err.message().contains("--"),
        "no flag in a library error: {err}"
    );
    assert_one_line(err.message());
    check_output(&model, &[], Product::LongLived, true).unwrap();
    // A quick product replaces a regular file.
    check_output(&model, &[], Product::Quick, false).unwrap();

    // Folders: a file is not one; a non-empty folder needs force.
    let run = dir.join("run");
    check_output(&run, &[], Product::Folder, false).unwrap();
    std::fs::create_dir(&run).unwrap();
    check_output(&run, &[], Product::Folder, false).unwrap();
    std::fs::write(run.join("manifest.json"), "{}").unwrap();
    let err = check_output(&run, &[], Product::Folder, false).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Exists, "{err}");
    check_output(&run, &[], Product::Folder, true).unwrap();
    let err = check_output(&model, &[], Product::Folder, true).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Invalid, "{err}");
    assert!(err.message().contains("not a folder"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_atomic_write_leaves_the_previous_state() {
    let dir = scratch("atomic");
    let target = dir.join("model.json");
    std::fs::write(&target, "old").unwrap();

    // Given up before the commit: the temporary file goes, the target stays.
    let mut file = AtomicFile::create(&target).unwrap();
    file.write_bytes(b"new, half").unwrap();
    assert_eq!(listing(&dir).len(), 2, "the temporary file is beside it");
    drop(file);
    assert_eq!(listing(&dir), ["model.json"]);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");

    // The rename fails: the target became a directory (with a file in it) meanwhile.
    let late = dir.join("late.json");
    let mut file = AtomicFile::create(&late).unwrap();
    file.write_bytes(b"data").unwrap();
    std::fs::create_dir(&late).unwrap();
    std::fs::write(late.join("inside"), "kept").unwrap();
    let err = file.commit().unwrap_err();
    assert!(err.message().contains("late.json"), "{err}");
    assert_eq!(listing(&dir), ["late.json", "model.json"]);
    assert_eq!(
        std::fs::read_to_string(late.join("inside")).unwrap(),
        "kept"
    );

    // A missing folder: nothing is created.
    let err = files::write_atomically(&dir.join("missing/x.json"), b"x").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Io, "{err}");
    assert_eq!(listing(&dir), ["late.json", "model.json"]);

    // And a commit replaces the file.
    files::write_atomically(&target, b"new").unwrap();
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    assert_eq!(listing(&dir), ["late.json", "model.json"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn temporary_files_of_killed_writers_are_removed_and_those_in_use_kept() {
    let dir = scratch("stale");
    let target = dir.join("video.mp4");
    // What a writer killed before its rename leaves: a temporary file nobody holds.
    let stale = dir.join(".video.mp4.tmp-4194303-0");
    std::fs::write(&stale, "half a video").unwrap();
    // Another target's temporary file is not this writer's business.
    let other = dir.join(".other.mp4.tmp-4194303-0");
    std::fs::write(&other, "half another").unwrap();
    // A writer at work holds its temporary file: kept.
    let mut busy = AtomicFile::create(&target).unwrap();
    busy.write_bytes(b"in progress").unwrap();
    assert!(!stale.exists(), "the stale temporary file is removed");
    let mut listed = listing(&dir);
    assert_eq!(listed.len(), 2, "{listed:?}");
    files::write_atomically(&target, b"done").unwrap();
    listed = listing(&dir);
    assert_eq!(listed.len(), 3, "the busy writer's file stays: {listed:?}");
    busy.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "in progress");
    assert_eq!(listing(&dir), [".other.mp4.tmp-4194303-0", "video.mp4"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs the binary under `ulimit -f` (file size, in 512-byte blocks) with SIGXFSZ ignored, so
/// that writes past the limit fail with EFBIG, as on a full disk.
fn elastoss_with_file_limit(dir: &Path, blocks: u32, args: &[&str]) -> std::process::Output {
    let mut script = format!(
        "trap '' XFSZ; ulimit -f {blocks}; exec '{}'",
        env!("CARGO_BIN_EXE_elastoss")
    );
    for arg in args {
        script.push_str(&format!(" '{arg}'"));
    }
    Command::new("sh")
        .arg("-c")
        .arg(script)
        .current_dir(dir)
        .output()
        .unwrap()
}

#[test]
fn writers_on_a_full_disk_leave_nothing_behind() {
    let dir = scratch("full");
    // Shards to merge: 64 rows of about 280 bytes, 18 kB in all.
    for k in 0..2 {
        let options = GenerateOptions {
            replace: false,
            out: dir.join(format!("s{k}.csv")),
            levels: vec![0.5, -0.5],
            shard: Some(dataset::Shard { index: k, count: 2 }),
            resume: false,
            threads: 1,
        };
        dataset::generate(
            &Scenario::load(FAST.as_ref()).unwrap(),
            &options,
            &AtomicBool::new(false),
        )
        .unwrap();
    }
    let before = listing(&dir);
    // 16 blocks = 8 kB: the merged rows do not fit.
    let out = elastoss_with_file_limit(&dir, 16, &["merge", "--out", "m.csv", "s0.csv", "s1.csv"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("m.csv"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert_eq!(listing(&dir), before, "a failed merge leaves nothing");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every writer of a product, on a disk that fills at 0, 4 or 12 kB into the file: a one-line
/// failure, and the folder as it was (the previous output byte-equal, no temporary file). (A
/// dataset keeps its partial file to resume: `writers_on_a_full_disk_leave_nothing_behind`
/// and tests/dataset.rs.)
#[test]
fn every_writer_on_a_full_disk_leaves_the_previous_state() {
    let dir = scratch("full-writers");
    let options = GenerateOptions {
        replace: false,
        out: dir.join("d.csv"),
        levels: vec![0.5, 0.0, -0.5],
        shard: None,
        resume: false,
        threads: 1,
    };
    let fast = Scenario::load(FAST.as_ref()).unwrap();
    dataset::generate(&fast, &options, &AtomicBool::new(false)).unwrap();
    #[allow(unused_mut)]
    let mut writers: Vec<(&str, Vec<&str>)> = vec![
        (
            "m.json",
            vec![
                "train",
                "--data",
                "d.csv",
                "--out",
                "m.json",
                "--max-epochs",
                "2",
                "--force",
            ],
        ),
        (
            "m.json",
            vec![
                "train",
                "--data",
                "d.csv",
                "--out",
                "m.json",
                "--max-epochs",
                "2",
                "--force",
                "--sweep",
            ],
        ),
        (
            "f.png",
            vec!["workspace", "--data", "d.csv", "--figure", "f.png"],
        ),
    ];
    #[cfg(feature = "video")]
    writers.push((
        "v.gif",
        vec![
            "video",
            "--targets",
            "0.3,0.3",
            "--gif",
            "--size",
            "160x120",
            "--fps",
            "10",
            "--slowmo",
            "1",
            "--out",
            "v.gif",
        ],
    ));
    #[cfg(feature = "recording")]
    writers.push((
        "r.rrd",
        vec![
            "record",
            "--tau",
            "0.3,0.2,0.1,0,0,0",
            "--rate",
            "240",
            "--out",
            "r.rrd",
        ],
    ));
    for (out, args) in &writers {
        let target = dir.join(out);
        std::fs::write(&target, "the previous output").unwrap();
        let before: Vec<(String, Vec<u8>)> = listing(&dir)
            .into_iter()
            .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
            .collect();
        for blocks in [0, 8, 24] {
            let done = elastoss_with_file_limit(&dir, blocks, args);
            let stderr = String::from_utf8_lossy(&done.stderr);
            let last = stderr.trim_end().rsplit(['\n', '\r']).next().unwrap_or("");
            assert!(
                !done.status.success(),
                "{args:?} at {blocks} blocks: {stderr}"
            );
            assert!(
                last.starts_with("elastoss: ") && !last.contains("panicked"),
                "{args:?} at {blocks} blocks: one line: {last}"
            );
            let now: Vec<(String, Vec<u8>)> = listing(&dir)
                .into_iter()
                .map(|n| (n.clone(), std::fs::read(dir.join(&n)).unwrap()))
                .collect();
            let names =
                |v: &[(String, Vec<u8>)]| v.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
            assert_eq!(
                names(&now),
                names(&before),
                "{args:?} at {blocks} blocks: {last}"
            );
            assert!(
                now == before,
                "{args:?} at {blocks} blocks changed a file: {last}"
            );
        }
        std::fs::remove_file(&target).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(feature = "recording")]
#[test]
fn a_recording_on_a_full_disk_leaves_nothing_behind() {
    let dir = scratch("full-record");
    let before = listing(&dir);
    // A recording whose first bytes do not fit (the file is created, its header fails): its
    // temporary file goes too. (Failures later in the file: the test above.)
    let out = elastoss_with_file_limit(
        &dir,
        0,
        &[
            "record",
            "--scenario",
            FAST,
            "--tau",
            "0.3,0.2,0.1,-0.1,-0.2,-0.3",
            "--out",
            "r.rrd",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("r.rrd"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert_eq!(
        listing(&dir),
        before,
        "a failed recording leaves nothing: {stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_second_lock_is_refused_naming_the_holder_and_a_stale_one_is_not() {
    let dir = scratch("lock");
    let out = dir.join("two.csv");
    let lock = Lock::exclusive(&out).unwrap();
    assert_eq!(lock.path(), dir.join("two.csv.lock"));
    let err = Lock::exclusive(&out).unwrap_err();
    let expected = format!(
        "{} is being written by process {}",
        out.display(),
        std::process::id()
    );
    assert!(err.message().starts_with(&expected), "{err}");
    assert_one_line(err.message());
    drop(lock);
    assert!(listing(&dir).is_empty(), "the lock file goes with the lock");

    // A crashed holder leaves its file with its (dead) process id but no lock.
    std::fs::write(dir.join("two.csv.lock"), "999999999\n").unwrap();
    let lock = Lock::exclusive(&out).unwrap();
    assert_eq!(
        std::fs::read_to_string(lock.path()).unwrap().trim(),
        std::process::id().to_string()
    );
    drop(lock);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn generate_options(out: &Path, resume: bool) -> GenerateOptions {
    GenerateOptions {
        replace: false,
        out: out.to_path_buf(),
        levels: vec![0.5, -0.5],
        shard: None,
        resume,
        threads: 2,
    }
}

#[test]
fn a_dataset_being_written_is_refused_and_a_stale_lock_resumes() {
    let dir = scratch("dataset-lock");
    let out = dir.join("two.csv");
    let scenario = Scenario::load(FAST.as_ref()).unwrap();
    let held = Lock::exclusive(&out).unwrap();
    let started = Instant::now();
    let err = dataset::generate(
        &scenario,
        &generate_options(&out, false),
        &AtomicBool::new(false),
    )
    .unwrap_err();
    assert!(
        started.elapsed() < Duration::from_secs(1),
        "refused at once"
    );
    assert!(
        err.message().contains("is being written by process"),
        "{err}"
    );
    assert_one_line(err.message());
    assert_eq!(
        listing(&dir),
        ["two.csv.lock"],
        "the refused run wrote nothing"
    );
    drop(held);

    // An interrupted run, then a crash's stale lock file: the resume takes over.
    let interrupted = dataset::generate(
        &scenario,
        &generate_options(&out, false),
        &AtomicBool::new(true),
    )
    .unwrap_err();
    assert!(interrupted.is_interrupted(), "{interrupted}");
    assert!(dir.join("two.csv.partial").exists());
    std::fs::write(dir.join("two.csv.lock"), "999999999\n").unwrap();
    let report = dataset::generate(
        &scenario,
        &generate_options(&out, true),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(report.rows, 64);
    let data = Dataset::load(&out).unwrap();
    assert_eq!(data.rows.len(), 64);
    assert_eq!(listing(&dir), ["two.csv", "two.csv.json"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn two_writers_of_one_dataset_at_once_one_is_refused() {
    let dir = scratch("two-writers");
    // 729 rows on one thread each: about a second, so that the two runs overlap.
    let args = [
        "dataset",
        "--scenario",
        FAST,
        "--out",
        "two.csv",
        "--levels",
        "0.5,0,-0.5",
        "--threads",
        "1",
    ];
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(args)
            .current_dir(&dir)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let succeeded = [&a, &b].iter().filter(|o| o.status.success()).count();
    assert_eq!(
        succeeded,
        1,
        "exactly one writer succeeds: {} / {}",
        String::from_utf8_lossy(&a.stderr),
        String::from_utf8_lossy(&b.stderr)
    );
    let refused = if a.status.success() { &b } else { &a };
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("two.csv is being written by process"),
        "{stderr}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");

    // The result is the same dataset as one writer alone makes.
    let data = Dataset::load(&dir.join("two.csv")).unwrap();
    assert_eq!(data.rows.len(), 729);
    let alone = dir.join("alone.csv");
    let options = GenerateOptions {
        replace: false,
        levels: vec![0.5, 0.0, -0.5],
        ..generate_options(&alone, false)
    };
    dataset::generate(
        &Scenario::load(FAST.as_ref()).unwrap(),
        &options,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(
        std::fs::read(dir.join("two.csv")).unwrap(),
        std::fs::read(&alone).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn merge_refuses_to_write_over_a_shard() {
    let dir = scratch("merge-input");
    let scenario = Scenario::load(FAST.as_ref()).unwrap();
    let mut shards = Vec::new();
    for k in 0..2 {
        let out = dir.join(format!("s{k}.csv"));
        let options = GenerateOptions {
            replace: false,
            shard: Some(dataset::Shard { index: k, count: 2 }),
            ..generate_options(&out, false)
        };
        dataset::generate(&scenario, &options, &AtomicBool::new(false)).unwrap();
        shards.push(out);
    }
    let before = std::fs::read(&shards[0]).unwrap();
    let err = dataset::merge(&shards[0], &shards).unwrap_err();
    assert!(err.message().contains("is also an input"), "{err}");
    // Through a link too.
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&shards[1], &link).unwrap();
    let err = dataset::merge(&link, &shards).unwrap_err();
    assert!(err.message().contains("is also an input"), "{err}");
    assert_eq!(std::fs::read(&shards[0]).unwrap(), before);
    assert_eq!(
        listing(&dir),
        ["link.csv", "s0.csv", "s0.csv.json", "s1.csv", "s1.csv.json"]
    );
    let err = dataset::merge(Path::new("/dev/full"), &shards).unwrap_err();
    assert!(err.message().contains("character device"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
