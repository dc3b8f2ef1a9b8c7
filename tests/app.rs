//! The workbench driven like a person would: egui_kittest clicks in the viewport at the screen
//! point of a known ground point, then the test checks the target, the solve, the playback
//! reaching the landing, the history, and that scrubbing the time slider moves the rod.

use egui::accesskit::Role;
use egui::{Event, Modifiers, PointerButton, Pos2};
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use elastoss::actuation::Actuation;
use elastoss::app::{Workbench, WorkbenchConfig};
use elastoss::render::scene::Phase;
use elastoss::throw::{throw, Extent};
use std::time::{Duration, Instant};

const SIZE: [f32; 2] = [1440.0, 900.0];
/// The UI clock's step per frame (the harness moves egui's time by this each step).
const STEP_S: f32 = 1.0 / 60.0;
/// How long a throw may take in wall time before the test gives up (solve + simulation take
/// tens of milliseconds; the CI machine is shared).
const WORKER_TIMEOUT: Duration = Duration::from_secs(60);

fn harness() -> Harness<'static, Workbench> {
    let mut harness = Harness::builder()
        .with_size(SIZE)
        .with_step_dt(STEP_S)
        .build_ui_state(
            |ui, wb: &mut Workbench| wb.ui(ui),
            Workbench::new(WorkbenchConfig::shipped(None)),
        );
    // Lay the window out: the viewport's rectangle is known from here on.
    harness.step();
    harness.step();
    harness
}

fn click(harness: &mut Harness<'_, Workbench>, pos: Pos2) {
    let button = |pressed| Event::PointerButton {
        pos,
        button: PointerButton::Primary,
        pressed,
        modifiers: Modifiers::NONE,
    };
    harness.event(Event::PointerMoved(pos));
    harness.step();
    harness.event(button(true));
    harness.step();
    harness.event(button(false));
    harness.step();
}

/// Steps (each moving the UI clock) until `done`, sleeping a little in wall time so the worker
/// thread gets on.
fn step_until(harness: &mut Harness<'_, Workbench>, done: impl Fn(&Workbench) -> bool) {
    let started = Instant::now();
    while !done(harness.state()) {
        assert!(
            started.elapsed() < WORKER_TIMEOUT,
            "timed out; status: {}",
            harness.state().status()
        );
        std::thread::sleep(Duration::from_millis(2));
        harness.step();
    }
}

/// A reachable ground point in the first quadrant (category B for d = 1.27 m).
const GOAL: [f64; 2] = [0.6, 0.45];

/// The pick tolerance: the click lands at an f32 screen position, and one pixel spans about
/// 6 mm of ground at the default camera's distance, so the round trip is far below 1 mm.
const PICK_TOLERANCE_M: f64 = 1e-3;

#[test]
fn a_click_on_the_ground_throws_at_it_and_the_throw_plays_to_the_landing() {
    let mut harness = harness();
    let region = harness
        .state()
        .region()
        .expect("the shipped model has a workspace");
    assert!(region.contains(GOAL), "the test goal must be reachable");
    let pos = harness
        .state()
        .screen_point_of(GOAL)
        .expect("the goal is in view");
    click(&mut harness, pos);

    // The click set the target (the throw may already be on its way or done).
    let target = harness
        .state()
        .pending_targets()
        .first()
        .copied()
        .or_else(|| harness.state().history().first().map(|e| e.target))
        .expect("the click set a target");
    let miss = (target[0] - GOAL[0]).hypot(target[1] - GOAL[1]);
    assert!(miss < PICK_TOLERANCE_M, "picked {target:?} for {GOAL:?}");

    // The solve and the simulated throw arrive.
    step_until(&mut harness, |wb| !wb.history().is_empty());
    let entry = harness.state().history()[0].clone();
    assert_eq!(entry.goal, entry.target, "a reachable target is the goal");
    let predicted_miss = (entry.solution.predicted[0] - entry.goal[0])
        .hypot(entry.solution.predicted[1] - entry.goal[1]);
    assert!(
        predicted_miss < 1e-3,
        "the model's landing is on the goal: {predicted_miss} m"
    );
    // The landing shown is the simulator's for the solved actuation (refinement is off).
    let scenario = harness.state().scenario().clone();
    let again = throw(
        &scenario,
        &Actuation::mirrored(entry.solution.tau),
        Extent::ToRelease,
    )
    .unwrap();
    assert_eq!(entry.landing_m(), again.landing_point_m);
    // The shipped model's test error is 2 mm on average, 13 mm at most: 50 mm is a broken
    // solve, not a model error.
    assert!(entry.error_mm() < 50.0, "error {} mm", entry.error_mm());
    assert_eq!(entry.category, 'B');
    let latency = entry.click_to_first_frame_ms.expect("drawn");
    assert!(latency.is_finite() && latency >= 0.0);

    // The playback starts at the click and runs to the landing.
    assert!(harness.state().playback().playing);
    step_until(&mut harness, |wb| !wb.playback().playing);
    let duration = entry.animation.duration_s();
    assert_eq!(harness.state().playback().time_s, duration);
    let scene = harness.state().scene_now();
    assert_eq!(scene.phase, Phase::Landed);
    assert_eq!(scene.landing_m, Some(entry.landing_m()));

    // The history lists it, with its goal and error.
    let label = format!("#{} ", entry.id);
    let row = harness.get_by_label_contains(&label);
    assert!(row.accesskit_node().label().unwrap().contains("mm"));
    assert_eq!(harness.state().history().len(), 1);
}

#[test]
fn scrubbing_the_time_slider_moves_the_rod() {
    let mut harness = harness();
    let pos = harness.state().screen_point_of(GOAL).unwrap();
    click(&mut harness, pos);
    step_until(&mut harness, |wb| !wb.history().is_empty());
    harness.state_mut().playback_mut().playing = false;
    harness.step();
    let release_s = harness.state().history()[0].animation.release_s();

    let slider = harness.get_by_role_and_label(Role::Slider, "time (s)");
    slider.set_value_accesskit(0.02);
    harness.step();
    let early = harness.state().scene_now();
    assert!((early.time_s - 0.02).abs() < 1e-9, "t = {}", early.time_s);

    let slider = harness.get_by_role_and_label(Role::Slider, "time (s)");
    slider.set_value_accesskit(release_s);
    harness.step();
    let at_release = harness.state().scene_now();
    assert!((at_release.time_s - release_s).abs() < 1e-9);

    let (a, b) = (early.tip_m(), at_release.tip_m());
    let moved = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    // The arm swings through tens of centimetres between the run-up and the release.
    assert!(moved > 0.05, "the tip moved {moved} m");
    // Paused: scrubbing does not start the playback.
    assert!(!harness.state().playback().playing);
}

#[test]
fn a_click_above_the_horizon_sets_no_target() {
    let mut harness = harness();
    harness.state_mut().camera_mut().pitch_rad = 0.0;
    harness.step();
    let rect = harness.state().viewport_rect().unwrap();
    click(&mut harness, rect.center_top() + egui::vec2(0.0, 5.0));
    assert!(harness.state().pending_targets().is_empty());
    assert!(harness.state().status().contains("horizon"));
}

#[test]
fn history_select_delete_clear() {
    let mut harness = harness();
    for goal in [GOAL, [-0.4, 0.3]] {
        let n = harness.state().history().len();
        let pos = harness.state().screen_point_of(goal).unwrap();
        click(&mut harness, pos);
        step_until(&mut harness, move |wb| wb.history().len() == n + 1);
    }
    assert_eq!(harness.state().selected().unwrap().id, 2);
    harness.get_by_label_contains("#1 ").click();
    harness.step();
    harness.step();
    assert_eq!(harness.state().selected().unwrap().id, 1);
    harness.get_all_by_label("Delete").next().unwrap().click();
    harness.step();
    harness.step();
    let ids: Vec<u64> = harness.state().history().iter().map(|e| e.id).collect();
    assert_eq!(ids, vec![2]);
    harness.get_by_label("Clear history").click();
    harness.step();
    harness.step();
    assert!(harness.state().history().is_empty());
}
