//! The viewer layout sent with every recording (the 0.36 Rust blueprint API): the 3D scene
//! large with the time series beside it (tip speed with the release speed, the six control
//! values, the bending energy), the text log below with the release angle and the landing
//! error; the time panel on `sim_time`, paused at the start (or following to the landing).
//! A session adds an overview of every target and landing, and its series views hold every
//! throw, one after the other along `sim_time`.
//!
//! The Rust `Spatial3DView` of 0.36 has no camera setter, so the camera (the view's
//! `EyeControls3D` property, as the Python API writes it) is logged into the same blueprint
//! store before the blueprint is activated. View queries have no wildcard inside a path
//! (`/**` ends one), so a session's views name each throw's entities.

use super::metrics::CONTROL_NAMES;
use super::scene::TIMELINE;
use super::OpenAt;
use re_sdk::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use re_sdk::log::LogMsg;
use re_sdk::time::TimeInt;
use re_sdk::{EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamResult};
use re_sdk_types::blueprint::archetypes::EyeControls3D;
use re_sdk_types::blueprint::components::{Eye3DKind, LoopMode, PanelState, PlayState};

/// Where the 3D view's camera is and what it looks at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub eye: [f32; 3],
    pub look_at: [f32; 3],
}

/// A camera that frames a throw from the base to `landing`: from the side, a little behind
/// the base and above, so that the throw runs left to right across the view.
pub fn camera_for(landing: [f64; 3], ground_z: f64) -> Camera {
    let [lx, ly, _] = landing;
    side_camera([lx, ly], lx.hypot(ly), ground_z)
}

/// A camera for the throws of a session, one at a time: from the side of their mean
/// direction, far enough for the farthest.
pub fn camera_for_all(landings: &[[f64; 3]], ground_z: f64) -> Camera {
    let n = landings.len().max(1) as f64;
    let mean = [0, 1].map(|k| landings.iter().map(|l| l[k]).sum::<f64>() / n);
    let reach = landings
        .iter()
        .map(|l| l[0].hypot(l[1]))
        .fold(0.0, f64::max);
    let norm = mean[0].hypot(mean[1]);
    let direction = if norm > 1e-6 {
        [mean[0] / norm, mean[1] / norm]
    } else {
        [1.0, 0.0]
    };
    side_camera(
        [reach * direction[0], reach * direction[1]],
        reach,
        ground_z,
    )
}

/// From the side of the throw towards `towards` (at distance `reach` on the ground).
fn side_camera(towards: [f64; 2], reach: f64, ground_z: f64) -> Camera {
    let [lx, ly] = towards;
    let (dx, dy) = if reach > 1e-6 {
        (lx / reach, ly / reach)
    } else {
        (1.0, 0.0)
    };
    // The view's right is forward x up; looking along p = z x d puts d on the right.
    let (px, py) = (-dy, dx);
    let look = [0.45 * lx, 0.45 * ly, 0.42 * ground_z];
    let dist = 1.25 * (reach.max(1.0) + 0.6);
    let eye = [
        look[0] - dist * (0.85 * px + 0.3 * dx),
        look[1] - dist * (0.85 * py + 0.3 * dy),
        look[2] + dist * 0.35,
    ];
    Camera {
        eye: eye.map(|v| v as f32),
        look_at: look.map(|v| v as f32),
    }
}

/// A camera that looks down on the ground around `points` (and the base), tilted a little so
/// that the labels stand apart.
pub fn camera_from_above(points: &[[f64; 2]], ground_z: f64) -> Camera {
    let (mut lo, mut hi) = ([0.0f64; 2], [0.0f64; 2]);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]) + 1.0;
    let height = 1.15 * span;
    Camera {
        eye: [
            centre[0] as f32,
            (centre[1] - 0.25 * height) as f32,
            (ground_z + height) as f32,
        ],
        look_at: [centre[0] as f32, centre[1] as f32, ground_z as f32],
    }
}

/// The query of entity `name` of the series below each prefix.
fn contents(prefixes: &[String], name: &str) -> Vec<String> {
    prefixes
        .iter()
        .map(|prefix| format!("/{prefix}metrics/{name}"))
        .collect()
}

/// The series views for the throws below `prefixes`: (tip speed, actuation, bending energy)
/// for the column beside the scene, (release angle, landing error) for the row of the log.
fn series_views(prefixes: &[String]) -> (ContainerLike, [ContainerLike; 2]) {
    let view = |name: &str, entities: &[&str]| -> ContainerLike {
        let queries: Vec<String> = entities
            .iter()
            .flat_map(|entity| contents(prefixes, entity))
            .collect();
        TimeSeriesView::new(name).with_contents(queries).into()
    };
    let actuation: Vec<String> = CONTROL_NAMES
        .iter()
        .map(|name| format!("actuation/{name}"))
        .collect();
    let actuation: Vec<&str> = actuation.iter().map(String::as_str).collect();
    let column = Vertical::new([
        view("tip speed (m/s)", &["tip_speed_m_s", "release_speed_m_s"]),
        view("actuation a1..a3, b1..b3", &actuation),
        view("bending energy (J)", &["bending_energy_j"]),
    ])
    .into();
    (
        column,
        [
            view("release elevation (deg)", &["release_angle_deg"]),
            view("landing error (mm)", &["error_mm"]),
        ],
    )
}

/// The time panel on `sim_time`, at 0.25x (real time is too fast to follow a 0.5 s throw).
fn time_panel(open_at: OpenAt) -> TimePanel {
    let time = TimePanel::new()
        .with_state(PanelState::Expanded)
        .with_timeline(TIMELINE)
        .with_playback_speed(0.25);
    match open_at {
        // The blueprint has no time cursor: paused, the viewer stays at the first time.
        OpenAt::Start => time.with_play_state(PlayState::Paused),
        // Following goes to the last time, the landing (a loop would start it playing).
        OpenAt::Landing => time.with_play_state(PlayState::Following),
    }
}

fn view_path(view: &ContainerLike) -> EntityPath {
    match view {
        ContainerLike::View(view) => view.blueprint_path(),
        _ => unreachable!("a view converts to ContainerLike::View"),
    }
}

/// Sends the layout of a recording of one throw (its scene below `/world`, its series below
/// `/metrics`). With `OpenAt::Start` the time panel selects the throw (run-up to landing,
/// `duration_s`) and loops over it when played.
pub fn send_throw(
    rec: &RecordingStream,
    duration_s: f64,
    open_at: OpenAt,
    camera: Camera,
) -> RecordingStreamResult<()> {
    let scene: ContainerLike = Spatial3DView::new("throw").with_origin("/world").into();
    let scene_path = view_path(&scene);
    let (column, [angle, error]) = series_views(&[String::new()]);
    let top = Horizontal::new([scene, column]).with_column_shares([3.0, 2.0]);
    let log = TextLogView::new("log").with_origin("/");
    let bottom = Horizontal::new([log.into(), angle, error]).with_column_shares([3.0, 1.0, 1.0]);
    let mut time = time_panel(open_at);
    if open_at == OpenAt::Start {
        time = time
            .with_loop_mode(LoopMode::Selection)
            .with_time_selection(TimeInt::ZERO..=TimeInt::from_secs(duration_s.max(0.0)));
    }
    let root = Vertical::new([top.into(), bottom.into()]).with_row_shares([3.0, 1.2]);
    send(rec, root, time, &[(scene_path, camera)])
}

/// Sends the layout of a session of `throws` throws (below `/throws/N/`, the overview below
/// `/session`): the scene of the throw at the time cursor, the overview of every target and
/// landing, and the series of every throw.
pub fn send_session(
    rec: &RecordingStream,
    throws: usize,
    open_at: OpenAt,
    scene_camera: Camera,
    overview_camera: Camera,
) -> RecordingStreamResult<()> {
    let scene: ContainerLike = Spatial3DView::new("throw").with_origin("/throws").into();
    let overview: ContainerLike = Spatial3DView::new("all landings")
        .with_origin("/session")
        .into();
    let cameras = [
        (view_path(&scene), scene_camera),
        (view_path(&overview), overview_camera),
    ];
    let prefixes: Vec<String> = (0..throws).map(|n| format!("throws/{n}/")).collect();
    let (column, [angle, error]) = series_views(&prefixes);
    let top = Horizontal::new([scene, overview, column]).with_column_shares([2.2, 1.4, 2.0]);
    let log = TextLogView::new("log").with_origin("/");
    let bottom = Horizontal::new([log.into(), angle, error]).with_column_shares([3.0, 1.0, 1.0]);
    let root = Vertical::new([top.into(), bottom.into()]).with_row_shares([3.0, 1.2]);
    send(rec, root, time_panel(open_at), &cameras)
}

/// Sends `root` with the time panel, and the cameras of the given 3D views.
fn send(
    rec: &RecordingStream,
    root: Vertical,
    time: TimePanel,
    cameras: &[(EntityPath, Camera)],
) -> RecordingStreamResult<()> {
    let layout = Blueprint::new(root)
        // The side panels are for exploring; the views need the room first.
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(time);

    // The layout's messages, caught in memory so that the cameras can join them.
    let (memory, storage) = RecordingStreamBuilder::new("elastoss")
        .enabled(true)
        .memory()?;
    layout.send(&memory, BlueprintActivation::default())?;
    let msgs = storage.take();
    let activation = msgs
        .iter()
        .find_map(|msg| match msg {
            LogMsg::BlueprintActivationCommand(cmd) => Some(cmd.clone()),
            _ => None,
        })
        .expect("Blueprint::send activates the blueprint");
    let blueprint_id = activation.blueprint_id.clone();
    let mut blueprint: Vec<LogMsg> = msgs
        .into_iter()
        .filter(|msg| {
            msg.store_id() == &blueprint_id && !matches!(msg, LogMsg::BlueprintActivationCommand(_))
        })
        .collect();
    if !cameras.is_empty() {
        let (eye_rec, eye_storage) =
            RecordingStreamBuilder::new(blueprint_id.application_id().clone())
                .enabled(true)
                .recording_id(blueprint_id.recording_id().clone())
                .blueprint()
                .memory()?;
        // Blueprint data lives on the "blueprint" timeline, as the layout's does.
        eye_rec.set_time_sequence("blueprint", 0);
        for (view, camera) in cameras {
            eye_rec.log(
                format!("{view}/EyeControls3D"),
                &EyeControls3D::new()
                    .with_kind(Eye3DKind::Orbital)
                    .with_position(camera.eye)
                    .with_look_target(camera.look_at)
                    .with_eye_up([0.0, 0.0, 1.0]),
            )?;
        }
        blueprint.extend(
            eye_storage.take().into_iter().filter(|msg| {
                msg.store_id() == &blueprint_id && matches!(msg, LogMsg::ArrowMsg(..))
            }),
        );
    }
    rec.send_blueprint(blueprint, activation);
    Ok(())
}
