//! Targets anywhere, through the shipped release model on the paper arm: a point at a height,
//! a box, walls, a moving target; each thrown in the simulator and judged on the exact flight
//! from the simulated release state (`TargetReport`), open loop and refined. And the reasons
//! a target is out of reach, on the command line.

use elastoss::model::{InverseModel, Model, ReleaseModel};
use elastoss::scenario::Scenario;
use elastoss::solve::aim::{AimOptions, Thrower};
use elastoss::target::{OpenBox, Target, Wall};
use elastoss::throw::SimulatedArm;
use std::process::Command;

fn thrower() -> Thrower {
    Thrower::new(
        Scenario::paper(),
        Model::shipped(),
        Some(InverseModel::shipped()),
        None,
    )
    .unwrap()
    .with_release(ReleaseModel::shipped())
}

fn refined() -> AimOptions {
    AimOptions {
        refine: true,
        ..AimOptions::default()
    }
}

/// The release model's held-out ground landings, through the exact flight, are as good as a
/// landing model's: within 2 mm mean (the direct model's is 0.89 mm), 20 mm max.
#[test]
fn shipped_release_model_predicts_landings_through_the_flight() {
    let release = ReleaseModel::shipped();
    let metrics = release.metrics.unwrap();
    assert!(metrics.test_mean_mm < 2.0, "{metrics:?}");
    assert!(metrics.test_max_mm < 20.0, "{metrics:?}");
    assert_eq!(release.levels.as_deref().map(<[f64]>::len), Some(6));
}

/// A point at -1.2 m: the simulated flight comes down through z = -1.2 within 0.07 % of d
/// of the goal open loop (the goal's mean), 0.01 % refined.
#[test]
fn point_at_a_height_is_met_open_loop_and_refined() {
    let thrower = thrower();
    let target = Target::Point([0.8, -0.3, -1.2]);
    let mut arm = SimulatedArm::new(&thrower.scenario);
    let aim = thrower
        .aim_target(&target, &[], &refined(), &mut arm)
        .unwrap();
    let g = aim.geometry.as_ref().unwrap();
    let open = g.open_loop.as_ref().unwrap();
    let last = g.refined.as_ref().unwrap();
    assert_eq!(open.arrival_m[2], -1.2);
    assert!(open.miss_mm < 0.0083 * 1e3 * aim.d_m, "{open:?}");
    assert!(last.miss_mm < 0.0001 * 1e3 * aim.d_m, "{last:?}");
    // The report's miss is the arrival's distance from the goal.
    let [x, y, _] = last.arrival_m;
    assert!(((x - 0.8).hypot(y + 0.3) * 1e3 - last.miss_mm).abs() < 1e-9);
}

/// A box of 14 cm with 10 cm walls on the ground: entered through the opening, landed on the
/// floor, both inside the walls by at least the margin's worth after refinement; and a flight
/// sampled finely never passes through a wall below the rim.
#[test]
fn box_is_entered_through_the_top() {
    let thrower = thrower();
    let b = OpenBox {
        floor_m: [0.9, 0.2, -1.5],
        width_m: 0.14,
        depth_m: 0.14,
        wall_height_m: 0.1,
    };
    let mut arm = SimulatedArm::new(&thrower.scenario);
    let aim = thrower
        .aim_target(&Target::Box(b), &[], &refined(), &mut arm)
        .unwrap();
    let g = aim.geometry.as_ref().unwrap();
    let last = g.last().unwrap();
    let [rim, floor] = last.box_clearance_mm.unwrap();
    assert!(last.clear && rim > 0.0 && floor > 0.0, "{last:?}");
    // Below the rim, the flight is inside the walls all the way to the floor.
    let release = aim.refined.as_ref().unwrap().outcome.release;
    let g_m_s2 = thrower.scenario.gravity_m_s2;
    for k in 0..=1000 {
        let t = last.flight_s * k as f64 / 1000.0;
        let p = elastoss::throw::flight_position(&release, g_m_s2, t);
        if p[2] < b.rim_z_m() {
            assert!(
                (p[0] - 0.9).abs() < 0.07 && (p[1] - 0.2).abs() < 0.07,
                "through a wall at {p:?}"
            );
        }
    }
}

/// A wall between the base and the goal: the flight passes above its top by a positive
/// clearance and still lands on the goal.
#[test]
fn wall_is_cleared() {
    let thrower = thrower();
    let wall = Wall {
        from: [0.6, -1.0],
        to: [0.6, 1.0],
        height_m: 0.4,
    };
    let mut arm = SimulatedArm::new(&thrower.scenario);
    let aim = thrower
        .aim_target(&Target::Ground([1.0, 0.1]), &[wall], &refined(), &mut arm)
        .unwrap();
    let last = aim.geometry.as_ref().unwrap().last().unwrap().clone();
    let clearance = last.wall_clearance_mm[0].expect("the flight passes over the wall");
    assert!(clearance > 0.0, "{last:?}");
    assert!(last.miss_mm < 0.0001 * 1e3 * aim.d_m, "{last:?}");
}

/// A target moving at 0.5 m/s: where it is when the object lands is where the object lands.
#[test]
fn moving_target_is_met_where_it_is_at_the_landing() {
    let thrower = thrower();
    let target = Target::Moving {
        start_m: [0.7, -0.2],
        velocity_m_s: [0.3, 0.4],
    };
    let mut arm = SimulatedArm::new(&thrower.scenario);
    let aim = thrower
        .aim_target(&target, &[], &refined(), &mut arm)
        .unwrap();
    let last = aim.geometry.as_ref().unwrap().last().unwrap().clone();
    let at = last.target_at_arrival_m.unwrap();
    let [x, y, _] = last.arrival_m;
    let distance_mm = 1e3 * (x - at[0]).hypot(y - at[1]);
    assert!((distance_mm - last.miss_mm).abs() < 1e-6, "{last:?}");
    assert!(last.miss_mm < 0.0001 * 1e3 * aim.d_m, "{last:?}");
}

fn elastoss(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(args)
        .output()
        .unwrap()
}

/// Out of reach, said in one line with the reason: too high, behind a wall, outside the
/// workspace at the height; bad spellings name their flag. Exit code 2, nothing on stdout.
#[test]
fn out_of_reach_targets_are_refused_with_the_reason() {
    for (args, expect) in [
        (vec!["--target", "0.8,-0.3,0.5"], "too high"),
        (
            vec!["--target", "1.0,0.0", "--wall", "0.5,-2,0.5,2,3"],
            "behind a wall",
        ),
        (
            vec!["--target", "5,5,-1.3"],
            "outside the reachable workspace at z = -1.3",
        ),
        (vec!["--box", "1,0,-1.5,0.1,0.1"], "--box"),
        (vec!["--moving", "1,0,x,0"], "--moving"),
        (vec!["--target", "1,0", "--wall", "0,0,0,0,1"], "--wall"),
    ] {
        let mut all = vec!["solve"];
        all.extend(args.iter().copied());
        let out = elastoss(&all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(stderr.contains(expect), "{all:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{all:?}: {stderr}");
        assert!(out.stdout.is_empty());
    }
}

/// `solve --box ... --json` reports the meeting: where it came down, the clearances, clear.
#[test]
fn solve_box_json_reports_the_meeting() {
    let out = elastoss(&[
        "solve",
        "--box",
        "0.9,-0.2,-1.5,0.14,0.14,0.1",
        "--refine",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["meeting"]["clear"], true, "{json}");
    assert_eq!(json["target"]["Box"]["width_m"], 0.14, "{json}");
    assert_eq!(json["landing"][2], -1.5, "{json}");
    let clearance = &json["meeting"]["box_clearance_mm"];
    assert!(clearance[0].as_f64().unwrap() > 0.0 && clearance[1].as_f64().unwrap() > 0.0);
}

/// `evaluate --boxes` and `--target-height` run and give their JSON.
#[test]
fn evaluations_off_the_ground_give_their_json() {
    let report = std::env::temp_dir().join(format!("elastoss-boxes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&report);
    let out = elastoss(&[
        "evaluate",
        "--boxes",
        "16",
        "--box-size",
        "0.14",
        "--refine",
        "--json",
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["boxes"], 16);
    assert_eq!(json["hits"], 16, "{json}");
    assert!(json["misses"].as_object().unwrap().is_empty(), "{json}");
    // The report keeps every box's throw and draws them; the terminal gets the summary.
    assert!(json.get("throws").is_none());
    let kept: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("boxes.json")).unwrap()).unwrap();
    assert_eq!(kept["throws"].as_array().unwrap().len(), 16);
    for figure in ["boxes.png", "box_clearance.png"] {
        assert!(report.join(figure).is_file(), "{figure}");
    }
    std::fs::remove_dir_all(&report).unwrap();
    let out = elastoss(&[
        "evaluate",
        "--target-height",
        "-1.3",
        "--goals",
        "16",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["target_height_m"], -1.3);
    assert_eq!(json["categories"]["all"]["throws"], 16);
    // Open loop: every goal within 0.83 % of d at that height.
    assert!(
        json["categories"]["all"]["max_percent"].as_f64().unwrap() < 0.83,
        "{json}"
    );
}

/// Any arm, from the command line: a small grid of the long soft arm, its direct and release
/// models (small and briefly trained), and a point at a height, a box and a moving target on
/// it refined on its own simulator to 0.01 % of d. The models are rough; the refinement
/// through the exact flight makes up for them.
#[test]
fn an_arm_of_our_own_throws_at_heights_boxes_and_moving_targets() {
    let dir = std::env::temp_dir().join(format!("elastoss-targets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/long-soft.json"
    );
    let ok = |args: &[&str]| {
        let out = elastoss(args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    };
    let (data, model, release) = (path("d.csv"), path("model.json"), path("release.json"));
    ok(&[
        "dataset",
        "--scenario",
        scenario,
        "--out",
        &data,
        "--levels",
        "0.45,0.15,-0.15,-0.45",
    ]);
    let small = ["--units", "32", "--max-epochs", "150", "--patience", "150"];
    let mut train = vec!["train", "--data", &data, "--out", &model];
    train.extend(small);
    ok(&train);
    let mut train = vec!["train", "--release", "--data", &data, "--out", &release];
    train.extend(small);
    ok(&train);
    // release.json beside model.json goes with it (trained on the same data).
    let out = ok(&["workspace", "--data", &data, "--json"]);
    let d: f64 = serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["d_m"]
        .as_f64()
        .unwrap();
    let solve = |flag: &str, value: &str| {
        let out = ok(&[
            "solve", "--model", &model, flag, value, "--refine", "--json",
        ]);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    // Goals a third of d out, inside every height's region of such an arm.
    let (x, y) = (0.33 * d, 0.1 * d);
    for (flag, value) in [
        ("--target", format!("{x},{y},-1.35")),
        ("--box", format!("{x},{y},-1.5,0.2,0.2,0.08")),
        ("--moving", format!("{x},{y},0.2,-0.3")),
    ] {
        let json = solve(flag, &value);
        let meeting = &json["meeting"];
        assert_eq!(meeting["clear"], true, "{flag} {value}: {json}");
        let miss = meeting["miss_mm"].as_f64().unwrap();
        assert!(
            miss < 1e-4 * 1e3 * d,
            "{flag} {value}: miss {miss} mm: {json}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
