//! Simulator speed: one paper throw, to the release (the landing point) and to the end of
//! the forward phase (a dataset row). Compare with `benches/pyelastica_throw.py`.

use criterion::{criterion_group, criterion_main, Criterion};
use elastoss::actuation::Actuation;
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, Extent};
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
    group.finish();
}

criterion_group!(benches, paper_throw);
criterion_main!(benches);
