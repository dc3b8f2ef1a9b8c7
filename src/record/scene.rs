//! Logs one captured throw in the entity layout of the interface spec ("Rerun recordings"),
//! below a prefix: "" for a recording of one throw, "throws/N/" in a session.

use super::capture::Capture;
use super::style;
use crate::actuation::Actuation;
use crate::scenario::Scenario;
use crate::throw::flight_position;
use re_sdk::RecordingStream;
use re_sdk_types::archetypes::{
    Arrows3D, Boxes3D, LineStrips3D, Points3D, Scalars, SeriesPoints, TextLog, ViewCoordinates,
};
use re_sdk_types::components::{FillMode, TextLogLevel};

/// The timeline every timed entity is logged on: seconds from the start of the run-up.
pub const TIMELINE: &str = "sim_time";

/// What one throw needs besides its simulation.
pub struct ThrowScene<'a> {
    pub scenario: &'a Scenario,
    pub actuation: &'a Actuation,
    pub goal: Option<[f64; 2]>,
    pub notes: &'a [String],
    pub frame_rate_hz: f64,
}

/// Landing minus goal distance in the ground plane, in millimetres.
pub fn error_mm(landing_m: [f64; 3], goal: [f64; 2]) -> f64 {
    1e3 * (landing_m[0] - goal[0]).hypot(landing_m[1] - goal[1])
}

fn f32x3(p: [f64; 3]) -> [f32; 3] {
    p.map(|v| v as f32)
}

fn fmt3(p: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", p[0], p[1], p[2])
}

fn fmt_tau(tau: &[f64]) -> String {
    let parts: Vec<String> = tau.iter().map(|v| format!("{v}")).collect();
    parts.join(", ")
}

/// Logs `capture` below `prefix`. Errors are the stream's (a closed sink, a bad path).
pub fn log_throw(
    rec: &RecordingStream,
    prefix: &str,
    scene: &ThrowScene,
    capture: &Capture,
) -> re_sdk::RecordingStreamResult<()> {
    let path = |name: &str| format!("{prefix}{name}");
    let ground_z = scene.scenario.ground_z_m;
    let outcome = &capture.outcome;
    let release = &outcome.release;

    // Static scene: axes, ground (sized to hold the landing and the goal), base and target.
    rec.log_static(path("world"), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let mut reach = outcome.landing_point_m[0]
        .abs()
        .max(outcome.landing_point_m[1].abs());
    if let Some([gx, gy]) = scene.goal {
        reach = reach.max(gx.abs()).max(gy.abs());
    }
    // Half a metre of margin, in whole half-metres so that the grid lines end on the edges.
    let half = ((reach + 0.5).max(1.0) * 2.0).ceil() as f32 / 2.0;
    rec.log_static(
        path("world/ground"),
        &Boxes3D::from_centers_and_half_sizes(
            [[0.0, 0.0, ground_z as f32 - style::GROUND_THICKNESS_M]],
            [[half, half, style::GROUND_THICKNESS_M]],
        )
        .with_fill_mode(FillMode::Solid)
        .with_colors([style::GROUND]),
    )?;
    rec.log_static(
        path("world/ground/grid"),
        &LineStrips3D::new(grid_lines(half, ground_z as f32 + 1e-3))
            .with_radii([style::GRID_RADIUS_M])
            .with_colors([style::GRID]),
    )?;
    rec.log_static(
        path("world/base"),
        &Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, 0.04]], [[0.06, 0.06, 0.04]])
            .with_fill_mode(FillMode::Solid)
            .with_colors([style::BASE]),
    )?;
    if let Some([gx, gy]) = scene.goal {
        rec.log_static(
            path("world/target"),
            &Points3D::new([[gx as f32, gy as f32, ground_z as f32]])
                .with_radii([style::MARKER_RADIUS_M])
                .with_colors([style::TARGET])
                .with_labels(["target"]),
        )?;
        // A single point per throw: drawn as a marker, a line would need two.
        rec.log_static(
            path("metrics/error_mm"),
            &SeriesPoints::new()
                .with_colors([style::TARGET])
                .with_names(["landing error (mm)"])
                .with_marker_sizes([6.0]),
        )?;
    }

    // The log at the start: goal, actuation and what the solver said.
    rec.set_duration_secs(TIMELINE, 0.0);
    if let Some([gx, gy]) = scene.goal {
        info(rec, &path("log"), format!("goal ({gx:.4}, {gy:.4}) m"))?;
    }
    info(
        rec,
        &path("log"),
        format!(
            "actuation: tau_ru = [{}], tau = [{}]",
            fmt_tau(&scene.actuation.run_up),
            fmt_tau(&scene.actuation.forward)
        ),
    )?;
    for note in scene.notes {
        info(rec, &path("log"), note.clone())?;
    }

    // The rod, with the object on its tip until the release.
    let radius = scene.scenario.rod.radius_m as f32;
    for frame in &capture.frames {
        rec.set_duration_secs(TIMELINE, frame.time_s);
        let nodes: Vec<[f32; 3]> = frame.nodes_m.iter().copied().map(f32x3).collect();
        let tip = *nodes.last().expect("a rod has nodes");
        rec.log(
            path("world/rod"),
            &LineStrips3D::new([nodes])
                .with_radii([radius])
                .with_colors([style::ROD]),
        )?;
        rec.log(
            path("world/tip"),
            &tip_point(tip, frame.time_s < release.time_s, radius),
        )?;
    }

    // Release: the point, the velocity arrow, the whole ballistic path and the tip let go.
    rec.set_duration_secs(TIMELINE, release.time_s);
    let release_p = f32x3(release.position_m);
    let speed = release
        .velocity_m_s
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt();
    rec.log(
        path("world/tip"),
        &tip_point(f32x3(release.position_m), false, radius),
    )?;
    rec.log(
        path("world/release"),
        &Points3D::new([release_p])
            .with_radii([style::RELEASE_RADIUS_M])
            .with_colors([style::RELEASE]),
    )?;
    rec.log(
        path("world/release/velocity"),
        &Arrows3D::from_vectors([f32x3(
            release.velocity_m_s.map(|v| v * style::VELOCITY_ARROW_S),
        )])
        .with_origins([release_p])
        .with_radii([style::ARROW_RADIUS_M])
        .with_colors([style::RELEASE])
        .with_labels([format!("{speed:.2} m/s")]),
    )?;
    let g = scene.scenario.gravity_m_s2;
    let flight = outcome.flight_time_s;
    let path_points: Vec<[f32; 3]> = (0..=style::FLIGHT_SAMPLES)
        .map(|k| {
            let t = flight * k as f64 / style::FLIGHT_SAMPLES as f64;
            f32x3(flight_position(release, g, t))
        })
        .collect();
    rec.log(
        path("world/flight"),
        &LineStrips3D::new([path_points])
            .with_radii([style::FLIGHT_RADIUS_M])
            .with_colors([style::FLIGHT]),
    )?;
    info(
        rec,
        &path("log"),
        format!(
            "release at {:.4} s at {} m, velocity {} m/s",
            release.time_s,
            fmt3(release.position_m),
            fmt3(release.velocity_m_s)
        ),
    )?;

    // The object in flight, at the display rate, then on the ground.
    let step = 1.0 / scene.frame_rate_hz;
    let mut k = 0usize;
    loop {
        let t = k as f64 * step;
        if t >= flight {
            break;
        }
        rec.set_duration_secs(TIMELINE, release.time_s + t);
        rec.log(
            path("world/object"),
            &object_point(f32x3(flight_position(release, g, t))),
        )?;
        k += 1;
    }
    let landed_s = release.time_s + flight;
    rec.set_duration_secs(TIMELINE, landed_s);
    let landing = f32x3(outcome.landing_point_m);
    rec.log(path("world/object"), &object_point(landing))?;
    rec.log(
        path("world/landing"),
        &Points3D::new([landing])
            .with_radii([style::MARKER_RADIUS_M])
            .with_colors([style::LANDING])
            .with_labels(["landing"]),
    )?;
    let [lx, ly, _] = outcome.landing_point_m;
    info(
        rec,
        &path("log"),
        format!("landed at ({lx:.4}, {ly:.4}) m after {flight:.4} s of flight"),
    )?;
    if let Some(goal) = scene.goal {
        let error = error_mm(outcome.landing_point_m, goal);
        rec.log(path("metrics/error_mm"), &Scalars::new([error]))?;
        info(rec, &path("log"), format!("error {error:.1} mm"))?;
    }
    Ok(())
}

fn info(rec: &RecordingStream, entity: &str, text: String) -> re_sdk::RecordingStreamResult<()> {
    rec.log(entity, &TextLog::new(text).with_level(TextLogLevel::INFO))
}

/// The tip: the object sits on it until the release, then it is a small marker.
fn tip_point(tip: [f32; 3], holding: bool, rod_radius: f32) -> Points3D {
    if holding {
        object_point(tip)
    } else {
        Points3D::new([tip])
            .with_radii([1.2 * rod_radius])
            .with_colors([style::ROD_TIP])
    }
}

fn object_point(p: [f32; 3]) -> Points3D {
    Points3D::new([p])
        .with_radii([style::OBJECT_RADIUS_M])
        .with_colors([style::OBJECT])
}

/// Lines every half metre on the ground, so that distances can be read off the scene.
fn grid_lines(half: f32, z: f32) -> Vec<Vec<[f32; 3]>> {
    let n = (2.0 * half).round() as i32;
    let mut lines = Vec::new();
    for i in -n..=n {
        let c = 0.5 * i as f32;
        lines.push(vec![[c, -half, z], [c, half, z]]);
        lines.push(vec![[-half, c, z], [half, c, z]]);
    }
    lines
}
