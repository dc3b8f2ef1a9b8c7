//! Tests of the amortised inverse (goal -> tau network): file, bounds, learning, warm start.

use elastoss::model::{
    train_inverse, Direction, EpochProgress, InverseModel, InverseRows, Metrics, Model, Predictor,
    TrainConfig, TrainedOn,
};
use elastoss::solve::goal::{warm_start_from_inverse, GoalSolver, SolveOptions};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::sync::atomic::AtomicBool;

/// An invertible map from a 2-D goal to 6 bounded values, smooth enough for a small network.
fn tiny_inverse_problem(n: usize, seed: u64) -> (Vec<[f64; 2]>, Vec<[f64; 6]>) {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let g: [f64; 2] = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let tau = [
                0.4 * g[0],
                0.4 * g[1],
                0.3 * (1.5 * g[0]).sin(),
                0.2 * g[0] * g[1],
                0.3 * (g[1] - 0.5 * g[0]).tanh(),
                -0.25 * g[1],
            ];
            (g, tau)
        })
        .unzip()
}

fn tiny_inverse(max_epochs: usize) -> (InverseModel, Vec<f64>) {
    let (goals, taus) = tiny_inverse_problem(2000, 1);
    let config = TrainConfig {
        units: 32,
        activation: "tanh".parse().unwrap(),
        max_epochs,
        patience: max_epochs,
        ..TrainConfig::default()
    };
    let mut losses = Vec::new();
    let mut model = train_inverse(
        &goals,
        &taus,
        0.5,
        InverseRows::All,
        &config,
        &mut |p: &EpochProgress| losses.push(p.validation_loss),
        &AtomicBool::new(false),
    )
    .unwrap();
    model.trained_on = Some(TrainedOn {
        data: "synthetic".into(),
        checksum: "none".into(),
        ..TrainedOn::default()
    });
    model.metrics = Some(Metrics {
        test_mean_mm: 1.0,
        test_max_mm: 2.0,
    });
    (model, losses)
}

#[test]
fn learns_a_tiny_invertible_problem() {
    let (model, losses) = tiny_inverse(300);
    // Held-out goals: the targets span up to 0.8, so 0.02 means the map was learned (the
    // first epoch is far off, checked so the test cannot pass on an untrained network).
    let (goals, taus) = tiny_inverse_problem(300, 7);
    let worst = goals
        .iter()
        .zip(&taus)
        .map(|(g, t)| {
            let p = model.predict(*g);
            p.iter()
                .zip(t)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(losses[0] > 10.0 * losses.last().unwrap(), "{losses:?}");
    assert!(worst < 0.02, "worst held-out tau error {worst}");
}

#[test]
fn inverse_file_round_trips_and_directions_are_kept_apart() {
    let (model, _) = tiny_inverse(5);
    let dir = std::env::temp_dir().join(format!("elastoss-inverse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("inverse.json");
    model.save(&path).unwrap();
    let back = InverseModel::load(&path).unwrap();
    assert_eq!(back, model);
    for g in [[0.1, -0.3], [2.0, 5.0]] {
        assert_eq!(
            back.predict(g).map(f64::to_bits),
            model.predict(g).map(f64::to_bits)
        );
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "elastoss-mlp/1");
    assert_eq!(v["direction"], Direction::Inverse.name());
    assert_eq!(
        (v["inputs"].as_u64(), v["outputs"].as_u64()),
        (Some(2), Some(6))
    );
    // An inverse file is not a direct model, and the other way round; both say why.
    let e = Model::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("direction") && e.contains("inverse model"),
        "{e}"
    );
    let e = InverseModel::from_json(elastoss::model::SHIPPED_MODEL_JSON)
        .unwrap_err()
        .to_string();
    assert!(e.contains("direction") && e.contains("direct model"), "{e}");
    // The direct file of the spec (no direction field) still loads as a direct model.
    assert!(!elastoss::model::SHIPPED_MODEL_JSON.contains("\"direction\""));
    Model::shipped();
    let bad = text.replace("\"output_bound\":0.5", "\"output_bound\":-1");
    let e = InverseModel::from_json(&bad).unwrap_err().to_string();
    assert!(e.starts_with("output_bound:"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_shipped_inverse_file_is_saved_back_byte_for_byte() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/inverse.json");
    let dir = std::env::temp_dir().join(format!("elastoss-inverse-shipped-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("inverse.json");
    InverseModel::load(&path).unwrap().save(&out).unwrap();
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&path).unwrap(),
        "load then save changed assets/inverse.json"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_inverse_files_are_refused_with_the_json_path_and_reason() {
    let good: serde_json::Value =
        serde_json::from_str(elastoss::model::SHIPPED_INVERSE_JSON).unwrap();
    type Mutation = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Mutation, &str)> = vec![
        (
            "wrong type",
            Box::new(|v| v["rows"]["cell_m"] = "x".into()),
            "rows.cell_m: invalid type: string \"x\", expected f64",
        ),
        (
            "unknown rows",
            Box::new(|v| v["rows"]["kind"] = "some".into()),
            "rows.kind: unknown \"some\" (expected all or canonical)",
        ),
        (
            "canonical without a cell",
            Box::new(|v| {
                v["rows"].as_object_mut().unwrap().remove("cell_m");
            }),
            "rows.cell_m: missing",
        ),
        (
            "no bound",
            Box::new(|v| {
                v.as_object_mut().unwrap().remove("output_bound");
            }),
            "output_bound: missing",
        ),
        (
            "zero bound",
            Box::new(|v| v["output_bound"] = 0.0.into()),
            "output_bound: must be a finite number > 0, got 0",
        ),
        (
            "inputs",
            Box::new(|v| v["inputs"] = 12.into()),
            "inputs: expected 2, got 12",
        ),
        (
            "output rows",
            Box::new(|v| {
                v["layers"][1]["weights"].as_array_mut().unwrap().pop();
            }),
            "layers[1].weights: expected 6 rows, got 5",
        ),
        (
            "unknown direction",
            Box::new(|v| v["direction"] = "sideways".into()),
            "direction: unknown \"sideways\" (expected direct, inverse or release)",
        ),
        (
            "no direction: a direct model",
            Box::new(|v| {
                v.as_object_mut().unwrap().remove("direction");
            }),
            "direction: this file is a direct model (actuation -> landing), expected an inverse model (goal -> tau)",
        ),
    ];
    for (name, mutate, expected) in cases {
        let mut v = good.clone();
        mutate(&mut v);
        let e = InverseModel::from_json(&v.to_string())
            .unwrap_err()
            .to_string();
        assert_eq!(e, expected, "{name}");
    }
}

#[test]
fn outputs_are_clamped_to_the_bound() {
    let (mut model, _) = tiny_inverse(5);
    // Far outside the training goals the linear output layer extrapolates past the bound.
    model.output.bias = vec![50.0, -50.0, 0.0, 50.0, -50.0, 0.0];
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..200 {
        let g = [rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)];
        let tau = model.predict(g);
        assert!(tau.iter().all(|v| v.abs() <= 0.5), "{tau:?} at {g:?}");
        assert_eq!((tau[0], tau[1]), (0.5, -0.5));
    }
    let shipped = InverseModel::shipped();
    for _ in 0..200 {
        let g = [rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0)];
        let bound = shipped.output_bound;
        assert!(shipped.predict(g).iter().all(|v| v.abs() <= bound));
    }
}

#[test]
fn the_solver_starts_from_the_inverse_and_stays_deterministic() {
    let model = Model::shipped();
    let predictor = Predictor::new(&model);
    let inverse = InverseModel::shipped();
    let options = SolveOptions::default();
    let mut cold = GoalSolver::new(&predictor, 0.5, &options).unwrap();
    let mut warm = GoalSolver::new(&predictor, 0.5, &options)
        .unwrap()
        .with_inverse(&inverse);
    let mut again = GoalSolver::new(&predictor, 0.5, &options)
        .unwrap()
        .with_inverse(&inverse);
    let mut rng = StdRng::seed_from_u64(5);
    let (mut cold_evaluations, mut warm_evaluations) = (0, 0);
    for _ in 0..60 {
        let goal = [rng.random_range(-0.9..0.9), rng.random_range(-0.9..0.9)];
        let start = warm_start_from_inverse(&inverse, goal);
        let w = warm.solve(goal, &[]).unwrap();
        // with_inverse is the same as passing the inverse's tau as the start, bit for bit.
        let explicit = cold.solve(goal, &[start]).unwrap();
        assert_eq!(w.tau.map(f64::to_bits), explicit.tau.map(f64::to_bits));
        assert_eq!(w.evaluations, explicit.evaluations);
        let w2 = again.solve(goal, &[]).unwrap();
        assert_eq!(w.tau.map(f64::to_bits), w2.tau.map(f64::to_bits));
        let c = cold.solve(goal, &[]).unwrap();
        cold_evaluations += c.evaluations;
        warm_evaluations += w.evaluations;
        // Both reach the goal on the model (1 um tolerance; 10 um allowed for goals the
        // model cannot quite reach).
        assert!(
            w.predicted_miss_m < 1e-5 && c.predicted_miss_m < 1e-5,
            "{goal:?}"
        );
    }
    // Starting near a solution costs fewer model evaluations in all.
    assert!(
        warm_evaluations < cold_evaluations,
        "warm {warm_evaluations} vs cold {cold_evaluations} evaluations"
    );
}
