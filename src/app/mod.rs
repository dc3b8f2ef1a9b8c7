//! The workbench: click a target on the ground, watch the arm throw at it.
//!
//! Targets off the ground are placed with the side panel's tool ([`Tool`]): a point at a
//! height or an open box (press on the ground and drag up to set its height), a wall (drag
//! along the ground from one end to the other; it stands for the later throws), a target
//! moving at the panel's velocity. They are aimed at through the goal pipeline's
//! [`Thrower::aim_target`](crate::solve::aim::Thrower::aim_target) with the release model.
//!
//! [`Workbench`] holds the state and draws the whole window into an [`egui::Ui`]
//! ([`Workbench::ui`]); it knows nothing of eframe, so the native window ([`native`]), the
//! headless runner ([`headless`]) and the tests (egui_kittest) all drive the same code with
//! the same clicks. The solver and the simulator run on a background thread
//! (`worker`); results stream back over a channel. The playback clock is egui's input time,
//! so a headless run that feeds fixed times is deterministic.
//!
//! A model throws only for its own arm. When the scenario in use is another arm, the
//! workbench takes a thrower it knows for that arm (the model it started with, the shipped
//! one for the paper arm, or one that `learn` finished in `throwers/<arm>-<digest>/`), and
//! otherwise says what is missing and offers to learn it (`learning`: the stages of
//! `elastoss learn` on a thread of their own, with progress, time left and Cancel).

mod learning;
mod panels;
mod worker;

pub mod headless;
pub mod native;

pub use panels::SIDE_PANEL_WIDTH;
pub use worker::SolverSettings;

use crate::actuation::Tau;
use crate::dataset::workspace::{category, ReachableRegion};
use crate::learn::LearnOptions;
use crate::model::{InverseModel, Model, ReleaseModel};
use crate::progress::ProgressUpdate;
use crate::record::{Capture, RodFrame};
use crate::render::camera::Camera;
use crate::render::scene::{draw_scene, rod_between_frames, SceneAt, ThrowAnimation};
use crate::scenario::Scenario;
use crate::solve::goal::{Refinement, Solution};
use crate::target::{OpenBox, Target, Wall};
use crate::throw::ThrowOutcome;
use egui::{PointerButton, Pos2, Rect, Sense};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;
use worker::{Job, Update};

/// The slowest playback: 1/20 of real time.
pub const SLOWEST_SPEED: f64 = 0.05;
/// The playback speed the workbench opens with (a 0.7 s throw then takes about 3 s).
pub const DEFAULT_SPEED: f64 = 0.25;

/// The model source shown for the shipped model.
const SHIPPED_MODEL_SOURCE: &str = "shipped model (assets/model.json)";

/// What the workbench starts with.
#[derive(Debug, Clone)]
pub struct WorkbenchConfig {
    pub scenario: Scenario,
    /// Where the scenario came from (a path, or "paper preset").
    pub scenario_source: String,
    pub model: Model,
    /// Where the model came from (a path, or "shipped model").
    pub model_source: String,
    /// The amortised inverse that goes with the model (the search's warm start), if any.
    pub inverse: Option<crate::model::InverseModel>,
    /// The release model that goes with the model, for targets off the ground, if any.
    pub release: Option<ReleaseModel>,
    /// Where the session's recording is written (`recordings/`); `None`: not recorded.
    pub recordings_dir: Option<PathBuf>,
    /// The folder of learnt throwers (`throwers/`): the thrower of an arm is learnt into, and
    /// found in, `<throwers_dir>/<arm name>-<digest>/` ([`crate::learn::thrower_dir`]).
    pub throwers_dir: PathBuf,
    /// How "Learn to throw with this arm" learns (its `out` is replaced by the arm's folder);
    /// `None`: `elastoss learn`'s defaults ([`LearnOptions::new`]) on every core.
    pub learn_options: Option<LearnOptions>,
    /// The arm actually thrown, standing in for hardware (`app --real-arm`): the solver never
    /// reads it; its landings identify it as throws accumulate, and the model's answers are
    /// corrected on the identified arm.
    pub real_arm: Option<Scenario>,
    /// The arm is real hardware (`app --typed-landings`): each throw is shown as the model
    /// expects it, and where it really landed is typed in; those landings identify the arm.
    pub typed_landings: bool,
}

impl WorkbenchConfig {
    /// The paper preset and the shipped model, recording into `recordings_dir`.
    pub fn shipped(recordings_dir: Option<PathBuf>) -> WorkbenchConfig {
        WorkbenchConfig {
            scenario: Scenario::paper(),
            scenario_source: "paper preset".to_string(),
            model: Model::shipped(),
            model_source: SHIPPED_MODEL_SOURCE.to_string(),
            inverse: Some(crate::model::InverseModel::shipped()),
            release: Some(ReleaseModel::shipped()),
            recordings_dir,
            throwers_dir: PathBuf::from("throwers"),
            learn_options: None,
            real_arm: None,
            typed_landings: false,
        }
    }
}

/// One throw of the session.
#[derive(Debug, Clone)]
pub struct ThrowEntry {
    pub id: u64,
    /// The scenario it was thrown in.
    pub scenario: Arc<Scenario>,
    /// Where the user clicked.
    pub target: [f64; 2],
    /// Where it landed on the real arm, as typed in (`app --typed-landings`).
    pub observed_landing: Option<[f64; 2]>,
    /// What was placed there (a ground point, a point at a height, a box, a moving target).
    pub placed: Target,
    /// The walls standing when it was thrown.
    pub walls: Vec<Wall>,
    /// What was aimed at: the target, or the nearest reachable point to it.
    pub goal: [f64; 2],
    /// A, B or C by distance (see [`category`]); '-' without a reachable region.
    pub category: char,
    pub solution: Solution,
    /// The open-loop throw of the solved actuation.
    pub open_loop: ThrowOutcome,
    pub refinement: Option<Refinement>,
    /// The throw shown: the refined one once it has arrived, else the open-loop one.
    pub animation: Arc<ThrowAnimation>,
    /// Wall time of the simulation of the open-loop throw.
    pub simulate_ms: f64,
    /// Wall time from the click to the first drawn frame of the throw.
    pub click_to_first_frame_ms: Option<f64>,
    /// The recording it was logged to (`Ok(None)`: recordings are off), or why not; `None`
    /// until the worker is done with it.
    pub recorded: Option<Result<Option<PathBuf>, String>>,
    clicked_at: Instant,
}

impl ThrowEntry {
    /// The forward actuation thrown (tau_ru = -tau).
    pub fn tau(&self) -> Tau {
        self.refinement
            .as_ref()
            .map_or(self.solution.tau, |r| r.tau)
    }

    /// Where the throw shown came to rest: its landing on the ground, or on a box's floor or
    /// at a point's height when it got there.
    pub fn landing_m(&self) -> [f64; 3] {
        self.animation.landing_point_m()
    }

    /// The miss of the throw shown, in mm: of its target's hit point when more than a ground
    /// point (see [`Target::meet`]), else of the landing.
    pub fn error_mm(&self) -> f64 {
        if let Some([x, y]) = self.observed_landing {
            return 1e3 * (x - self.goal[0]).hypot(y - self.goal[1]);
        }
        if let Some(meeting) = self.animation.meeting() {
            return meeting.miss_mm;
        }
        let landing = self.landing_m();
        1e3 * (landing[0] - self.goal[0]).hypot(landing[1] - self.goal[1])
    }

    /// Whether it met every constraint of its target (entered the box and landed on its
    /// floor, cleared the walls); `None` for a bare ground point.
    pub fn clear(&self) -> Option<bool> {
        self.animation.meeting().map(|m| m.clear)
    }
}

/// The playback of the selected throw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Playback {
    /// Time in the throw, from the start of the run-up.
    pub time_s: f64,
    pub playing: bool,
    /// Simulated seconds per real second, in [SLOWEST_SPEED, 1].
    pub speed: f64,
    pub looping: bool,
}

/// A clicked goal whose throw has not been simulated yet.
struct Pending {
    id: u64,
    scenario: Arc<Scenario>,
    target: [f64; 2],
    placed: Target,
    walls: Vec<Wall>,
    goal: [f64; 2],
    clicked_at: Instant,
    solution: Option<Solution>,
    /// The rod so far, while the throw is being simulated.
    frames: Vec<RodFrame>,
    click_to_first_frame_ms: Option<f64>,
}

/// What the workbench knows of the real arm (`app --real-arm`).
#[derive(Debug, Clone)]
pub struct RealArmView {
    /// The hidden arm's name (its values are not shown: it stands for hardware); `None`: real
    /// hardware, its landings typed in.
    pub name: Option<String>,
    /// The landing being typed for the throw shown (`x,y` in metres).
    pub landing_text: String,
    /// Throws observed on it so far (open loop and refinement).
    pub observations: usize,
    /// The arm identified from them, once there is one.
    pub identified: Option<Box<crate::identify::Identified>>,
    /// Why there is no fit, when the last one failed.
    pub status: String,
    /// Throws announced for the next fit (it is going on while more than `observations`).
    pub announced: usize,
}

/// A thrower the workbench can switch to when its arm is loaded.
#[derive(Clone)]
struct KnownThrower {
    model: Arc<Model>,
    inverse: Option<InverseModel>,
    release: Option<ReleaseModel>,
    source: String,
}

/// What a click (or a drag) in the viewport places.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    /// A point on the ground: a click throws at it (the paper's goals).
    Ground,
    /// A point at a height: a click places it at the panel's height; press on the ground and
    /// drag up to raise it.
    Point,
    /// An open box of the panel's size: its floor at the panel's height, or dragged up.
    Box,
    /// A wall of the panel's height: press at one end, drag to the other.
    Wall,
    /// A target on the ground moving at the panel's velocity from where it is clicked.
    Moving,
}

/// The tool and the sizes of what it places (the side panel's "Target" section).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placing {
    pub tool: Tool,
    /// Height above the ground of a point or a box's floor.
    pub height_m: f64,
    /// A box's inside width (along x) and depth (along y).
    pub box_width_m: f64,
    pub box_depth_m: f64,
    pub box_wall_m: f64,
    pub wall_height_m: f64,
    pub velocity_m_s: [f64; 2],
}

impl Default for Placing {
    /// Ground points; boxes the size of SofToss's (14 cm, 10 cm walls) on the ground.
    fn default() -> Self {
        Placing {
            tool: Tool::Ground,
            height_m: 0.0,
            box_width_m: 0.14,
            box_depth_m: 0.14,
            box_wall_m: 0.1,
            wall_height_m: 0.3,
            velocity_m_s: [0.0, 0.3],
        }
    }
}

impl Placing {
    /// What the tool places at the ground point `p` with its floor `height_m` above a ground
    /// at `ground_z_m`; `None` for walls (dragged, not clicked).
    pub fn target_at(&self, p: [f64; 2], height_m: f64, ground_z_m: f64) -> Option<Target> {
        let z = ground_z_m + height_m.max(0.0);
        match self.tool {
            Tool::Ground => Some(Target::Ground(p)),
            Tool::Point => Some(Target::Point([p[0], p[1], z])),
            Tool::Box => Some(Target::Box(OpenBox {
                floor_m: [p[0], p[1], z],
                width_m: self.box_width_m,
                depth_m: self.box_depth_m,
                wall_height_m: self.box_wall_m,
            })),
            Tool::Moving => Some(Target::Moving {
                start_m: p,
                velocity_m_s: self.velocity_m_s,
            }),
            Tool::Wall => None,
        }
    }
}

/// A placement being dragged in the viewport: from the ground point pressed on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Drag {
    from: [f64; 2],
    /// The height dragged to (points, boxes) above the ground.
    height_m: f64,
    /// The ground point dragged to (walls).
    to: [f64; 2],
}

/// The workbench's state; draw it with [`Workbench::ui`].
pub struct Workbench {
    scenario: Arc<Scenario>,
    scenario_source: String,
    /// The scenario file field of the side panel.
    scenario_path_text: String,
    model: Arc<Model>,
    model_source: String,
    /// Whether the thrower in use has a release model (targets off the ground need one).
    has_release: bool,
    placing: Placing,
    /// The walls standing: every later throw clears them.
    walls: Vec<Wall>,
    drag: Option<Drag>,
    /// The throwers of this session (the model it started with, those learnt since), looked
    /// at first when another arm is loaded.
    known: Vec<KnownThrower>,
    throwers_dir: PathBuf,
    learn_options: Option<LearnOptions>,
    /// The learn run in the background, if any.
    learning: Option<learning::Learning>,
    /// The last message about learning (finished, cancelled, failed).
    learn_status: String,
    region: Option<Arc<ReachableRegion>>,
    settings: SolverSettings,
    camera: Camera,
    playback: Playback,
    last_input_time_s: Option<f64>,
    history: Vec<ThrowEntry>,
    selected: Option<usize>,
    pending: Vec<Pending>,
    /// The pending throw being played while its frames stream in (shown instead of the
    /// selected one).
    streaming: Option<u64>,
    /// Throws sent to the worker whose recording step has not reported back.
    in_flight: usize,
    next_id: u64,
    jobs: Option<Sender<Job>>,
    updates: Receiver<Update>,
    worker: Option<JoinHandle<()>>,
    recording_path: Option<PathBuf>,
    /// The last message about the recording (saved, viewer opened, errors).
    recording_status: String,
    /// The last message about targets and scenarios.
    status: String,
    viewport_rect: Option<Rect>,
    real_arm: Option<RealArmView>,
}

impl Workbench {
    /// A workbench on `config`; starts its worker thread.
    pub fn new(config: WorkbenchConfig) -> Workbench {
        let model = Arc::new(config.model);
        let region = model.workspace.clone().map(Arc::new);
        let recording_path = config.recordings_dir.map(|dir| {
            let seconds = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            dir.join(format!("session-{seconds}.rrd"))
        });
        let (jobs, job_rx) = mpsc::channel();
        let (update_tx, updates) = mpsc::channel();
        let known = vec![KnownThrower {
            model: model.clone(),
            inverse: config.inverse.clone(),
            release: config.release.clone(),
            source: config.model_source.clone(),
        }];
        let has_release = config.release.is_some();
        let typed = config.typed_landings && config.real_arm.is_none();
        let real_arm_view = (config.real_arm.is_some() || typed).then(|| RealArmView {
            name: config.real_arm.as_ref().map(|r| r.name.clone()),
            landing_text: String::new(),
            observations: 0,
            identified: None,
            status: String::new(),
            announced: 0,
        });
        let worker = {
            let start = worker::Start {
                model: model.clone(),
                inverse: config.inverse,
                release: config.release,
                region: region.clone(),
                recording_path: recording_path.clone(),
                real_arm: (config.real_arm.is_some() || typed)
                    .then(|| worker::RealArm::new(config.real_arm)),
            };
            std::thread::Builder::new()
                .name("elastoss-workbench".to_string())
                .spawn(move || worker::run(start, job_rx, update_tx))
                .expect("the workbench thread starts")
        };
        let mut workbench = Workbench {
            scenario: Arc::new(config.scenario),
            scenario_path_text: String::new(),
            scenario_source: config.scenario_source,
            model,
            model_source: config.model_source,
            has_release,
            placing: Placing::default(),
            walls: Vec::new(),
            drag: None,
            known,
            throwers_dir: config.throwers_dir,
            learn_options: config.learn_options,
            learning: None,
            learn_status: String::new(),
            region,
            settings: SolverSettings::default(),
            camera: Camera::orbit(),
            playback: Playback {
                time_s: 0.0,
                playing: false,
                speed: DEFAULT_SPEED,
                looping: false,
            },
            last_input_time_s: None,
            history: Vec::new(),
            selected: None,
            pending: Vec::new(),
            streaming: None,
            in_flight: 0,
            next_id: 1,
            jobs: Some(jobs),
            updates,
            worker: Some(worker),
            recording_path,
            recording_status: String::new(),
            status: "click on the ground to throw".to_string(),
            viewport_rect: None,
            real_arm: real_arm_view,
        };
        // The arm asked for may have a thrower of its own already.
        if workbench.arm_mismatch().is_err() {
            workbench.arm_changed();
        }
        workbench
    }

    /// Draws the whole window and handles its input.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        self.receive();
        self.receive_learning();
        self.advance_playback(ui.ctx());
        panels::side_panels(self, ui);
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui));
        // While a throw is being solved, no frames are drawn: the worker wakes the UI with
        // each result, and meanwhile has the CPU to itself.
        if self.playback.playing {
            ui.ctx().request_repaint();
        }
    }

    /// The throws of the session, oldest first.
    pub fn history(&self) -> &[ThrowEntry] {
        &self.history
    }

    /// The throw being shown.
    pub fn selected(&self) -> Option<&ThrowEntry> {
        self.selected.and_then(|k| self.history.get(k))
    }

    /// Shows throw `index` of the history from its start.
    pub fn select(&mut self, index: usize) {
        if index < self.history.len() {
            self.streaming = None;
            self.selected = Some(index);
            self.playback.time_s = 0.0;
            self.playback.playing = true;
        }
    }

    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    pub fn playback_mut(&mut self) -> &mut Playback {
        &mut self.playback
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    pub fn camera_mut(&mut self) -> &mut Camera {
        &mut self.camera
    }

    pub fn settings_mut(&mut self) -> &mut SolverSettings {
        &mut self.settings
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn region(&self) -> Option<&ReachableRegion> {
        self.region.as_deref()
    }

    /// The real arm thrown on, and what is known of it (`app --real-arm`).
    pub fn real_arm(&self) -> Option<&RealArmView> {
        self.real_arm.as_ref()
    }

    /// Records where throw `index` of the history landed on the real arm (typed in by hand):
    /// an observation that identifies the arm for the next throws. Refused (with the status
    /// saying why) unless the landings are typed in.
    pub fn observe_landing(&mut self, ctx: &egui::Context, index: usize, landing: [f64; 2]) {
        let typed = self.real_arm.as_ref().is_some_and(|r| r.name.is_none());
        if !typed {
            self.status = "landings are typed in only with `app --typed-landings`".to_string();
            return;
        }
        let Some(entry) = self.history.get_mut(index) else {
            return;
        };
        if !landing.iter().all(|v| v.is_finite()) {
            self.status = "a landing is two finite numbers, x,y in metres".to_string();
            return;
        }
        entry.observed_landing = Some(landing);
        // Its fit is coming: the workbench is busy until it has arrived.
        if let Some(real) = &mut self.real_arm {
            real.announced = real.announced.max(real.observations) + 1;
        }
        let observation = crate::identify::Observation {
            actuation: crate::actuation::Actuation::mirrored(entry.tau()),
            landing_m: landing,
        };
        self.status = format!(
            "throw #{} landed at ({:.4}, {:.4}) m: {:.2} mm from its goal",
            entry.id,
            landing[0],
            landing[1],
            entry.error_mm()
        );
        self.send(Job::Observe {
            observation,
            repaint: ctx.clone(),
        });
    }

    /// The target tool and its sizes (the side panel's "Target" section).
    pub fn placing_mut(&mut self) -> &mut Placing {
        &mut self.placing
    }

    pub fn placing(&self) -> &Placing {
        &self.placing
    }

    /// The walls standing.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// Stands `wall` for the later throws (what a wall dragged in the viewport does).
    pub fn add_wall(&mut self, wall: Wall) {
        self.status = format!(
            "wall from ({:.3}, {:.3}) to ({:.3}, {:.3}) m, {:.2} m high: later throws clear it",
            wall.from[0], wall.from[1], wall.to[0], wall.to[1], wall.height_m
        );
        self.walls.push(wall);
    }

    /// Takes the walls down.
    pub fn clear_walls(&mut self) {
        self.walls.clear();
        self.status = "walls removed".to_string();
    }

    /// The targets clicked whose throw is still being solved or simulated.
    pub fn pending_targets(&self) -> Vec<[f64; 2]> {
        self.pending.iter().map(|p| p.target).collect()
    }

    /// Whether the worker still has throws to finish (solve, simulation, refinement,
    /// recording), or the real arm's fit on the throws so far is still coming.
    pub fn busy(&self) -> bool {
        self.in_flight > 0
            || self
                .real_arm
                .as_ref()
                .is_some_and(|r| r.announced > r.observations)
    }

    /// The file the session's recording goes to.
    pub fn recording_path(&self) -> Option<&std::path::Path> {
        self.recording_path.as_deref()
    }

    /// The last message about the recording.
    pub fn recording_status(&self) -> &str {
        &self.recording_status
    }

    /// The last message about targets and scenarios.
    pub fn status(&self) -> &str {
        &self.status
    }

    /// The viewport's rectangle in the last frame.
    pub fn viewport_rect(&self) -> Option<Rect> {
        self.viewport_rect
    }

    /// Where the ground point `p` appears on screen in the last frame's viewport.
    pub fn screen_point_of(&self, p: [f64; 2]) -> Option<Pos2> {
        let rect = self.viewport_rect?;
        let screen = self
            .camera
            .project(rect, [p[0], p[1], self.scenario.ground_z_m])?;
        rect.contains(screen).then_some(screen)
    }

    /// The scene the viewport shows now.
    pub fn scene_now(&self) -> SceneAt {
        let mut scene = match (self.streamed(), self.selected()) {
            (Some(pending), _) => {
                // The throw as far as it is simulated: the object is still with the tip.
                let mut scene = SceneAt::idle(&pending.scenario, self.region.clone());
                scene.time_s = self.playback.time_s;
                scene.rod_nodes_m = rod_between_frames(&pending.frames, self.playback.time_s);
                scene.object_m = Some(scene.tip_m());
                scene.goal = Some(pending.goal);
                scene.placed = placed_shown(&pending.placed);
                scene.walls = pending.walls.clone();
                scene.predicted_landing_m = pending
                    .solution
                    .as_ref()
                    .map(|s| [s.predicted[0], s.predicted[1]]);
                scene
            }
            (None, Some(entry)) => entry.animation.at(self.playback.time_s),
            // The workspace drawn is the model's: not shown on an arm the model is not for.
            (None, None) => {
                let mut scene = SceneAt::idle(
                    &self.scenario,
                    self.region.clone().filter(|_| self.arm_mismatch().is_ok()),
                );
                scene.walls = self.walls.clone();
                scene
            }
        };
        // What is being placed, drawn as it is dragged, over the throw shown.
        if let Some(drag) = &self.drag {
            match self.placing.tool {
                Tool::Wall => scene.walls.push(Wall {
                    from: drag.from,
                    to: drag.to,
                    height_m: self.placing.wall_height_m,
                }),
                _ => {
                    let dragged =
                        self.placing
                            .target_at(drag.from, drag.height_m, self.scenario.ground_z_m);
                    if let Some(target) = dragged {
                        scene.placed = Some(target);
                        scene.goal = Some(target.goal());
                        scene.meeting = None;
                    }
                }
            }
        }
        let shown = self.streaming.or(self.selected().map(|e| e.id));
        scene.targets = self
            .history
            .iter()
            .filter(|e| Some(e.id) != shown)
            .map(|e| e.goal)
            .chain(
                self.pending
                    .iter()
                    .filter(|p| Some(p.id) != shown)
                    .map(|p| p.target),
            )
            .collect();
        scene
    }

    /// How long the throw on screen lasts (so far, while it streams in).
    pub fn shown_duration_s(&self) -> Option<f64> {
        match self.streamed() {
            Some(p) => p.frames.last().map(|f| f.time_s),
            None => self.selected().map(|e| e.animation.duration_s()),
        }
    }

    /// The pending throw shown while it streams in, once it has frames.
    fn streamed(&self) -> Option<&Pending> {
        let id = self.streaming?;
        self.pending
            .iter()
            .find(|p| p.id == id && !p.frames.is_empty())
    }

    /// Aims a throw at the ground point `target` (what a click in the viewport does with the
    /// ground tool).
    pub fn throw_at(&mut self, ctx: &egui::Context, target: [f64; 2]) {
        self.throw_at_target(ctx, Target::Ground(target));
    }

    /// Aims a throw at `placed` with the walls standing.
    pub fn throw_at_target(&mut self, ctx: &egui::Context, placed: Target) {
        // A model knows only its own arm: another scenario gets no throw, and says why.
        if let Err(why) = self.arm_mismatch() {
            self.status = why;
            return;
        }
        let off_ground = !matches!(placed, Target::Ground(_)) || !self.walls.is_empty();
        if off_ground && !self.has_release {
            self.status = format!(
                "a {} target{} needs a release model, and none goes with {} (`elastoss learn --release`, or `elastoss train --release` saved as release.json beside the model)",
                placed.kind(),
                if self.walls.is_empty() { "" } else { " with walls" },
                self.model_source
            );
            return;
        }
        // The goal pipeline decides where to aim (the nearest reachable point when outside);
        // until it has, the clicked point is shown.
        let target = placed.goal();
        let goal = target;
        self.status = match placed {
            Target::Ground(_) => format!("throwing at ({:.3}, {:.3})", target[0], target[1]),
            _ => format!(
                "throwing at a {} at ({:.3}, {:.3}), z = {:.3} m",
                placed.kind(),
                target[0],
                target[1],
                placed.height_m(self.scenario.ground_z_m)
            ),
        };
        let id = self.next_id;
        self.next_id += 1;
        let job = Job::Throw {
            id,
            target: placed,
            walls: self.walls.clone(),
            scenario: self.scenario.clone(),
            settings: self.settings,
            repaint: ctx.clone(),
        };
        if self.send(job) {
            self.in_flight += 1;
            self.pending.push(Pending {
                id,
                scenario: self.scenario.clone(),
                target,
                placed,
                walls: self.walls.clone(),
                goal,
                clicked_at: Instant::now(),
                solution: None,
                frames: Vec::new(),
                click_to_first_frame_ms: None,
            });
        }
    }

    /// Deletes throw `index` from the history.
    pub fn delete(&mut self, index: usize) {
        if index >= self.history.len() {
            return;
        }
        self.history.remove(index);
        self.selected = match self.selected {
            Some(k) if k == index => None,
            Some(k) if k > index => Some(k - 1),
            other => other,
        };
    }

    /// Empties the history.
    pub fn clear(&mut self) {
        self.history.clear();
        self.selected = None;
    }

    /// `Err` with the reason when the scenario in use is not the model's arm.
    pub fn arm_mismatch(&self) -> Result<(), String> {
        self.model
            .arm_for(Some((*self.scenario).clone()))
            .map(|_| ())
            .map_err(|e| {
                format!(
                    "no thrower for this arm: {e} (press \"Learn to throw with this arm\" in the model panel, or `elastoss learn --scenario F --out DIR`, then `elastoss app --model DIR/model.json`)"
                )
            })
    }

    /// The model in use.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Where the model in use came from (a path, or "shipped model").
    pub fn model_source(&self) -> &str {
        &self.model_source
    }

    /// The folder the thrower of the scenario in use is learnt into and found in.
    pub fn thrower_dir(&self) -> PathBuf {
        crate::learn::thrower_dir(&self.throwers_dir, &self.scenario)
    }

    /// Loads the scenario file at `path` for the next throws. A scenario that is not the
    /// model's arm is loaded (its values can be read) and thrown with its own thrower when
    /// the workbench knows one (see [`Workbench::arm_changed`]); otherwise it is not thrown,
    /// and the status says why and what to learn.
    pub fn load_scenario(&mut self, path: &std::path::Path) -> crate::Result<()> {
        let scenario = Scenario::load(path)?;
        self.status = format!(
            "scenario '{}' loaded from {}",
            scenario.name,
            path.display()
        );
        self.scenario = Arc::new(scenario);
        self.scenario_source = path.display().to_string();
        self.arm_changed();
        Ok(())
    }

    fn use_paper_scenario(&mut self) {
        self.scenario = Arc::new(Scenario::paper());
        self.scenario_source = "paper preset".to_string();
        self.status = "scenario: the paper preset".to_string();
        self.arm_changed();
    }

    /// After the scenario changed: when it is not the model's arm, switches to a thrower of
    /// its arm, looked for in this order: the session's (the one it started with, those
    /// learnt since), the shipped model for the paper arm, a finished one in the arm's
    /// folder of `throwers_dir`. Without one, the status says what is missing.
    fn arm_changed(&mut self) {
        if self.arm_mismatch().is_ok() {
            return;
        }
        let fits = |model: &Model| model.arm_for(Some((*self.scenario).clone())).is_ok();
        let mut found = self.known.iter().find(|k| fits(&k.model)).cloned();
        if found.is_none() {
            let shipped = Model::shipped();
            if fits(&shipped) {
                found = Some(KnownThrower {
                    model: Arc::new(shipped),
                    inverse: Some(InverseModel::shipped()),
                    release: Some(ReleaseModel::shipped()),
                    source: SHIPPED_MODEL_SOURCE.to_string(),
                });
            }
        }
        if found.is_none() {
            let dir = self.thrower_dir();
            match crate::learn::finished_thrower(&dir, &self.scenario) {
                Ok(Some(t)) => {
                    found = Some(KnownThrower {
                        model: Arc::new(t.model),
                        inverse: t.inverse,
                        release: t.release,
                        source: t.model_path.display().to_string(),
                    });
                }
                Ok(None) => {}
                Err(e) => self.learn_status = format!("the thrower in {}: {e}", dir.display()),
            }
        }
        match found {
            Some(thrower) => {
                self.status = format!(
                    "scenario '{}': throwing with its own thrower ({})",
                    self.scenario.name, thrower.source
                );
                self.use_thrower(thrower);
            }
            None => {
                if let Err(why) = self.arm_mismatch() {
                    self.status = why;
                }
            }
        }
    }

    /// Throws with `thrower` from the next click on (the worker takes it before any later
    /// throw, so no throw is made with a model of another arm).
    fn use_thrower(&mut self, thrower: KnownThrower) {
        if !self
            .known
            .iter()
            .any(|k| Arc::ptr_eq(&k.model, &thrower.model))
        {
            self.known.push(thrower.clone());
        }
        self.region = thrower.model.workspace.clone().map(Arc::new);
        self.model = thrower.model.clone();
        self.model_source = thrower.source;
        self.has_release = thrower.release.is_some();
        self.send(Job::UseModel {
            model: thrower.model,
            inverse: thrower.inverse.map(Box::new),
            release: thrower.release.map(Box::new),
        });
    }

    /// Starts learning a thrower for the scenario in use in [`Workbench::thrower_dir`] (what
    /// "Learn to throw with this arm" does): the stages of `elastoss learn`, in the
    /// background; a folder left by a cancelled run is continued. Refused while another run
    /// is learning.
    pub fn learn(&mut self, ctx: &egui::Context) {
        if let Some(running) = &self.learning {
            self.learn_status = format!(
                "already learning the arm '{}': cancel it first",
                running.scenario.name
            );
            return;
        }
        let dir = self.thrower_dir();
        let options = learning::options_for(&self.scenario, dir, self.learn_options.as_ref());
        match learning::Learning::start(self.scenario.clone(), options, ctx.clone()) {
            Ok(run) => {
                // The panel shows the run itself.
                self.learn_status.clear();
                self.learning = Some(run);
            }
            Err(e) => self.learn_status = format!("cannot start learning: {e}"),
        }
    }

    /// Cancels the learn run (at its next safe point); Learn again continues it.
    pub fn cancel_learning(&mut self) {
        if let Some(run) = &self.learning {
            run.cancel();
            self.learn_status = "cancelling...".to_string();
        }
    }

    /// Whether a learn run is going on.
    pub fn is_learning(&self) -> bool {
        self.learning.is_some()
    }

    /// The latest progress of the learn run, while one is going on.
    pub fn learn_progress(&self) -> Option<&ProgressUpdate> {
        self.learning.as_ref()?.progress.as_ref()
    }

    /// The last message about learning (started, finished, cancelled, failed).
    pub fn learn_status(&self) -> &str {
        &self.learn_status
    }

    /// Takes in the learn run's progress; at its end, uses the new thrower when its arm is
    /// still the one in use.
    fn receive_learning(&mut self) {
        let Some(run) = &mut self.learning else {
            return;
        };
        let Some(result) = run.receive() else {
            return;
        };
        let run = self.learning.take().expect("a learn run");
        let report = match result {
            Ok(report) => report,
            Err(e) if e.is_interrupted() => {
                let stage = run.progress.as_ref().map_or("", |p| p.stage.as_str());
                self.learn_status = format!(
                    "cancelled during {stage}; what is done is kept in {}: Learn again continues from there",
                    run.dir.display()
                );
                return;
            }
            Err(e) => {
                self.learn_status = format!("learning failed: {e}");
                return;
            }
        };
        let thrower = match crate::learn::finished_thrower(&report.dir, &run.scenario) {
            Ok(Some(t)) => KnownThrower {
                model: Arc::new(t.model),
                inverse: t.inverse,
                release: t.release,
                source: t.model_path.display().to_string(),
            },
            Ok(None) => {
                self.learn_status = format!(
                    "learning ended but {} holds no thrower for this arm",
                    report.dir.display()
                );
                return;
            }
            Err(e) => {
                self.learn_status = format!("learning ended but the thrower cannot be read: {e}");
                return;
            }
        };
        let open = report.open_loop_categories.get("all");
        self.learn_status = format!(
            "learnt a thrower for '{}' in {:.1} s: {} ({}){}",
            run.scenario.name,
            report.seconds,
            report.model.display(),
            report.configuration,
            open.map_or(String::new(), |c| format!(
                "; check on {} goals: open loop mean {:.3} % of d, max {:.3} %",
                report.check_goals, c.mean_percent, c.max_percent
            )),
        );
        if thrower
            .model
            .arm_for(Some((*self.scenario).clone()))
            .is_ok()
        {
            self.use_thrower(thrower);
            self.status = format!(
                "throwing with the new thrower of '{}': click on the ground",
                self.scenario.name
            );
        } else {
            // Another arm is in use now: the thrower waits until its arm is loaded again.
            self.known.push(thrower);
        }
    }

    /// Completes the recording file; with `open_viewer`, opens it in the Rerun viewer after.
    pub fn save_recording(&mut self, ctx: &egui::Context, open_viewer: bool) {
        if open_viewer && !crate::record::viewer_on_path() {
            self.recording_status = "no Rerun viewer: `rerun` is not on PATH (`pip install rerun-sdk==0.36.*` provides it)".to_string();
            return;
        }
        let job = Job::Save {
            open_viewer,
            repaint: ctx.clone(),
        };
        if self.send(job) {
            self.recording_status = "saving...".to_string();
        }
    }

    fn send(&mut self, job: Job) -> bool {
        let sent = self
            .jobs
            .as_ref()
            .is_some_and(|jobs| jobs.send(job).is_ok());
        if !sent {
            self.status = "the workbench thread has stopped".to_string();
        }
        sent
    }

    /// Takes in what the worker has sent since the last frame.
    fn receive(&mut self) {
        while let Ok(update) = self.updates.try_recv() {
            match update {
                Update::Solved { id, goal, solution } => {
                    if let Some(p) = self.pending.iter_mut().find(|p| p.id == id) {
                        if goal != p.target {
                            let distance = (goal[0] - p.target[0]).hypot(goal[1] - p.target[1]);
                            self.status = format!(
                                "({:.3}, {:.3}) is outside the reachable workspace: throwing at the nearest reachable point ({:.3}, {:.3}), {:.3} m away",
                                p.target[0], p.target[1], goal[0], goal[1], distance
                            );
                        }
                        p.goal = goal;
                        p.solution = Some(solution);
                    }
                }
                Update::Frames { id, frames } => self.frames_arrived(id, frames),
                Update::Simulated {
                    id,
                    capture,
                    simulate_ms,
                } => self.simulated(id, capture, simulate_ms),
                Update::Refined {
                    id,
                    refinement,
                    capture,
                } => {
                    let region = self.region.clone();
                    if let Some(entry) = self.history.iter_mut().find(|e| e.id == id) {
                        entry.animation = Arc::new(animation_of(
                            capture,
                            &entry.scenario,
                            entry.goal,
                            &entry.solution,
                            region,
                            &entry.placed,
                            &entry.walls,
                        ));
                        entry.refinement = Some(*refinement);
                    }
                }
                Update::Failed { id, message } => {
                    self.pending.retain(|p| p.id != id);
                    if self.streaming == Some(id) {
                        self.streaming = None;
                    }
                    self.in_flight = self.in_flight.saturating_sub(1);
                    self.status = format!("throw failed: {message}");
                }
                Update::Recorded { id, result } => {
                    self.in_flight = self.in_flight.saturating_sub(1);
                    if let Err(message) = &result {
                        self.recording_status = format!("not recorded: {message}");
                    }
                    if let Some(entry) = self.history.iter_mut().find(|e| e.id == id) {
                        entry.recorded = Some(result);
                    }
                }
                Update::Identifying { observations } => {
                    if let Some(view) = &mut self.real_arm {
                        view.announced = observations;
                    }
                }
                Update::Identified { observations, fit } => {
                    if let Some(view) = &mut self.real_arm {
                        view.observations = observations;
                        match fit {
                            Ok(Some(fit)) => {
                                view.identified = Some(fit);
                                view.status.clear();
                            }
                            Ok(None) => view.status = "too few throws to identify it".to_string(),
                            Err(e) => view.status = format!("not identified: {e}"),
                        }
                    }
                }
                Update::Saved {
                    result,
                    open_viewer,
                } => {
                    self.recording_status = match result {
                        Err(message) => format!("not saved: {message}"),
                        Ok(path) if open_viewer => match open_in_viewer(&path) {
                            Ok(()) => format!("saved {} and opened the viewer", path.display()),
                            Err(message) => format!("saved {}; {message}", path.display()),
                        },
                        Ok(path) => format!("saved {}", path.display()),
                    };
                }
            }
        }
    }

    /// The first frames of a throw start its playback, if it is the latest one clicked.
    fn frames_arrived(&mut self, id: u64, frames: Vec<RodFrame>) {
        let newest = self.pending.iter().map(|p| p.id).max();
        let Some(pending) = self.pending.iter_mut().find(|p| p.id == id) else {
            return;
        };
        let first = pending.frames.is_empty();
        pending.frames.extend(frames);
        if first && newest == Some(id) {
            self.streaming = Some(id);
            self.playback.time_s = 0.0;
            self.playback.playing = true;
        }
    }

    fn simulated(&mut self, id: u64, capture: Capture, simulate_ms: f64) {
        let Some(index) = self.pending.iter().position(|p| p.id == id) else {
            return;
        };
        let pending = self.pending.remove(index);
        let Some(solution) = pending.solution else {
            return;
        };
        let open_loop = capture.outcome;
        let animation = animation_of(
            capture,
            &pending.scenario,
            pending.goal,
            &solution,
            self.region.clone(),
            &pending.placed,
            &pending.walls,
        );
        self.history.push(ThrowEntry {
            id,
            scenario: pending.scenario,
            target: pending.target,
            observed_landing: None,
            placed: pending.placed,
            walls: pending.walls,
            goal: pending.goal,
            category: self
                .region
                .as_ref()
                .map_or('-', |r| category(pending.goal, r.d_m)),
            solution,
            open_loop,
            refinement: None,
            animation: Arc::new(animation),
            simulate_ms,
            click_to_first_frame_ms: pending.click_to_first_frame_ms,
            recorded: None,
            clicked_at: pending.clicked_at,
        });
        match self.streaming {
            // It was playing as it streamed in: it goes on from where it is.
            Some(shown) if shown == id => {
                self.streaming = None;
                self.selected = Some(self.history.len() - 1);
            }
            // A later throw is on screen already.
            Some(_) => {}
            None => self.select(self.history.len() - 1),
        }
    }

    fn advance_playback(&mut self, ctx: &egui::Context) {
        let now = ctx.input(|i| i.time);
        // A long gap (the window was hidden) does not jump the playback.
        let dt = self
            .last_input_time_s
            .map_or(0.0, |last| (now - last).clamp(0.0, 0.1));
        self.last_input_time_s = Some(now);
        if let Some(streamed) = self.streamed() {
            // Played up to the last frame simulated so far, where it waits for more.
            let simulated_s = streamed.frames.last().map_or(0.0, |f| f.time_s);
            let playback = &mut self.playback;
            if playback.playing {
                playback.time_s = (playback.time_s + dt * playback.speed).min(simulated_s);
            }
            return;
        }
        let duration = match self.selected() {
            Some(entry) => entry.animation.duration_s(),
            None => return,
        };
        let playback = &mut self.playback;
        if playback.playing {
            playback.time_s += dt * playback.speed;
            if playback.time_s >= duration {
                if playback.looping {
                    playback.time_s = 0.0;
                } else {
                    playback.time_s = duration;
                    playback.playing = false;
                }
            }
        }
        playback.time_s = playback.time_s.clamp(0.0, duration);
    }

    /// The 3D view: orbit (left drag), pan (right or middle drag, or shift + left drag),
    /// zoom (scroll), and a click on the ground sets a target. With a tool that places (all
    /// but the ground point), a left drag places instead and the right drag orbits.
    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        self.viewport_rect = Some(rect);
        let shift = ui.input(|i| i.modifiers.shift);
        let places = self.placing.tool != Tool::Ground;
        if places && !shift {
            self.drag_placement(ui.ctx(), rect, &response);
            if response.dragged_by(PointerButton::Secondary) {
                self.camera.orbit_by(rect, response.drag_delta());
            } else if response.dragged_by(PointerButton::Middle) {
                self.camera.pan_by(rect, response.drag_delta());
            }
        } else if response.dragged_by(PointerButton::Primary) && !shift {
            self.camera.orbit_by(rect, response.drag_delta());
        } else if response.dragged_by(PointerButton::Secondary)
            || response.dragged_by(PointerButton::Middle)
            || response.dragged_by(PointerButton::Primary)
        {
            self.camera.pan_by(rect, response.drag_delta());
        }
        if response.hovered() {
            let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            let factor = (scroll as f64 * 0.002).exp() * pinch as f64;
            if factor != 1.0 {
                self.camera.zoom_by(factor);
            }
        }
        if response.clicked() {
            let picked = response
                .interact_pointer_pos()
                .and_then(|pos| self.camera.pick_ground(rect, pos, self.scenario.ground_z_m));
            let ground_z = self.scenario.ground_z_m;
            match picked.map(|p| self.placing.target_at(p, self.placing.height_m, ground_z)) {
                Some(Some(target)) => self.throw_at_target(ui.ctx(), target),
                Some(None) => {
                    self.status =
                        "drag along the ground from one end of the wall to the other".to_string()
                }
                None => self.status = "that is above the horizon: click on the ground".to_string(),
            }
        }
        let scene = self.scene_now();
        draw_scene(ui.painter(), rect, &self.camera, &scene);
        if let Some(id) = self.streaming {
            if let Some(p) = self.pending.iter_mut().find(|p| p.id == id) {
                if !p.frames.is_empty() && p.click_to_first_frame_ms.is_none() {
                    p.click_to_first_frame_ms = Some(p.clicked_at.elapsed().as_secs_f64() * 1e3);
                }
            }
        } else if let Some(index) = self.selected {
            let entry = &mut self.history[index];
            if entry.click_to_first_frame_ms.is_none() {
                entry.click_to_first_frame_ms =
                    Some(entry.clicked_at.elapsed().as_secs_f64() * 1e3);
            }
        }
    }
}

impl Workbench {
    /// A left drag with a placing tool: pressed on the ground at a point, it raises a point or
    /// a box to the height pointed at above it (and throws when let go), or draws a wall from
    /// there to the ground point under the pointer (and stands it when let go).
    fn drag_placement(&mut self, ctx: &egui::Context, rect: Rect, response: &egui::Response) {
        let ground_z = self.scenario.ground_z_m;
        let pointer = response.interact_pointer_pos();
        if response.drag_started_by(PointerButton::Primary) {
            // Where the press was (the drag starts a few points later).
            let pressed = ctx.input(|i| i.pointer.press_origin()).or(pointer);
            self.drag = pressed
                .and_then(|pos| self.camera.pick_ground(rect, pos, ground_z))
                .map(|from| Drag {
                    from,
                    height_m: self.placing.height_m,
                    to: from,
                });
            if self.drag.is_none() {
                self.status = "start on the ground to place a target".to_string();
            }
        }
        let Some(mut drag) = self.drag else {
            return;
        };
        if let Some(pos) = pointer {
            match self.placing.tool {
                Tool::Wall => {
                    if let Some(to) = self.camera.pick_ground(rect, pos, ground_z) {
                        drag.to = to;
                    }
                }
                _ => {
                    if let Some(z) = self.camera.pick_height(rect, pos, drag.from) {
                        drag.height_m = (z - ground_z).max(0.0);
                    }
                }
            }
            self.drag = Some(drag);
        }
        if !response.drag_stopped_by(PointerButton::Primary) {
            return;
        }
        self.drag = None;
        match self.placing.tool {
            Tool::Wall => {
                let length = (drag.to[0] - drag.from[0]).hypot(drag.to[1] - drag.from[1]);
                if length < 0.01 {
                    self.status =
                        "a wall needs two ends: drag further along the ground".to_string();
                } else {
                    self.add_wall(Wall {
                        from: drag.from,
                        to: drag.to,
                        height_m: self.placing.wall_height_m,
                    });
                }
            }
            _ => {
                // The height dragged to becomes the panel's, for the next clicks.
                self.placing.height_m = drag.height_m;
                if let Some(target) = self.placing.target_at(drag.from, drag.height_m, ground_z) {
                    self.throw_at_target(ctx, target);
                }
            }
        }
    }
}

impl Drop for Workbench {
    /// Stops the worker after its last job, which completes the recording file.
    fn drop(&mut self) {
        // A learn run stops at its next safe point; its folder keeps what is done.
        self.learning = None;
        self.jobs = None;
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

/// The target drawn for `placed`: none for a bare ground point (the goal's marker is).
fn placed_shown(placed: &Target) -> Option<Target> {
    (!matches!(placed, Target::Ground(_))).then_some(*placed)
}

/// The animation of a throw of the session: at its target with its walls when more than a
/// bare ground point.
fn animation_of(
    capture: Capture,
    scenario: &Scenario,
    goal: [f64; 2],
    solution: &Solution,
    region: Option<Arc<ReachableRegion>>,
    placed: &Target,
    walls: &[Wall],
) -> ThrowAnimation {
    let predicted = [solution.predicted[0], solution.predicted[1]];
    let animation = ThrowAnimation::new(capture, scenario, Some(goal), Some(predicted), region);
    match (placed, walls) {
        (Target::Ground(_), []) => animation,
        _ => animation.with_target(*placed, walls.to_vec()),
    }
}

fn open_in_viewer(path: &std::path::Path) -> Result<(), String> {
    std::process::Command::new("rerun")
        .arg(path)
        .spawn()
        .map(|_| ())
        .map_err(|e| format!("cannot start `rerun`: {e}"))
}
