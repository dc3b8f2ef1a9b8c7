//! `learn`: a thrower for an arm in one call, on a tiny grid of the fast test scenario: the
//! folder's files, the model's arm, resuming and reusing, and a folder of another arm refused.

use elastoss::dataset::RowParts;
use elastoss::learn::{grid_levels, learn, LearnOptions};
use elastoss::model::{Model, TrainConfig};
use elastoss::scenario::Scenario;
use elastoss::ErrorKind;
use std::sync::atomic::AtomicBool;

const FAST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fast.json");

fn options(scenario: &Scenario, out: std::path::PathBuf) -> LearnOptions {
    let mut options = LearnOptions::new(scenario, out, 2);
    // 3^6 = 729 throws, a short training, a few check goals: seconds, not minutes.
    options.levels = vec![0.5, 0.0, -0.5];
    options.config = TrainConfig {
        max_epochs: 40,
        members: 2,
        ..options.config
    };
    options.check_goals = 12;
    options.aimed_throws = 80;
    options
}

#[test]
fn learn_makes_a_thrower_that_knows_its_arm_and_reuses_its_stages() {
    let scenario = Scenario::load(FAST.as_ref()).unwrap();
    let dir = std::env::temp_dir().join(format!("elastoss-learn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stop = AtomicBool::new(false);
    let first = learn(&scenario, &options(&scenario, dir.clone()), &stop).unwrap();
    for file in [
        "data.csv",
        "model.json",
        "inverse.json",
        "pilot.json",
        "aimed.csv",
        "check.json",
        "report.md",
        "report.json",
        "manifest.json",
        "arm.json",
    ] {
        assert!(dir.join(file).is_file(), "{file} missing");
    }
    assert_eq!(first.model, dir.join("model.json"));
    assert_eq!(first.dataset_rows, 729);
    assert!(first.stages.iter().all(|s| !s.reused));
    let model = Model::load(&first.model).unwrap();
    assert_eq!(model.arm(), Some(&scenario), "the thrower knows its arm");
    // The aimed throws are trained on with the grid; the workspace is the grid's alone.
    let trained_on = model.trained_on.as_ref().unwrap();
    let aimed = trained_on
        .aimed
        .as_ref()
        .expect("the aimed throws are recorded");
    assert_eq!((aimed.rows, first.aimed_throws), (80, 80));
    let grid = elastoss::dataset::Dataset::load(&dir.join("data.csv")).unwrap();
    assert_eq!(trained_on.checksum, grid.checksum);
    assert_eq!(
        model.workspace.as_ref(),
        Some(&elastoss::dataset::workspace::ReachableRegion::of_dataset(&grid).unwrap()),
        "and the grid's workspace"
    );
    let thrown = elastoss::dataset::Dataset::load(&dir.join("aimed.csv")).unwrap();
    assert_eq!(thrown.checksum, aimed.checksum);
    let [mean, max] = first.aimed_miss_mm.unwrap();
    assert!(mean > 0.0 && mean <= max && max.is_finite());
    let first_aimed = thrown.rows[0];
    assert_eq!(
        elastoss::dataset::simulate_row(&scenario, first_aimed.tau()).unwrap(),
        first_aimed,
        "an aimed row is the throw of its actuation"
    );
    let inverse = elastoss::model::InverseModel::load(&dir.join("inverse.json")).unwrap();
    assert!(
        inverse.metrics.unwrap().test_mean_mm > 0.0,
        "the inverse is checked by throwing"
    );
    assert_eq!(first.check_goals, 12);
    for stats in [&first.open_loop_categories, &first.refined_categories] {
        assert_eq!(stats["all"].throws, 12);
        assert!(stats["all"].mean_mm.is_finite());
    }
    assert!(
        first.refined_categories["all"].max_mm <= first.open_loop_categories["all"].max_mm,
        "refinement never makes a throw worse"
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("fast-test") && report.contains("refined on the simulator"));

    // Every command takes the thrower with its own arm: no --scenario needed, another refused.
    let check: elastoss::solve::evaluate::Evaluation =
        serde_json::from_slice(&std::fs::read(dir.join("check.json")).unwrap()).unwrap();
    let goal = check.goals[0].goal;
    let solve = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(["solve", "--model", first.model.to_str().unwrap(), "--json"])
            .arg(format!("--target={},{}", goal[0], goal[1]))
            .args(extra)
            .output()
            .unwrap()
    };
    let own = solve(&[]);
    let stderr = String::from_utf8_lossy(&own.stderr);
    assert!(own.status.success(), "{stderr}");
    assert!(!stderr.contains("note"), "the arm is recorded: {stderr}");
    let json: serde_json::Value = serde_json::from_slice(&own.stdout).unwrap();
    // (The tiny grid's model is rough: the point is the arm, not the accuracy.)
    assert!(json["error_mm"].as_f64().unwrap().is_finite());
    assert_eq!(json["goal"][0].as_f64(), Some(goal[0]));
    let other = solve(&["--scenario", "paper"]);
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert_eq!(other.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr
            .contains("--scenario: 'paper' is not the arm the model was trained for ('fast-test')")
            && stderr.contains("rod.elements: 10 vs 50"),
        "{stderr}"
    );

    // The same call again reuses every stage and gives the same thrower.
    let second = learn(&scenario, &options(&scenario, dir.clone()), &stop).unwrap();
    assert!(
        second.stages.iter().all(|s| s.reused),
        "{:?}",
        second.stages
    );
    assert_eq!(Model::load(&second.model).unwrap(), model);

    // Another arm in the same folder is refused (the thrower would be lost) unless forced.
    let mut other = scenario.clone();
    other.rod.damping_per_s *= 1.25;
    let refused = learn(&other, &options(&other, dir.clone()), &stop).unwrap_err();
    assert_eq!(refused.kind(), ErrorKind::Exists);
    assert!(
        refused.to_string().contains("holds a thrower for the arm"),
        "{refused}"
    );
    assert_eq!(Model::load(&dir.join("model.json")).unwrap(), model, "kept");

    // Resuming needs something to resume; a folder of other files is not taken over.
    let empty = dir.with_extension("empty");
    let _ = std::fs::remove_dir_all(&empty);
    let mut resume = options(&scenario, empty.clone());
    resume.resume = true;
    assert!(learn(&scenario, &resume, &stop)
        .unwrap_err()
        .to_string()
        .contains("no earlier run to resume"));
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::write(empty.join("notes.txt"), "mine").unwrap();
    let occupied = learn(&scenario, &options(&scenario, empty.clone()), &stop).unwrap_err();
    assert_eq!(occupied.kind(), ErrorKind::Exists);
    assert_eq!(
        std::fs::read_to_string(empty.join("notes.txt")).unwrap(),
        "mine"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn the_default_grid_is_the_papers_spacing_scaled_to_the_arms_bound() {
    assert_eq!(grid_levels(0.5), elastoss::dataset::PAPER_LEVELS.to_vec());
    let wide = grid_levels(0.8);
    assert_eq!(wide.len(), 6);
    assert!((wide[0] - 0.8).abs() < 1e-15 && (wide[5] + 0.8).abs() < 1e-15);
    assert!((wide[2] - 0.16).abs() < 1e-15);
}

/// A grid or a check the library refuses is refused before the folder is claimed: the
/// folder stays absent.
#[test]
fn bad_grids_and_checks_are_refused_before_the_folder_is_claimed() {
    let scenario = Scenario::load(FAST.as_ref()).unwrap();
    let dir = std::env::temp_dir().join(format!("elastoss-learn-bad-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stop = AtomicBool::new(false);
    let bound = scenario.actuation.tau_bound;
    type Change = Box<dyn Fn(&mut LearnOptions)>;
    let cases: [(&str, Change); 4] = [
        ("levels", Box::new(|o| o.levels = vec![0.5, 0.5])),
        (
            "levels",
            Box::new(move |o| o.levels = vec![2.0 * bound, 0.0]),
        ),
        (
            "levels",
            Box::new(|o| o.levels = (0..17).map(|k| k as f64 / 40.0).collect()),
        ),
        (
            "check goals",
            Box::new(|o| o.check_goals = elastoss::solve::evaluate::MAX_GOALS + 1),
        ),
    ];
    for (field, change) in cases {
        let mut bad = options(&scenario, dir.clone());
        change(&mut bad);
        let err = learn(&scenario, &bad, &stop).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Invalid, "{err}");
        assert!(err.to_string().contains(field), "{err}");
        assert!(!dir.exists(), "{err}: the folder was claimed");
    }
}

/// `learn` with the release stage: `DIR/release.json` beside the model, which `solve --model
/// DIR/model.json` then aims at a point above the ground with (refined on the arm).
#[test]
fn learn_with_the_release_stage_throws_at_heights() {
    let scenario = Scenario::load(FAST.as_ref()).unwrap();
    let dir = std::env::temp_dir().join(format!("elastoss-learn-release-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut options = options(&scenario, dir.clone());
    options.release = true;
    let report = learn(&scenario, &options, &AtomicBool::new(false)).unwrap();
    assert_eq!(
        report.release.as_deref(),
        Some(dir.join("release.json").as_path())
    );
    let release = elastoss::model::ReleaseModel::load(&dir.join("release.json")).unwrap();
    assert_eq!(release.levels.as_deref(), Some(&[0.5, 0.0, -0.5][..]));
    assert!(report.stages.iter().any(|s| s.name == "release"));
    let check: elastoss::solve::evaluate::Evaluation =
        serde_json::from_slice(&std::fs::read(dir.join("check.json")).unwrap()).unwrap();
    // A point 5 cm up that the release model reaches: where it has one of the check's
    // solutions pass that height, the first inside the workspace there (the tiny grid's model
    // is rough: the point is the pipeline, not the accuracy).
    let z = scenario.ground_z_m + 0.05;
    let thrower = elastoss::solve::aim::Thrower::new(
        scenario.clone(),
        elastoss::model::Model::load(&report.model).unwrap(),
        None,
        None,
    )
    .unwrap()
    .with_release(release.clone());
    let region = thrower.region_at(z).unwrap();
    let goal = check
        .goals
        .iter()
        .filter_map(|g| {
            let state = release.predictor().predict_tau(&g.tau);
            let arrival = elastoss::target::descent_through(
                &elastoss::target::constant_state(&elastoss::model::release_state(&state)),
                scenario.gravity_m_s2,
                z,
            )?;
            Some([arrival[0].value, arrival[1].value])
        })
        .find(|goal| region.contains(*goal))
        .expect("a check solution comes down through the height inside the workspace");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args([
            "solve",
            "--model",
            report.model.to_str().unwrap(),
            "--refine",
            "--json",
        ])
        .arg(format!("--target={},{},{z}", goal[0], goal[1]))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["meeting"]["arrival_m"][2], z, "{json}");
    assert_eq!(json["meeting"]["clear"], true, "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}
