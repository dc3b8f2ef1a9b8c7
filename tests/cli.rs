//! The command line: results, one-line refusals that name the flag, exit codes, help derived
//! from the definitions (src/cmd, included here as it is), version, completions, a closed
//! stdout.

use clap::{CommandFactory, Parser};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The command line's definitions, the very modules of the binary.
#[allow(dead_code)]
#[path = "../src/cmd/mod.rs"]
mod cmd;

const FAST: &str = "tests/data/fast.json";

fn elastoss(args: &[&str]) -> (bool, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(args)
        .env("ELASTOSS_QUIET", "1")
        .output()
        .expect("the binary runs")
}

/// A refusal: non-zero exit, nothing on stdout, one line on stderr containing `expected`.
fn assert_refused(args: &[&str], expected: &str) {
    let (ok, stdout, stderr) = elastoss(args);
    assert!(!ok, "{args:?} should fail");
    assert!(stderr.starts_with("elastoss: "), "{args:?}: {stderr}");
    assert!(stdout.is_empty(), "{args:?}: stdout {stdout}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "{args:?}: one line, got {stderr}"
    );
    assert!(
        stderr.contains(expected),
        "{args:?}: expected '{expected}' in {stderr}"
    );
}

#[test]
fn throw_prints_the_library_result_as_json() {
    let tau = "0.5,-0.3,0.1,-0.1,0.3,-0.5";
    let (ok, stdout, stderr) = elastoss(&[
        "throw",
        "--scenario",
        "assets/scenarios/paper.json",
        "--tau",
        tau,
        "--json",
    ]);
    assert!(ok, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
    let scenario = elastoss::scenario::Scenario::paper();
    let actuation = elastoss::actuation::Actuation::mirrored([0.5, -0.3, 0.1, -0.1, 0.3, -0.5]);
    let outcome =
        elastoss::throw::throw(&scenario, &actuation, elastoss::throw::Extent::ToEnd).unwrap();
    let landing: Vec<f64> = serde_json::from_value(json["landing"].clone()).unwrap();
    assert_eq!(
        landing,
        outcome.landing_point_m.to_vec(),
        "bit-exact through JSON"
    );
    let release: Vec<f64> = serde_json::from_value(json["release_position"].clone()).unwrap();
    assert_eq!(release, outcome.release.position_m.to_vec());
    let velocity: Vec<f64> = serde_json::from_value(json["release_velocity"].clone()).unwrap();
    assert_eq!(velocity, outcome.release.velocity_m_s.to_vec());
    assert_eq!(json["steps"], 8000);
}

#[test]
fn an_explicit_run_up_changes_the_throw() {
    let (ok, mirrored, _) = elastoss(&["throw", "--tau", "0.3,0.3,0.3,0,0,0", "--json"]);
    assert!(ok);
    let (ok, explicit, _) = elastoss(&[
        "throw",
        "--tau",
        "0.3,0.3,0.3,0,0,0",
        "--tau-ru",
        "-0.3,-0.3,-0.3,0,0,0",
        "--json",
    ]);
    assert!(ok);
    assert_eq!(mirrored, explicit, "--tau-ru defaults to -tau");
    let (ok, other, _) = elastoss(&[
        "throw",
        "--tau",
        "0.3,0.3,0.3,0,0,0",
        "--tau-ru",
        "0,0,0,0,0,0",
        "--json",
    ]);
    assert!(ok);
    assert_ne!(mirrored, other);
}

#[test]
fn bad_flags_are_refused_with_a_clear_message() {
    assert_refused(
        &["throw", "--tau", "0.1,0.2,0.3"],
        "--tau: expected 6 comma-separated values",
    );
    assert_refused(
        &["throw", "--tau", "0.1,0.2,0.3,0,0,0.6"],
        "--tau: b3 = 0.6 is outside the bound [-0.5, 0.5]",
    );
    assert_refused(
        &[
            "throw",
            "--tau",
            "0,0,0,0,0,0",
            "--tau-ru",
            "0,0,0,0,0,-0.9",
        ],
        "--tau-ru: b3 = -0.9 is outside the bound",
    );
    assert_refused(
        &["throw", "--tau", "0,0,x,0,0,0"],
        "--tau: 'x' is not a number",
    );
    assert_refused(
        &["throw", "--tau", "nan,0,0,0,0,0"],
        "--tau: a1 = NaN is outside the bound",
    );
    assert_refused(&["throw"], "--tau: required by `elastoss throw`");
    assert_refused(&["throw", "--tau"], "--tau: missing value");
    assert_refused(
        &["throw", "--tua", "0,0,0,0,0,0"],
        "--tua: not a flag of `elastoss throw`",
    );
    assert_refused(
        &["throw", "--json=yes", "--tau", "0,0,0,0,0,0"],
        "--json: takes no value",
    );
    assert_refused(
        &[
            "throw",
            "--tau",
            "0,0,0,0,0,0",
            "--scenario",
            "missing.json",
        ],
        "cannot read missing.json",
    );
    assert_refused(&["fly"], "'fly' is not a command");
}

/// A usage error: exit code 2, one line naming the flag.
fn assert_usage_error(args: &[&str], expected: &str) {
    assert_refused(args, expected);
    assert_eq!(run(args).status.code(), Some(2), "{args:?}: exit code");
}

/// The subcommands of the definitions (clap's own `help` aside).
fn subcommands() -> Vec<clap::Command> {
    cmd::Cli::command()
        .get_subcommands()
        .filter(|c| c.get_name() != "help")
        .cloned()
        .collect()
}

/// Every argument a subcommand's definition has, as its help names it: "--tau", "<SHELL>".
fn arguments(command: &clap::Command) -> Vec<String> {
    command
        .get_arguments()
        .filter(|a| !a.is_hide_set())
        .map(|a| match a.get_long() {
            Some(long) => format!("--{long}"),
            None => format!(
                "<{}>",
                a.get_value_names().expect("a positional has a value name")[0]
            ),
        })
        .collect()
}

#[test]
fn every_subcommand_has_help_listing_every_flag_it_accepts() {
    let top = run(&["--help"]);
    assert!(top.status.success());
    let top = String::from_utf8(top.stdout).unwrap();
    let commands = subcommands();
    assert!(commands.len() >= 9, "{} subcommands", commands.len());
    for command in &commands {
        let name = command.get_name();
        assert!(
            top.contains(&format!("  {name} ")),
            "`elastoss --help` lists {name}"
        );
        let long = run(&[name, "--help"]);
        assert!(long.status.success(), "{name} --help: {:?}", long.status);
        let long = String::from_utf8(long.stdout).unwrap();
        let short = String::from_utf8(run(&[name, "-h"]).stdout).unwrap();
        let help = run(&["help", name]);
        assert!(help.status.success());
        assert_eq!(String::from_utf8(help.stdout).unwrap(), long, "help {name}");
        let args = arguments(command);
        assert!(!args.is_empty(), "{name} has arguments");
        for arg in args {
            assert!(
                long.contains(&arg),
                "`elastoss {name} --help` lists {arg}:\n{long}"
            );
            assert!(
                short.contains(&arg),
                "`elastoss {name} -h` lists {arg}:\n{short}"
            );
        }
        // Every argument has a help line.
        for arg in command.get_arguments().filter(|a| !a.is_hide_set()) {
            assert!(
                arg.get_help().is_some(),
                "{name}: {} has no help",
                arg.get_id()
            );
        }
    }
}

#[test]
fn help_shows_defaults_and_possible_values() {
    // Words as they stand, whatever the wrapping.
    let words = |args: &[&str]| {
        let text = String::from_utf8(run(args).stdout).unwrap();
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    let help = |name: &str| words(&[name, "--help"]);
    let train = help("train");
    for expected in [
        "[possible values: relu, tanh, sigmoid]",
        "[possible values: zscore, rescaling]",
        "[default: relu]",
        "[default: canonical]",
        "[default: 64]",
    ] {
        assert!(train.contains(expected), "train --help: {expected}");
    }
    let dataset = help("dataset");
    assert!(dataset.contains(&format!("[default: {}]", cmd::dataset::PAPER_LEVELS)));
    let solve = help("solve");
    let defaults = elastoss::solve::goal::SolveOptions::default();
    assert!(solve.contains(&format!("[default: {}]", defaults.iterations)));
    // The defaults --reproduce's help states are the library's.
    let reproduce = help("reproduce");
    let full = elastoss::reproduce::ReproduceOptions::full("x".into(), 1);
    let quick = elastoss::reproduce::ReproduceOptions::quick("x".into(), 1);
    for (what, full, quick) in [
        ("epochs", full.max_epochs, quick.max_epochs),
        ("patience", full.patience, quick.patience),
        ("goals", full.goals, quick.goals),
        ("members", full.members, quick.members),
    ] {
        assert!(
            reproduce.contains(&format!("[default: {full}; with --quick {quick}]")),
            "reproduce --help: {what} defaults {full}/{quick}:\n{reproduce}"
        );
    }
    assert!(reproduce.contains(&format!(
        "Table 2, 1 to {} [default: {}",
        elastoss::solve::evaluate::MAX_GOALS,
        full.goals
    )));
    let learn = help("learn");
    let options =
        elastoss::learn::LearnOptions::new(&elastoss::scenario::Scenario::paper(), "x".into(), 1);
    for (what, default) in [
        ("goals", options.check_goals as u64),
        ("seed", options.seed),
        ("members", options.config.members as u64),
        ("aimed throws", options.aimed_throws as u64),
    ] {
        assert!(
            learn.contains(&format!("[default: {default}]")),
            "learn --help: {what} default {default}:\n{learn}"
        );
    }
    #[cfg(feature = "recording")]
    {
        let short = words(&["record", "-h"]);
        assert!(
            short.contains("[possible values: start, landing]"),
            "{short}"
        );
        let long = help("record");
        assert!(long.contains("- landing: The landing"), "{long}");
    }
    #[cfg(feature = "video")]
    assert!(help("video").contains("[possible values: orbit, side, top]"));
}

#[test]
fn the_paper_levels_shown_are_the_library_ones() {
    let levels = cmd::parse::levels(cmd::dataset::PAPER_LEVELS).unwrap();
    assert_eq!(levels.0, elastoss::dataset::PAPER_LEVELS.to_vec());
    let defaults = elastoss::solve::goal::SolveOptions::default();
    let parsed = cmd::Cli::try_parse_from(["elastoss", "solve", "--target", "0,0"]).unwrap();
    let Some(cmd::Command::Solve(solve)) = parsed.command else {
        panic!("solve parses");
    };
    assert_eq!(solve.solver.search.iterations, defaults.iterations);
    assert_eq!(solve.solver.search.seed, defaults.seed);
}

#[test]
fn version_is_the_crate_version() {
    for flag in ["--version", "-V"] {
        let out = run(&[flag]);
        assert!(out.status.success());
        assert_eq!(
            String::from_utf8(out.stdout).unwrap().trim(),
            format!("elastoss {}", env!("CARGO_PKG_VERSION"))
        );
    }
}

#[test]
fn completions_for_bash_zsh_and_fish_name_every_command_and_flag() {
    for shell in ["bash", "zsh", "fish"] {
        let out = run(&["completions", shell]);
        assert!(out.status.success(), "{shell}");
        let script = String::from_utf8(out.stdout).unwrap();
        for command in subcommands() {
            assert!(
                script.contains(command.get_name()),
                "{shell}: {}",
                command.get_name()
            );
        }
        // Fish lists long flags without their dashes.
        for flag in ["throw-nearest", "cold-start", "tau-ru"] {
            assert!(script.contains(flag), "{shell}: {flag}");
        }
    }
    assert_usage_error(&["completions", "tcsh"], "'tcsh' is not one of");
}

#[test]
fn usage_errors_are_one_line_naming_the_flag_with_exit_code_2() {
    assert_usage_error(
        &["throw", "--tau", "1,2"],
        "--tau: expected 6 comma-separated values",
    );
    assert_usage_error(
        &["throw", "--tau", "0.6,0,0,0,0,0"],
        "--tau: a1 = 0.6 is outside",
    );
    assert_usage_error(&["throw", "--tau"], "--tau: missing value");
    assert_usage_error(
        &["throw", "--json=1", "--tau", "0,0,0,0,0,0"],
        "--json: takes no value",
    );
    // One of the three ways to name a goal.
    assert_usage_error(&["solve"], "--target or --box or --moving: required");
    assert_usage_error(&["solve", "--target", "1"], "--target: expected x,y");
    assert_usage_error(
        &["solve", "--target", "0,0", "--iterations", "many"],
        "--iterations: 'many' is not a whole number",
    );
    assert_usage_error(
        &[
            "solve",
            "--target",
            "0,0",
            "--inverse",
            "shipped",
            "--cold-start",
        ],
        "--inverse: cannot be used with --cold-start",
    );
    assert_usage_error(
        &["solve", "--target", "9,9"],
        "--target: (9, 9) is outside the reachable workspace",
    );
    assert_usage_error(
        &[
            "train",
            "--data",
            "d.csv",
            "--out",
            "m.json",
            "--activation",
            "swish",
        ],
        "--activation: 'swish' is not one of relu, tanh, sigmoid",
    );
    assert_usage_error(
        &["dataset", "--out", "x.csv", "--levels", "0.5,0.5"],
        "--levels: 0.5 is given twice",
    );
    assert_usage_error(&["fly"], "'fly' is not a command");
    assert_usage_error(&["solv"], "did you mean 'solve'?");
    assert_usage_error(&["merge", "--out", "x.csv"], "<SHARD.csv>: required");
    // A failure (not the command line's fault) exits 1.
    assert_refused(
        &["workspace", "--data", "missing.csv"],
        "cannot read missing.csv",
    );
    assert_eq!(
        run(&["workspace", "--data", "missing.csv"]).status.code(),
        Some(1)
    );
}

/// Flags that used to be accepted and then ignored are refused now (or work).
#[test]
fn no_flag_is_accepted_and_ignored() {
    let train = ["train", "--data", "d.csv", "--out", "m.json"];
    for extra in [
        &["--model", "m.json"][..],
        &["--scenario", "paper"],
        &["--rows", "all"],
        &["--cell-m", "0.05"],
    ] {
        let args: Vec<&str> = train.iter().chain(extra).copied().collect();
        assert_usage_error(&args, "--inverse: required");
    }
    let inverse = ["train", "--inverse", "--data", "d.csv", "--out", "i.json"];
    for (extra, expected) in [
        (&["--sweep"][..], "--inverse: cannot be used with --sweep"),
        (
            &["--members", "4"],
            "--inverse: cannot be used with --members",
        ),
    ] {
        let args: Vec<&str> = inverse.iter().chain(extra).copied().collect();
        assert_usage_error(&args, expected);
    }
    #[cfg(feature = "workbench")]
    for extra in [
        &["--target", "0.6,0.45"][..],
        &["--screenshot", "x.png"],
        &["--size", "800x600"],
        &["--speed", "0.5"],
        &["--pause-at", "0.2"],
        &["--json"],
    ] {
        let args: Vec<&str> = ["app"].iter().chain(extra).copied().collect();
        assert_usage_error(&args, "--headless: required");
    }
    #[cfg(feature = "recording")]
    for extra in [
        &["--refine"][..],
        &["--iterations", "5"],
        &["--seed", "3"],
        &["--model", "m.json"],
        &["--inverse", "shipped"],
        &["--cold-start"],
        &["--throw-nearest"],
    ] {
        let args: Vec<&str> = ["record", "--tau", "0,0,0,0,0,0", "--out", "x.rrd"]
            .iter()
            .chain(extra)
            .copied()
            .collect();
        assert_usage_error(&args, "--tau: cannot be used with");
    }
}

#[cfg(any(feature = "workbench", feature = "video"))]
#[test]
fn sizes_follow_one_rule() {
    assert_eq!(cmd::parse::size("1920x1080"), Ok([1920, 1080]));
    assert_eq!(cmd::parse::size("160X96"), Ok([160, 96]));
    for bad in ["12x", "0x10", "10x0", "9000x10", "wide", "-1x2"] {
        let err = cmd::parse::size(bad).unwrap_err();
        assert!(err.contains("expected WxH"), "{bad}: {err}");
    }
}

#[test]
fn library_errors_are_reworded_with_the_flags() {
    use cmd::failure::Failure;
    let fields = &[("levels", "--levels"), ("resume", "--resume")];
    let usage =
        Failure::from(elastoss::Error::invalid("levels", "0.7 is outside")).reworded(fields);
    assert_eq!(usage.message().unwrap(), "--levels: 0.7 is outside");
    assert_eq!(usage.code(), 2);
    let hint = Failure::from(elastoss::Error::new(
        "x is left over: pass `resume` to continue it",
    ))
    .reworded(fields);
    assert_eq!(
        hint.message().unwrap(),
        "x is left over: pass --resume to continue it"
    );
    assert_eq!(hint.code(), 1);
    let interrupted = Failure::from(elastoss::Error::interrupted(
        "kept; run again with `resume`",
    ))
    .reworded(fields);
    assert_eq!(
        interrupted.message().unwrap(),
        "kept; run again with --resume"
    );
    assert_eq!(interrupted.code(), 130);
    let other = Failure::from(elastoss::Error::new("units: must be at least 1")).reworded(fields);
    assert_eq!(
        other.code(),
        1,
        "a field the command does not set stays a failure"
    );
}

/// Printing to a closed stdout (`elastoss help | true`) does not panic: exit 0, nothing on
/// stderr.
#[test]
fn a_closed_stdout_ends_quietly() {
    let commands: &[&[&str]] = &[
        &["help"],
        &["--help"],
        &["solve", "--help"],
        &["help", "train"],
        &["--version"],
        &["completions", "bash"],
        &["throw", "--tau", "0.5,-0.3,0.1,-0.1,0.3,-0.5"],
        &["throw", "--tau", "0.5,-0.3,0.1,-0.1,0.3,-0.5", "--json"],
        &["solve", "--target", "0.8,-0.3", "--json"],
    ];
    for args in commands {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(*args)
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
            .wait_with_output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}

/// Ctrl-C: the run stops at a safe point, says what it kept, and exits 130.
#[test]
fn an_interrupted_run_exits_130() {
    let dir = scratch("interrupted");
    let out = dir.join("d.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args([
            "dataset",
            "--scenario",
            FAST,
            "--levels",
            "0.5,0.3,0.1,-0.1",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .env("ELASTOSS_QUIET", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let partial = elastoss::files::with_suffix(&out, ".partial");
    let start = Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < 50 {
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
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("elastoss: interrupted after"), "{stderr}");
    assert!(last.contains("--resume"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `tau` and `tau_ru` in the JSON of every command that throws.
#[test]
fn every_throw_reports_its_actuation() {
    let tau = [0.5, -0.3, 0.1, -0.1, 0.3, -0.5];
    let json = |args: &[&str]| -> serde_json::Value {
        let out = run(args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("one JSON object")
    };
    let taus = |value: &serde_json::Value| -> ([f64; 6], [f64; 6]) {
        (
            serde_json::from_value(value["tau"].clone()).expect("tau"),
            serde_json::from_value(value["tau_ru"].clone()).expect("tau_ru"),
        )
    };
    let thrown = json(&["throw", "--tau", "0.5,-0.3,0.1,-0.1,0.3,-0.5", "--json"]);
    assert_eq!(taus(&thrown), (tau, tau.map(|v| -v)));
    let solved = json(&["solve", "--target", "0.8,-0.3", "--json"]);
    let (forward, run_up) = taus(&solved);
    assert_eq!(run_up, forward.map(|v| -v));
    // Warm-started from the shipped inverse by default, with the shipped model.
    assert_eq!(solved["warm_started"], true);
    assert_eq!(
        json(&["solve", "--target", "0.8,-0.3", "--cold-start", "--json"])["warm_started"],
        false
    );
    let dir = scratch("taus");
    #[cfg(feature = "recording")]
    {
        let out = dir.join("r.rrd");
        let recorded = json(&[
            "record",
            "--target",
            "0.8,-0.3",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert_eq!(taus(&recorded).0, forward, "the same solve as `solve`");
    }
    #[cfg(feature = "workbench")]
    {
        let app = json(&[
            "app",
            "--headless",
            "--no-record",
            "--size",
            "480x320",
            "--target",
            "0.8,-0.3",
            "--json",
        ]);
        let (forward, run_up) = taus(&app["throws"][0]);
        assert_eq!(run_up, forward.map(|v| -v));
    }
    #[cfg(feature = "video")]
    {
        let out = dir.join("v.gif");
        let video = json(&[
            "video",
            "--gif",
            "--targets",
            "0.8,-0.3",
            "--out",
            out.to_str().unwrap(),
            "--size",
            "64x48",
            "--fps",
            "10",
            "--slowmo",
            "1",
            "--json",
        ]);
        let (forward, run_up) = taus(&video["throws"][0]);
        assert_eq!(run_up, forward.map(|v| -v));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Commands of features left out of the build are absent from it.
#[test]
fn the_commands_are_those_of_the_build() {
    let names: Vec<String> = subcommands()
        .iter()
        .map(|c| c.get_name().to_string())
        .collect();
    for core in [
        "learn",
        "throw",
        "dataset",
        "merge",
        "workspace",
        "train",
        "solve",
        "evaluate",
        "reproduce",
        "completions",
    ] {
        assert!(names.iter().any(|n| n == core), "{core}");
    }
    for (name, built) in [
        ("app", cfg!(feature = "workbench")),
        ("record", cfg!(feature = "recording")),
        ("video", cfg!(feature = "video")),
    ] {
        assert_eq!(names.iter().any(|n| n == name), built, "{name}");
        if !built {
            assert_usage_error(&[name], "is not a command");
        }
    }
    // Plain `elastoss` is the workbench; without it, a command must be named.
    if !cfg!(feature = "workbench") {
        assert_usage_error(&[], "a command is needed (see `elastoss help`)");
    }
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Nothing lost: a model is never written over the dataset it is trained on, and an existing
/// dataset or model is replaced only with --force.
#[test]
fn outputs_never_replace_inputs_or_earlier_products_without_force() {
    let dir = std::env::temp_dir().join(format!("elastoss-cli-keep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let data = dir.join("keep.csv");
    let data_text = data.to_str().unwrap();
    let make = |levels: &str, extra: &[&str]| {
        let mut args = vec![
            "dataset",
            "--scenario",
            FAST,
            "--levels",
            levels,
            "--out",
            data_text,
        ];
        args.extend(extra);
        elastoss(&args)
    };
    let (ok, _, stderr) = make("0.5,-0.5", &[]);
    assert!(ok, "{stderr}");
    let kept = std::fs::read(&data).unwrap();
    let sidecar = std::fs::read(dir.join("keep.csv.json")).unwrap();

    // train --out = its own --data: refused even with --force; the dataset is intact.
    for force in [&[][..], &["--force"][..]] {
        let mut args = vec![
            "train",
            "--data",
            data_text,
            "--out",
            data_text,
            "--max-epochs",
            "2",
        ];
        args.extend(force);
        assert_refused(&args, "--out");
    }
    assert_eq!(std::fs::read(&data).unwrap(), kept);
    assert_eq!(std::fs::read(dir.join("keep.csv.json")).unwrap(), sidecar);

    // Another grid on the same path: refused without --force, replaced with it.
    assert_refused(
        &[
            "dataset",
            "--scenario",
            FAST,
            "--levels",
            "0.5,0,-0.5",
            "--out",
            data_text,
        ],
        "pass --force to replace it",
    );
    assert_eq!(std::fs::read(&data).unwrap(), kept);
    let (ok, _, stderr) = make("0.5,0,-0.5", &["--force"]);
    assert!(ok, "{stderr}");
    assert_ne!(std::fs::read(&data).unwrap(), kept);

    // A model: written once, then refused, then replaced with --force.
    let model = dir.join("m.json");
    let model_text = model.to_str().unwrap();
    let train = |extra: &[&str]| {
        let mut args = vec![
            "train",
            "--data",
            data_text,
            "--out",
            model_text,
            "--max-epochs",
            "2",
        ];
        args.extend(extra);
        elastoss(&args)
    };
    let (ok, _, stderr) = train(&[]);
    assert!(ok, "{stderr}");
    assert_refused(
        &[
            "train",
            "--data",
            data_text,
            "--out",
            model_text,
            "--max-epochs",
            "2",
        ],
        "pass --force to replace it",
    );
    let (ok, _, stderr) = train(&["--force"]);
    assert!(ok, "{stderr}");

    // reproduce does not take over a folder of other files (an earlier run's folder resumes).
    assert_refused(
        &["reproduce", "--quick", "--out", dir.to_str().unwrap()],
        "not an earlier run of reproduce; pass --force to use it",
    );
    assert!(dir.join("m.json").is_file(), "kept");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every output of every command is checked before any work: never one of the command's
/// inputs (the dataset, its sidecar, the model, the scenario file), never a non-regular file.
#[test]
fn no_output_is_an_input_or_a_device() {
    let dir = scratch("outputs");
    let data = dir.join("d.csv");
    let made = run(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        "0.5,-0.5",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let model = dir.join("m.json");
    let trained = run(&[
        "train",
        "--data",
        data.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--max-epochs",
        "2",
    ]);
    assert!(
        trained.status.success(),
        "{}",
        String::from_utf8_lossy(&trained.stderr)
    );
    let scenario = dir.join("arm.json");
    std::fs::copy(FAST, &scenario).unwrap();
    let (d, m, s) = (
        data.to_str().unwrap(),
        model.to_str().unwrap(),
        scenario.to_str().unwrap(),
    );
    let sidecar = format!("{d}.json");
    let before: Vec<(PathBuf, Vec<u8>)> = [&data, &model, &scenario]
        .iter()
        .map(|p| (p.to_path_buf(), std::fs::read(p).unwrap()))
        .collect();
    // A link to a device, and a scenario file that happens to end in .mp4.
    let device = dir.join("device.mp4");
    std::os::unix::fs::symlink("/dev/null", &device).unwrap();
    let arm_mp4 = dir.join("arm.mp4");
    std::fs::copy(FAST, &arm_mp4).unwrap();
    let (device, arm_mp4) = (device.to_str().unwrap(), arm_mp4.to_str().unwrap());
    #[allow(unused_mut)]
    let mut cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["workspace", "--data", d, "--figure", device],
            "--figure",
        ),
        (
            vec![
                "dataset",
                "--scenario",
                arm_mp4,
                "--levels",
                "0.5,-0.5",
                "--out",
                arm_mp4,
            ],
            "--out",
        ),
        (vec!["workspace", "--data", d, "--figure", d], "--figure"),
        (
            vec!["workspace", "--data", d, "--figure", &sidecar],
            "--figure",
        ),
        (
            vec!["workspace", "--data", d, "--figure", "/dev/null"],
            "--figure",
        ),
        (
            vec![
                "dataset",
                "--scenario",
                s,
                "--levels",
                "0.5,-0.5",
                "--out",
                s,
            ],
            "--out",
        ),
        (
            vec!["dataset", "--levels", "0.5,-0.5", "--out", "/dev/null"],
            "--out",
        ),
        (
            vec!["evaluate", "--model", m, "--goals", "2", "--report", d],
            "--report",
        ),
    ];
    // train --sweep writes M.sweep.json beside M.json: here the dataset, through a link.
    std::fs::hard_link(&data, dir.join("link.sweep.json")).unwrap();
    let link_out = dir.join("link.json");
    cases.push((
        vec![
            "train",
            "--data",
            d,
            "--out",
            link_out.to_str().unwrap(),
            "--sweep",
            "--max-epochs",
            "1",
        ],
        "--out",
    ));
    #[cfg(feature = "video")]
    {
        cases.extend([
            (
                vec![
                    "video",
                    "--model",
                    m,
                    "--targets",
                    "0.3,0.3",
                    "--out",
                    device,
                ],
                "--out",
            ),
            (
                vec![
                    "video",
                    "--scenario",
                    arm_mp4,
                    "--targets",
                    "0.3,0.3",
                    "--out",
                    arm_mp4,
                ],
                "--out",
            ),
        ]);
    }
    #[cfg(feature = "recording")]
    cases.extend([
        (
            vec![
                "record",
                "--scenario",
                s,
                "--tau",
                "0.3,0,0,0,0,0",
                "--out",
                s,
            ],
            "--out",
        ),
        (
            vec!["record", "--model", m, "--target", "0.3,0.3", "--out", m],
            "--out",
        ),
        (
            vec!["record", "--tau", "0.3,0,0,0,0,0", "--out", "/dev/null"],
            "--out",
        ),
    ]);
    #[cfg(feature = "workbench")]
    cases.push((
        vec![
            "app",
            "--headless",
            "--model",
            m,
            "--target",
            "0.3,0.3",
            "--screenshot",
            m,
        ],
        "--screenshot",
    ));
    for (args, flag) in &cases {
        let refused = run(args);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.trim_end().lines().count() == 1
                && stderr.starts_with(&format!("elastoss: {flag}: ")),
            "{args:?}: one line naming {flag}: {stderr}"
        );
        for (path, bytes) in &before {
            assert_eq!(
                &std::fs::read(path).unwrap(),
                bytes,
                "{args:?} changed {path:?}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every limit checked before allocation, as (command line, flag, limit): the limit is the
/// library's (or the parser's) constant, shown in the flag's help and in its one-line refusal.
fn limits(data: &str, out: &str) -> Vec<(Vec<String>, &'static str, String)> {
    let seventeen_levels = (0..=elastoss::dataset::MAX_LEVELS)
        .map(|k| format!("{:.3}", 0.5 - k as f64 * 0.05))
        .collect::<Vec<_>>()
        .join(",");
    let past = |n: usize| (n + 1).to_string();
    let train = |flag: &str, value: String| {
        vec![
            "train".to_string(),
            "--data".into(),
            data.into(),
            "--out".into(),
            out.into(),
            flag.into(),
            value,
        ]
    };
    let folder = |command: &str, flag: &str, value: String| {
        vec![
            command.to_string(),
            "--scenario".into(),
            FAST.into(),
            "--out".into(),
            out.into(),
            flag.into(),
            value,
        ]
    };
    use elastoss::model::{MAX_EPOCHS, MAX_MEMBERS, MAX_UNITS};
    use elastoss::solve::evaluate::MAX_GOALS;
    let levels = elastoss::dataset::MAX_LEVELS;
    #[allow(unused_mut)]
    let mut cases = vec![
        (
            folder("dataset", "--levels", seventeen_levels.clone()),
            "--levels",
            levels.to_string(),
        ),
        (
            train("--units", past(MAX_UNITS)),
            "--units",
            MAX_UNITS.to_string(),
        ),
        (
            train("--max-epochs", past(MAX_EPOCHS)),
            "--max-epochs",
            MAX_EPOCHS.to_string(),
        ),
        (
            train("--members", past(MAX_MEMBERS)),
            "--members",
            MAX_MEMBERS.to_string(),
        ),
        (
            folder("reproduce", "--levels", seventeen_levels.clone()),
            "--levels",
            levels.to_string(),
        ),
        (
            folder("reproduce", "--max-epochs", past(MAX_EPOCHS)),
            "--max-epochs",
            MAX_EPOCHS.to_string(),
        ),
        (
            folder("reproduce", "--goals", past(MAX_GOALS)),
            "--goals",
            MAX_GOALS.to_string(),
        ),
        (
            folder("reproduce", "--members", past(MAX_MEMBERS)),
            "--members",
            MAX_MEMBERS.to_string(),
        ),
        (
            folder("learn", "--levels", seventeen_levels),
            "--levels",
            levels.to_string(),
        ),
        (
            folder("learn", "--goals", past(MAX_GOALS)),
            "--goals",
            MAX_GOALS.to_string(),
        ),
        (
            folder("learn", "--members", past(MAX_MEMBERS)),
            "--members",
            MAX_MEMBERS.to_string(),
        ),
        (
            folder("learn", "--max-epochs", past(MAX_EPOCHS)),
            "--max-epochs",
            MAX_EPOCHS.to_string(),
        ),
        (
            vec!["evaluate".into(), "--goals".into(), past(MAX_GOALS)],
            "--goals",
            MAX_GOALS.to_string(),
        ),
    ];
    #[cfg(feature = "video")]
    {
        let side = cmd::parse::MAX_SIDE_PX;
        let many_targets = vec!["0.3,0.3"; cmd::parse::MAX_TARGETS + 1].join(";");
        let mp4_out = format!("{out}.mp4");
        let video = |more: &[&str]| {
            let mut args: Vec<String> = ["video", "--out", &mp4_out, "--targets", "0.3,0.3"]
                .iter()
                .map(|s| s.to_string())
                .collect();
            args.extend(more.iter().map(|s| s.to_string()));
            args
        };
        let gif_out = format!("{out}.gif");
        cases.extend([
            (
                video(&["--size", &format!("{}x10", side + 1)]),
                "--size",
                side.to_string(),
            ),
            (
                vec![
                    "video".into(),
                    "--out".into(),
                    format!("{out}.mp4"),
                    "--targets".into(),
                    many_targets.clone(),
                ],
                "--targets",
                cmd::parse::MAX_TARGETS.to_string(),
            ),
            (
                vec![
                    "video".into(),
                    "--gif".into(),
                    "--out".into(),
                    gif_out,
                    "--targets".into(),
                    "0.3,0.3".into(),
                    "--fps".into(),
                    (elastoss::video::MAX_GIF_FPS + 1).to_string(),
                ],
                "--fps",
                elastoss::video::MAX_GIF_FPS.to_string(),
            ),
            (
                video(&["--size", "64x48", "--fps", "100000"]),
                "--fps",
                elastoss::video::MAX_FRAMES.to_string(),
            ),
        ]);
        #[cfg(feature = "recording")]
        cases.extend([
            (
                vec![
                    "record".into(),
                    "--tau".into(),
                    "0.3,0.2,0.1,0,0,0".into(),
                    "--out".into(),
                    format!("{out}.rrd"),
                    "--rate".into(),
                    (elastoss::record::MAX_FRAME_RATE_HZ + 1.0).to_string(),
                ],
                "--rate",
                elastoss::record::MAX_FRAME_RATE_HZ.to_string(),
            ),
            (
                vec![
                    "record".into(),
                    "--targets".into(),
                    many_targets,
                    "--out".into(),
                    format!("{out}.rrd"),
                ],
                "--targets",
                cmd::parse::MAX_TARGETS.to_string(),
            ),
        ]);
        #[cfg(feature = "workbench")]
        cases.push((
            vec![
                "app".into(),
                "--headless".into(),
                "--size".into(),
                format!("10x{}", side + 1),
            ],
            "--size",
            side.to_string(),
        ));
    }
    cases
}

#[test]
fn every_limit_is_in_its_flags_help_and_refused_in_one_line_before_any_work() {
    let dir = scratch("limits");
    let made = run(&[
        "dataset",
        "--scenario",
        FAST,
        "--levels",
        "0.5,-0.5",
        "--out",
        dir.join("d.csv").to_str().unwrap(),
    ]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let data = dir.join("d.csv");
    let out = dir.join("out");
    let cases = limits(data.to_str().unwrap(), out.to_str().unwrap());
    assert!(cases.len() >= 13, "{} limits", cases.len());
    let before: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    for (args, flag, limit) in &cases {
        let name = &args[0];
        // The flag's help, from its definition.
        let command = cmd::Cli::command();
        let sub = command.find_subcommand(name).expect("a subcommand");
        let arg = sub
            .get_arguments()
            .find(|a| a.get_long().is_some_and(|l| format!("--{l}") == *flag))
            .unwrap_or_else(|| panic!("{name} has {flag}"));
        let help = arg.get_help().expect("a help line").to_string();
        assert!(
            help.contains(limit.as_str()),
            "`elastoss {name} --help`: {flag} does not show its limit {limit}: {help}"
        );
        let shown = String::from_utf8(run(&[name.as_str(), "--help"]).stdout).unwrap();
        assert!(
            shown.contains(limit.as_str()),
            "{name} --help shows {limit}"
        );
        // The refusal: one line naming the flag and the limit, exit 2, nothing written.
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let refused = run(&args);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{args:?}: {stderr}");
        let line = stderr.trim_end();
        assert!(!line.contains('\n'), "{args:?}: not one line: {stderr}");
        assert!(
            line.starts_with(&format!("elastoss: {flag}: ")) && line.contains(limit.as_str()),
            "{args:?}: the refusal names {flag} and its limit {limit}: {line}"
        );
        let now: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(now, before, "{args:?} wrote something");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
