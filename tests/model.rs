//! Tests of the direct model: gradients, learning, file format, normalisation, determinism.

mod common;

use elastoss::dataset::Dataset;
use elastoss::model::{
    fit_with_threads, landing_errors, learning_rate_at, split_rows, train, train_member,
    Activation, Dense, EpochProgress, Model, Normalization, NormalizationKind, Predictor, Split,
    StopReason, TrainConfig, INPUTS,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::Value;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-model-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn no_stop() -> AtomicBool {
    AtomicBool::new(false)
}

fn bits3(v: [f64; 3]) -> [u64; 3] {
    v.map(f64::to_bits)
}

/// A smooth function of 12 independent inputs, for a problem small enough to learn exactly.
fn tiny_problem(n: usize, seed: u64) -> (Vec<[f64; 12]>, Vec<[f64; 3]>) {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let x: [f64; 12] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
            let s: f64 = x
                .iter()
                .enumerate()
                .map(|(i, v)| (i as f64 - 5.5) * v)
                .sum();
            let y = [
                0.8 * (0.3 * s).tanh() + 0.3 * x[0] * x[6],
                (x[1] - x[7]).sin() + 0.2 * x[11],
                4.0,
            ];
            (x, y)
        })
        .unzip()
}

// ---------- inference ----------

#[test]
fn jacobian_matches_central_differences() {
    // Relative tolerance 1e-6 of the Jacobian's largest entry; the step 1e-5 makes the central
    // difference's truncation (~h^2) and rounding (~1e-16 / h) errors both far smaller.
    const H: f64 = 1e-5;
    const REL_TOL: f64 = 1e-6;
    let mut rng = StdRng::seed_from_u64(11);
    for activation in Activation::ALL {
        for units in [64, 128] {
            let model = common::random_model(units, activation, 5 + units as u64);
            let p = Predictor::new(&model);
            for _ in 0..20 {
                let tau: [f64; 6] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
                let (value, jac) = p.predict_with_jacobian(&tau);
                assert_eq!(bits3(value), bits3(p.predict_tau(&tau)));
                let biggest = jac.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(biggest > 1e-3, "{activation}: degenerate Jacobian {jac:?}");
                for j in 0..6 {
                    let (mut up, mut down) = (tau, tau);
                    up[j] += H;
                    down[j] -= H;
                    let (fu, fd) = (p.predict_tau(&up), p.predict_tau(&down));
                    for o in 0..3 {
                        let fd_o = (fu[o] - fd[o]) / (2.0 * H);
                        assert!(
                            (jac[o][j] - fd_o).abs() <= REL_TOL * biggest,
                            "{activation} {units}: d{o}/dtau{j} = {} but finite difference {fd_o}",
                            jac[o][j]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn jacobian_counts_the_run_up_half_of_the_input() {
    // A model that only looks at the run-up inputs: d/dtau must be -d/d(tau_ru).
    let mut model = common::random_model(64, Activation::Tanh, 3);
    for h in 0..64 {
        for i in 6..12 {
            model.hidden.weights[h * INPUTS + i] = 0.0;
        }
    }
    let p = Predictor::new(&model);
    let tau = [0.1, -0.2, 0.3, 0.05, -0.4, 0.25];
    let (_, jac) = p.predict_with_jacobian(&tau);
    let h = 1e-5;
    for j in 0..6 {
        let mut up = Predictor::input_for_tau(&tau);
        let mut down = up;
        up[j] += h;
        down[j] -= h;
        let (fu, fd) = (p.predict(&up), p.predict(&down));
        for o in 0..3 {
            let d_ru = (fu[o] - fd[o]) / (2.0 * h);
            assert!((jac[o][j] + d_ru).abs() < 1e-7, "o {o} j {j}");
        }
    }
}

#[test]
fn predictor_matches_model_predict_bit_for_bit() {
    let mut rng = StdRng::seed_from_u64(2);
    for activation in Activation::ALL {
        let model = common::random_model(64, activation, 9);
        let p = Predictor::new(&model);
        for _ in 0..100 {
            let x: [f64; 12] = std::array::from_fn(|_| rng.random_range(-0.6..0.6));
            assert_eq!(bits3(model.predict(&x)), bits3(p.predict(&x)));
        }
    }
}

#[test]
fn input_for_tau_is_minus_tau_then_tau() {
    let tau = [0.1, 0.2, 0.3, -0.4, -0.5, 0.0];
    let x = Predictor::input_for_tau(&tau);
    assert_eq!(&x[..6], &[-0.1, -0.2, -0.3, 0.4, 0.5, -0.0]);
    assert_eq!(&x[6..], &tau);
}

// ---------- training ----------

/// Trains `config` and returns the model with its validation loss after every epoch.
fn train_recording_losses(
    x: &[[f64; INPUTS]],
    y: &[[f64; 3]],
    config: &TrainConfig,
) -> (Model, Vec<f64>) {
    let mut losses = Vec::new();
    let model = train(
        x,
        y,
        config,
        &mut |p: &EpochProgress| losses.push(p.validation_loss),
        &no_stop(),
    )
    .unwrap();
    (model, losses)
}

#[test]
fn learns_a_tiny_problem_to_near_zero_loss() {
    let (x, y) = tiny_problem(3000, 1);
    let config = TrainConfig {
        max_epochs: 400,
        patience: 400,
        ..TrainConfig::default()
    };
    let (model, losses) = train_recording_losses(&x, &y, &config);
    let info = model.training.as_ref().unwrap();
    assert_eq!(info.epochs, 400);
    assert_eq!(info.stop_reason, StopReason::MaxEpochs);
    assert!(losses[0] > 0.01, "first epoch already at {}", losses[0]);
    assert!(
        info.best_validation_loss < 2e-4,
        "best validation MSE {}",
        info.best_validation_loss
    );
    // Held-out rows: the outputs span about a metre, so a few mm means it was learned.
    let (tx, ty) = tiny_problem(500, 99);
    let rows: Vec<usize> = (0..500).collect();
    let e = landing_errors(&model, &tx, &ty, &rows);
    assert!(e.mean_mm < 10.0, "held-out mean error {} mm", e.mean_mm);
    // The constant output (z = 4) gets scale 1, not NaN, is not trained, and comes out exact.
    assert_eq!(model.output_normalization.scale[2], 1.0);
    assert!(model.output.row(2).iter().all(|&w| w == 0.0) && model.output.bias[2] == 0.0);
    assert!(tx.iter().all(|x| model.predict(x)[2] == 4.0));
}

#[test]
fn same_seed_same_weights_other_seed_other_weights() {
    let (x, y) = common::random_rows(1500, 4);
    for activation in Activation::ALL {
        let config = TrainConfig {
            max_epochs: 15,
            activation,
            normalization: NormalizationKind::Rescaling,
            seed: 42,
            ..TrainConfig::default()
        };
        let a = train(&x, &y, &config, &mut |_| {}, &no_stop()).unwrap();
        let b = train(&x, &y, &config, &mut |_| {}, &no_stop()).unwrap();
        assert_eq!(a.hidden, b.hidden);
        assert_eq!(a.output, b.output);
        assert_eq!(a.input_normalization, b.input_normalization);
        let c = train(
            &x,
            &y,
            &TrainConfig { seed: 43, ..config },
            &mut |_| {},
            &no_stop(),
        )
        .unwrap();
        assert_ne!(a.hidden, c.hidden);
    }
}

#[test]
fn an_ensemble_is_one_network_predicting_the_members_mean() {
    let (x, y) = common::random_rows(1500, 4);
    let config = TrainConfig {
        max_epochs: 20,
        units: 16,
        activation: Activation::Sigmoid,
        normalization: NormalizationKind::Rescaling,
        ..TrainConfig::default()
    };
    let members: Vec<Model> = (0..3)
        .map(|k| train_member(&x, &y, &config, k, &mut |_| {}, &no_stop()).unwrap())
        .collect();
    // Member 0 is `train`'s network; the others start elsewhere but hold out the same rows.
    let single = train(&x, &y, &config, &mut |_| {}, &no_stop()).unwrap();
    assert_eq!(members[0].hidden, single.hidden);
    assert_ne!(members[1].hidden, members[0].hidden);
    let rows = |m: &Model| {
        let t = m.training.as_ref().unwrap();
        (t.train_rows, t.validation_rows)
    };
    assert_eq!(rows(&members[1]), rows(&members[0]));
    let ensemble = Model::average(&members).unwrap();
    assert_eq!(ensemble.units(), 48);
    ensemble.validate().unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..50 {
        let input: [f64; INPUTS] = std::array::from_fn(|_| rng.random_range(-0.5..0.5));
        let mean = members
            .iter()
            .map(|m| m.predict(&input))
            .fold([0.0; 3], |a, p| {
                [a[0] + p[0] / 3.0, a[1] + p[1] / 3.0, a[2] + p[2] / 3.0]
            });
        let got = ensemble.predict(&input);
        for o in 0..3 {
            assert!((got[o] - mean[o]).abs() < 1e-12, "{got:?} vs {mean:?}");
        }
    }
    // The solver's path (the Predictor, mirrored tau) gives the members' mean too.
    let tau = [0.1, -0.2, 0.3, -0.4, 0.25, 0.05];
    let (p, _) = Predictor::new(&ensemble).predict_with_jacobian(&tau);
    let input = Predictor::input_for_tau(&tau);
    let mean_x: f64 = members.iter().map(|m| m.predict(&input)[0]).sum::<f64>() / 3.0;
    assert!((p[0] - mean_x).abs() < 1e-12, "{} vs {mean_x}", p[0]);
    // Members trained on other rows normalise differently: refused, saying why.
    let (x2, y2) = common::random_rows(1500, 9);
    let other = train(&x2, &y2, &config, &mut |_| {}, &no_stop()).unwrap();
    let e = Model::average(&[members[0].clone(), other]).unwrap_err();
    assert!(
        e.to_string().contains("member 1 normalises differently"),
        "{e}"
    );
    assert!(Model::average(&[]).is_err());
}

#[test]
fn the_cosine_schedule_runs_from_the_first_step_to_the_last() {
    let config = TrainConfig {
        learning_rate: 3e-3,
        final_learning_rate: Some(1e-5),
        max_epochs: 101,
        ..TrainConfig::default()
    };
    assert_eq!(learning_rate_at(&config, 1), 3e-3);
    assert!((learning_rate_at(&config, 51) - (3e-3 + 1e-5) / 2.0).abs() < 1e-15);
    assert!((learning_rate_at(&config, 101) - 1e-5).abs() < 1e-15);
    let constant = TrainConfig::default();
    assert_eq!(learning_rate_at(&constant, 77), constant.learning_rate);
    let bad = TrainConfig {
        final_learning_rate: Some(1.0),
        ..TrainConfig::default()
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("final_learning_rate"));
    let none = TrainConfig {
        members: 0,
        ..TrainConfig::default()
    };
    assert!(none.validate().unwrap_err().to_string().contains("members"));
}

#[test]
fn early_stopping_keeps_the_best_weights() {
    let (x, y) = common::random_rows(800, 6);
    let config = TrainConfig {
        patience: 5,
        max_epochs: 2500,
        ..TrainConfig::default()
    };
    let mut seen: Vec<EpochProgress> = Vec::new();
    let model = train(&x, &y, &config, &mut |p| seen.push(*p), &no_stop()).unwrap();
    let info = model.training.clone().unwrap();
    assert_eq!(info.stop_reason, StopReason::Patience);
    assert_eq!(info.epochs - info.best_epoch, 5);
    assert_eq!(seen.len(), info.epochs);
    let best = seen
        .iter()
        .min_by(|a, b| a.validation_loss.total_cmp(&b.validation_loss))
        .unwrap();
    assert_eq!(best.epoch, info.best_epoch);
    assert_eq!(best.validation_loss, info.best_validation_loss);
    // The returned weights are the best epoch's: a model trained for exactly that many epochs
    // without early stopping ends on the same weights.
    let exact = train(
        &x,
        &y,
        &TrainConfig {
            max_epochs: info.best_epoch,
            patience: 2500,
            ..config
        },
        &mut |_| {},
        &no_stop(),
    )
    .unwrap();
    assert_eq!(model.hidden, exact.hidden);
    assert_eq!(model.output, exact.output);
}

#[test]
fn stop_flag_ends_training_between_epochs() {
    let (x, y) = common::random_rows(500, 8);
    let stop = AtomicBool::new(false);
    let model = train(
        &x,
        &y,
        &TrainConfig::default(),
        &mut |p| {
            if p.epoch == 3 {
                stop.store(true, Ordering::Relaxed);
            }
        },
        &stop,
    )
    .unwrap();
    let info = model.network.training.unwrap();
    assert_eq!(info.stop_reason, StopReason::Interrupted);
    assert_eq!(info.epochs, 3);
    // Raised before the start: no epoch runs, the initial weights come back.
    let model = train(
        &x,
        &y,
        &TrainConfig::default(),
        &mut |_| panic!("no epoch"),
        &stop,
    )
    .unwrap();
    assert_eq!(model.network.training.unwrap().epochs, 0);
}

/// The validated (and returned) weights are the moving average when asked for: its
/// validation loss wanders far less from epoch to epoch than the raw weights' does, and the
/// model differs from the raw-weights one.
#[test]
fn weight_averaging_smooths_the_validation_loss() {
    let (x, y) = tiny_problem(3000, 4);
    let run = |decay: f64| {
        let config = TrainConfig {
            max_epochs: 120,
            patience: 120,
            weight_average_decay: decay,
            ..TrainConfig::default()
        };
        let (model, losses) = train_recording_losses(&x, &y, &config);
        // Noise, not trend: the share of epochs in the second half whose validation loss
        // is higher than the epoch before (a smooth descent has none).
        let rises = losses[60..].windows(2).filter(|w| w[1] > w[0]).count();
        (model, rises as f64 / (losses.len() - 61) as f64, losses)
    };
    let (raw, raw_rises, raw_losses) = run(0.0);
    let (averaged, averaged_rises, averaged_losses) = run(0.999);
    eprintln!("epochs with a rise: raw {raw_rises:.3}, averaged {averaged_rises:.3}");
    // The raw curve rises on about a quarter of the epochs here (checked above 0.1, so the
    // comparison means something); a factor 3 fewer rises is smoothing.
    assert!(
        averaged_rises < raw_rises / 3.0 && raw_rises > 0.1,
        "raw {raw_rises}, averaged {averaged_rises}"
    );
    assert_ne!(raw.hidden, averaged.hidden);
    // Both learn (the averaged weights lag the raw ones by about 1000 steps, not more).
    let best = |l: &[f64]| l.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(best(&averaged_losses) < 0.1 * averaged_losses[0]);
    assert!(best(&raw_losses) < 0.1 * raw_losses[0]);
    let info = averaged.network.training.unwrap();
    assert_eq!(info.config.weight_average_decay, 0.999);
}

#[test]
fn training_refuses_bad_input() {
    let (x, mut y) = common::random_rows(100, 1);
    let go = |x: &[[f64; 12]], y: &[[f64; 3]], c: &TrainConfig| {
        train(x, y, c, &mut |_| {}, &no_stop())
            .unwrap_err()
            .to_string()
    };
    let c = TrainConfig::default();
    assert!(go(&x, &y[..99], &c).contains("100 input rows but 99 target rows"));
    assert!(go(&x[..1], &y[..1], &c).contains("at least 2 rows"));
    let bad = TrainConfig {
        units: 0,
        ..c.clone()
    };
    assert!(go(&x, &y, &bad).starts_with("units:"));
    let bad = TrainConfig {
        validation_fraction: 1.0,
        ..c.clone()
    };
    assert!(go(&x, &y, &bad).starts_with("validation_fraction:"));
    let bad = TrainConfig {
        learning_rate: f64::NAN,
        ..c.clone()
    };
    assert!(go(&x, &y, &bad).starts_with("learning_rate:"));
    let bad = TrainConfig {
        weight_average_decay: 1.0,
        ..c.clone()
    };
    assert!(go(&x, &y, &bad).starts_with("weight_average_decay:"));
    y[17][1] = f64::NAN;
    assert!(go(&x, &y, &c).contains("target row 17 is not finite"));
}

// ---------- split and metrics ----------

#[test]
fn split_is_deterministic_disjoint_and_complete() {
    let (train_a, test_a) = split_rows(46656, 0.1, 7).unwrap();
    let (train_b, test_b) = split_rows(46656, 0.1, 7).unwrap();
    assert_eq!((&train_a, &test_a), (&train_b, &test_b));
    assert_eq!(test_a.len(), 4666);
    assert_eq!(train_a.len(), 46656 - 4666);
    let mut all: Vec<usize> = train_a.iter().chain(&test_a).copied().collect();
    all.sort_unstable();
    assert_eq!(all, (0..46656).collect::<Vec<_>>());
    assert_ne!(split_rows(46656, 0.1, 8).unwrap().1, test_a);
    assert!(split_rows(10, 1.0, 0)
        .unwrap_err()
        .to_string()
        .starts_with("test_fraction:"));
}

#[test]
fn split_file_round_trips_and_is_checked() {
    let dir = temp_dir("split");
    let path = dir.join("split.json");
    let split = Split::new(1000, 0.1, 3).unwrap();
    split.save(&path).unwrap();
    assert_eq!(Split::load(&path).unwrap(), split);
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["test"][0] = v["train"][0].clone();
    std::fs::write(&path, v.to_string()).unwrap();
    let e = Split::load(&path).unwrap_err().to_string();
    assert!(e.contains("listed twice"), "{e}");
}

#[test]
fn landing_errors_are_euclidean_millimetres() {
    // A model whose output is the constant (1, 2, 3): zero weights, output shift (1, 2, 3).
    let mut model = common::random_model(4, Activation::Relu, 1);
    model.output = Dense::zeros(4, 3);
    model.output_normalization.shift = vec![1.0, 2.0, 3.0];
    let x = vec![[0.0; 12]; 2];
    let y = vec![[1.0, 2.0, 3.004], [1.003, 2.004, 3.0]];
    let e = landing_errors(&model, &x, &y, &[0, 1]);
    assert!((e.mean_mm - 4.5).abs() < 1e-9, "{e:?}");
    assert!((e.max_mm - 5.0).abs() < 1e-9, "{e:?}");
    assert_eq!(landing_errors(&model, &x, &y, &[]).mean_mm, 0.0);
}

// ---------- normalisation ----------

#[test]
fn normalization_inverts_and_has_the_right_statistics() {
    let (x, _) = common::random_rows(1000, 5);
    for kind in NormalizationKind::ALL {
        let n = Normalization::fit(kind, &x);
        for row in &x {
            let z = n.normalize_row(row);
            let back = n.denormalize_row(&z);
            for c in 0..12 {
                assert!((back[c] - row[c]).abs() <= 1e-15 * (1.0 + row[c].abs()));
            }
        }
        let z: Vec<[f64; 12]> = x.iter().map(|r| n.normalize_row(r)).collect();
        for c in 0..12 {
            let col = z.iter().map(|r| r[c]);
            match kind {
                NormalizationKind::Zscore => {
                    let mean = col.clone().sum::<f64>() / 1000.0;
                    let var = col.map(|v| (v - mean) * (v - mean)).sum::<f64>() / 1000.0;
                    assert!(
                        mean.abs() < 1e-12 && (var - 1.0).abs() < 1e-12,
                        "{mean} {var}"
                    );
                }
                NormalizationKind::Rescaling => {
                    let lo = col.clone().fold(f64::INFINITY, f64::min);
                    let hi = col.fold(f64::NEG_INFINITY, f64::max);
                    assert!(lo.abs() < 1e-15 && (hi - 1.0).abs() < 1e-15, "{lo} {hi}");
                }
            }
        }
    }
}

#[test]
fn constant_column_gets_scale_one() {
    let rows = vec![[1.0, -1.5], [2.0, -1.5], [3.0, -1.5 + 1e-16 * 0.0]];
    for kind in NormalizationKind::ALL {
        let n = Normalization::fit(kind, &rows);
        assert_eq!(n.scale[1], 1.0);
        assert_eq!(n.normalize(1, -1.5), 0.0);
        assert!(n.scale[0] > 0.5);
    }
    // Rounding noise in a constant column is not blown up either.
    let noisy = vec![[-1.5], [-1.5000000000000002]];
    assert_eq!(
        Normalization::fit(NormalizationKind::Zscore, &noisy).scale[0],
        1.0
    );
    // Many copies of one value: their summed mean is off by about 1e-12 (a deviation test took
    // that for spread and normalised the column to -1); the column is still constant, exactly 0.
    let many = vec![[-1.7]; 55490];
    for kind in NormalizationKind::ALL {
        let n = Normalization::fit(kind, &many);
        assert_eq!((n.shift[0], n.scale[0]), (-1.7, 1.0), "{kind:?}");
        assert_eq!(n.normalize(0, -1.7), 0.0);
    }
}

// ---------- the model file ----------

/// A trained model (with its `training` record) ready to save.
fn trained_model() -> Model {
    let (x, y) = common::random_rows(600, 12);
    let mut m = train(
        &x,
        &y,
        &TrainConfig {
            max_epochs: 5,
            ..TrainConfig::default()
        },
        &mut |_| {},
        &no_stop(),
    )
    .unwrap();
    let rows: Vec<usize> = (0..600).collect();
    let e = landing_errors(&m, &x, &y, &rows);
    m.metrics = Some(elastoss::model::Metrics {
        test_mean_mm: e.mean_mm,
        test_max_mm: e.max_mm,
    });
    m.trained_on = common::random_model(1, Activation::Relu, 0)
        .network
        .trained_on;
    m
}

#[test]
fn save_load_predict_round_trip_exactly() {
    let dir = temp_dir("roundtrip");
    let mut tricky = common::random_model(64, Activation::Sigmoid, 21);
    // Numbers whose shortest decimal form needs all 17 digits, or sit at the ends of the range.
    tricky.hidden.weights[..6].copy_from_slice(&[
        0.1 + 0.2,
        1.0 / 3.0,
        -2.0f64.sqrt(),
        5e-324,
        1.7976931348623157e308,
        -1e-300,
    ]);
    for (name, model) in [("tricky", tricky), ("trained", trained_model())] {
        let path = dir.join(format!("{name}.json"));
        model.save(&path).unwrap();
        let loaded = Model::load(&path).unwrap();
        // (assert! rather than assert_eq!: a failure would print two whole models)
        assert!(
            loaded == model,
            "{name}: the loaded model differs from the saved one"
        );
        assert_eq!(
            loaded.to_json().unwrap(),
            std::fs::read_to_string(&path).unwrap()
        );
        let (a, b) = (Predictor::new(&model), Predictor::new(&loaded));
        let (x, _) = common::random_rows(200, 13);
        for row in &x {
            assert_eq!(bits3(a.predict(row)), bits3(b.predict(row)));
        }
        let tau = [0.2, -0.3, 0.1, 0.4, -0.1, 0.0];
        assert_eq!(
            format!("{:?}", a.predict_with_jacobian(&tau)),
            format!("{:?}", b.predict_with_jacobian(&tau))
        );
        // The temporary file was renamed away.
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .contains(".tmp")
            })
            .collect();
        assert!(leftovers.is_empty());
    }
}

#[test]
fn file_has_the_interface_fields() {
    let model = trained_model();
    let v: Value = serde_json::from_str(&model.to_json().unwrap()).unwrap();
    assert_eq!(v["format"], "elastoss-mlp/1");
    assert_eq!(v["inputs"], 12);
    assert_eq!(v["outputs"], 3);
    assert_eq!(v["activation"], "relu");
    assert_eq!(v["input_normalization"]["kind"], "zscore");
    assert_eq!(
        v["input_normalization"]["shift"].as_array().unwrap().len(),
        12
    );
    assert_eq!(
        v["output_normalization"]["scale"].as_array().unwrap().len(),
        3
    );
    let layers = v["layers"].as_array().unwrap();
    assert_eq!(layers.len(), 2);
    assert_eq!(layers[0]["weights"].as_array().unwrap().len(), 64);
    assert_eq!(layers[0]["weights"][0].as_array().unwrap().len(), 12);
    assert_eq!(layers[1]["weights"].as_array().unwrap().len(), 3);
    assert_eq!(layers[1]["weights"][2].as_array().unwrap().len(), 64);
    assert_eq!(layers[1]["bias"].as_array().unwrap().len(), 3);
    assert!(v["trained_on"]["data"].is_string() && v["trained_on"]["checksum"].is_string());
    assert!(v["metrics"]["test_mean_mm"].is_number() && v["metrics"]["test_max_mm"].is_number());
    assert_eq!(v["training"]["epochs"], 5);
    assert_eq!(v["training"]["stop_reason"], "max_epochs");
    assert_eq!(v["training"]["weight_average_decay"], 0.999);
    // Files from before weight averaging (no such field) read as raw-weight training.
    let mut old = v.clone();
    old["training"]
        .as_object_mut()
        .unwrap()
        .remove("weight_average_decay");
    let back = Model::from_json(&old.to_string()).unwrap();
    assert_eq!(
        back.network.training.unwrap().config.weight_average_decay,
        0.0
    );
    // The file's weight [h][i] is the weight from input i into hidden unit h.
    assert_eq!(
        layers[0]["weights"][5][7].as_f64().unwrap(),
        model.hidden.weights[5 * 12 + 7]
    );
}

#[test]
fn bad_model_files_are_refused_with_the_field_and_reason() {
    let good: Value = serde_json::from_str(&trained_model().to_json().unwrap()).unwrap();
    type Mutation = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Mutation, &str)> = vec![
        (
            "format",
            Box::new(|v| v["format"] = "elastoss-mlp/2".into()),
            "format: expected \"elastoss-mlp/1\", got \"elastoss-mlp/2\"",
        ),
        (
            "inputs",
            Box::new(|v| v["inputs"] = 13.into()),
            "inputs: expected 12, got 13",
        ),
        (
            "activation",
            Box::new(|v| v["activation"] = "swish".into()),
            "activation: unknown activation \"swish\"",
        ),
        (
            "norm kind",
            Box::new(|v| v["input_normalization"]["kind"] = "minmax".into()),
            "input_normalization.kind: unknown normalization \"minmax\"",
        ),
        (
            "shift size",
            Box::new(|v| {
                v["input_normalization"]["shift"]
                    .as_array_mut()
                    .unwrap()
                    .pop();
            }),
            "input_normalization.shift: expected 12 numbers, got 11",
        ),
        (
            "zero scale",
            Box::new(|v| v["output_normalization"]["scale"][2] = 0.0.into()),
            "output_normalization.scale[2]: must be > 0, got 0",
        ),
        (
            "null number",
            Box::new(|v| v["layers"][0]["bias"][7] = Value::Null),
            "layers[0].bias[7]: invalid type: null, expected f64",
        ),
        (
            "string number",
            Box::new(|v| v["layers"][1]["weights"][1][3] = "1.0".into()),
            "layers[1].weights[1][3]: invalid type: string \"1.0\", expected f64",
        ),
        (
            "short row",
            Box::new(|v| {
                v["layers"][0]["weights"][3].as_array_mut().unwrap().pop();
            }),
            "layers[0].weights[3]: expected 12 numbers, got 11",
        ),
        (
            "hidden size",
            Box::new(|v| {
                v["layers"][0]["weights"].as_array_mut().unwrap().pop();
            }),
            "layers[0].bias: expected 63 numbers, got 64",
        ),
        (
            "output rows",
            Box::new(|v| {
                v["layers"][1]["weights"].as_array_mut().unwrap().pop();
            }),
            "layers[1].weights: expected 3 rows, got 2",
        ),
        (
            "layer count",
            Box::new(|v| {
                let l = v["layers"][1].clone();
                v["layers"].as_array_mut().unwrap().push(l);
            }),
            "layers: expected 2 (one hidden, one output), got 3",
        ),
        (
            "missing",
            Box::new(|v| {
                v.as_object_mut().unwrap().remove("metrics");
            }),
            "missing field `metrics`",
        ),
        (
            "negative metric",
            Box::new(|v| v["metrics"]["test_max_mm"] = (-1.0).into()),
            "metrics.test_max_mm: must be a finite number >= 0, got -1",
        ),
        (
            "bad training",
            Box::new(|v| v["training"]["stop_reason"] = "bored".into()),
            "training.stop_reason: unknown \"bored\"",
        ),
        (
            "not an object",
            Box::new(|v| *v = Value::Array(vec![])),
            "invalid type: sequence, expected a model object",
        ),
    ];
    for (name, mutate, expected) in cases {
        let mut v = good.clone();
        mutate(&mut v);
        let e = Model::from_json(&v.to_string()).unwrap_err().to_string();
        assert!(
            e.contains(expected),
            "{name}: got \"{e}\", wanted \"{expected}\""
        );
        assert!(!e.contains('\n'), "{name}: not one line: {e}");
    }
    // Infinity cannot be written in JSON; an overflowing number is refused by the parser.
    let text = good
        .to_string()
        .replacen("\"bias\":[", "\"bias\":[1e999,", 1);
    assert!(Model::from_json(&text)
        .unwrap_err()
        .to_string()
        .starts_with("not JSON:"));
    // Through a file: the message starts with the path.
    let dir = temp_dir("bad");
    let path = dir.join("bad.json");
    let mut v = good.clone();
    v["format"] = "x".into();
    std::fs::write(&path, v.to_string()).unwrap();
    let e = Model::load(&path).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: format:", path.display())),
        "{e}"
    );
    let e = Model::load(&dir.join("missing.json"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cannot read"), "{e}");
}

/// A dataset in memory of `n` synthetic rows (inputs and landings; the rest 0).
fn synthetic_dataset(n: usize, seed: u64) -> Dataset {
    let (x, y) = common::random_rows(n, seed);
    let rows = x
        .iter()
        .zip(&y)
        .map(|(x, y)| {
            let mut row = [0.0; 24];
            row[..12].copy_from_slice(x);
            row[12..15].copy_from_slice(y);
            row
        })
        .collect();
    Dataset {
        path: "synthetic.csv".into(),
        rows,
        sidecar: None,
        checksum: "none".into(),
        aimed: None,
    }
}

#[test]
fn an_ensemble_does_not_depend_on_the_threads_it_trains_on() {
    let data = synthetic_dataset(300, 4);
    let config = TrainConfig {
        units: 8,
        members: 3,
        max_epochs: 6,
        patience: 6,
        ..TrainConfig::default()
    };
    let mut last = Vec::new();
    let mut models = Vec::new();
    for threads in [1, 2, 3] {
        let mut epochs = 0;
        let model = fit_with_threads(
            &data,
            &config,
            threads,
            &mut |p| {
                epochs = p.epoch;
                assert_eq!(p.max_epochs, 18);
            },
            &no_stop(),
        )
        .unwrap();
        last.push(epochs);
        models.push(model);
    }
    // Every member's every epoch was shown, summed.
    assert_eq!(last, [18, 18, 18]);
    for m in &models[1..] {
        assert_eq!(m.units(), 24);
        assert_eq!(m.hidden, models[0].hidden);
        assert_eq!(m.output, models[0].output);
        assert_eq!(m.metrics, models[0].metrics);
    }
    // Stopped from the start: every member ends at once, none is left out of the average.
    let stopped = fit_with_threads(&data, &config, 2, &mut |_| {}, &AtomicBool::new(true)).unwrap();
    assert_eq!(stopped.units(), 24);
    let info = stopped.training.as_ref().unwrap();
    assert_eq!(
        (info.epochs, info.stop_reason),
        (0, StopReason::Interrupted)
    );
}

/// The sweep trains its configurations several at a time; its results, best model and
/// checkpoints do not depend on the threads, and a stop before the start is an interruption
/// that leaves no checkpoint.
#[test]
fn a_sweep_does_not_depend_on_the_threads_it_trains_on() {
    let data = synthetic_dataset(300, 5);
    let base = TrainConfig {
        units: 8,
        max_epochs: 5,
        patience: 5,
        ..TrainConfig::default()
    };
    let configs = elastoss::model::sweep_configurations(&base);
    let dir = temp_dir("sweep-threads");
    let strip = |r: &elastoss::model::SweepResult| {
        (
            r.configuration.clone(),
            r.test_mean_mm.to_bits(),
            r.test_max_mm.to_bits(),
            r.epochs,
        )
    };
    let mut runs = Vec::new();
    for threads in [1, 2, 3] {
        let checkpoints = dir.join(format!("t{threads}"));
        let sweep =
            elastoss::model::run_sweep(&data, &configs, Some(&checkpoints), threads, &no_stop())
                .unwrap();
        assert_eq!((sweep.results.len(), sweep.reused), (12, 0));
        let mut names: Vec<_> = std::fs::read_dir(&checkpoints)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        names.sort();
        let files: Vec<_> = names
            .iter()
            .map(|p| Model::load(p).unwrap().hidden.clone())
            .collect();
        assert_eq!(files.len(), 12);
        runs.push((
            sweep.results.iter().map(strip).collect::<Vec<_>>(),
            sweep.best,
            sweep.best_model.hidden.clone(),
            files,
        ));
    }
    assert!(runs[1] == runs[0] && runs[2] == runs[0]);
    // Again on the first run's checkpoints: every configuration reused.
    let again =
        elastoss::model::run_sweep(&data, &configs, Some(&dir.join("t1")), 2, &no_stop()).unwrap();
    assert_eq!(again.reused, 12);
    let stopped = dir.join("stopped");
    let e = elastoss::model::run_sweep(&data, &configs, Some(&stopped), 2, &AtomicBool::new(true))
        .unwrap_err();
    assert!(e.is_interrupted(), "{e}");
    assert_eq!(std::fs::read_dir(&stopped).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_shipped_model_file_is_saved_back_byte_for_byte() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/model.json");
    let out = temp_dir("shipped").join("model.json");
    Model::load(&path).unwrap().save(&out).unwrap();
    // (assert! rather than assert_eq!: a failure would print two whole files)
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&path).unwrap(),
        "load then save changed assets/model.json"
    );
}

#[test]
fn files_with_the_older_covered_workspace_load_as_their_runs() {
    // Before the closing, model files listed the covered cells `row * columns + column`.
    let mut v: Value = serde_json::from_str(elastoss::model::SHIPPED_MODEL_JSON).unwrap();
    let workspace = v["workspace"].as_object_mut().unwrap();
    let columns = workspace["columns"].as_u64().unwrap();
    let runs = workspace.remove("runs").unwrap();
    let covered: Vec<u64> = runs
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| {
            let r: Vec<u64> = r
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap())
                .collect();
            (r[1]..=r[2]).map(move |i| r[0] * columns + i)
        })
        .collect();
    workspace.insert("covered".into(), covered.into());
    let old = Model::from_json(&v.to_string()).unwrap();
    assert!(
        old == Model::shipped(),
        "the covered cells are not the runs"
    );
    // Written back as runs.
    assert_eq!(old.to_json().unwrap(), elastoss::model::SHIPPED_MODEL_JSON);
}

#[test]
fn refusals_name_the_file_the_json_path_and_the_reason_on_one_line() {
    let good: Value = serde_json::from_str(elastoss::model::SHIPPED_MODEL_JSON).unwrap();
    type Mutation = Box<dyn Fn(&mut Value)>;
    let cases: Vec<(&str, Mutation, &str)> = vec![
        (
            "wrong type",
            Box::new(|v| v["layers"][1]["bias"][2] = "x".into()),
            "layers[1].bias[2]: invalid type: string \"x\", expected f64",
        ),
        (
            "wrong type in training",
            Box::new(|v| v["training"]["units"] = "many".into()),
            "training.units: invalid type: string \"many\", expected usize",
        ),
        (
            "wrong type in the workspace",
            Box::new(|v| v["workspace"]["cell_m"] = true.into()),
            "workspace.cell_m: invalid type: boolean `true`, expected f64",
        ),
        (
            "wrong format tag",
            Box::new(|v| v["format"] = "elastoss-mlp/2".into()),
            "format: expected \"elastoss-mlp/1\", got \"elastoss-mlp/2\"",
        ),
        (
            // A file of another format is refused by its tag, not by what differs first.
            "wrong format tag and contents",
            Box::new(|v| {
                v["format"] = "other/3".into();
                v["layers"] = "none".into();
            }),
            "format: expected \"elastoss-mlp/1\", got \"other/3\"",
        ),
        (
            "the other direction",
            Box::new(|v| {
                v["direction"] = "inverse".into();
                v["layers"][0]["bias"][0] = Value::Null;
            }),
            "direction: this file is an inverse model (goal -> tau), expected a direct model (actuation -> landing)",
        ),
        (
            "short row",
            Box::new(|v| {
                v["layers"][0]["weights"][5].as_array_mut().unwrap().pop();
            }),
            "layers[0].weights[5]: expected 12 numbers, got 11",
        ),
        (
            "bias of the wrong length",
            Box::new(|v| {
                v["layers"][1]["bias"].as_array_mut().unwrap().push(0.5.into());
            }),
            "layers[1].bias: expected 3 numbers, got 4",
        ),
        (
            "output rows",
            Box::new(|v| {
                v["layers"][1]["weights"].as_array_mut().unwrap().pop();
            }),
            "layers[1].weights: expected 3 rows, got 2",
        ),
        (
            "outputs",
            Box::new(|v| v["outputs"] = 6.into()),
            "outputs: expected 3, got 6",
        ),
        (
            "normalization size",
            Box::new(|v| {
                v["output_normalization"]["scale"]
                    .as_array_mut()
                    .unwrap()
                    .pop();
            }),
            "output_normalization.scale: expected 3 numbers, got 2",
        ),
        (
            "negative scale",
            Box::new(|v| v["input_normalization"]["scale"][4] = (-2.0).into()),
            "input_normalization.scale[4]: must be > 0, got -2",
        ),
    ];
    let dir = temp_dir("refusals");
    let path = dir.join("model.json");
    for (name, mutate, expected) in cases {
        let mut v = good.clone();
        mutate(&mut v);
        let e = Model::from_json(&v.to_string()).unwrap_err();
        assert_eq!(e.to_string(), expected, "{name}");
        assert_eq!(e.kind(), elastoss::ErrorKind::Invalid, "{name}");
        std::fs::write(&path, v.to_string()).unwrap();
        let e = Model::load(&path).unwrap_err().to_string();
        assert_eq!(e, format!("{}: {expected}", path.display()), "{name}");
    }
    // NaN cannot be written in JSON: such a file is refused as text, where it is.
    let text = elastoss::model::SHIPPED_MODEL_JSON.replacen("\"bias\":[", "\"bias\":[NaN,", 1);
    let column = text.find("NaN").unwrap() + 1;
    let e = Model::from_json(&text).unwrap_err().to_string();
    assert_eq!(
        e,
        format!("not JSON: expected value at line 1 column {column}")
    );
    // ... and a NaN in memory is not saved, by name.
    let mut model = Model::shipped();
    model.output.bias[1] = f64::NAN;
    let e = model.to_json().unwrap_err().to_string();
    assert_eq!(e, "layers[1].bias[1]: not a finite number (NaN)");
    model.output.bias[1] = 0.0;
    model.input_normalization.shift[3] = f64::NAN;
    let e = model.save(&path).unwrap_err().to_string();
    assert_eq!(e, "input_normalization.shift[3]: not a finite number (NaN)");
}

#[test]
fn saving_refuses_incomplete_models_and_leaves_nothing_behind() {
    let dir = temp_dir("save");
    let mut model = common::random_model(8, Activation::Relu, 2);
    model.trained_on = None;
    let path = dir.join("m.json");
    let e = model.save(&path).unwrap_err().to_string();
    assert!(e.starts_with("trained_on: not set"), "{e}");
    assert!(!path.exists());
    let mut model = common::random_model(8, Activation::Relu, 2);
    model.hidden.weights[3] = f64::INFINITY;
    let e = model.save(&path).unwrap_err().to_string();
    assert_eq!(e, "layers[0].weights[0][3]: not a finite number (inf)");
    let model = common::random_model(8, Activation::Relu, 2);
    let e = model
        .save(&dir.join("no-such-dir").join("m.json"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("cannot write"), "{e}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

/// A model knows the arm it was trained for: the shipped one the paper arm; another arm is
/// refused with the fields that differ; a file without an arm counts as the paper arm.
#[test]
fn a_model_throws_only_with_the_arm_it_was_trained_for() {
    use elastoss::scenario::Scenario;
    let shipped = elastoss::model::Model::shipped();
    let paper = Scenario::paper();
    assert_eq!(shipped.arm(), Some(&paper));
    assert_eq!(
        shipped.trained_on.as_ref().unwrap().scenario_digest,
        Some(paper.digest())
    );
    // No scenario given: the model's own; the same arm under another name: accepted.
    assert_eq!(shipped.arm_for(None).unwrap().scenario, paper);
    let renamed = Scenario {
        name: "my copy".into(),
        ..paper.clone()
    };
    let choice = shipped.arm_for(Some(renamed.clone())).unwrap();
    assert!(choice.note.is_none());
    assert_eq!(choice.scenario, renamed);
    // Another arm: one line naming both arms and each differing field with both values.
    let mut stiffer = paper.clone();
    stiffer.name = "stiffer".into();
    stiffer.rod.youngs_modulus_pa *= 1.08;
    stiffer.rod.damping_per_s *= 1.2;
    let err = shipped.arm_for(Some(stiffer.clone())).unwrap_err();
    let message = err.to_string();
    assert_eq!(err.kind(), elastoss::ErrorKind::Invalid);
    assert_eq!(message.lines().count(), 1, "{message}");
    for part in [
        "scenario: 'stiffer' is not the arm the model was trained for ('paper')",
        &format!(
            "rod.youngs_modulus_pa: {} vs {}",
            serde_json::json!(paper.rod.youngs_modulus_pa),
            serde_json::json!(stiffer.rod.youngs_modulus_pa)
        ),
        "rod.damping_per_s",
        "learn",
    ] {
        assert!(message.contains(part), "'{part}' not in: {message}");
    }
    assert_eq!(paper.differences(&stiffer).len(), 2);
    // A file from before models knew their arm: the paper arm, with a note; or the given one.
    let mut old = shipped.clone();
    old.trained_on.as_mut().unwrap().scenario = None;
    let assumed = old.arm_for(None).unwrap();
    assert_eq!(assumed.scenario, paper);
    assert!(assumed.note.unwrap().contains("records no arm"));
    assert_eq!(
        old.arm_for(Some(stiffer.clone())).unwrap().scenario,
        stiffer
    );
}
