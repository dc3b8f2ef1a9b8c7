//! The simulator against PyElastica 1.0.0 (`tests/data/paper_throws.jsonl`): the same
//! discretisation and integrator, so the tolerances are tight.
//!
//! Tolerances: release position within 0.01 mm, landing within 0.1 mm, tip within 0.1 mm
//! at every simulated millisecond up to the release.

use elastoss::actuation::Actuation;
use elastoss::scenario::Scenario;
use elastoss::throw::{throw_observed, Extent};
use serde::Deserialize;
use std::path::PathBuf;

#[derive(Deserialize)]
struct ReferenceThrow {
    tau: [f64; 6],
    release_position: [f64; 3],
    release_velocity: [f64; 3],
    landing: [f64; 3],
    rod_at_release: Vec<[f64; 3]>,
    tip_every_ms: Vec<[f64; 4]>,
}

/// The reference file: `ELASTOSS_REFERENCE` if set, else the PyElastica throws kept in
/// `tests/data`.
fn reference_path() -> PathBuf {
    if let Ok(path) = std::env::var("ELASTOSS_REFERENCE") {
        return PathBuf::from(path);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/paper_throws.jsonl")
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn every_reference_throw_is_reproduced() {
    let text = std::fs::read_to_string(reference_path()).expect("reference throws are readable");
    let scenario = Scenario::paper();
    let mut checked = 0;
    for (line_no, line) in text.lines().enumerate() {
        let reference: ReferenceThrow = serde_json::from_str(line).expect("a reference throw");
        let mut tips = Vec::new();
        let mut rod_at_release = Vec::new();
        let release_step = scenario.release_step();
        let outcome = throw_observed(
            &scenario,
            &Actuation::mirrored(reference.tau),
            Extent::ToRelease,
            1000.0,
            &mut |rod| {
                tips.push((rod.time_s(), rod.tip_position()));
                if rod.steps_done() == release_step {
                    rod_at_release = rod.positions();
                }
            },
        )
        .expect("the throw runs");
        let release_error = distance(outcome.release.position_m, reference.release_position);
        let velocity_error = distance(outcome.release.velocity_m_s, reference.release_velocity);
        let landing_error = distance(outcome.landing_point_m, reference.landing);
        eprintln!(
            "throw {line_no} tau {:?}: release {:.3e} m, velocity {:.3e} m/s, landing {:.3e} m",
            reference.tau, release_error, velocity_error, landing_error
        );
        assert!(
            release_error < 1e-5,
            "throw {line_no}: release off by {release_error} m"
        );
        assert!(
            landing_error < 1e-4,
            "throw {line_no}: landing off by {landing_error} m"
        );
        assert_eq!(rod_at_release.len(), reference.rod_at_release.len());
        for (ours, theirs) in rod_at_release.iter().zip(&reference.rod_at_release) {
            assert!(
                distance(*ours, *theirs) < 1e-5,
                "throw {line_no}: rod shape at release"
            );
        }
        let mut worst_tip = 0.0f64;
        for sample in &reference.tip_every_ms {
            let t = sample[0];
            let (_, ours) = tips
                .iter()
                .find(|(time, _)| (time - t).abs() < 1e-9)
                .unwrap_or_else(|| panic!("throw {line_no}: no frame at t = {t}"));
            worst_tip = worst_tip.max(distance(*ours, [sample[1], sample[2], sample[3]]));
        }
        eprintln!("throw {line_no}: worst tip deviation {worst_tip:.3e} m");
        assert!(
            worst_tip < 1e-4,
            "throw {line_no}: tip path off by {worst_tip} m"
        );
        checked += 1;
    }
    assert_eq!(checked, 8, "all eight reference throws were checked");
}
