//! Batched throws (lanes across throws) against the single-throw path, bit for bit, on every
//! step kernel the CPU has (AVX-512, AVX2 + FMA, portable).

use elastoss::actuation::Actuation;
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, throw_many, Extent, ThrowOutcome};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::path::Path;

/// Nine actuations (three batches, the last one padded): random run-up and forward sets within
/// the bound (not mirrored), the bound's corners, and zero.
fn actuations(scenario: &Scenario) -> Vec<Actuation> {
    let bound = scenario.actuation.tau_bound;
    let mut rng = StdRng::seed_from_u64(15);
    let mut tau = || std::array::from_fn(|_| rng.random_range(-bound..=bound));
    let mut all: Vec<Actuation> = (0..6)
        .map(|_| Actuation {
            run_up: tau(),
            forward: tau(),
        })
        .collect();
    all.push(Actuation::mirrored([bound; 6]));
    all.push(Actuation::mirrored([
        -bound, bound, -bound, bound, -bound, bound,
    ]));
    all.push(Actuation::mirrored([0.0; 6]));
    all
}

/// Every number of an outcome, as bits.
fn bits(outcome: &ThrowOutcome) -> Vec<u64> {
    let r = &outcome.release;
    let mut all = vec![r.time_s.to_bits(), outcome.flight_time_s.to_bits()];
    let vectors = [r.position_m, r.velocity_m_s, outcome.landing_point_m];
    all.extend(vectors.iter().flatten().map(|v| v.to_bits()));
    all.extend(outcome.tip_end_m.iter().flatten().map(|v| v.to_bits()));
    all.push(outcome.steps as u64);
    all
}

/// The paper's arm and one of another element count (another padding in the single path).
fn arms() -> Vec<Scenario> {
    let own = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/short-stiff.json");
    let arms = vec![Scenario::paper(), Scenario::load(&own).unwrap()];
    assert_ne!(arms[0].rod.elements, arms[1].rod.elements);
    arms
}

/// The bits of every throw of [`actuations`] on every arm, to the release and to the end,
/// checking on the way that each batched throw equals its single throw bit for bit.
fn batched_equal_single() -> Vec<Vec<u64>> {
    let mut all = Vec::new();
    for scenario in arms() {
        let actuations = actuations(&scenario);
        for extent in [Extent::ToRelease, Extent::ToEnd] {
            let batched = throw_many(&scenario, &actuations, extent);
            assert_eq!(batched.len(), actuations.len());
            for (k, (actuation, batched)) in actuations.iter().zip(batched).enumerate() {
                let single = bits(&throw(&scenario, actuation, extent).unwrap());
                let batched = bits(&batched.unwrap());
                assert_eq!(
                    batched, single,
                    "{}: throw {k} ({extent:?}) differs in a batch",
                    scenario.name
                );
                all.push(single);
            }
        }
    }
    all
}

#[test]
fn a_batched_throw_equals_its_single_throw_bit_for_bit() {
    eprintln!("step kernel: {}", elastoss::rod::step_kernel_name());
    batched_equal_single();
}

/// A throw that diverges fails alone, with the error its single throw gives; the throws
/// beside it in the batch are unchanged.
#[test]
fn a_diverging_throw_fails_alone() {
    let scenario = Scenario::paper();
    let mut actuations = actuations(&scenario)[..3].to_vec();
    // Far beyond any bound: the rod blows up during the run-up.
    actuations.insert(1, Actuation::mirrored([1e9; 6]));
    let batched = throw_many(&scenario, &actuations, Extent::ToEnd);
    for (k, (actuation, batched)) in actuations.iter().zip(batched).enumerate() {
        match (throw(&scenario, actuation, Extent::ToEnd), batched) {
            (Ok(single), Ok(batched)) => assert_eq!(bits(&single), bits(&batched), "throw {k}"),
            (Err(single), Err(batched)) => {
                assert_eq!(single.to_string(), batched.to_string(), "throw {k}");
                assert!(single.to_string().contains("diverged at step"), "{single}");
            }
            (single, batched) => panic!("throw {k}: single {single:?}, batched {batched:?}"),
        }
    }
}

/// Run by [`every_step_kernel_computes_the_same_bits`] in a child process with a kernel
/// forced: writes the throws' bits to the file it is given. Does nothing otherwise.
#[test]
fn emit_throw_bits_for_the_parent() {
    let Some(out) = std::env::var_os("ELASTOSS_TEST_EMIT_BITS") else {
        return;
    };
    let text = serde_json::to_string(&(elastoss::rod::step_kernel_name(), batched_equal_single()))
        .unwrap();
    std::fs::write(out, text).unwrap();
}

/// Each slower kernel (forced with ELASTOSS_STEP_KERNEL, in a child process since the choice
/// is made once per process) batches bit for bit too, and computes the same bits as this
/// process's fastest one.
#[test]
fn every_step_kernel_computes_the_same_bits() {
    let dir = std::env::temp_dir().join(format!("elastoss-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fastest = batched_equal_single();
    eprintln!("this process: {}", elastoss::rod::step_kernel_name());
    let mut kernels = vec![elastoss::rod::step_kernel_name().to_string()];
    for asked in ["avx2", "portable"] {
        let out = dir.join(format!("{asked}.json"));
        let status = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "emit_throw_bits_for_the_parent", "--nocapture"])
            .env("ELASTOSS_STEP_KERNEL", asked)
            .env("ELASTOSS_TEST_EMIT_BITS", &out)
            .status()
            .unwrap();
        assert!(status.success(), "the run with {asked} failed");
        let (kernel, bits): (String, Vec<Vec<u64>>) =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        eprintln!("asked {asked}: ran {kernel}");
        assert_eq!(bits, fastest, "{kernel} against {}", kernels[0]);
        kernels.push(kernel);
    }
    assert!(kernels.iter().any(|k| k == "portable"), "{kernels:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
