//! Recordings read back with the Rerun decoder: the entity layout of the interface spec, the
//! rod's frames at the display rate, the time series of each throw against the simulator's
//! own state, the release, landing and error of the throw itself, and sessions of several
//! throws on their own stretches of the timeline.

mod common;
use common::listing;

use elastoss::actuation::{Actuation, TimeProfile};
use elastoss::record::{self, RecordOptions, Session, SessionThrow};
use elastoss::rod::rotation::turn;
use elastoss::rod::RodModel;
use elastoss::scenario::Scenario;
use elastoss::throw::{frame_interval_steps, throw, throw_observed, Extent};
use elastoss::ErrorKind;
use re_log_encoding::DecoderApp;
use re_sdk::log::{Chunk, LogMsg};
use re_sdk::time::TimeInt;
use re_sdk::{ComponentIdentifier, TimelineName};
use re_sdk_types::archetypes::{Arrows3D, Clear, LineStrips3D, Points3D, Scalars, TextLog};
use re_sdk_types::components::{
    ClearIsRecursive, LineStrip3D, Position3D, Radius, Scalar, Text, Vector3D,
};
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

    /// The values of `component` at `entity` in the row logged last (the one a latest-at
    /// query shows where all rows share one time, as a throw's do on the `throw` timeline).
    fn last_logged<C: re_sdk::Component + Clone>(
        &self,
        entity: &str,
        component: ComponentIdentifier,
    ) -> Vec<C> {
        let timeline = TimelineName::from(record::THROW_TIMELINE);
        let mut last = None;
        for chunk in self.chunks.get(entity).map(Vec::as_slice).unwrap_or(&[]) {
            let ids: Vec<re_sdk::log::RowId> = chunk
                .iter_component_indices(timeline, component)
                .map(|(_, id)| id)
                .collect();
            for (id, values) in ids.into_iter().zip(chunk.iter_component::<C>(component)) {
                if last.as_ref().is_none_or(|(best, _)| id > *best) {
                    last = Some((id, values.to_vec()));
                }
            }
        }
        last.expect("rows").1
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

    fn labels(&self, entity: &str) -> Vec<String> {
        self.rows::<Text>(entity, Points3D::descriptor_labels().component)
            .into_iter()
            .flat_map(|(_, texts)| texts.into_iter().map(|t| t.as_str().to_string()))
            .collect()
    }

    /// The values of a one-scalar series, with their times.
    fn scalars(&self, entity: &str) -> Vec<(Option<f64>, f64)> {
        self.rows::<Scalar>(entity, Scalars::descriptor_scalars().component)
            .into_iter()
            .map(|(time, values)| {
                assert_eq!(values.len(), 1, "{entity}: one value per row");
                (time, values[0].0 .0)
            })
            .collect()
    }

    /// The values on the `throw` timeline of every timed row of `entity` and below.
    fn throw_sequence(&self, prefix: &str) -> Vec<i64> {
        let timeline = TimelineName::from(record::THROW_TIMELINE);
        let mut values = Vec::new();
        for (entity, chunks) in &self.chunks {
            if !entity.starts_with(prefix) {
                continue;
            }
            for chunk in chunks.iter().filter(|c| !c.is_static()) {
                match chunk.timelines().get(&timeline) {
                    Some(column) => values.extend(column.times().map(|t| t.as_i64())),
                    None => panic!("{entity}: a timed chunk off the throw timeline"),
                }
            }
        }
        values
    }

    /// Whether any chunk is on the `throw` timeline.
    fn has_throw_timeline(&self) -> bool {
        let timeline = TimelineName::from(record::THROW_TIMELINE);
        self.chunks
            .values()
            .flatten()
            .any(|chunk| chunk.timelines().contains_key(&timeline))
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

/// One throw as the tests expect to find it in a recording.
struct Expected<'a> {
    scenario: &'a Scenario,
    actuation: Actuation,
    goal: Option<[f64; 2]>,
    rate_hz: f64,
    /// Where its run-up starts on `sim_time`.
    start_s: f64,
    /// Its number in a session (below `throws/N/`); `None` alone.
    number: Option<usize>,
}

impl Expected<'_> {
    fn alone(
        scenario: &Scenario,
        actuation: Actuation,
        goal: Option<[f64; 2]>,
        rate_hz: f64,
    ) -> Expected<'_> {
        Expected {
            scenario,
            actuation,
            goal,
            rate_hz,
            start_s: 0.0,
            number: None,
        }
    }

    fn prefix(&self) -> String {
        self.number
            .map_or(String::new(), |n| format!("throws/{n}/"))
    }

    fn label(&self, what: &str) -> String {
        self.number
            .map_or(what.to_string(), |n| format!("{what} {n}"))
    }
}

/// The simulator's own state at each displayed frame, from an independent run: (time, tip
/// speed, the rod's bend/twist energy from `Rod::energy`).
fn observed(scenario: &Scenario, actuation: &Actuation, rate_hz: f64) -> Vec<[f64; 3]> {
    let mut frames = Vec::new();
    throw_observed(scenario, actuation, Extent::ToEnd, rate_hz, &mut |rod| {
        let [x, y, z] = rod.tip_velocity();
        frames.push([
            rod.time_s(),
            (x * x + y * y + z * z).sqrt(),
            rod.energy().bend_twist,
        ]);
    })
    .unwrap();
    frames
}

/// Checks one throw's entities against a throw simulated here.
fn check_throw(rec: &Recording, expected: &Expected) {
    let Expected {
        scenario,
        actuation,
        goal,
        rate_hz,
        start_s,
        ..
    } = *expected;
    let actuation = &actuation;
    let prefix = &expected.prefix();
    let outcome = &throw(scenario, actuation, Extent::ToEnd).unwrap();
    let e = |name: &str| format!("{prefix}{name}");
    let rod = rec.rows::<LineStrip3D>(&e("world/rod"), LineStrips3D::descriptor_strips().component);
    // Frames every round(1 / (rate dt)) steps, from step 0 to the end of the forward phase.
    let every = frame_interval_steps(scenario, rate_hz);
    let expected_frames = scenario.end_step() / every + 1;
    let frame_time = |k: usize| (k * every) as f64 * scenario.time_step_s;
    assert_eq!(rod.len(), expected_frames, "{prefix}rod frames");
    for (k, (time, strips)) in rod.iter().enumerate() {
        assert_time(*time, start_s + frame_time(k), "rod frame");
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

    // The series sampled every frame: one value per displayed frame, at the rod's times,
    // equal to the simulator's own state there.
    let state = observed(scenario, actuation, rate_hz);
    assert_eq!(state.len(), expected_frames);
    let speeds = rec.scalars(&e("metrics/tip_speed_m_s"));
    let energies = rec.scalars(&e("metrics/bending_energy_j"));
    assert_eq!(speeds.len(), expected_frames, "tip speed per frame");
    assert_eq!(energies.len(), expected_frames, "bending energy per frame");
    for (k, [t, speed, energy]) in state.iter().enumerate() {
        assert_time(speeds[k].0, start_s + t, "tip speed");
        assert_time(energies[k].0, start_s + t, "bending energy");
        assert_eq!(speeds[k].1, *speed, "tip speed = |v_tip| at frame {k}");
        // The same sum as Rod::energy's, in the same order: equal to rounding.
        assert!(
            (energies[k].1 - energy).abs() <= 1e-12 * energy.abs().max(1e-12),
            "bending energy at frame {k}: {} vs {energy}",
            energies[k].1
        );
    }
    assert!(
        energies.iter().any(|(_, e)| *e > 1e-3),
        "the swing bends the rod: {energies:?}"
    );
    // The control values the arm receives: the time profile's weights at the frame times.
    let profile = TimeProfile::new(scenario);
    for (k, name) in record::CONTROL_NAMES.iter().enumerate() {
        let series = rec.scalars(&e(&format!("metrics/actuation/{name}")));
        assert_eq!(series.len(), expected_frames, "{name} per frame");
        for (j, (time, value)) in series.iter().enumerate() {
            let t = frame_time(j);
            assert_time(*time, start_s + t, name);
            let (w_ru, w_fw) = profile.weights(t);
            let want = w_ru * actuation.run_up[k] + w_fw * actuation.forward[k];
            assert_eq!(*value, want, "{name} at {t} s");
        }
    }

    if expected.number.is_some() {
        // Stepping to the throw on the `throw` timeline shows its last state: the rod at the
        // end of the forward phase with its tip, the object on the ground.
        let last_rod = &rod.last().unwrap().1[0].0;
        let shown = rec.last_logged::<LineStrip3D>(
            &e("world/rod"),
            LineStrips3D::descriptor_strips().component,
        );
        assert_eq!(&shown[0].0, last_rod);
        let tip = rec
            .last_logged::<Position3D>(&e("world/tip"), Points3D::descriptor_positions().component);
        assert_eq!(tip[0].0, *last_rod.last().unwrap());
        let object = rec.last_logged::<Position3D>(
            &e("world/object"),
            Points3D::descriptor_positions().component,
        );
        assert_close(
            object[0].0.into(),
            outcome.landing_point_m,
            "object shown on the ground",
        );
    }

    let release = outcome.release;
    let rel = rec.positions(&e("world/release"));
    assert_eq!(rel.len(), 1);
    assert_time(rel[0].0, start_s + release.time_s, "release");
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
    let [vx, vy, vz] = release.velocity_m_s;
    let speed = (vx * vx + vy * vy + vz * vz).sqrt();
    let elevation = vz.atan2(vx.hypot(vy)).to_degrees();
    let release_speed = rec.scalars(&e("metrics/release_speed_m_s"));
    assert_eq!(release_speed.len(), 1);
    assert_time(
        release_speed[0].0,
        start_s + release.time_s,
        "release speed",
    );
    assert!((release_speed[0].1 - speed).abs() <= 1e-12 * speed);
    let release_angle = rec.scalars(&e("metrics/release_angle_deg"));
    assert_eq!(release_angle.len(), 1);
    assert_time(
        release_angle[0].0,
        start_s + release.time_s,
        "release angle",
    );
    assert!((release_angle[0].1 - elevation).abs() <= 1e-12 * elevation.abs().max(1.0));
    if release.time_s == frame_time((release.time_s / frame_time(1)).round() as usize) {
        // The release is a displayed frame: the release speed is the tip speed there.
        let at = speeds
            .iter()
            .find(|(t, _)| (t.unwrap() - (start_s + release.time_s)).abs() < 2e-9)
            .expect("a frame at the release");
        assert!((at.1 - speed).abs() <= 1e-12 * speed);
    }

    let flight = rec.rows::<LineStrip3D>(
        &e("world/flight"),
        LineStrips3D::descriptor_strips().component,
    );
    assert_eq!(flight.len(), 1);
    assert_time(flight[0].0, start_s + release.time_s, "flight path");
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
    assert_time(landing[0].0, start_s + landed_s, "landing");
    assert_close(
        landing[0].1[0].0.into(),
        outcome.landing_point_m,
        "landing point",
    );
    assert_eq!(rec.labels(&e("world/landing")), [expected.label("landing")]);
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
    // The actuation line reads back to the actuation to its 4 decimals:
    // "actuation: tau_ru = [..], tau = [..]".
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
    assert_eq!(sets.len(), 2, "{line}");
    for (got, want) in sets.iter().zip([actuation.run_up, actuation.forward]) {
        assert_eq!(got.len(), 6, "{line}");
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 0.5e-4 + 1e-12, "{line}");
        }
    }
    for number in line.split(['[', ']', ',', ' ']).filter(|t| t.contains('.')) {
        let decimals = number.split('.').nth(1).unwrap().len();
        assert_eq!(decimals, 4, "control values to 4 decimals: {line}");
    }
    let release_line = format!(
        "release at {:.4} s at ({:.3}, {:.3}, {:.3}) m, velocity ({vx:.2}, {vy:.2}, {vz:.2}) m/s: {speed:.2} m/s at {elevation:.1} deg elevation",
        release.time_s, release.position_m[0], release.position_m[1], release.position_m[2]
    );
    assert!(log.contains(&release_line), "{release_line} in {log:?}");
    let [lx, ly, _] = outcome.landing_point_m;
    let landed_line = format!(
        "landed at ({lx:.3}, {ly:.3}) m after {:.4} s of flight",
        outcome.flight_time_s
    );
    assert!(log.contains(&landed_line), "{landed_line} in {log:?}");
    let errors = rec.scalars(&e("metrics/error_mm"));
    match goal {
        Some(goal) => {
            let want = 1e3
                * (outcome.landing_point_m[0] - goal[0])
                    .hypot(outcome.landing_point_m[1] - goal[1]);
            assert_eq!(errors.len(), 1);
            assert_time(errors[0].0, start_s + landed_s, "error");
            assert!(
                (errors[0].1 - want).abs() < 1e-9,
                "error {errors:?} vs {want}"
            );
            assert!(
                log.iter().any(|t| t == &format!("error {want:.3} mm")),
                "{log:?}"
            );
            assert!(
                log.contains(&format!("goal ({:.3}, {:.3}) m", goal[0], goal[1])),
                "{log:?}"
            );
            let target = rec.positions(&e("world/target"));
            match expected.number {
                None => assert_eq!(target[0].0, None, "the target is static"),
                // In a session it is shown with its throw.
                Some(_) => assert_time(target[0].0, start_s, "target"),
            }
            assert_close(
                target[0].1[0].0.into(),
                [goal[0], goal[1], scenario.ground_z_m],
                "target",
            );
            assert_eq!(rec.labels(&e("world/target")), [expected.label("target")]);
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
    assert_eq!(
        listing(&dir),
        ["paper.rrd"],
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
        "metrics/tip_speed_m_s",
        "metrics/actuation/a1",
        "metrics/actuation/a2",
        "metrics/actuation/a3",
        "metrics/actuation/b1",
        "metrics/actuation/b2",
        "metrics/actuation/b3",
        "metrics/bending_energy_j",
        "metrics/release_speed_m_s",
        "metrics/release_angle_deg",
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
        &Expected::alone(
            &scenario,
            actuation,
            Some(GOAL),
            record::DEFAULT_FRAME_RATE_HZ,
        ),
    );
    assert!(!rec.has_throw_timeline(), "one throw: no throw timeline");
    let log = rec.texts("log");
    assert!(log.contains(&notes[0]), "solver notes in the log: {log:?}");
    assert!(
        log.contains(&"goal (0.600, -0.400) m".to_string()),
        "{log:?}"
    );
    assert!(
        log.contains(&"actuation: tau_ru = [-0.5000, 0.3000, -0.1000, 0.1000, -0.3000, 0.5000], tau = [0.5000, -0.3000, 0.1000, -0.1000, 0.3000, -0.5000]".to_string()),
        "{log:?}"
    );
    let recorded = &report.throws[0];
    assert_eq!(recorded.rod_frames, rec.positions("world/tip").len() - 1);
    assert_eq!(recorded.start_s, 0.0);
    let landed_s = outcome.release.time_s + outcome.flight_time_s;
    assert_eq!(
        recorded.end_s,
        landed_s.max(scenario.end_step() as f64 * scenario.time_step_s)
    );

    assert!(rec.blueprint_activated, "the blueprint is activated");
    // Scene, three series beside it, the log with two more series below.
    assert_eq!(views(&rec), 7, "{:?}", rec.blueprint_entities);
    assert!(rec.blueprint_entities.iter().any(|e| e == "/time_panel"));
}

/// The views of the recording's blueprint.
fn views(rec: &Recording) -> usize {
    let mut views: Vec<&String> = rec
        .blueprint_entities
        .iter()
        .filter(|e| e.starts_with("/view/") && e.matches('/').count() == 2)
        .collect();
    views.sort();
    views.dedup();
    views.len()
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
    check_throw(
        &read(&out),
        &Expected::alone(&scenario, actuation, None, 2000.0),
    );
}

/// Checks a session's throws: each below its number with the layout of one throw, on its own
/// stretch of `sim_time` after the previous one's, at its number on the `throw` timeline,
/// its scene cleared when the next starts, and the overview of every target and landing.
fn check_session(
    rec: &Recording,
    report: &record::RecordReport,
    scenario: &Scenario,
    throws: &[(Actuation, Option<[f64; 2]>)],
) {
    assert_eq!(report.throws.len(), throws.len());
    assert_eq!(rec.footers, [false, true]);
    let mut previous_end = f64::NEG_INFINITY;
    for (n, ((actuation, goal), recorded)) in throws.iter().zip(&report.throws).enumerate() {
        // Disjoint, increasing stretches, each from a whole second.
        assert!(
            recorded.start_s > previous_end,
            "throw {n} after {previous_end}"
        );
        assert!(recorded.end_s > recorded.start_s);
        assert_eq!(recorded.start_s, recorded.start_s.round(), "a whole second");
        if n == 0 {
            assert_eq!(recorded.start_s, 0.0);
        } else {
            assert_eq!(
                recorded.start_s,
                (previous_end + record::SESSION_GAP_S).ceil(),
                "the first whole second after the gap"
            );
        }
        let expected = Expected {
            scenario,
            actuation: *actuation,
            goal: *goal,
            rate_hz: record::DEFAULT_FRAME_RATE_HZ,
            start_s: recorded.start_s,
            number: Some(n),
        };
        check_throw(rec, &expected);
        let prefix = format!("throws/{n}/");
        // Every timed row of the throw within its stretch (a clear of its scene, logged when
        // the next throw starts, is the next throw's).
        for (entity, chunks) in rec.chunks.iter().filter(|(e, _)| e.starts_with(&prefix)) {
            for chunk in chunks.iter().filter(|c| !c.is_static()) {
                let clears = chunk
                    .components()
                    .contains_component(Clear::descriptor_is_recursive().component);
                let times = chunk.timelines()[&TimelineName::from(record::TIMELINE)].times();
                for time in times {
                    let t = time.as_i64() as f64 * 1e-9;
                    if clears {
                        let next = &report.throws[n + 1];
                        assert!((t - next.start_s).abs() < 2e-9, "{entity}: clear at {t}");
                    } else {
                        assert!(
                            t >= recorded.start_s - 2e-9 && t <= recorded.end_s + 2e-9,
                            "{entity} at {t} s, outside [{}, {}]",
                            recorded.start_s,
                            recorded.end_s
                        );
                    }
                }
            }
        }
        previous_end = recorded.end_s;
    }
    // The `throw` timeline: throw N's rows at N, and the clears of throw N's scene at N + 1.
    for n in 0..throws.len() {
        let prefix = format!("throws/{n}/");
        let clears = rec
            .rows::<ClearIsRecursive>(
                &format!("{prefix}world/rod"),
                Clear::descriptor_is_recursive().component,
            )
            .len();
        let sequence = rec.throw_sequence(&prefix);
        assert!(!sequence.is_empty());
        let at_next = sequence.iter().filter(|&&s| s == n as i64 + 1).count();
        assert!(
            sequence.iter().all(|&s| s == n as i64 || s == n as i64 + 1),
            "{prefix}: {sequence:?}"
        );
        let expected_clears = usize::from(n + 1 < throws.len());
        assert_eq!(
            clears, expected_clears,
            "{prefix}world/rod cleared once by the next throw"
        );
        // One flat clear per timed scene entity (the target only with a goal).
        let timed = 7 + usize::from(throws[n].1.is_some());
        assert_eq!(
            at_next,
            timed * expected_clears,
            "{prefix}: the next throw's rows"
        );
    }
    assert!(
        !rec.chunks.contains_key("world/rod"),
        "nothing outside throws/N/ and session/"
    );
    // The overview: every target and landing, numbered, whatever the time.
    let landings = rec.positions("session/landings");
    let last = &landings.last().expect("an overview").1;
    assert_eq!(landings.last().unwrap().0, None, "static");
    assert_eq!(last.len(), throws.len());
    for (point, recorded) in last.iter().zip(&report.throws) {
        assert_close(
            point.0.into(),
            recorded.outcome.landing_point_m,
            "overview landing",
        );
    }
    let labels = rec.labels("session/landings");
    let labels = &labels[labels.len() - throws.len()..];
    for (n, (label, recorded)) in labels.iter().zip(&report.throws).enumerate() {
        match recorded.error_mm {
            Some(error) => assert_eq!(label, &format!("{n}: {error:.3} mm")),
            None => assert_eq!(label, &format!("{n}")),
        }
    }
    let targets = rec.positions("session/targets");
    let goals: Vec<[f64; 2]> = throws.iter().filter_map(|(_, goal)| *goal).collect();
    let last = &targets.last().unwrap().1;
    assert_eq!(last.len(), goals.len());
    for (point, goal) in last.iter().zip(&goals) {
        assert_close(
            point.0.into(),
            [goal[0], goal[1], scenario.ground_z_m],
            "overview target",
        );
    }
    // The scene and the overview, three series columns and two more below the log.
    assert!(rec.blueprint_activated);
    assert_eq!(views(rec), 8, "{:?}", rec.blueprint_entities);
}

#[test]
fn a_session_puts_each_throw_below_its_number() {
    let dir = scratch("session");
    let out = dir.join("session.rrd");
    let scenario = Scenario::paper();
    let sets = [
        (Actuation::mirrored(TAU), Some(GOAL)),
        (Actuation::mirrored([-0.2, 0.4, 0.0, 0.5, -0.1, 0.2]), None),
        (
            Actuation {
                run_up: [0.1, 0.0, -0.2, 0.3, 0.1, 0.0],
                forward: [0.3, -0.1, 0.2, -0.4, 0.0, 0.2],
            },
            Some([-0.5, 0.7]),
        ),
    ];
    let mut session = Session::create(Some(&out), &RecordOptions::default()).unwrap();
    for (actuation, goal) in &sets {
        session.add_throw(&scenario, actuation, *goal, &[]).unwrap();
    }
    let report = session.finish().unwrap();
    check_session(&read(&out), &report, &scenario, &sets);
}

/// Ten throws at ten targets in one file, as `record --targets` makes it: stepped through one
/// by one on the `throw` timeline.
#[test]
fn a_recorded_session_of_ten_throws_steps_throw_by_throw() {
    let dir = scratch("ten");
    let out = dir.join("ten.rrd");
    let scenario = Scenario::paper();
    let targets = record::parse_targets(
        "0.6,-0.4; 0.8,-0.3; -0.5,0.7; 0.2,0.9; -0.9,-0.2; 1.1,0.4; 0.0,-1.0; -0.3,-0.6; 0.5,0.5; -1.2,0.1",
    )
    .unwrap();
    assert_eq!(targets.len(), 10);
    let throws: Vec<SessionThrow> = targets
        .iter()
        .enumerate()
        .map(|(n, &goal)| {
            let k = n as f64 / 10.0;
            SessionThrow {
                actuation: Actuation::mirrored([
                    0.5 - k,
                    -0.3 + 0.5 * k,
                    0.1,
                    -0.1 + k * 0.4,
                    0.3,
                    -0.5 + k,
                ]),
                goal: Some(goal),
                notes: vec![format!("throw {n} of 10")],
            }
        })
        .collect();
    let report =
        record::record_session(&scenario, &throws, Some(&out), &RecordOptions::default()).unwrap();
    let rec = read(&out);
    let sets: Vec<(Actuation, Option<[f64; 2]>)> =
        throws.iter().map(|t| (t.actuation, t.goal)).collect();
    check_session(&rec, &report, &scenario, &sets);
    for (n, throw) in throws.iter().enumerate() {
        assert!(rec
            .texts(&format!("throws/{n}/log"))
            .contains(&throw.notes[0]));
        // Each throw is the simulator's, bit for bit.
        assert_eq!(
            report.throws[n].outcome,
            elastoss::throw::throw(&scenario, &throw.actuation, Extent::ToEnd).unwrap()
        );
    }
}

#[test]
fn a_session_needs_throws_and_targets_read_as_pairs() {
    let dir = scratch("targets");
    let out = dir.join("none.rrd");
    let err = record::record_session(
        &Scenario::paper(),
        &[],
        Some(&out),
        &RecordOptions::default(),
    )
    .unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Invalid);
    assert!(err.message().starts_with("throws: "), "{err}");
    assert!(!out.exists());

    assert_eq!(
        record::parse_targets("0.5,-0.25;1,2").unwrap(),
        [[0.5, -0.25], [1.0, 2.0]]
    );
    assert_eq!(record::parse_targets(" 0.5 , 1 ").unwrap(), [[0.5, 1.0]]);
    assert_eq!(
        record::parse_targets("1,2;").unwrap(),
        [[1.0, 2.0]],
        "a trailing ';'"
    );
    for (text, expected) in [
        ("", "targets: "),
        (" ; ", "targets: "),
        ("0.5", "target 0: '0.5' is not x,y"),
        ("0.5,1;0.5,x", "target 1: '0.5,x' is not x,y"),
        ("1,2,3", "target 0: '1,2,3' is not x,y"),
        ("1,inf", "target 0: '1,inf' is not x,y"),
    ] {
        let err = record::parse_targets(text).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Invalid, "{text}");
        assert!(err.message().starts_with(expected), "{text}: {err}");
        assert_eq!(err.message().lines().count(), 1);
    }
}

/// A rod bent to a constant curvature kappa about d1 (every Voronoi region turning by
/// kappa l_hat) stores E = 1/2 E I kappa^2 over the length its n - 1 Voronoi regions cover,
/// (n - 1) l_hat = L - l_hat: to 1e-12 relative (rounding of the rotation's log). The
/// continuum's 1/2 E I kappa^2 L is 1/n = 2 % above it for 50 elements.
#[test]
fn bending_energy_of_a_constant_curvature_is_half_ei_kappa_squared_l() {
    let scenario = Scenario::paper();
    let model = RodModel::new(&scenario);
    let n = model.elements;
    let l_hat = model.element_length_m;
    let ei = model.bend_stiffness[0];
    for kappa in [0.1, 1.0, 3.0] {
        let mut frame = elastoss::rod::REST_DIRECTORS;
        let directors: Vec<[f64; 9]> = (0..n)
            .map(|_| {
                let this = frame;
                frame = turn([kappa * l_hat, 0.0, 0.0], &frame);
                this
            })
            .collect();
        let energy = record::bending_energy_j(&model, &directors);
        let discrete = 0.5 * ei * kappa * kappa * (n - 1) as f64 * l_hat;
        assert!(
            (energy - discrete).abs() <= 1e-12 * discrete,
            "kappa {kappa}: {energy} J vs {discrete} J"
        );
        let continuum = 0.5 * ei * kappa * kappa * scenario.rod.length_m;
        assert!(
            (continuum - energy).abs() <= continuum / n as f64 * (1.0 + 1e-9),
            "kappa {kappa}: {energy} J vs the continuum's {continuum} J"
        );
    }
    // Twist is stored with 2 G I: the torsion of the same rate about d3.
    let twist = 0.5;
    let mut frame = elastoss::rod::REST_DIRECTORS;
    let directors: Vec<[f64; 9]> = (0..n)
        .map(|_| {
            let this = frame;
            frame = turn([0.0, 0.0, twist * l_hat], &frame);
            this
        })
        .collect();
    let energy = record::bending_energy_j(&model, &directors);
    let want = 0.5 * model.bend_stiffness[2] * twist * twist * (n - 1) as f64 * l_hat;
    assert!((energy - want).abs() <= 1e-12 * want, "{energy} vs {want}");
}

/// The capture is the throw with frames: its outcome is `throw`'s bit for bit at any rate,
/// and its frames carry the simulator's state.
#[test]
fn a_capture_is_the_throw_bit_for_bit() {
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored([0.3, 0.2, -0.4, 0.1, 0.0, 0.5]);
    let thrown = throw(&scenario, &actuation, Extent::ToEnd).unwrap();
    let profile = TimeProfile::new(&scenario);
    for rate in [1000.0, 2000.0, 333.0] {
        let capture = record::capture(&scenario, &actuation, rate).unwrap();
        assert_eq!(capture.outcome, thrown, "at {rate} Hz");
        let state = observed(&scenario, &actuation, rate);
        assert_eq!(capture.frames.len(), state.len());
        for (frame, [t, speed, energy]) in capture.frames.iter().zip(&state) {
            assert_eq!(frame.time_s, *t);
            assert_eq!(frame.tip_speed_m_s(), *speed);
            assert!((frame.bending_energy_j - energy).abs() <= 1e-12 * energy.max(1e-12));
            assert_eq!(
                frame.controls,
                record::control_values(&profile, &actuation, *t)
            );
        }
    }
    // The control values follow the profile: zero at rest, the run-up set on its plateau,
    // the forward set after the ramp.
    assert_eq!(record::control_values(&profile, &actuation, 0.0), [0.0; 6]);
    assert_eq!(
        record::control_values(&profile, &actuation, 0.05),
        actuation.run_up
    );
    assert_eq!(
        record::control_values(&profile, &actuation, 0.15),
        actuation.forward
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
    assert!(
        listing(&dir).iter().any(|n| n.contains(".tmp")),
        "a session being written has its temporary file"
    );
    drop(session);
    assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
    assert!(!out.exists());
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
        &Expected::alone(&scenario, Actuation::mirrored(TAU), Some(GOAL), 1000.0),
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

/// Writes a session of ten throws, each solved on the shipped model for its target, to the
/// file `ELASTOSS_RECORD_DEMO` names (the README's screenshot is of it): `cargo test --release
/// --test record -- --ignored`. Until the command line records several targets
/// (`record --targets`), this is how such a session is made from the shell.
#[test]
#[ignore]
fn write_demo_session() {
    use elastoss::model::{InverseModel, Model};
    use elastoss::solve::aim::{AimOptions, Thrower};
    let out = PathBuf::from(std::env::var("ELASTOSS_RECORD_DEMO").expect("ELASTOSS_RECORD_DEMO"));
    let scenario = Scenario::paper();
    let thrower = Thrower::new(
        scenario.clone(),
        Model::shipped(),
        Some(InverseModel::shipped()),
        None,
    )
    .unwrap();
    let targets = record::parse_targets(
        "0.8,-0.3; 0.6,0.5; -0.4,0.7; -0.7,-0.3; 0.2,-0.9; 1.0,0.2; -0.2,1.0; 0.4,-0.5; -1.0,0.3; 0.0,0.6",
    )
    .unwrap();
    let throws: Vec<SessionThrow> = targets
        .iter()
        .map(|&target| {
            let aim = thrower.aim(target, &AimOptions::default()).unwrap();
            SessionThrow {
                actuation: Actuation::mirrored(aim.tau()),
                goal: Some(target),
                notes: aim.notes(),
            }
        })
        .collect();
    let options = RecordOptions {
        open_at: record::OpenAt::Landing,
        ..RecordOptions::default()
    };
    let report = record::record_session(&scenario, &throws, Some(&out), &options).unwrap();
    for (n, throw) in report.throws.iter().enumerate() {
        println!(
            "throw {n}: sim_time {:.3}..{:.3} s, error {:.3} mm, release {:.2} m/s at {:.1} deg",
            throw.start_s,
            throw.end_s,
            throw.error_mm.unwrap(),
            throw.release_speed_m_s,
            throw.release_elevation_deg
        );
    }
}

/// `record --targets`: several goals solved on the shipped model and thrown into one session,
/// each on its own stretch of the timeline, with the tau it threw.
#[test]
fn the_record_command_records_several_targets_as_a_session() {
    let dir = std::env::temp_dir().join(format!("elastoss-record-{}-targets", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("two.rrd");
    let (ok, stdout, stderr) = elastoss(
        &[
            "record",
            "--targets",
            "0.6,0.45;-0.5,0.8",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
        None,
    );
    assert!(ok, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let throws = json["throws"].as_array().unwrap();
    assert_eq!(throws.len(), 2);
    let starts: Vec<f64> = throws
        .iter()
        .map(|t| t["start_s"].as_f64().unwrap())
        .collect();
    assert!(starts[0] == 0.0 && starts[1] > 0.0, "{starts:?}");
    for (t, goal) in throws.iter().zip([[0.6, 0.45], [-0.5, 0.8]]) {
        assert_eq!(t["goal"][0].as_f64(), Some(goal[0]));
        assert!(t["error_mm"].as_f64().unwrap() < 10.0, "{t}");
        assert_eq!(t["tau"].as_array().unwrap().len(), 6);
    }
    assert!(out.is_file());
    // --targets with --tau is refused in one line (it would be ignored).
    let (ok, _, stderr) = elastoss(
        &[
            "record",
            "--targets",
            "0.6,0.45",
            "--tau",
            "0.1,0.1,0.1,0.1,0.1,0.1",
            "--out",
            "x.rrd",
        ],
        None,
    );
    assert!(!ok && stderr.lines().count() == 1, "{stderr}");
    assert!(
        stderr.contains("--targets") || stderr.contains("--tau"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A box with a wall in front of it, recorded: the target at the floor's height, the box and
/// the wall as static `Boxes3D` (the wall turned along its line), and the meeting in the log.
#[test]
fn targets_off_the_ground_are_recorded_as_static_geometry() {
    use re_sdk_types::archetypes::Boxes3D;
    use re_sdk_types::components::{HalfSize3D, RotationAxisAngle};
    let dir = scratch("geometry");
    let out = dir.join("box.rrd");
    let status = Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args([
            "record",
            "--box",
            "0.9,0.2,-1.5,0.14,0.14,0.1",
            "--wall",
            "0.6,-1,0.6,1,0.3",
        ])
        .args(["--refine", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let recording = read(&out);
    let target: Rows<Position3D> =
        recording.rows("world/target", Points3D::descriptor_positions().component);
    assert_eq!(target.len(), 1);
    assert_eq!(target[0].0, None, "static");
    assert_eq!(target[0].1[0].0 .0, [0.9, 0.2, -1.5]);
    let box_sizes: Rows<HalfSize3D> =
        recording.rows("world/box", Boxes3D::descriptor_half_sizes().component);
    assert_eq!(box_sizes[0].1[0].0 .0, [0.07, 0.07, 0.05]);
    let wall_sizes: Rows<HalfSize3D> =
        recording.rows("world/walls", Boxes3D::descriptor_half_sizes().component);
    assert_eq!(wall_sizes[0].1[0].0 .0, [1.0, 0.005, 0.15]);
    let turns: Rows<RotationAxisAngle> = recording.rows(
        "world/walls",
        Boxes3D::descriptor_rotation_axis_angles().component,
    );
    let angle = turns[0].1[0].0.angle.radians();
    assert!(
        (angle - std::f32::consts::FRAC_PI_2).abs() < 1e-6,
        "{angle}"
    );
    let log: Rows<Text> = recording.rows("log", TextLog::descriptor_text().component);
    assert!(
        log.iter().any(|(_, t)| t[0]
            .as_str()
            .starts_with("box target: came down through z = -1.500 m")),
        "{:?}",
        log.iter().map(|(_, t)| t[0].as_str()).collect::<Vec<_>>()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
