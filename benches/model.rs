//! Inference + Jacobian time, and one training epoch on 42000 rows of synthetic data.

use criterion::{criterion_group, criterion_main, Criterion};
use elastoss::model::{train, Activation, Predictor, TrainConfig};
use std::hint::black_box;
use std::sync::atomic::AtomicBool;

#[path = "../tests/common/mod.rs"]
mod common;

fn inference(c: &mut Criterion) {
    for units in [64, 128] {
        let model = common::random_model(units, Activation::Relu, 7);
        let predictor = Predictor::new(&model);
        let tau = [0.31, -0.12, 0.44, -0.27, 0.05, 0.18];
        c.bench_function(&format!("predict_with_jacobian_{units}_relu"), |b| {
            b.iter(|| predictor.predict_with_jacobian(black_box(&tau)))
        });
        c.bench_function(&format!("predict_tau_{units}_relu"), |b| {
            b.iter(|| predictor.predict_tau(black_box(&tau)))
        });
    }
}

fn training_epoch(c: &mut Criterion) {
    // 46667 rows with a 10 % validation carve-out leave 42000 rows for the gradient steps.
    let (inputs, targets) = common::random_rows(46_667, 3);
    let mut group = c.benchmark_group("train");
    group.sample_size(10);
    // A `train` call also fits the normalisation, converts the rows and allocates; the
    // difference between the 2-epoch and the 1-epoch call is the cost of one more epoch.
    let runs = Activation::ALL
        .into_iter()
        .map(|a| (a, 1))
        .chain([(Activation::Relu, 2)]);
    for (activation, epochs) in runs {
        let config = TrainConfig {
            max_epochs: epochs,
            activation,
            ..TrainConfig::default()
        };
        let stop = AtomicBool::new(false);
        group.bench_function(format!("{epochs}_epochs_42000_rows_64_{activation}"), |b| {
            b.iter(|| train(&inputs, &targets, &config, &mut |_| {}, &stop).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, inference, training_epoch);
criterion_main!(benches);
