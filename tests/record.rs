//! Recordings read back with the Rerun decoder: the entity layout of the interface spec, the
//! rod's frames at the display rate, and the release, landing and error of the throw itself.

use elastoss::actuation::Actuation;
use elastoss::record::{self, RecordOptions, Session};
use elastoss::scenario::Scenario;
use elastoss::throw::{frame_interval_steps, throw, Extent};
use re_log_encoding::DecoderApp;
use re_sdk::log::{Chunk, LogMsg};
use re_sdk::time::TimeInt;
use re_sdk::{ComponentIdentifier, TimelineName};
use re_sdk_types::archetypes::{Arrows3D, LineStrips3D, Points3D, Scalars, TextLog};
use re_sdk_types::components::{LineStrip3D, Position3D, Radius, Scalar, Text, Vector3D};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const TAU: [f64; 6] = [0.5, -0.3, 0.1, -0.1, 0.3, -0.5];
const GOAL: [f64; 2] = [0.6, -0.4];

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-record-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The recording's data chunks by entity path, and whether a blueprint came with it.
struct Recording {
    chunks: BTreeMap<String, Vec<Chunk>>,
    blueprint_entities: Vec<String>,
    blueprint_activated: bool,
    /// Stores (recording, blueprint) with a manifest in the footer.
    footers: Vec<bool>,
}

fn read(path: &Path) -> Recording {
    let file = std::fs::File::open(path).expect("the recording exists");
    let mut decoder = DecoderApp::decode_lazy(std::io::BufReader::new(file));
    let mut recording = Recording {
        chunks: BTreeMap::new(),
        blueprint_entities: Vec::new(),
        blueprint_activated: false,
        footers: Vec::new(),
    };
    for msg in decoder.by_ref() {
        match msg.expect("the recording decodes") {
            LogMsg::ArrowMsg(store, arrow) => {
                let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
                let entity = chunk.entity_path().to_string();
                if store.is_blueprint() {
                    recording.blueprint_entities.push(entity);
                } else {
                    let entity = entity.trim_start_matches('/').to_string();
                    recording.chunks.entry(entity).or_default().push(chunk);
                }
            }
            LogMsg::BlueprintActivationCommand(_) => recording.blueprint_activated = true,
            _ => {}
        }
    }
    recording.footers = decoder
        .rrd_manifests()
        .expect("manifests")
        .iter()
        .map(|manifest| manifest.store_id.is_blueprint())
        .collect();
    recording.footers.sort();
    recording
}

/// One timed value of a component: (time on `sim_time`, the row's values).
type Rows<C> = Vec<(Option<f64>, Vec<C>)>;

impl Recording {
    fn entities(&self) -> Vec<&str> {
        self.chunks.keys().map(String::as_str).collect()
    }

    /// Every row of `component` at `entity`, in time order; the time is `None` for static data.
    fn rows<C: re_sdk::Component + Clone>(
        &self,
        entity: &str,
        component: ComponentIdentifier,
    ) -> Rows<C> {
        let timeline = TimelineName::from(record::TIMELINE);
        let mut rows = Vec::new();
        for chunk in self.chunks.get(entity).map(Vec::as_slice).unwrap_or(&[]) {
            let times: Vec<TimeInt> = chunk
                .iter_component_indices(timeline, component)
                .map(|(t, _)| t)
                .collect();
            for (time, values) in times.into_iter().zip(chunk.iter_component::<C>(component)) {
                let time = (!chunk.is_static()).then(|| time.as_i64() as f64 * 1e-9);
                rows.push((time, values.to_vec()));
            }
        }
        rows.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        rows
    }

    fn positions(&self, entity: &str) -> Rows<Position3D> {
        self.rows(entity, Points3D::descriptor_positions().component)
    }

    fn texts(&self, entity: &str) -> Vec<String> {
        self.rows::<Text>(entity, TextLog::descriptor_text().component)
            .into_iter()
            .flat_map(|(_, texts)| texts.into_iter().map(|t| t.as_str().to_string()))
            .collect()
    }
}

fn assert_close(got: [f32; 3], want: [f64; 3], what: &str) {
    for k in 0..3 {
        // The recording holds f32: 1e-6 relative, on coordinates of a few metres.
        assert!(
            (got[k] as f64 - want[k]).abs() < 1e-5,
            "{what}: got {got:?}, want {want:?}"
        );
    }
}

fn assert_time(got: Option<f64>, want: f64, what: &str) {
    let got = got.unwrap_or_else(|| panic!("{what}: static, expected a time"));
    // The timeline holds whole nanoseconds.
    assert!(
        (got - want).abs() < 2e-9,
        "{what}: at {got} s, want {want} s"
    );
}

/// Checks one throw's entities below `prefix` against `outcome`.
fn check_throw(
    rec: &Recording,
    prefix: &str,
    scenario: &Scenario,
    actuation: &Actuation,
    goal: Option<[f64; 2]>,
    rate_hz: f64,
) {
    let outcome = &throw(scenario, actuation, Extent::ToEnd).unwrap();
    let e = |name: &str| format!("{prefix}{name}");
    let rod = rec.rows::<LineStrip3D>(&e("world/rod"), LineStrips3D::descriptor_strips().component);
    // Frames every round(1 / (rate dt)) steps, from step 0 to the end of the forward phase.
    let every = frame_interval_steps(scenario, rate_hz);
    let expected_frames = scenario.end_step() / every + 1;
    assert_eq!(rod.len(), expected_frames, "{prefix}rod frames");
    for (k, (time, strips)) in rod.iter().enumerate() {
        assert_time(
            *time,
            (k * every) as f64 * scenario.time_step_s,
            "rod frame",
        );
        assert_eq!(strips.len(), 1, "one strip per frame");
        assert_eq!(strips[0].0.len(), scenario.rod.elements + 1, "all nodes");
        assert_eq!(strips[0].0[0].0, [0.0; 3], "the clamped base");
    }
    let radii = rec.rows::<Radius>(&e("world/rod"), LineStrips3D::descriptor_radii().component);
    assert_eq!(
        radii[0].1[0].scene_units(),
        Some(scenario.rod.radius_m as f32)
    );
    let tips = rec.positions(&e("world/tip"));
    assert_eq!(
        tips.len(),
        expected_frames + 1,
        "the tip every frame and at the release"
    );
    for (time, strips) in &rod {
        let tip = tips
            .iter()
            .find(|(t, _)| t == time)
            .expect("a tip per frame");
        assert_eq!(tip.1[0].0, *strips[0].0.last().unwrap(), "tip = last node");
    }

    let release = outcome.release;
    let rel = rec.positions(&e("world/release"));
    assert_eq!(rel.len(), 1);
    assert_time(rel[0].0, release.time_s, "release");
    assert_close(rel[0].1[0].0.into(), release.position_m, "release point");
    let arrow = e("world/release/velocity");
    let origins = rec.rows::<Position3D>(&arrow, Arrows3D::descriptor_origins().component);
    assert_close(origins[0].1[0].0.into(), release.position_m, "arrow origin");
    let vectors = rec.rows::<Vector3D>(&arrow, Arrows3D::descriptor_vectors().component);
    let v: [f32; 3] = vectors[0].1[0].0.into();
    let scale = v[0] as f64 / release.velocity_m_s[0];
    assert!(scale > 0.0, "the arrow points along the velocity");
    assert_close(
        v,
        release.velocity_m_s.map(|c| c * scale),
        "arrow ∥ velocity",
    );

    let flight = rec.rows::<LineStrip3D>(
        &e("world/flight"),
        LineStrips3D::descriptor_strips().component,
    );
    assert_eq!(flight.len(), 1);
    assert_time(flight[0].0, release.time_s, "flight path");
    let path = &flight[0].1[0].0;
    assert_close(
        path[0].0,
        release.position_m,
        "flight starts at the release",
    );
    let landed_s = release.time_s + outcome.flight_time_s;
    assert_close(
        path.last().unwrap().0,
        outcome.landing_point_m,
        "flight ends on the ground",
    );

    let landing = rec.positions(&e("world/landing"));
    assert_eq!(landing.len(), 1);
    assert_time(landing[0].0, landed_s, "landing");
    assert_close(
        landing[0].1[0].0.into(),
        outcome.landing_point_m,
        "landing point",
    );
    let object = rec.positions(&e("world/object"));
    assert_close(
        object.last().unwrap().1[0].0.into(),
        outcome.landing_point_m,
        "object lands",
    );
    assert!(
        object.len() as f64 >= outcome.flight_time_s * rate_hz,
        "the object flies at the display rate"
    );

    let log = rec.texts(&e("log"));
    // The actuation line reads back to the actuation: "actuation: tau_ru = [..], tau = [..]".
    let line = log
        .iter()
        .find(|t| t.starts_with("actuation: "))
        .expect("the actuation is logged");
    let sets: Vec<Vec<f64>> = line
        .split('[')
        .skip(1)
        .map(|part| {
            let numbers = part.split(']').next().unwrap();
            numbers.split(", ").map(|v| v.parse().unwrap()).collect()
        })
        .collect();
    assert_eq!(
        sets,
        [actuation.run_up.to_vec(), actuation.forward.to_vec()],
        "{line}"
    );
    let errors = rec.rows::<Scalar>(
        &e("metrics/error_mm"),
        Scalars::descriptor_scalars().component,
    );
    match goal {
        Some(goal) => {
            let want = 1e3
                * (outcome.landing_point_m[0] - goal[0])
                    .hypot(outcome.landing_point_m[1] - goal[1]);
            assert_eq!(errors.len(), 1);
            assert_time(errors[0].0, landed_s, "error");
            assert!(
                (errors[0].1[0].0 .0 - want).abs() < 1e-9,
                "error {errors:?} vs {want}"
            );
            assert!(
                log.iter().any(|t| t == &format!("error {want:.1} mm")),
                "{log:?}"
            );
            let target = rec.positions(&e("world/target"));
            assert_eq!(target[0].0, None, "the target is static");
            assert_close(
                target[0].1[0].0.into(),
                [goal[0], goal[1], scenario.ground_z_m],
                "target",
            );
        }
        None => {
            assert!(errors.is_empty(), "no goal, no error");
            assert!(
                !rec.chunks.contains_key(&e("world/target")),
                "no goal, no target"
            );
        }
    }
}

#[test]
fn one_throw_has_the_layout_and_the_throws_numbers() {
    let dir = scratch("one");
    let out = dir.join("paper.rrd");
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored(TAU);
    let notes = vec!["solver: basin-hopping, 20 hops, 35 ms".to_string()];
    let report = record::record_throw(&scenario, &actuation, Some(GOAL), &notes, &out).unwrap();
    assert_eq!(report.path.as_deref(), Some(out.as_path()));
    assert!(
        !dir.join("paper.rrd.tmp").exists(),
        "the temporary file is renamed"
    );

    let outcome = throw(&scenario, &actuation, Extent::ToEnd).unwrap();
    assert_eq!(
        report.throws[0].outcome, outcome,
        "recording does not change the throw"
    );
    let rec = read(&out);
    assert_eq!(
        rec.footers,
        [false, true],
        "the footer indexes the recording and its blueprint"
    );
    let entities = rec.entities();
    for entity in [
        "world",
        "world/ground",
        "world/base",
        "world/target",
        "world/rod",
        "world/tip",
        "world/release",
        "world/release/velocity",
        "world/flight",
        "world/object",
        "world/landing",
        "metrics/error_mm",
        "log",
    ] {
        assert!(
            entities.contains(&entity),
            "{entity} missing from {entities:?}"
        );
    }
    check_throw(
        &rec,
        "",
        &scenario,
        &actuation,
        Some(GOAL),
        record::DEFAULT_FRAME_RATE_HZ,
    );
    let log = rec.texts("log");
    assert!(log.contains(&notes[0]), "solver notes in the log: {log:?}");
    assert!(
        log.contains(&"goal (0.6000, -0.4000) m".to_string()),
        "{log:?}"
    );
    assert_eq!(
        report.throws[0].rod_frames,
        rec.positions("world/tip").len() - 1
    );

    assert!(rec.blueprint_activated, "the blueprint is activated");
    let views = rec
        .blueprint_entities
        .iter()
        .filter(|e| e.starts_with("/view/"));
    assert!(
        views.count() >= 3,
        "scene, series and log views: {:?}",
        rec.blueprint_entities
    );
    assert!(rec.blueprint_entities.iter().any(|e| e == "/time_panel"));
}

#[test]
fn display_rate_sets_the_rod_frames_and_no_goal_means_no_error() {
    let dir = scratch("rate");
    let out = dir.join("fast.rrd");
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored([0.3, 0.2, -0.4, 0.1, 0.0, 0.5]);
    let options = RecordOptions {
        frame_rate_hz: 2000.0,
        ..RecordOptions::default()
    };
    let report =
        record::record_throw_with(&scenario, &actuation, None, &[], Some(&out), &options).unwrap();
    assert_eq!(report.throws[0].error_mm, None);
    check_throw(&read(&out), "", &scenario, &actuation, None, 2000.0);
}

#[test]
fn a_session_puts_each_throw_below_its_number() {
    let dir = scratch("session");
    let out = dir.join("session.rrd");
    let scenario = Scenario::paper();
    let sets = [
        (Actuation::mirrored(TAU), Some(GOAL)),
        (Actuation::mirrored([-0.2, 0.4, 0.0, 0.5, -0.1, 0.2]), None),
    ];
    let mut session = Session::create(Some(&out), &RecordOptions::default()).unwrap();
    for (actuation, goal) in &sets {
        session.add_throw(&scenario, actuation, *goal, &[]).unwrap();
    }
    let report = session.finish().unwrap();
    assert_eq!(report.throws.len(), 2);
    let rec = read(&out);
    assert_eq!(rec.footers, [false, true]);
    for (n, (actuation, goal)) in sets.iter().enumerate() {
        check_throw(
            &rec,
            &format!("throws/{n}/"),
            &scenario,
            actuation,
            *goal,
            record::DEFAULT_FRAME_RATE_HZ,
        );
    }
    assert!(
        !rec.chunks.contains_key("world/rod"),
        "nothing outside throws/N/"
    );
}

#[test]
fn a_session_given_up_leaves_no_file() {
    let dir = scratch("dropped");
    let out = dir.join("dropped.rrd");
    let mut session = Session::create(Some(&out), &RecordOptions::default()).unwrap();
    session
        .add_throw(&Scenario::paper(), &Actuation::mirrored(TAU), None, &[])
        .unwrap();
    drop(session);
    assert!(!out.exists() && !dir.join("dropped.rrd.tmp").exists());
}

#[test]
fn bad_requests_are_refused_without_a_file() {
    let dir = scratch("bad");
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored(TAU);
    let missing = dir.join("no/such/dir/r.rrd");
    let err = record::record_throw(&scenario, &actuation, None, &[], &missing).unwrap_err();
    assert!(err.message().contains("cannot write"), "{err}");
    let out = dir.join("r.rrd");
    let options = RecordOptions {
        frame_rate_hz: 0.0,
        ..RecordOptions::default()
    };
    let err = record::record_throw_with(&scenario, &actuation, None, &[], Some(&out), &options)
        .unwrap_err();
    assert!(err.message().contains("display rate"), "{err}");
    let err = record::record_throw_with(
        &scenario,
        &actuation,
        None,
        &[],
        None,
        &RecordOptions::default(),
    )
    .unwrap_err();
    assert!(err.message().contains("needs a file"), "{err}");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "nothing written"
    );
}

fn elastoss(args: &[&str], path_env: Option<&str>) -> (bool, String, String) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_elastoss"));
    command.args(args);
    if let Some(path) = path_env {
        command.env("PATH", path);
    }
    let output = command.output().expect("the binary runs");
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn the_record_command_writes_the_recording_and_prints_its_path() {
    let dir = scratch("cli");
    let out = dir.join("cli.rrd");
    let out_text = out.to_str().unwrap();
    let (ok, stdout, stderr) = elastoss(
        &[
            "record",
            "--tau",
            "0.5,-0.3,0.1,-0.1,0.3,-0.5",
            "--target",
            "0.6,-0.4",
            "--out",
            out_text,
            "--json",
        ],
        None,
    );
    assert!(ok, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
    assert_eq!(json["path"], out_text);
    let scenario = Scenario::paper();
    check_throw(
        &read(&out),
        "",
        &scenario,
        &Actuation::mirrored(TAU),
        Some(GOAL),
        1000.0,
    );

    // Refusals: one line on stderr naming the flag, no file.
    let refused = |args: &[&str], path_env: Option<&str>, expected: &str| {
        let (ok, stdout, stderr) = elastoss(args, path_env);
        assert!(!ok && stdout.is_empty(), "{args:?} should fail");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    };
    let other = dir.join("other.rrd");
    let other = other.to_str().unwrap();
    refused(
        &["record", "--target", "5,5", "--out", other],
        None,
        "--target: (5, 5) is outside the reachable workspace",
    );
    refused(
        &["record", "--tau", "0.5,0,0,0,0,0"],
        None,
        "--out: required",
    );
    refused(
        &["record", "--tau", "0.9,0,0,0,0,0", "--out", other],
        None,
        "--tau",
    );
    refused(
        &["record", "--tau", "0.5,0,0,0,0,0", "--spawn"],
        Some(dir.to_str().unwrap()),
        "--spawn: no `rerun` viewer on PATH (`pip install rerun-sdk==0.36.*` provides it)",
    );
    assert!(!Path::new(other).exists());
}

#[test]
fn a_target_alone_is_solved_on_the_shipped_model_and_logged() {
    let dir = scratch("target");
    let out = dir.join("target.rrd");
    let (ok, stdout, stderr) = elastoss(
        &[
            "record",
            "--target",
            "0.8,-0.3",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
        None,
    );
    assert!(ok, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    // The shipped model misses by its own error only: a few millimetres at most here.
    let error_mm = json["error_mm"].as_f64().unwrap();
    assert!(error_mm < 20.0, "error {error_mm} mm");
    let texts = read(&out).texts("log");
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("solver: Basin-Hopping on the model")),
        "{texts:?}"
    );
}
