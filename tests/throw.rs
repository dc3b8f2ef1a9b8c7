//! Properties of a whole throw: resolution independence, divergence, the observer.

use elastoss::actuation::Actuation;
use elastoss::scenario::Scenario;
use elastoss::throw::{landing_point, throw, throw_observed, Extent, ReleaseState};

const TAUS: [[f64; 6]; 3] = [
    [0.5, -0.3, 0.1, -0.1, 0.3, -0.5],
    [-0.5, -0.5, -0.5, 0.5, 0.5, 0.5],
    [0.1, 0.3, -0.5, 0.3, -0.1, 0.5],
];

/// Doubling the element count (50 -> 100) moves the landing by less than 2 % of the throw
/// distance (from the base's ground projection).
#[test]
fn landing_is_resolution_independent() {
    let coarse = Scenario::paper();
    let mut fine = coarse.clone();
    fine.rod.elements = 100;
    fine.validate().unwrap();
    for tau in TAUS {
        let actuation = Actuation::mirrored(tau);
        let a = throw(&coarse, &actuation, Extent::ToRelease)
            .unwrap()
            .landing_point_m;
        let b = throw(&fine, &actuation, Extent::ToRelease)
            .unwrap()
            .landing_point_m;
        let distance = a[0].hypot(a[1]);
        let shift = (a[0] - b[0]).hypot(a[1] - b[1]);
        eprintln!("tau {tau:?}: distance {distance:.4} m, 50 vs 100 elements {shift:.5} m");
        assert!(distance > 0.3, "a real throw");
        assert!(
            shift < 0.02 * distance,
            "tau {tau:?}: shift {shift} m of {distance} m"
        );
    }
}

/// Watching a throw does not change it, and frames come at the asked rate.
#[test]
fn observer_sees_frames_without_changing_the_throw() {
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored(TAUS[0]);
    let plain = throw(&scenario, &actuation, Extent::ToEnd).unwrap();
    let mut frames = Vec::new();
    let watched = throw_observed(&scenario, &actuation, Extent::ToEnd, 1000.0, &mut |rod| {
        frames.push((rod.steps_done(), rod.positions().len()));
    })
    .unwrap();
    assert_eq!(plain, watched);
    // 0.2 s at 1 kHz: frames at steps 0, 40, ..., 8000.
    assert_eq!(frames.len(), 201);
    assert!(frames
        .iter()
        .enumerate()
        .all(|(k, &(step, nodes))| step == 40 * k && nodes == 51));
    assert_eq!(plain.steps, 8000);
    assert!(plain.tip_end_m.is_some());
    assert_eq!(plain.release.time_s, 4200.0 * scenario.time_step_s);
}

/// Stopping at the release gives the same landing as simulating to the end.
#[test]
fn the_landing_does_not_depend_on_simulating_past_the_release() {
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored(TAUS[1]);
    let short = throw(&scenario, &actuation, Extent::ToRelease).unwrap();
    let long = throw(&scenario, &actuation, Extent::ToEnd).unwrap();
    assert_eq!(short.landing_point_m, long.landing_point_m);
    assert_eq!(short.steps, 4200);
    assert_eq!(short.tip_end_m, None);
}

/// The ballistic flight: a horizontal throw from height h lands after sqrt(2 h / g).
#[test]
fn flight_lands_where_the_parabola_meets_the_ground() {
    let release = ReleaseState {
        time_s: 0.0,
        position_m: [0.0, 0.0, -1.0],
        velocity_m_s: [2.0, 1.0, 0.0],
    };
    let (point, time) = landing_point(&release, 9.81, -1.5);
    let expected_time = (2.0 * 0.5 / 9.81f64).sqrt();
    assert!((time - expected_time).abs() < 1e-15);
    assert!((point[0] - 2.0 * expected_time).abs() < 1e-15);
    assert!((point[1] - expected_time).abs() < 1e-15);
    assert_eq!(point[2], -1.5);
}

/// A simulation whose state stops being finite is reported as diverged, with its step.
#[test]
fn divergence_is_reported_with_its_step() {
    let mut scenario = Scenario::paper();
    scenario.actuation.torque_density_scale_nm_per_m = 1e9;
    scenario.validate().unwrap();
    let err = throw(&scenario, &Actuation::mirrored(TAUS[0]), Extent::ToRelease).unwrap_err();
    let message = err.to_string();
    assert!(message.contains("diverged at step"), "{message}");
    let step: usize = message
        .split("diverged at step ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("a step number");
    assert!(step > 0 && step <= 4200, "{message}");
}
