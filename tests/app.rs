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

#[path = "common/kittest.rs"]
mod kittest;

const SIZE: [f32; 2] = [1440.0, 900.0];
/// The UI clock's step per frame (the harness moves egui's time by this each step).
const STEP_S: f32 = 1.0 / 60.0;
/// How long a throw may take in wall time before the test gives up (solve + simulation take
/// tens of milliseconds; the CI machine is shared).
const WORKER_TIMEOUT: Duration = Duration::from_secs(60);

fn harness() -> Harness<'static, Workbench> {
    harness_of(WorkbenchConfig::shipped(None))
}

/// A window of the usual size on a workbench of `config`, laid out.
fn harness_of(config: WorkbenchConfig) -> Harness<'static, Workbench> {
    let mut harness = Harness::builder()
        .with_size(SIZE)
        .with_step_dt(STEP_S)
        .build_ui_state(|ui, wb: &mut Workbench| wb.ui(ui), Workbench::new(config));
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
fn a_scenario_of_another_arm_is_shown_but_not_thrown_with_the_paper_model() {
    let mut harness = harness();
    let dir = scratch("other-arm");
    let mut stiffer = elastoss::scenario::Scenario::paper();
    stiffer.name = "stiffer".into();
    stiffer.rod.youngs_modulus_pa *= 1.08;
    let path = dir.join("stiffer.json");
    std::fs::write(&path, serde_json::to_string(&stiffer).unwrap()).unwrap();
    harness.state_mut().load_scenario(&path).unwrap();
    assert!(
        harness.state().status().contains("no thrower for this arm"),
        "{}",
        harness.state().status()
    );
    assert!(harness.state().arm_mismatch().is_err());
    let ctx = harness.ctx.clone();
    harness.state_mut().throw_at(&ctx, GOAL);
    assert!(harness.state().pending_targets().is_empty(), "no throw");
    assert!(harness.state().status().contains("rod.youngs_modulus_pa"));
    // The paper preset again: throws as before.
    harness
        .state_mut()
        .load_scenario("assets/scenarios/paper.json".as_ref())
        .unwrap();
    assert!(harness.state().arm_mismatch().is_ok());
    harness.state_mut().throw_at(&ctx, GOAL);
    assert_eq!(harness.state().pending_targets().len(), 1);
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

/// The whole window mid-throw, rendered by the CPU rasteriser, against the snapshot in
/// tests/snapshots/app_window.png (`UPDATE_SNAPSHOTS=1` rewrites it). The wall-clock timings
/// (solve, simulation, click to first frame) are masked: they differ from run to run.
///
/// Tolerance: egui_kittest's per-pixel colour threshold (0.6, its default) and at most 500
/// differing pixels of the 1.15 million: the model's f32 kernel may round differently on a
/// CPU without AVX2, which can move the arm's edge by a pixel here and there; a moved panel,
/// a missing shape or a changed text differs in thousands of pixels.
#[test]
fn snapshot_of_the_window_mid_throw() {
    let size = [1280.0, 900.0];
    let mut harness = Harness::builder()
        .with_size(size)
        .with_step_dt(STEP_S)
        .renderer(kittest::Raster::new())
        .build_ui_state(
            |ui, wb: &mut Workbench| wb.ui(ui),
            Workbench::new(WorkbenchConfig::shipped(None)),
        );
    harness.step();
    harness.step();
    for goal in [[-0.8, 0.9], GOAL] {
        let n = harness.state().history().len();
        let pos = harness.state().screen_point_of(goal).unwrap();
        click(&mut harness, pos);
        step_until(&mut harness, move |wb| wb.history().len() == n + 1);
    }
    // Mid-flight of the second throw, paused.
    let playback = harness.state_mut().playback_mut();
    playback.playing = false;
    playback.time_s = 0.3;
    harness.remove_cursor();
    harness.step();
    harness.step();
    for row in ["solve", "simulate", "click to first frame"] {
        let r = harness.get_by_label(row).rect();
        let panel_right = elastoss::app::SIDE_PANEL_WIDTH;
        harness.mask(egui::Rect::from_min_max(
            r.min,
            egui::pos2(panel_right, r.max.y),
        ));
    }
    let options = egui_kittest::SnapshotOptions::new()
        .threshold(0.6)
        .max_failed_pixels(500);
    harness.snapshot_options("app_window", &options);
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-app-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The entity paths of a recording's data (not its blueprint).
fn recorded_entities(path: &std::path::Path) -> Vec<String> {
    use re_sdk::log::{Chunk, LogMsg};
    let file = std::fs::File::open(path).expect("the recording exists");
    let mut entities = Vec::new();
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        if let LogMsg::ArrowMsg(store, arrow) = msg.expect("the recording decodes") {
            if !store.is_blueprint() {
                let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
                entities.push(chunk.entity_path().to_string());
            }
        }
    }
    entities
}

/// Every throw goes to the session's recording; Save recording completes the file with the
/// throws so far, and recording goes on: after closing, the file holds every throw.
#[test]
fn throws_are_recorded_and_save_completes_the_file() {
    let dir = scratch("recording");
    let mut harness = harness_of(WorkbenchConfig::shipped(Some(dir.clone())));
    let path = harness.state().recording_path().unwrap().to_path_buf();
    assert_eq!(path.parent(), Some(dir.as_path()));
    let pos = harness.state().screen_point_of(GOAL).unwrap();
    click(&mut harness, pos);
    step_until(&mut harness, |wb| {
        wb.history().first().is_some_and(|e| e.recorded.is_some())
    });
    assert_eq!(
        harness.state().history()[0].recorded,
        Some(Ok(Some(path.clone())))
    );
    harness.get_by_label("Save recording").click();
    harness.step();
    step_until(&mut harness, |wb| {
        wb.recording_status().starts_with("saved")
    });
    let saved = recorded_entities(&path);
    assert!(
        saved.iter().any(|e| e.starts_with("/throws/0/")),
        "{saved:?}"
    );
    assert!(!saved.iter().any(|e| e.starts_with("/throws/1/")));

    let pos = harness.state().screen_point_of([-0.4, 0.3]).unwrap();
    click(&mut harness, pos);
    step_until(&mut harness, |wb| {
        wb.history().get(1).is_some_and(|e| e.recorded.is_some())
    });
    drop(harness);
    let closed = recorded_entities(&path);
    assert!(closed.iter().any(|e| e.starts_with("/throws/0/")));
    assert!(
        closed.iter().any(|e| e.starts_with("/throws/1/")),
        "{closed:?}"
    );
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "only the recording: {leftovers:?}");
}

fn elastoss() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
}

#[test]
fn without_a_display_plain_elastoss_says_so_in_one_line() {
    let out = elastoss()
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("no display"), "{stderr}");
    assert!(stderr.contains("elastoss app --headless"), "{stderr}");
    assert!(stderr.contains("elastoss help"), "{stderr}");
    assert!(out.stdout.is_empty());
}

#[test]
fn headless_run_clicks_each_target_and_renders_the_window() {
    let dir = scratch("headless");
    let shot = dir.join("app.png");
    let out = elastoss()
        .current_dir(&dir)
        .args([
            "app",
            "--headless",
            "--target",
            "0.6,0.45",
            "--target",
            "-0.4,0.3",
            "--size",
            "800x600",
            "--screenshot",
            shot.to_str().unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let throws = report["throws"].as_array().unwrap();
    assert_eq!(throws.len(), 2);
    for (throw, target) in throws.iter().zip([[0.6, 0.45], [-0.4, 0.3]]) {
        let goal: Vec<f64> = serde_json::from_value(throw["goal"].clone()).unwrap();
        assert!((goal[0] - target[0]).hypot(goal[1] - target[1]) < PICK_TOLERANCE_M);
        assert!(throw["error_mm"].as_f64().unwrap() < 50.0);
        assert!(throw["click_to_first_frame_ms"]
            .as_f64()
            .unwrap()
            .is_finite());
    }
    let image = image::open(&shot).unwrap();
    assert_eq!((image.width(), image.height()), (800, 600));
    // The session recording went to ./recordings.
    let recording = report["recording"].as_str().unwrap();
    assert!(dir.join(recording).is_file(), "{recording}");

    let bad = elastoss()
        .args(["app", "--headless", "--size", "12x"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--size"));
}

/// With refinement on, the throw shown becomes the refined one once it arrives, and it lands
/// closer: within the refinement's tolerance of 0.01 % of d (0.13 mm for d = 1.27 m), against
/// the open loop's millimetres.
#[test]
fn refinement_replaces_the_throw_with_a_closer_one() {
    // A goal near the base, which the shipped model's open loop misses by about 1.7 mm.
    const NEAR_BASE: [f64; 2] = [0.3, 0.2];
    let mut harness = harness();
    harness.state_mut().settings_mut().refine = true;
    let pos = harness.state().screen_point_of(NEAR_BASE).unwrap();
    click(&mut harness, pos);
    step_until(&mut harness, |wb| {
        wb.history().first().is_some_and(|e| e.refinement.is_some())
    });
    let entry = harness.state().history()[0].clone();
    let d_m = harness.state().region().unwrap().d_m;
    let open_loop_mm = 1e3 * elastoss::solve::goal::miss_m(&entry.open_loop, entry.goal);
    let tolerance_mm = 1e3 * 1e-4 * d_m;
    assert!(
        open_loop_mm > tolerance_mm,
        "the premise: the open loop misses by more than the tolerance ({open_loop_mm} mm)"
    );
    assert!(entry.error_mm() < open_loop_mm);
    assert!(entry.error_mm() < tolerance_mm, "{} mm", entry.error_mm());
    assert_eq!(entry.tau(), entry.refinement.as_ref().unwrap().tau);
    assert_eq!(
        entry.landing_m(),
        entry.refinement.as_ref().unwrap().landing
    );
}

/// How long a tiny learn run may take in wall time: about 6 s on one thread of a quiet
/// machine (729 throws, then a small training and a 20-goal check); the CI machine is shared.
const LEARN_TIMEOUT: Duration = Duration::from_secs(300);

/// Steps until `done`, like [`step_until`] but with the learn run's timeout; returns the longest
/// frame (a frame that waited on the learning thread would take seconds).
fn step_learning(
    harness: &mut Harness<'_, Workbench>,
    mut done: impl FnMut(&Workbench) -> bool,
) -> Duration {
    let started = Instant::now();
    let mut longest = Duration::ZERO;
    while !done(harness.state()) {
        assert!(
            started.elapsed() < LEARN_TIMEOUT,
            "timed out; learn status: {}",
            harness.state().learn_status()
        );
        std::thread::sleep(Duration::from_millis(2));
        let frame = Instant::now();
        harness.step();
        longest = longest.max(frame.elapsed());
    }
    longest
}

/// A workbench on the shipped model whose "Learn" runs a tiny configuration into `throwers`:
/// 3 levels per actuation value (729 throws), one 128-unit network, a 20-goal check, on one
/// thread (slow enough for the test to cancel the dataset midway).
fn tiny_learning_workbench(throwers: &std::path::Path, scenario: Option<&str>) -> Workbench {
    let arm = elastoss::scenario::Scenario::load(SHORT_STIFF.as_ref()).unwrap();
    let mut options = elastoss::learn::LearnOptions::new(&arm, std::path::PathBuf::new(), 1);
    let b = arm.actuation.tau_bound;
    options.levels = vec![-b, 0.0, b];
    options.config.members = 1;
    options.config.max_epochs = 1000;
    options.check_goals = 20;
    options.aimed_throws = 40;
    let mut config = WorkbenchConfig::shipped(None);
    config.throwers_dir = throwers.to_path_buf();
    config.learn_options = Some(options);
    if let Some(path) = scenario {
        config.scenario = elastoss::scenario::Scenario::load(path.as_ref()).unwrap();
        config.scenario_source = path.to_string();
    }
    Workbench::new(config)
}

const SHORT_STIFF: &str = "assets/scenarios/short-stiff.json";

/// The open-loop tolerance of the tiny thrower's throws, as a fraction of d (see the test).
const OPEN_LOOP_TOLERANCE_OF_D: f64 = 0.10;

/// The workbench learns a loaded arm: the panel says what is missing, Learn runs the stages
/// in the background (the frames go on), Cancel stops it in the dataset and Learn again
/// continues from the rows kept, and then a click throws with the new thrower on the new arm.
/// Later, the arm loaded again (or given at start, or to `elastoss app --scenario`) takes its
/// finished thrower at once.
#[test]
fn the_workbench_learns_a_loaded_arm_cancels_resumes_and_throws_with_it() {
    let dir = scratch("learn");
    let throwers = dir.join("throwers");
    let mut harness = Harness::builder()
        .with_size([1440.0, 1400.0])
        .with_step_dt(STEP_S)
        .build_ui_state(
            |ui, wb: &mut Workbench| wb.ui(ui),
            tiny_learning_workbench(&throwers, None),
        );
    harness.step();
    harness.step();
    harness
        .state_mut()
        .load_scenario(SHORT_STIFF.as_ref())
        .unwrap();
    harness.step();
    assert!(harness.state().arm_mismatch().is_err());
    harness.get_by_label_contains("missing: a thrower for the arm 'short-stiff'");
    let folder = harness.state().thrower_dir();
    assert!(folder.starts_with(&throwers), "{}", folder.display());

    // Learn, and cancel once the dataset is under way (100 of its 529 throws, about 0.6 s:
    // of the 729 rows, those mirroring an earlier one are not thrown; of the 27 triples of
    // levels -b, 0, b, the 8 of +-b pair up, so 23 kinds of a and as many of b).
    harness.get_by_label("Learn to throw with this arm").click();
    harness.step();
    assert!(harness.state().is_learning());
    let longest = step_learning(&mut harness, |wb| {
        wb.learn_progress()
            .is_some_and(|p| p.stage == "dataset" && p.unit == "throws" && p.done >= 100)
    });
    let p = harness.state().learn_progress().unwrap().clone();
    assert_eq!(p.total, 23 * 23);
    harness.get_by_label_contains("stage 1 of 6: dataset");
    harness.get_by_label_contains("left;");
    harness.get_by_label("Cancel").click();
    harness.step();
    let longer = step_learning(&mut harness, |wb| !wb.is_learning());
    let status = harness.state().learn_status().to_string();
    assert!(status.contains("cancelled during dataset"), "{status}");
    assert!(harness.state().arm_mismatch().is_err(), "no thrower yet");
    assert!(!folder.join("model.json").exists());

    // Learn again: the dataset continues from the rows kept, then the other stages run.
    harness.get_by_label("Learn to throw with this arm").click();
    harness.step();
    let mut resumed = None;
    let mut stages = Vec::new();
    let longest_again = step_learning(&mut harness, |wb| {
        if let Some(p) = wb.learn_progress() {
            if p.stage == "dataset" && p.unit == "throws" {
                resumed = Some(p.resumed);
            }
            if stages.last() != Some(&p.stage) {
                stages.push(p.stage.clone());
            }
        }
        !wb.is_learning()
    });
    let resumed = resumed.expect("the dataset's progress was seen");
    // Every throw reported before Cancel was kept and taken over, not thrown again.
    assert!(
        resumed >= p.done && resumed < 23 * 23,
        "the resumed run took over {resumed} throws; {} were done at Cancel",
        p.done
    );
    assert_eq!(
        stages,
        ["dataset", "inverse", "pilot", "aimed", "model", "check"]
    );
    let status = harness.state().learn_status().to_string();
    assert!(
        status.starts_with("learnt a thrower for 'short-stiff'"),
        "{status}"
    );
    // The UI thread never waited on the learning thread: the dataset alone takes seconds.
    let longest = longest.max(longer).max(longest_again);
    assert!(longest < Duration::from_secs(2), "a frame took {longest:?}");

    // The model panel names the new model's arm, and the workbench throws with it.
    let wb = harness.state();
    assert!(wb.arm_mismatch().is_ok(), "{}", wb.status());
    assert_eq!(wb.model().arm().unwrap().name, "short-stiff");
    assert_eq!(
        std::path::Path::new(wb.model_source()),
        folder.join("model.json")
    );
    harness.step();
    assert!(harness
        .get_all_by_label_contains("short-stiff (")
        .next()
        .is_some());
    let d_m = harness.state().region().unwrap().d_m;
    let goal = [[0.3, 0.2], [0.2, 0.1], [0.1, 0.3], [0.0, 0.2]]
        .into_iter()
        .find(|&g| harness.state().region().unwrap().contains(g))
        .expect("a reachable goal near the base");
    harness.state_mut().settings_mut().refine = true;
    let pos = harness.state().screen_point_of(goal).unwrap();
    click(&mut harness, pos);
    step_learning(&mut harness, |wb| {
        wb.history().first().is_some_and(|e| e.refinement.is_some())
    });
    let entry = harness.state().history()[0].clone();
    assert_eq!(entry.scenario.name, "short-stiff");
    assert!((entry.goal[0] - goal[0]).hypot(entry.goal[1] - goal[1]) < PICK_TOLERANCE_M);
    // Open loop, the tiny thrower is coarse: with 3 levels per value its training throws are
    // a whole level (0.6) apart, and its 20-goal check missed by up to 2.9 % of d (this goal:
    // 3.2 %, 24 mm). 10 % of d (75 mm) is that resolution with room for another CPU's
    // rounding; a solve that failed, or aimed with another arm's model, lands farther.
    let open_loop_mm = 1e3 * elastoss::solve::goal::miss_m(&entry.open_loop, entry.goal);
    assert!(
        open_loop_mm < OPEN_LOOP_TOLERANCE_OF_D * 1e3 * d_m,
        "open loop {open_loop_mm} mm, d = {d_m} m"
    );
    // Refined on this arm's simulator, the throw lands within the refinement's tolerance,
    // 0.01 % of d (0.075 mm for d = 0.748 m), whatever the model's own error.
    assert!(
        entry.error_mm() < 1e-4 * 1e3 * d_m,
        "refined {} mm",
        entry.error_mm()
    );

    eprintln!(
        "learnt: resumed {resumed} of 729 rows; throw at {goal:?}: open loop {open_loop_mm:.3} mm, refined {:.4} mm (d = {d_m:.4} m)",
        entry.error_mm()
    );

    // The paper preset: the shipped model again. The short arm again: its thrower at once.
    harness
        .state_mut()
        .load_scenario("assets/scenarios/paper.json".as_ref())
        .unwrap();
    assert!(harness.state().arm_mismatch().is_ok());
    assert!(
        harness.state().model_source().starts_with("shipped model"),
        "{}",
        harness.state().model_source()
    );
    harness
        .state_mut()
        .load_scenario(SHORT_STIFF.as_ref())
        .unwrap();
    assert!(harness.state().arm_mismatch().is_ok());
    assert_eq!(harness.state().model().arm().unwrap().name, "short-stiff");
    // A third arm has no thrower: shown, not thrown, and the status says why.
    let mut stiffer = elastoss::scenario::Scenario::paper();
    stiffer.name = "stiffer".into();
    stiffer.rod.youngs_modulus_pa *= 1.08;
    let path = dir.join("stiffer.json");
    std::fs::write(&path, serde_json::to_string(&stiffer).unwrap()).unwrap();
    harness.state_mut().load_scenario(&path).unwrap();
    assert!(harness.state().arm_mismatch().is_err());
    let ctx = harness.ctx.clone();
    let throws = harness.state().history().len();
    harness.state_mut().throw_at(&ctx, goal);
    assert!(harness.state().pending_targets().is_empty(), "no throw");
    assert_eq!(harness.state().history().len(), throws);
    assert!(harness.state().status().contains("no thrower for this arm"));
    drop(harness);

    // A new workbench started on the short arm finds its finished thrower in the folder.
    let wb = tiny_learning_workbench(&throwers, Some(SHORT_STIFF));
    assert!(wb.arm_mismatch().is_ok(), "{}", wb.status());
    assert_eq!(
        std::path::Path::new(wb.model_source()),
        folder.join("model.json")
    );
    drop(wb);
    // So does `elastoss app --scenario F` without --model.
    let out = elastoss()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["app", "--headless", "--no-record", "--json", "--scenario"])
        .arg(SHORT_STIFF)
        .arg("--throwers")
        .arg(&throwers)
        .arg("--target")
        .arg(format!("{},{}", goal[0], goal[1]))
        .args(["--size", "800x600"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let error_mm = report["throws"][0]["error_mm"].as_f64().unwrap();
    assert!(
        error_mm < OPEN_LOOP_TOLERANCE_OF_D * 1e3 * d_m,
        "open loop {error_mm} mm"
    );
}

/// A left drag in the viewport from `from` to `to`, in steps (egui tells a drag from a click
/// by the distance moved).
fn drag(harness: &mut Harness<'_, Workbench>, from: Pos2, to: Pos2) {
    let button = |pos, pressed| Event::PointerButton {
        pos,
        button: PointerButton::Primary,
        pressed,
        modifiers: Modifiers::NONE,
    };
    harness.event(Event::PointerMoved(from));
    harness.step();
    harness.event(button(from, true));
    harness.step();
    for k in 1..=8 {
        let s = k as f32 / 8.0;
        harness.event(Event::PointerMoved(from + s * (to - from)));
        harness.step();
    }
    harness.event(button(to, false));
    harness.step();
}

/// Where the world point `p` is on screen in the last frame's viewport.
fn screen_of(harness: &Harness<'_, Workbench>, p: [f64; 3]) -> Pos2 {
    let wb = harness.state();
    let rect = wb.viewport_rect().expect("laid out");
    wb.camera().project(rect, p).expect("in view")
}

/// The box tool: pressed on the ground and dragged up, the box's floor goes to the height
/// pointed at; let go, the throw lands on its floor inside the walls, the scene rests the
/// object there, and the session's recording holds the box.
#[test]
fn a_box_dragged_up_from_the_ground_is_thrown_into() {
    use elastoss::app::Tool;
    use elastoss::target::Target;
    let dir = scratch("box");
    let mut harness = harness_of(WorkbenchConfig::shipped(Some(dir.clone())));
    harness.state_mut().placing_mut().tool = Tool::Box;
    let ground = harness.state().scenario().ground_z_m;
    let spot = [0.9, 0.2];
    let from = screen_of(&harness, [spot[0], spot[1], ground]);
    let to = screen_of(&harness, [spot[0], spot[1], ground + 0.15]);
    drag(&mut harness, from, to);
    step_until(&mut harness, |wb| {
        wb.history().first().is_some_and(|e| e.recorded.is_some())
    });
    let entry = harness.state().history()[0].clone();
    let Target::Box(b) = entry.placed else {
        panic!("placed {:?}", entry.placed);
    };
    // The pointer is at f32 pixels, a pixel is a few mm here: within 5 mm of the height
    // dragged to, and on the spot pressed within the pick tolerance.
    assert!((b.floor_m[2] - (ground + 0.15)).abs() < 5e-3, "{b:?}");
    assert!((b.floor_m[0] - spot[0]).hypot(b.floor_m[1] - spot[1]) < PICK_TOLERANCE_M);
    assert_eq!((b.width_m, b.wall_height_m), (0.14, 0.1));
    let meeting = entry.animation.meeting().expect("met").clone();
    let [rim, floor] = meeting.box_clearance_mm.unwrap();
    assert!(rim > 0.0 && floor > 0.0, "{meeting:?}");
    assert_eq!(entry.clear(), Some(true));
    // The height the panel shows is the one dragged to.
    assert_eq!(harness.state().placing().height_m, b.floor_m[2] - ground);
    step_until(&mut harness, |wb| !wb.playback().playing);
    let scene = harness.state().scene_now();
    assert_eq!(scene.phase, Phase::Landed);
    assert_eq!(scene.landing_m.unwrap()[2], b.floor_m[2]);
    drop(harness);
    let path = std::fs::read_dir(&dir)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let entities = recorded_entities(&path);
    assert!(
        entities.iter().any(|e| e == "/throws/0/world/box"),
        "{entities:?}"
    );
}

/// The wall tool: a drag along the ground stands a wall; a later click on a ground point
/// behind it throws over it (clearing it, with the clearance shown); the point and moving
/// tools place where clicked, at the panel's height and velocity.
#[test]
fn a_dragged_wall_is_cleared_and_points_and_moving_targets_are_placed_by_clicks() {
    use elastoss::app::Tool;
    use elastoss::target::Target;
    let mut harness = harness();
    let ground = harness.state().scenario().ground_z_m;
    harness.state_mut().placing_mut().tool = Tool::Wall;
    harness.state_mut().placing_mut().wall_height_m = 0.3;
    let a = screen_of(&harness, [0.6, -0.6, ground]);
    let b = screen_of(&harness, [0.6, 0.6, ground]);
    drag(&mut harness, a, b);
    let walls = harness.state().walls().to_vec();
    assert_eq!(walls.len(), 1, "{}", harness.state().status());
    assert!((walls[0].from[0] - 0.6).abs() < PICK_TOLERANCE_M);
    assert!((walls[0].to[1] - 0.6).abs() < PICK_TOLERANCE_M);
    assert_eq!(walls[0].height_m, 0.3);

    harness.state_mut().placing_mut().tool = Tool::Ground;
    let pos = screen_of(&harness, [1.0, 0.1, ground]);
    click(&mut harness, pos);
    step_until(&mut harness, |wb| !wb.history().is_empty());
    let entry = harness.state().history()[0].clone();
    assert_eq!(entry.walls, walls);
    let meeting = entry.animation.meeting().expect("met").clone();
    assert!(
        meeting.wall_clearance_mm[0].is_some_and(|c| c > 0.0),
        "{meeting:?}"
    );
    assert_eq!(entry.clear(), Some(true));
    harness.state_mut().clear_walls();

    harness.state_mut().placing_mut().tool = Tool::Point;
    harness.state_mut().placing_mut().height_m = 0.2;
    let pos = screen_of(&harness, [0.8, -0.3, ground]);
    click(&mut harness, pos);
    step_until(&mut harness, |wb| wb.history().len() == 2);
    let entry = harness.state().history()[1].clone();
    assert!(matches!(entry.placed, Target::Point([.., z]) if z == ground + 0.2));
    assert!(entry.walls.is_empty());
    // The release model's held-out landings are 1.4 mm off on average: 20 mm is a broken aim.
    assert!(entry.error_mm() < 20.0, "{} mm", entry.error_mm());
    let arrival = entry.animation.meeting().unwrap().arrival_m;
    assert_eq!(entry.animation.landing_point_m(), arrival);

    harness.state_mut().placing_mut().tool = Tool::Moving;
    harness.state_mut().placing_mut().velocity_m_s = [0.0, 0.4];
    let pos = screen_of(&harness, [0.7, -0.4, ground]);
    click(&mut harness, pos);
    step_until(&mut harness, |wb| wb.history().len() == 3);
    let entry = harness.state().history()[2].clone();
    assert!(
        matches!(entry.placed, Target::Moving { velocity_m_s, .. } if velocity_m_s == [0.0, 0.4])
    );
    let meeting = entry.animation.meeting().unwrap();
    let at = meeting.target_at_arrival_m.unwrap();
    let landing = entry.landing_m();
    assert!(1e3 * (landing[0] - at[0]).hypot(landing[1] - at[1]) < 20.0);
    assert!(at[1] > -0.4 + 0.1, "it moved: {at:?}");
}

/// A real arm behind the workbench (8 % stiffer, 20 % more damped, 3 % weaker, releasing 1 ms
/// later; hidden from the solver): the first throw misses it by about a decimetre, each throw's
/// landing identifies the arm anew (on a thread of its own), and from the third throw on the
/// model's answers corrected on the identified arm land within a few millimetres.
#[test]
fn on_a_real_arm_each_throw_identifies_it_and_the_next_lands_closer() {
    let mut real = elastoss::scenario::Scenario::paper();
    real.name = "hidden".to_string();
    real.rod.youngs_modulus_pa *= 1.08;
    real.rod.shear_modulus_pa *= 1.08;
    real.rod.damping_per_s *= 1.2;
    real.actuation.torque_density_scale_nm_per_m *= 0.97;
    real.release_s += 40.0 * real.time_step_s;
    let config = WorkbenchConfig {
        real_arm: Some(real),
        ..WorkbenchConfig::shipped(None)
    };
    let mut harness = harness_of(config);
    let ground = harness.state().scenario().ground_z_m;
    for (k, goal) in [[0.8, -0.3], [0.5, 0.4], [-0.6, 0.7], [0.2, -0.9]]
        .into_iter()
        .enumerate()
    {
        let pos = screen_of(&harness, [goal[0], goal[1], ground]);
        click(&mut harness, pos);
        step_until(&mut harness, |wb| wb.history().len() == k + 1 && !wb.busy());
    }
    let errors: Vec<f64> = harness
        .state()
        .history()
        .iter()
        .map(|e| e.error_mm())
        .collect();
    assert!(errors[0] > 50.0, "the arm is mismatched: {errors:?}");
    assert!(errors[2] < 5.0 && errors[3] < 5.0, "{errors:?}");
    let real = harness.state().real_arm().expect("a real arm");
    assert_eq!(real.observations, 4);
    let fit = real.identified.as_ref().expect("identified");
    assert_eq!(fit.observations, 4);
    assert!(fit.residual_mm < 1.0, "{}", fit.residual_mm);
    // The panel says what is thrown on and what was identified.
    harness.get_by_label_contains("throwing on 'hidden'");
    harness.get_by_label_contains("youngs_modulus_pa");
}

/// Real hardware (`app --typed-landings`): the workbench cannot see the arm; the test plays
/// the person who watches each throw land (on a hidden arm, as a stand-in) and types the
/// landing into the Real arm panel. Those landings identify the arm, and after three of them the
/// next throw's actuation lands on the hidden arm within a few millimetres of its goal.
#[test]
fn typed_landings_identify_the_arm_for_the_next_throw() {
    let mut hidden = elastoss::scenario::Scenario::paper();
    hidden.rod.youngs_modulus_pa *= 0.93;
    hidden.rod.shear_modulus_pa *= 0.93;
    hidden.rod.damping_per_s *= 0.85;
    hidden.actuation.torque_density_scale_nm_per_m *= 1.03;
    hidden.release_s -= 20.0 * hidden.time_step_s;
    let config = WorkbenchConfig {
        typed_landings: true,
        ..WorkbenchConfig::shipped(None)
    };
    let mut harness = harness_of(config);
    let ground = harness.state().scenario().ground_z_m;
    let mut misses = Vec::new();
    for (k, goal) in [[0.8, -0.3], [0.5, 0.4], [-0.6, 0.7], [0.2, -0.9]]
        .into_iter()
        .enumerate()
    {
        let pos = screen_of(&harness, [goal[0], goal[1], ground]);
        click(&mut harness, pos);
        step_until(&mut harness, |wb| wb.history().len() == k + 1 && !wb.busy());
        // Where the hardware put it: typed into the panel's field.
        let tau = harness.state().history()[k].tau();
        let landed = throw(&hidden, &Actuation::mirrored(tau), Extent::ToRelease)
            .unwrap()
            .landing_point_m;
        misses.push(1e3 * (landed[0] - goal[0]).hypot(landed[1] - goal[1]));
        let field = |harness: &Harness<'_, Workbench>| {
            harness
                .get_all_by_role(Role::TextInput)
                .find(|n| {
                    n.accesskit_node()
                        .label()
                        .is_some_and(|l| l.contains("landed at"))
                })
                .expect("the landing field")
                .accesskit_node()
                .id()
        };
        let id = field(&harness);
        harness.get_by(|n| n.id() == id).focus();
        harness.step();
        harness
            .get_by(|n| n.id() == id)
            .type_text(&format!("{},{}", landed[0], landed[1]));
        harness.step();
        harness.get_by_label("Observe").click();
        harness.step();
        step_until(&mut harness, |wb| !wb.busy());
        let entry = &harness.state().history()[k];
        assert_eq!(entry.observed_landing, Some([landed[0], landed[1]]));
    }
    let real = harness.state().real_arm().unwrap();
    assert!(misses[0] > 30.0, "the arm is mismatched: {misses:?}");
    assert!(misses[3] < 5.0, "{misses:?}; {}", real.status);
    assert_eq!(real.observations, 4);
    assert!(real.identified.is_some());
}
