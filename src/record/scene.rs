//! Logs one captured throw in the entity layout of the interface spec ("Rerun recordings"),
//! below a prefix: "" for a recording of one throw, "throws/N/" in a session, where throw N
//! also has its own stretch of `sim_time` and the value N on the `throw` timeline.

use super::capture::Capture;
use super::metrics::{self, CONTROL_NAMES};
use super::style;
use crate::actuation::Actuation;
use crate::scenario::Scenario;
use crate::solve::aim::Geometry;
use crate::target::Target;
use crate::throw::flight_position;
use re_sdk::RecordingStream;
use re_sdk_types::archetypes::{
    Arrows3D, Boxes3D, Clear, LineStrips3D, Points3D, Scalars, SeriesLines, SeriesPoints, TextLog,
    ViewCoordinates,
};
use re_sdk_types::components::{Color, FillMode, TextLogLevel};
use re_sdk_types::datatypes::{Angle, RotationAxisAngle};

/// The timeline every timed entity is logged on: seconds from the start of the run-up (of
/// the session's first throw, in a session).
pub const TIMELINE: &str = "sim_time";

/// The sequence timeline of a session: everything of throw N is logged at N, so that the
/// viewer steps from throw to throw on it.
pub const THROW_TIMELINE: &str = "throw";

/// The entities of a throw's scene that change over time (all but the ground and the base).
/// In a session they are cleared when the next throw starts, so that one rod is shown.
pub const TIMED_SCENE: [&str; 8] = [
    "world/rod",
    "world/tip",
    "world/release",
    "world/release/velocity",
    "world/flight",
    "world/object",
    "world/landing",
    "world/target",
];

/// What one throw needs besides its simulation.
pub struct ThrowScene<'a> {
    pub scenario: &'a Scenario,
    pub actuation: &'a Actuation,
    pub goal: Option<[f64; 2]>,
    /// A target off the ground (single throws only), drawn as static geometry.
    pub geometry: Option<&'a Geometry>,
    pub notes: &'a [String],
    pub frame_rate_hz: f64,
    /// The throw's number in a session (labels, the `throw` timeline); `None` alone.
    pub number: Option<usize>,
    /// Where its run-up starts on `sim_time`.
    pub start_s: f64,
}

impl ThrowScene<'_> {
    /// A label of the scene, numbered in a session ("target 3").
    fn label(&self, what: &str) -> String {
        match self.number {
            Some(n) => format!("{what} {n}"),
            None => what.to_string(),
        }
    }
}

/// A target off the ground as static geometry: its point at its height (for a moving target,
/// where it is at the landing, with its track from the start), the box's walls, the walls.
fn log_target_geometry(
    rec: &RecordingStream,
    path: &dyn Fn(&str) -> String,
    geometry: &Geometry,
    ground_z: f64,
    timed: bool,
) -> re_sdk::RecordingStreamResult<()> {
    // Alone, the target is part of the scene; in a session it is shown with its throw.
    let put = |entity: String, what: &dyn re_sdk::AsComponents| {
        if timed {
            rec.log(entity, what)
        } else {
            rec.log_static(entity, what)
        }
    };
    let f = |v: f64| v as f32;
    let point = |p: [f64; 3]| {
        Points3D::new([[f(p[0]), f(p[1]), f(p[2])]])
            .with_radii([style::MARKER_RADIUS_M])
            .with_colors([style::TARGET])
            .with_labels(["target"])
    };
    let wall_colour = Color::from_unmultiplied_rgba(150, 150, 160, 180);
    match geometry.target {
        Target::Ground([x, y]) => put(path("world/target"), &point([x, y, ground_z]))?,
        Target::Point(p) => put(path("world/target"), &point(p))?,
        Target::Box(b) => {
            put(path("world/target"), &point(b.floor_m))?;
            let [x, y, z] = b.floor_m;
            let h = b.wall_height_m;
            put(
                path("world/box"),
                &Boxes3D::from_centers_and_half_sizes(
                    [[f(x), f(y), f(z + 0.5 * h)]],
                    [[f(0.5 * b.width_m), f(0.5 * b.depth_m), f(0.5 * h)]],
                )
                .with_colors([wall_colour])
                .with_labels(["box"]),
            )?;
        }
        Target::Moving {
            start_m,
            velocity_m_s,
        } => {
            let at = geometry
                .last()
                .and_then(|r| r.target_at_arrival_m)
                .unwrap_or(start_m);
            put(path("world/target"), &point([at[0], at[1], ground_z]))?;
            let _ = velocity_m_s;
            put(
                path("world/target/track"),
                &LineStrips3D::new([[
                    [f(start_m[0]), f(start_m[1]), f(ground_z)],
                    [f(at[0]), f(at[1]), f(ground_z)],
                ]])
                .with_colors([style::TARGET]),
            )?;
        }
    }
    if !geometry.walls.is_empty() {
        let thickness = 0.01;
        let centres: Vec<[f32; 3]> = geometry
            .walls
            .iter()
            .map(|w| {
                [
                    f(0.5 * (w.from[0] + w.to[0])),
                    f(0.5 * (w.from[1] + w.to[1])),
                    f(ground_z + 0.5 * w.height_m),
                ]
            })
            .collect();
        let half_sizes: Vec<[f32; 3]> = geometry
            .walls
            .iter()
            .map(|w| {
                let length = (w.to[0] - w.from[0]).hypot(w.to[1] - w.from[1]);
                [f(0.5 * length), f(0.5 * thickness), f(0.5 * w.height_m)]
            })
            .collect();
        let rotations: Vec<RotationAxisAngle> = geometry
            .walls
            .iter()
            .map(|w| {
                let angle = (w.to[1] - w.from[1]).atan2(w.to[0] - w.from[0]);
                RotationAxisAngle::new([0.0, 0.0, 1.0], Angle::from_radians(f(angle)))
            })
            .collect();
        put(
            path("world/walls"),
            &Boxes3D::from_centers_and_half_sizes(centres, half_sizes)
                .with_rotation_axis_angles(rotations)
                .with_fill_mode(FillMode::Solid)
                .with_colors([wall_colour]),
        )?;
    }
    if let Some(r) = geometry.last() {
        let mut line = format!(
            "{} target: came down through z = {:.3} m at ({:.4}, {:.4}) m, miss {:.3} mm",
            r.kind, r.arrival_m[2], r.arrival_m[0], r.arrival_m[1], r.miss_mm
        );
        if let Some([rim, floor]) = r.box_clearance_mm {
            line.push_str(&format!(
                "; inside the rim by {rim:.1} mm, on the floor by {floor:.1} mm"
            ));
        }
        for (k, c) in r.wall_clearance_mm.iter().enumerate() {
            if let Some(c) = c {
                line.push_str(&format!("; {c:.1} mm above wall {}", k + 1));
            }
        }
        info(rec, &path("log"), line)?;
    }
    Ok(())
}

/// Landing minus goal distance in the ground plane, in millimetres.
pub fn error_mm(landing_m: [f64; 3], goal: [f64; 2]) -> f64 {
    1e3 * (landing_m[0] - goal[0]).hypot(landing_m[1] - goal[1])
}

fn f32x3(p: [f64; 3]) -> [f32; 3] {
    p.map(|v| v as f32)
}

// The log is read, not parsed: positions to the millimetre, speeds to 0.01 m/s, control
// values to 4 decimals, times to 0.1 ms.

/// A position in metres, to the millimetre.
fn fmt_position(p: &[f64]) -> String {
    let parts: Vec<String> = p.iter().map(|v| format!("{v:.3}")).collect();
    format!("({})", parts.join(", "))
}

/// A velocity in m/s, to 0.01 m/s.
fn fmt_velocity(v: [f64; 3]) -> String {
    format!("({:.2}, {:.2}, {:.2})", v[0], v[1], v[2])
}

/// Control values, to 4 decimals.
fn fmt_tau(tau: &[f64]) -> String {
    let parts: Vec<String> = tau.iter().map(|v| format!("{v:.4}")).collect();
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
    // Every timed entity of the throw at `t_s` from its own run-up.
    let at = |t_s: f64| rec.set_duration_secs(TIMELINE, scene.start_s + t_s);
    if let Some(n) = scene.number {
        rec.set_time_sequence(THROW_TIMELINE, n as i64);
    }
    let ground_z = scene.scenario.ground_z_m;
    let outcome = &capture.outcome;
    let release = &outcome.release;

    // Static scene: axes, ground (sized to hold the landing and the goal) and base.
    rec.log_static(path("world"), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let mut reach = outcome.landing_point_m[0]
        .abs()
        .max(outcome.landing_point_m[1].abs());
    if let Some([gx, gy]) = scene.goal {
        reach = reach.max(gx.abs()).max(gy.abs());
    }
    log_ground(rec, &path("world/ground"), reach, ground_z)?;
    rec.log_static(
        path("world/base"),
        &Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, 0.04]], [[0.06, 0.06, 0.04]])
            .with_fill_mode(FillMode::Solid)
            .with_colors([style::BASE]),
    )?;

    // How each series is drawn: lines for those sampled every frame, markers for the values
    // of the release and the landing.
    let series = |name: &str, label: &str, color: Color| {
        rec.log_static(
            path(name),
            &SeriesLines::new()
                .with_names([label])
                .with_colors([color])
                .with_widths([style::SERIES_WIDTH]),
        )
    };
    series("metrics/tip_speed_m_s", "tip speed (m/s)", style::TIP_SPEED)?;
    for (k, name) in CONTROL_NAMES.iter().enumerate() {
        series(
            &format!("metrics/actuation/{name}"),
            name,
            style::CONTROLS[k],
        )?;
    }
    series(
        "metrics/bending_energy_j",
        "bending energy (J)",
        style::BENDING_ENERGY,
    )?;
    let marker = |name: &str, label: &str, color: Color| {
        rec.log_static(
            path(name),
            &SeriesPoints::new()
                .with_names([label])
                .with_colors([color])
                .with_marker_sizes([style::SERIES_MARKER]),
        )
    };
    marker(
        "metrics/release_speed_m_s",
        "release speed (m/s)",
        style::RELEASE,
    )?;
    marker(
        "metrics/release_angle_deg",
        "release elevation (deg)",
        style::RELEASE,
    )?;

    // The goal, and the log at the start: goal, actuation and what the solver said.
    at(0.0);
    if let Some([gx, gy]) = scene.goal {
        let target = Points3D::new([[gx as f32, gy as f32, ground_z as f32]])
            .with_radii([style::MARKER_RADIUS_M])
            .with_colors([style::TARGET])
            .with_labels([scene.label("target")]);
        // Alone, the goal is part of the scene; in a session it is shown with its throw.
        if scene.number.is_some() {
            rec.log(path("world/target"), &target)?;
        } else {
            rec.log_static(path("world/target"), &target)?;
        }
        marker("metrics/error_mm", "landing error (mm)", style::TARGET)?;
        info(
            rec,
            &path("log"),
            format!("goal {} m", fmt_position(&[gx, gy])),
        )?;
    }
    if let Some(geometry) = scene.geometry {
        log_target_geometry(rec, &path, geometry, ground_z, scene.number.is_some())?;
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

    // The rod, with the object on its tip until the release, and the series of each frame.
    let radius = scene.scenario.rod.radius_m as f32;
    // The tip let go at the release, logged in time order among the frames: on the `throw`
    // timeline, where a throw's rows share one value, the last row logged is the one shown.
    let let_go = || {
        at(release.time_s);
        rec.log(
            path("world/tip"),
            &tip_point(f32x3(release.position_m), false, radius),
        )
    };
    let mut released = false;
    for frame in &capture.frames {
        if !released && frame.time_s >= release.time_s {
            let_go()?;
            released = true;
        }
        at(frame.time_s);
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
        rec.log(
            path("metrics/tip_speed_m_s"),
            &Scalars::single(frame.tip_speed_m_s()),
        )?;
        for (name, value) in CONTROL_NAMES.iter().zip(frame.controls) {
            rec.log(
                path(&format!("metrics/actuation/{name}")),
                &Scalars::single(value),
            )?;
        }
        rec.log(
            path("metrics/bending_energy_j"),
            &Scalars::single(frame.bending_energy_j),
        )?;
    }

    if !released {
        let_go()?;
    }

    // Release: the point, the velocity arrow and the whole ballistic path.
    at(release.time_s);
    let release_p = f32x3(release.position_m);
    let speed = metrics::speed_m_s(release.velocity_m_s);
    let elevation = metrics::elevation_deg(release.velocity_m_s);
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
    rec.log(path("metrics/release_speed_m_s"), &Scalars::single(speed))?;
    rec.log(
        path("metrics/release_angle_deg"),
        &Scalars::single(elevation),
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
            "release at {:.4} s at {} m, velocity {} m/s: {speed:.2} m/s at {elevation:.1} deg elevation",
            release.time_s,
            fmt_position(&release.position_m),
            fmt_velocity(release.velocity_m_s),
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
        at(release.time_s + t);
        rec.log(
            path("world/object"),
            &object_point(f32x3(flight_position(release, g, t))),
        )?;
        k += 1;
    }
    let landed_s = release.time_s + flight;
    at(landed_s);
    let landing = f32x3(outcome.landing_point_m);
    rec.log(path("world/object"), &object_point(landing))?;
    rec.log(
        path("world/landing"),
        &Points3D::new([landing])
            .with_radii([style::MARKER_RADIUS_M])
            .with_colors([style::LANDING])
            .with_labels([scene.label("landing")]),
    )?;
    info(
        rec,
        &path("log"),
        format!(
            "landed at {} m after {flight:.4} s of flight",
            fmt_position(&outcome.landing_point_m[..2])
        ),
    )?;
    if let Some(goal) = scene.goal {
        let error = error_mm(outcome.landing_point_m, goal);
        rec.log(path("metrics/error_mm"), &Scalars::single(error))?;
        info(rec, &path("log"), format!("error {error:.3} mm"))?;
    }
    Ok(())
}

/// Clears the timed scene of the session throw below `prefix` (the next throw starts), at
/// the stream's current time; `world/target` only if it had a goal, the target's geometry
/// only if it had one (nothing is logged at paths the throw did not have).
pub fn clear_scene(
    rec: &RecordingStream,
    prefix: &str,
    had: &Summary,
) -> re_sdk::RecordingStreamResult<()> {
    for name in TIMED_SCENE {
        if name != "world/target" || had.goal.is_some() {
            rec.log(format!("{prefix}{name}"), &Clear::flat())?;
        }
    }
    for name in &had.geometry {
        rec.log(format!("{prefix}{name}"), &Clear::flat())?;
    }
    Ok(())
}

/// The entities the geometry of a target logs besides `world/target`.
pub fn geometry_entities(geometry: &Geometry) -> Vec<&'static str> {
    let mut names = Vec::new();
    match geometry.target {
        Target::Box(_) => names.push("world/box"),
        Target::Moving { .. } => names.push("world/target/track"),
        Target::Ground(_) | Target::Point(_) => {}
    }
    if !geometry.walls.is_empty() {
        names.push("world/walls");
    }
    names
}

/// One throw of a session, as its overview shows it.
pub struct Summary {
    pub goal: Option<[f64; 2]>,
    pub landing_m: [f64; 3],
    /// The entities of its target's geometry ([`geometry_entities`]).
    pub geometry: Vec<&'static str>,
}

/// The session's overview below `session/`, static and rewritten after each throw so that
/// it always holds every throw: the targets and the landings, numbered, on one ground.
pub fn log_overview(
    rec: &RecordingStream,
    throws: &[Summary],
) -> re_sdk::RecordingStreamResult<()> {
    // The landings are on their scenario's ground; the last one's is drawn.
    let ground_z = throws.last().map_or(0.0, |t| t.landing_m[2]);
    let mut reach = 0.0f64;
    let (mut targets, mut target_labels) = (Vec::new(), Vec::new());
    let (mut landings, mut landing_labels) = (Vec::new(), Vec::new());
    for (n, throw) in throws.iter().enumerate() {
        let [lx, ly, lz] = throw.landing_m;
        reach = reach.max(lx.abs()).max(ly.abs());
        landings.push([lx as f32, ly as f32, lz as f32]);
        match throw.goal {
            Some(goal @ [gx, gy]) => {
                reach = reach.max(gx.abs()).max(gy.abs());
                targets.push([gx as f32, gy as f32, lz as f32]);
                target_labels.push(format!("{n}"));
                let error = error_mm(throw.landing_m, goal);
                landing_labels.push(format!("{n}: {error:.3} mm"));
            }
            None => landing_labels.push(format!("{n}")),
        }
    }
    log_ground(rec, "session/ground", reach, ground_z)?;
    rec.log_static(
        "session/base",
        &Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, 0.04]], [[0.06, 0.06, 0.04]])
            .with_fill_mode(FillMode::Solid)
            .with_colors([style::BASE]),
    )?;
    rec.log_static(
        "session/targets",
        &Points3D::new(targets)
            .with_radii([style::MARKER_RADIUS_M])
            .with_colors([style::TARGET])
            .with_labels(target_labels),
    )?;
    rec.log_static(
        "session/landings",
        &Points3D::new(landings)
            .with_radii([0.6 * style::MARKER_RADIUS_M])
            .with_colors([style::LANDING])
            .with_labels(landing_labels),
    )
}

/// The ground slab and its grid at `ground_z`, static, with half a metre of margin around
/// `reach` (in whole half-metres, so that the grid lines end on the edges).
fn log_ground(
    rec: &RecordingStream,
    entity: &str,
    reach: f64,
    ground_z: f64,
) -> re_sdk::RecordingStreamResult<()> {
    let half = ((reach + 0.5).max(1.0) * 2.0).ceil() as f32 / 2.0;
    rec.log_static(
        entity,
        &Boxes3D::from_centers_and_half_sizes(
            [[0.0, 0.0, ground_z as f32 - style::GROUND_THICKNESS_M]],
            [[half, half, style::GROUND_THICKNESS_M]],
        )
        .with_fill_mode(FillMode::Solid)
        .with_colors([style::GROUND]),
    )?;
    rec.log_static(
        format!("{entity}/grid"),
        &LineStrips3D::new(grid_lines(half, ground_z as f32 + 1e-3))
            .with_radii([style::GRID_RADIUS_M])
            .with_colors([style::GRID]),
    )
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
