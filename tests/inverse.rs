//! The inverse end to end on a small grid: a model trained here, goals solved on it, thrown in
//! the simulator and refined; unreachable and malformed goals refused clearly.

use elastoss::actuation::Actuation;
use elastoss::dataset::workspace::ReachableRegion;
use elastoss::dataset::{self, Dataset, GenerateOptions, RowParts};
use elastoss::model::{fit, Predictor, TrainConfig};
use elastoss::scenario::Scenario;
use elastoss::solve::aim::Thrower;
use elastoss::solve::evaluate::{evaluate, EvaluateOptions};
use elastoss::solve::goal::{miss_m, refine, GoalSolver, SolveOptions};
use elastoss::throw::{throw, Extent, SimulatedArm};
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

const FAST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fast.json");

fn fast() -> Scenario {
    Scenario::load(FAST.as_ref()).unwrap()
}

/// A 4^6 grid on the fast scenario and a model trained on it (once for all tests), saved.
fn trained() -> &'static (Dataset, PathBuf) {
    static TRAINED: OnceLock<(Dataset, PathBuf)> = OnceLock::new();
    TRAINED.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("elastoss-inverse-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("grid.csv");
        let options = GenerateOptions {
            replace: false,
            out: out.clone(),
            levels: vec![0.5, 0.17, -0.17, -0.5],
            shard: None,
            resume: false,
            threads: 2,
        };
        dataset::generate(&fast(), &options, &AtomicBool::new(false)).unwrap();
        let data = Dataset::load(&out).unwrap();
        let config = TrainConfig {
            max_epochs: 300,
            ..TrainConfig::default()
        };
        let model = fit(&data, &config, &mut |_| {}, &AtomicBool::new(false)).unwrap();
        let path = dir.join("model.json");
        model.save(&path).unwrap();
        (data, path)
    })
}

#[test]
fn solve_reaches_a_goal_that_a_known_actuation_lands_on() {
    let (data, model_path) = trained();
    let model = elastoss::model::Model::load(model_path).unwrap();
    let predictor = Predictor::new(&model);
    let scenario = fast();
    let region = ReachableRegion::of_dataset(data).unwrap();
    let mut solver = GoalSolver::new(&predictor, 0.5, &SolveOptions::default()).unwrap();
    // A throw off the grid: its landing is reachable by construction.
    let known = [0.3, -0.2, 0.1, 0.25, 0.4, -0.35];
    let goal_point = throw(&scenario, &Actuation::mirrored(known), Extent::ToRelease)
        .unwrap()
        .landing_point_m;
    let goal = [goal_point[0], goal_point[1]];
    assert!(region.contains(goal));
    let solution = solver.solve(goal, &[]).unwrap();
    assert!(
        solution.predicted_miss_m < 1e-6,
        "the model's own miss: {}",
        solution.predicted_miss_m
    );
    assert!(solution.tau.iter().all(|t| t.abs() <= 0.5));
    let outcome = throw(
        &scenario,
        &Actuation::mirrored(solution.tau),
        Extent::ToRelease,
    )
    .unwrap();
    let open = miss_m(&outcome, goal);
    // Open loop, the miss is the model's error: a few per cent of d on this coarse grid.
    assert!(
        open < 0.05 * region.d_m,
        "open-loop miss {open} m, d = {} m",
        region.d_m
    );
    let refined = refine(
        &mut SimulatedArm::new(&scenario),
        &mut solver,
        goal,
        solution.tau,
        &outcome,
        1e-4 * region.d_m,
        16,
    )
    .unwrap();
    eprintln!(
        "open loop {:.3} mm, refined {:.5} mm in {} throws",
        1e3 * open,
        1e3 * refined.miss_m,
        refined.throws
    );
    assert!(
        refined.miss_m < 1e-4 * region.d_m,
        "refined miss {} m",
        refined.miss_m
    );
    let check = throw(
        &scenario,
        &Actuation::mirrored(refined.tau),
        Extent::ToRelease,
    )
    .unwrap();
    assert_eq!(
        check.landing_point_m, refined.landing,
        "the refined landing is a real throw's"
    );
}

#[test]
fn evaluation_counts_categories_and_is_deterministic_by_seed() {
    let (data, model_path) = trained();
    let model = elastoss::model::Model::load(model_path).unwrap();
    let region = ReachableRegion::of_dataset(data).unwrap();
    let thrower = Thrower::new(fast(), model, None, Some(region)).unwrap();
    let options = EvaluateOptions {
        goals: 24,
        seed: 7,
        refine: true,
        threads: 2,
        ..EvaluateOptions::default()
    };
    let stop = AtomicBool::new(false);
    let a = evaluate(&thrower, &options, &stop).unwrap();
    let b = evaluate(
        &thrower,
        &EvaluateOptions {
            threads: 1,
            ..options.clone()
        },
        &stop,
    )
    .unwrap();
    let goals = |e: &elastoss::solve::evaluate::Evaluation| {
        e.goals
            .iter()
            .map(|g| (g.goal, g.tau, g.landing))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        goals(&a),
        goals(&b),
        "same seed, same goals and answers, whatever the threads"
    );
    let all = a.categories["all"];
    assert_eq!(all.throws, 24);
    assert_eq!(
        a.categories["A"].throws + a.categories["B"].throws + a.categories["C"].throws,
        24
    );
    for g in &a.goals {
        let r = g.goal[0].hypot(g.goal[1]);
        let expected = if r < 0.5 * a.d_m {
            'A'
        } else if r < a.d_m {
            'B'
        } else {
            'C'
        };
        assert_eq!(g.category, expected);
        assert!(thrower.region.contains(g.goal));
        assert!(
            g.refined_error_mm.unwrap() <= g.error_mm + 1e-12,
            "refinement never makes a throw worse"
        );
    }
    let mean: f64 = a.goals.iter().map(|g| g.error_mm).sum::<f64>() / 24.0;
    assert!((all.mean_mm - mean).abs() < 1e-9);
    assert!((all.mean_percent - 100.0 * mean / (1e3 * a.d_m)).abs() < 1e-9);
}

#[test]
fn unreachable_and_malformed_goals_are_refused_clearly() {
    let (_, model_path) = trained();
    let model = model_path.to_str().unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(args)
            .output()
            .unwrap()
    };
    let out = run(&[
        "solve",
        "--model",
        model,
        "--scenario",
        FAST,
        "--target",
        "5,5",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains(
            "--target: (5, 5) is outside the reachable workspace; the nearest reachable point is ("
        ),
        "{stderr}"
    );
    assert!(stderr.contains("add --throw-nearest"), "{stderr}");
    let out = run(&[
        "solve",
        "--model",
        model,
        "--scenario",
        FAST,
        "--target",
        "5,5",
        "--throw-nearest",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let goal: Vec<f64> = serde_json::from_value(json["goal"].clone()).unwrap();
    assert!(
        goal[0] < 5.0 && goal[1] < 5.0,
        "it threw at the nearest reachable point {goal:?}"
    );
    for (target, expected) in [
        ("1", "--target: expected x,y"),
        ("1,2,3,4", "--target: expected x,y"),
        ("a,1", "--target: 'a' is not a finite number"),
        ("inf,1", "--target: 'inf' is not a finite number"),
    ] {
        let out = run(&[
            "solve",
            "--model",
            model,
            "--scenario",
            FAST,
            "--target",
            target,
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(expected),
            "{target}: {stderr}"
        );
        assert_eq!(stderr.lines().count(), 1);
    }
    let out = run(&["solve", "--model", "missing.json", "--target", "0,0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read missing.json"));
}

#[test]
fn the_region_holds_the_landings_inside_the_rim_and_nothing_far_past_it() {
    // The region is the strict closing of the landings: the landings inside it are covered,
    // a landing on the rim may fall outside (nothing is known past it), and every covered
    // cell lies within the closing radius of a landing.
    let (data, _) = trained();
    let region = ReachableRegion::of_dataset(data).unwrap();
    let landings: Vec<[f64; 2]> = data
        .rows
        .iter()
        .map(|r| [r.landing()[0], r.landing()[1]])
        .collect();
    let inside = landings.iter().filter(|&&p| region.contains(p)).count();
    assert!(
        inside * 10 >= landings.len() * 7,
        "{inside} of {} landings inside",
        landings.len()
    );
    for goal in region.sample(
        200,
        &mut <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(3),
    ) {
        let nearest = landings
            .iter()
            .map(|p| (p[0] - goal[0]).hypot(p[1] - goal[1]))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= region.closing_m + region.cell_m,
            "goal {goal:?}: {nearest} m"
        );
    }
    assert!(!region.contains([10.0, 0.0]));
}

/// The amortised inverse end to end through the command line: `train --inverse` on the small
/// grid, then `evaluate --inverse` and `solve --inverse` with it.
#[test]
fn inverse_model_trains_and_warm_starts_from_the_command_line() {
    let (data, model_path) = trained();
    let model = model_path.to_str().unwrap();
    let data_path = data.path.to_str().unwrap();
    let inverse_path = model_path.with_file_name("inverse.json");
    let inverse = inverse_path.to_str().unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let trained = run(&[
        "train",
        "--inverse",
        "--data",
        data_path,
        "--model",
        model,
        "--scenario",
        FAST,
        "--out",
        inverse,
        "--max-epochs",
        "200",
        "--rows",
        "all",
        "--json",
    ]);
    assert_eq!(trained["direction"], "inverse");
    let loaded = elastoss::model::InverseModel::load(&inverse_path).unwrap();
    assert_eq!(loaded.rows, elastoss::model::InverseRows::All);
    let evaluation = run(&[
        "evaluate",
        "--model",
        model,
        "--scenario",
        FAST,
        "--data",
        data_path,
        "--goals",
        "30",
        "--seed",
        "2",
        "--inverse",
        inverse,
        "--threads",
        "1",
        "--json",
    ]);
    let inv = &evaluation["inverse"];
    assert_eq!(inv["categories"]["all"]["throws"], 30);
    assert_eq!(inv["warm_categories"]["all"]["throws"], 30);
    let alone = inv["categories"]["all"]["mean_mm"].as_f64().unwrap();
    let warm = inv["warm_categories"]["all"]["mean_mm"].as_f64().unwrap();
    let cold = evaluation["categories"]["all"]["mean_mm"].as_f64().unwrap();
    eprintln!("inverse alone {alone:.1} mm, warm-started {warm:.2} mm, cold {cold:.2} mm");
    // The search on the model removes the inverse's own error: the warm-started throws are as
    // good as the cold-started ones (both limited by the same model; 25 % slack for the goals
    // where the two searches end on different solutions) and better than the inverse alone.
    assert!(warm < alone, "warm {warm} mm vs inverse alone {alone} mm");
    assert!(warm < 1.25 * cold + 0.5, "warm {warm} mm vs cold {cold} mm");
    let solved = run(&[
        "solve",
        "--model",
        model,
        "--scenario",
        FAST,
        "--target",
        &format!("{},{}", evaluation_goal(data).0, evaluation_goal(data).1),
        "--inverse",
        inverse,
        "--json",
    ]);
    assert!(solved["inverse"]["error_mm"].as_f64().unwrap().is_finite());
    // The search started at the inverse's tau and ended on the model's solution: no worse
    // than that start, but for 1 mm of model error either way.
    assert!(
        solved["error_mm"].as_f64().unwrap()
            < solved["inverse"]["error_mm"].as_f64().unwrap() + 1.0
    );
}

/// A goal inside the grid's landings: the landing of its middle row.
fn evaluation_goal(data: &Dataset) -> (f64, f64) {
    let l = data.rows[data.rows.len() / 2].landing();
    (l[0], l[1])
}

/// Training takes the arm from the dataset's sidecar into the model file.
#[test]
fn the_trained_model_file_records_its_arm() {
    let (data, model_path) = trained();
    let model = elastoss::model::Model::load(model_path).unwrap();
    assert_eq!(model.arm(), Some(&fast()));
    assert_eq!(
        model.trained_on.as_ref().unwrap().scenario_digest,
        Some(fast().digest())
    );
    assert_eq!(
        data.sidecar.as_ref().unwrap().scenario,
        fast(),
        "the sidecar is where it comes from"
    );
}
