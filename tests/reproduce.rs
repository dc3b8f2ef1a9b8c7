//! `elastoss reproduce`: the whole experiment on a tiny grid (the fast test scenario, 2 levels =
//! 64 throws, few epochs and goals), its report against the stages' own JSON outputs, and the
//! reuse of finished stages.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn reproduce(out: &Path, goals: &str) -> Value {
    let output = Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args([
            "reproduce",
            "--quick",
            "--scenario",
            "tests/data/fast.json",
            "--levels",
            "0.5,-0.5",
            "--max-epochs",
            "15",
            "--goals",
            goals,
            "--threads",
            "2",
            "--json",
            "--out",
        ])
        .arg(out)
        .env("ELASTOSS_QUIET", "1")
        .output()
        .expect("the binary runs");
    assert!(
        output.status.success(),
        "reproduce failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("--json prints JSON")
}

fn read_json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).expect("stage output exists")).expect("JSON")
}

fn reused(summary: &Value) -> Vec<(String, bool)> {
    summary["stages"]
        .as_array()
        .expect("stages")
        .iter()
        .map(|s| {
            (
                s["name"].as_str().unwrap().to_string(),
                s["reused"].as_bool().unwrap(),
            )
        })
        .collect()
}

#[test]
fn quick_run_writes_a_report_whose_numbers_are_the_stages_outputs_and_reuses_stages() {
    let dir = std::env::temp_dir().join(format!("elastoss-reproduce-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let first = reproduce(&dir, "12");
    assert_eq!(
        reused(&first),
        [
            ("dataset".into(), false),
            ("workspace".into(), false),
            ("sweep".into(), false),
            ("ensemble".into(), false),
            ("inverse".into(), false),
            ("evaluate".into(), false)
        ]
    );
    for figure in [
        "workspace.png",
        "sweep.png",
        "goals.png",
        "errors.png",
        "refined_errors.png",
        "solve_times.png",
    ] {
        let bytes = std::fs::read(dir.join(figure)).expect("figure written");
        assert!(bytes.starts_with(b"\x89PNG"), "{figure} is a PNG");
        let linked = format!("]({figure})");
        let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
        assert!(report.contains(&linked), "report links {figure}");
    }
    let report = std::fs::read_to_string(dir.join("report.md")).expect("report.md");

    // Workspace figures, as the stage wrote them.
    let workspace = read_json(&dir.join("workspace.json"));
    let d_m = workspace["d_m"].as_f64().unwrap();
    assert!(
        report.contains(&format!("| {d_m:.4} m | 1.256 m |")),
        "d in report"
    );
    let growth = workspace["growth_percent"].as_f64().unwrap();
    assert!(
        report.contains(&format!("| {growth:.1} % |")),
        "growth in report"
    );

    // Every configuration's row.
    let sweep = read_json(&dir.join("sweep.json"));
    let sweep = sweep.as_array().expect("a list");
    assert_eq!(sweep.len(), 12);
    for row in sweep {
        let line = format!(
            "| {} | {:.3} | {:.3} | {} |",
            row["configuration"].as_str().unwrap(),
            row["test_mean_mm"].as_f64().unwrap(),
            row["test_max_mm"].as_f64().unwrap(),
            row["epochs"]
        );
        assert!(report.contains(&line), "sweep row {line} in report");
    }
    let best = sweep
        .iter()
        .min_by(|a, b| {
            a["test_mean_mm"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["test_mean_mm"].as_f64().unwrap())
        })
        .unwrap();
    let model = read_json(&dir.join("model.json"));
    let metrics_mean = model["metrics"]["test_mean_mm"].as_f64();
    assert_eq!(
        metrics_mean,
        best["test_mean_mm"].as_f64(),
        "model.json is the best configuration"
    );
    // The goals are thrown with the best configuration's ensemble (--quick: 2 members), one
    // network of twice the units, whose test errors the report gives.
    let ensemble = read_json(&dir.join("ensemble.json"));
    let units = |m: &Value| m["layers"][0]["weights"].as_array().unwrap().len();
    assert_eq!(units(&ensemble), 2 * units(&model));
    assert_eq!(ensemble["training"]["members"], 2);
    assert_eq!(
        ensemble["training"]["activation"],
        model["training"]["activation"]
    );
    let ensemble_mean = ensemble["metrics"]["test_mean_mm"].as_f64().unwrap();
    assert!(
        report.contains(&format!("test mean {ensemble_mean:.3} mm")),
        "ensemble's test error in report"
    );
    assert_eq!(
        read_json(&dir.join("report.json"))["final_model"]["file"],
        "ensemble.json"
    );

    // Table 2, open loop and refined, and the solve times.
    let evaluation = read_json(&dir.join("evaluation.json"));
    assert_eq!(evaluation["goals"].as_array().unwrap().len(), 12);
    for (key, table) in [
        ("categories", "### Open loop"),
        ("refined_categories", "### Refined"),
    ] {
        let all = &evaluation[key]["all"];
        let line = format!(
            "| all | {} | {:.3} | {:.4} | {:.3} | {:.4} |",
            all["throws"],
            all["max_mm"].as_f64().unwrap(),
            all["max_percent"].as_f64().unwrap(),
            all["mean_mm"].as_f64().unwrap(),
            all["mean_percent"].as_f64().unwrap()
        );
        let section = &report[report.find(table).expect("table section")..];
        assert!(section.contains(&line), "{key}: {line} in report");
    }
    let inverse = &evaluation["inverse"];
    for (key, table) in [
        ("categories", "inverse alone"),
        ("warm_categories", "warm-started"),
    ] {
        let all = &inverse[key]["all"];
        let line = format!(
            "| all | {} | {:.3} | {:.4} |",
            all["throws"],
            all["max_mm"].as_f64().unwrap(),
            all["max_percent"].as_f64().unwrap()
        );
        let section = &report[report.find(table).expect("inverse section")..];
        assert!(section.contains(&line), "inverse {key}: {line} in report");
    }
    let median = evaluation["solve_ms_median"].as_f64().unwrap();
    assert!(report.contains(&format!("median {median:.4} ms")));

    // A second run reuses every stage and gives the same report numbers; more goals recompute
    // only the evaluation.
    let report_json = read_json(&dir.join("report.json"));
    let second = reproduce(&dir, "12");
    assert!(reused(&second).iter().all(|(_, r)| *r), "{second}");
    let again = read_json(&dir.join("report.json"));
    assert_eq!(again["evaluation"], report_json["evaluation"]);
    assert_eq!(
        report_json["evaluation"]["categories"],
        evaluation["categories"]
    );
    assert_eq!(report_json["evaluation"]["goal_count"], 12);
    assert_eq!(again["sweep"], report_json["sweep"]);
    let third = reproduce(&dir, "13");
    assert_eq!(
        reused(&third),
        [
            ("dataset".into(), true),
            ("workspace".into(), true),
            ("sweep".into(), true),
            ("ensemble".into(), true),
            ("inverse".into(), true),
            ("evaluate".into(), false)
        ]
    );
    assert_eq!(
        read_json(&dir.join("evaluation.json"))["goals"]
            .as_array()
            .unwrap()
            .len(),
        13
    );

    // A changed output is not trusted: the stage runs again, and the ones after it.
    std::fs::write(dir.join("ensemble.json"), b"{}").unwrap();
    let fourth = reproduce(&dir, "13");
    assert_eq!(reused(&fourth)[2], ("sweep".into(), true));
    assert_eq!(reused(&fourth)[3], ("ensemble".into(), false));
    std::fs::write(dir.join("model.json"), b"{}").unwrap();
    let fifth = reproduce(&dir, "13");
    assert_eq!(reused(&fifth)[2], ("sweep".into(), false));
    let _ = std::fs::remove_dir_all(&dir);
}
