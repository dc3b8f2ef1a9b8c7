//! Simulator speed: one paper throw, to the release (the landing point) and to the end of
//! the forward phase (a dataset row), alone and as one batch of [`RodBatch::throws`] throws
//! (lanes across throws, as the dataset and evaluate run them). Compare with
//! `benches/pyelastica_throw.py` (benches/compare_pyelastica.sh does, in one run).

use criterion::{criterion_group, criterion_main, Criterion};
use elastoss::actuation::Actuation;
use elastoss::rod::RodBatch;
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, throw_many, Extent};
use std::hint::black_box;

fn paper_throw(c: &mut Criterion) {
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored([0.5, -0.3, 0.1, -0.1, 0.3, -0.5]);
    let mut group = c.benchmark_group("paper_throw");
    group.sample_size(30);
    group.bench_function("to_release_4200_steps", |b| {
        b.iter(|| {
            throw(
                black_box(&scenario),
                black_box(&actuation),
                Extent::ToRelease,
            )
            .unwrap()
        })
    });
    group.bench_function("to_end_8000_steps", |b| {
        b.iter(|| throw(black_box(&scenario), black_box(&actuation), Extent::ToEnd).unwrap())
    });
    // A batch of different throws: the grid's corners around the single throw's tau.
    let batch: Vec<Actuation> = (0..RodBatch::throws())
        .map(|k| {
            Actuation::mirrored(
                [0.5, -0.3, 0.1, -0.1, 0.3, -0.5].map(|v| v * (1.0 - 0.2 * k as f64)),
            )
        })
        .collect();
    // Named with the batch's size and the kernel, for benches/compare_pyelastica.sh.
    let kernel = elastoss::rod::step_kernel_name();
    for (steps, extent) in [
        ("to_release_4200_steps", Extent::ToRelease),
        ("to_end_8000_steps", Extent::ToEnd),
    ] {
        let name = format!("batch_of_{}_{kernel}_{steps}", batch.len());
        group.bench_function(name, |b| {
            b.iter(|| {
                let outcomes = throw_many(black_box(&scenario), black_box(&batch), extent);
                assert!(outcomes.iter().all(Result::is_ok));
                outcomes
            })
        });
    }
    group.finish();
}

criterion_group!(benches, paper_throw);
criterion_main!(benches);
