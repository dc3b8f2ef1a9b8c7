//! The viewer layout sent with every recording (the 0.36 Rust blueprint API): the 3D scene
//! large, the error series beside it, the text log below at full width (its lines are long);
//! the time panel on `sim_time`, paused at the start (or following to the landing), with the
//! throw selected so that playing loops over it.
//!
//! The Rust `Spatial3DView` of 0.36 has no camera setter, so the camera (the view's
//! `EyeControls3D` property, as the Python API writes it) is logged into the same blueprint
//! store before the blueprint is activated.

use super::scene::TIMELINE;
use super::OpenAt;
use re_sdk::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use re_sdk::log::LogMsg;
use re_sdk::time::TimeInt;
use re_sdk::{RecordingStream, RecordingStreamBuilder, RecordingStreamResult};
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
    let reach = lx.hypot(ly);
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

/// Sends the layout for a recording whose 3D content lives below `origin` (`/world` for one
/// throw, `/` for a session). With the throw's duration (run-up to landing) the time panel
/// selects it and loops over it; a session's throws are not known when its layout is sent.
pub fn send(
    rec: &RecordingStream,
    origin: &str,
    duration_s: Option<f64>,
    open_at: OpenAt,
    camera: Option<Camera>,
) -> RecordingStreamResult<()> {
    let scene: ContainerLike = Spatial3DView::new("throw").with_origin(origin).into();
    let scene_path = match &scene {
        ContainerLike::View(view) => view.blueprint_path(),
        _ => unreachable!("a view converts to ContainerLike::View"),
    };
    let error = TimeSeriesView::new("landing error (mm)").with_origin("/");
    let log = TextLogView::new("log").with_origin("/");
    let top = Horizontal::new([scene, error.into()]).with_column_shares([3.0, 1.0]);
    let mut time = TimePanel::new()
        .with_state(PanelState::Expanded)
        .with_timeline(TIMELINE)
        // Real time is too fast to follow a 0.5 s throw.
        .with_playback_speed(0.25);
    time = match open_at {
        // The blueprint has no time cursor: paused, the viewer stays at the first time.
        OpenAt::Start => time.with_play_state(PlayState::Paused),
        // Following goes to the last time, the landing (a loop would start it playing).
        OpenAt::Landing => time.with_play_state(PlayState::Following),
    };
    if let (Some(duration_s), OpenAt::Start) = (duration_s, open_at) {
        time = time
            .with_loop_mode(LoopMode::Selection)
            .with_time_selection(TimeInt::ZERO..=TimeInt::from_secs(duration_s.max(0.0)));
    }
    let layout =
        Blueprint::new(Vertical::new([top.into(), log.into()]).with_row_shares([3.0, 1.0]))
            // The side panels are for exploring; the scene needs the room first.
            .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
            .with_time_panel(time);

    // The layout's messages, caught in memory so that the camera can join them.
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
    if let Some(camera) = camera {
        let (eye_rec, eye_storage) =
            RecordingStreamBuilder::new(blueprint_id.application_id().clone())
                .enabled(true)
                .recording_id(blueprint_id.recording_id().clone())
                .blueprint()
                .memory()?;
        // Blueprint data lives on the "blueprint" timeline, as the layout's does.
        eye_rec.set_time_sequence("blueprint", 0);
        eye_rec.log(
            format!("{scene_path}/EyeControls3D"),
            &EyeControls3D::new()
                .with_kind(Eye3DKind::Orbital)
                .with_position(camera.eye)
                .with_look_target(camera.look_at)
                .with_eye_up([0.0, 0.0, 1.0]),
        )?;
        blueprint.extend(
            eye_storage.take().into_iter().filter(|msg| {
                msg.store_id() == &blueprint_id && matches!(msg, LogMsg::ArrowMsg(..))
            }),
        );
    }
    rec.send_blueprint(blueprint, activation);
    Ok(())
}
