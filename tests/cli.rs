//! The command line: results, and one-line refusals that name the flag.

use std::process::Command;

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

/// A refusal: non-zero exit, nothing on stdout, one line on stderr containing `expected`.
fn assert_refused(args: &[&str], expected: &str) {
    let (ok, stdout, stderr) = elastoss(args);
    assert!(!ok, "{args:?} should fail");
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
