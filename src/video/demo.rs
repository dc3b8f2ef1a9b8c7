//! The demo video of `elastoss video`: for each target, the goal solved on the model, the
//! throw simulated and played back (slowed down) with the workbench's own scene drawing
//! ([`crate::render::scene`]), an overlay with the throw's number and landing error, a short
//! pause on the landing, and a last frame holding every landing and its error.

use super::{VideoFormat, VideoWriter};
use crate::actuation::Actuation;
use crate::dataset::workspace::ReachableRegion;
use crate::model::{InverseModel, Model, ReleaseModel};
use crate::progress::Progress;
use crate::record::capture;
use crate::render::offscreen::Offscreen;
use crate::render::scene::{draw_scene, Camera, SceneAt, ThrowAnimation};
use crate::scenario::Scenario;
use crate::solve::aim::{AimOptions, Thrower};
use crate::solve::goal::miss_m;
use crate::target::{Target, Wall};
use crate::{interrupt, Error, Result};
use egui::{Align2, Color32, FontId, Stroke, Vec2};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// The camera a video is seen through: the workbench's presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraPreset {
    Orbit,
    Side,
    Top,
}

impl CameraPreset {
    fn camera(self) -> Camera {
        match self {
            CameraPreset::Orbit => Camera::orbit(),
            CameraPreset::Side => Camera::side(),
            CameraPreset::Top => Camera::top(),
        }
    }
}

/// What `render_video` makes.
#[derive(Debug, Clone)]
pub struct VideoOptions {
    /// The direct model the goals are solved on (and whose workspace they must lie in).
    pub model: Model,
    pub scenario: Scenario,
    /// The targets, thrown in order: points on the ground or at a height, boxes, moving
    /// targets.
    pub targets: Vec<Target>,
    /// Walls standing for every throw.
    pub walls: Vec<Wall>,
    /// The release model that aims at targets off the ground (needed for those and walls).
    pub release: Option<ReleaseModel>,
    /// The arm actually thrown, standing in for hardware (never read by the solver): each
    /// throw's landing identifies it for the next ([`crate::solve::real_arm::Adapting`]).
    pub real_arm: Option<Scenario>,
    pub out: PathBuf,
    pub format: VideoFormat,
    pub fps: u32,
    pub size_px: [u32; 2],
    /// Playback speed: 0.25 shows one simulated second in four seconds of video.
    pub slowmo: f64,
    pub camera: CameraPreset,
    /// The amortised inverse that warm-starts the search (`aim.warm_start`), if any.
    pub inverse: Option<InverseModel>,
    /// How each target is aimed at (the goal pipeline's options).
    pub aim: AimOptions,
    /// Video seconds the landing of each throw stays on screen.
    pub pause_s: f64,
    /// Video seconds of the last frame (all landings).
    pub hold_s: f64,
}

impl VideoOptions {
    /// The defaults of `elastoss video` for these targets and output (the shipped models).
    pub fn new(targets: Vec<Target>, out: PathBuf) -> VideoOptions {
        VideoOptions {
            model: Model::shipped(),
            scenario: Scenario::paper(),
            targets,
            walls: Vec::new(),
            release: Some(ReleaseModel::shipped()),
            real_arm: None,
            out,
            format: VideoFormat::Mp4,
            fps: 60,
            size_px: [1920, 1080],
            slowmo: 0.25,
            camera: CameraPreset::Orbit,
            inverse: None,
            aim: AimOptions::default(),
            pause_s: 0.75,
            hold_s: 2.0,
        }
    }
}

/// One throw of the video.
#[derive(Debug, Clone, Serialize)]
pub struct VideoThrow {
    pub goal: [f64; 2],
    /// "ground", "point", "box" or "moving".
    pub kind: &'static str,
    pub tau: [f64; 6],
    /// Where the object came to rest (on the ground, a box's floor, a point's height).
    pub landing: [f64; 3],
    /// The miss of the target's hit point (the landing's, on the ground).
    pub error_mm: f64,
    /// How the throw met a target off the ground (clearances), when it was one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meeting: Option<crate::target::TargetReport>,
}

/// What was written.
#[derive(Debug, Clone, Serialize)]
pub struct VideoReport {
    pub path: PathBuf,
    pub frames: u64,
    /// Video length.
    pub seconds: f64,
    pub throws: Vec<VideoThrow>,
    /// Wall time of solving, simulating, drawing and encoding.
    pub wall_s: f64,
}

/// Solves, throws, draws and encodes the video; the file appears only when complete.
pub fn render_video(options: &VideoOptions) -> Result<VideoReport> {
    let started = std::time::Instant::now();
    if !(options.slowmo.is_finite() && options.slowmo > 0.0 && options.slowmo <= 1.0) {
        return Err(Error::invalid(
            "slowmo",
            format!(
                "expected a playback speed in (0, 1], e.g. 0.25, got {}",
                options.slowmo
            ),
        ));
    }
    if options.targets.is_empty() {
        return Err(Error::invalid("targets", "expected at least one goal"));
    }
    let region = options.model.workspace.clone().map(Arc::new);
    // The writer first: a bad size or rate is refused before any work.
    let mut writer = VideoWriter::new(&options.out, options.format, options.size_px, options.fps)?;
    let throws = throw_all(options, region.as_ref())?;

    let video_dt_s = 1.0 / options.fps as f64;
    let sim_dt_s = options.slowmo * video_dt_s;
    let frames_of = |video_s: f64| (video_s / video_dt_s).round().max(1.0) as u64;
    let throw_frames: Vec<u64> = throws
        .iter()
        .map(|(animation, _)| (animation.duration_s() / sim_dt_s).ceil() as u64 + 1)
        .collect();
    let total = throw_frames.iter().sum::<u64>()
        + frames_of(options.pause_s) * throws.len() as u64
        + frames_of(options.hold_s);
    // Before any frame is drawn: the encoded video is held in memory.
    if total > super::MAX_FRAMES {
        return Err(Error::invalid(
            "fps",
            format!(
                "{} fps at slow motion {} make {total} frames for these goals, more than the \
                 limit of {} (the video is held in memory until it is written): lower --fps, \
                 raise --slowmo or give fewer goals",
                options.fps,
                options.slowmo,
                super::MAX_FRAMES
            ),
        ));
    }

    // Text stays legible from 480x270 (1 px per point) to 1920x1080 (1.5).
    let pixels_per_point = (options.size_px[1] as f32 / 720.0).max(1.0);
    let mut offscreen = Offscreen::new();
    offscreen.background = Color32::BLACK;
    let camera = options.camera.camera();
    let mut progress = Progress::new("video", "frames", total, 0);
    let stop = interrupt::stop_flag();
    let mut push = |writer: &mut VideoWriter, overlay: &Overlay, scene: &SceneAt| -> Result<()> {
        if stop.load(Ordering::SeqCst) {
            return Err(Error::interrupted(format!(
                "interrupted: no video written to {}",
                options.out.display()
            )));
        }
        let image = offscreen.render(options.size_px, pixels_per_point, vec![], |ui| {
            let rect = ui.max_rect();
            draw_scene(ui.painter(), rect, &camera, scene);
            overlay.draw(ui.painter(), rect, &camera);
        });
        writer.push(&image)?;
        progress.update(writer.frames());
        Ok(())
    };

    let goals: Vec<[f64; 2]> = throws.iter().map(|(_, t)| t.goal).collect();
    for (i, ((animation, thrown), frames)) in throws.iter().zip(&throw_frames).enumerate() {
        let mut overlay = Overlay {
            throw: Some((i + 1, throws.len())),
            slowmo: options.slowmo,
            error_mm: None,
            landings: Vec::new(),
        };
        let mut scene = animation.at(0.0);
        for k in 0..*frames {
            scene = animation.at(k as f64 * sim_dt_s);
            scene.targets = other_goals(&goals, i);
            overlay.error_mm = scene.landing_m.map(|_| thrown.error_mm);
            push(&mut writer, &overlay, &scene)?;
        }
        // The landing stays a moment (the animation's end holds it).
        overlay.error_mm = Some(thrown.error_mm);
        for _ in 0..frames_of(options.pause_s) {
            push(&mut writer, &overlay, &scene)?;
        }
    }
    // The last frame: every goal, every landing and its error.
    let (last_animation, _) = throws.last().expect("at least one throw");
    let mut scene = last_animation.at(last_animation.duration_s());
    scene.goal = None;
    scene.predicted_landing_m = None;
    scene.release = None;
    scene.flight_path_m.clear();
    scene.landing_m = None;
    scene.placed = None;
    scene.meeting = None;
    scene.object_m = None;
    scene.targets = goals.clone();
    let overlay = Overlay {
        throw: None,
        slowmo: options.slowmo,
        error_mm: None,
        landings: throws
            .iter()
            .map(|(_, t)| (t.goal, t.landing, t.error_mm))
            .collect(),
    };
    for _ in 0..frames_of(options.hold_s) {
        push(&mut writer, &overlay, &scene)?;
    }
    let frames = writer.frames();
    progress.finish(frames);
    let path = writer.finish()?;
    Ok(VideoReport {
        path,
        frames,
        seconds: frames as f64 * video_dt_s,
        throws: throws.into_iter().map(|(_, t)| t).collect(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}

fn other_goals(goals: &[[f64; 2]], current: usize) -> Vec<[f64; 2]> {
    goals
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != current)
        .map(|(_, &g)| g)
        .collect()
}

/// Each target solved on the model and thrown on the simulator, rod frames at the video's
/// rate of simulated time.
fn throw_all(
    options: &VideoOptions,
    region: Option<&Arc<ReachableRegion>>,
) -> Result<Vec<(ThrowAnimation, VideoThrow)>> {
    let mut thrower = Thrower::new(
        options.scenario.clone(),
        options.model.clone(),
        options.inverse.clone(),
        None,
    )?;
    if let Some(release) = &options.release {
        thrower = thrower.with_release(release.clone());
    }
    thrower.real_arm = options.real_arm.clone();
    let sim_rate_hz = options.fps as f64 / options.slowmo;
    let mut throws = Vec::new();
    let mut adapting = crate::solve::real_arm::Adapting::default();
    for target in &options.targets {
        let thrown_on = thrower.thrown_arm().clone();
        let mut arm = crate::throw::SimulatedArm::new(&thrown_on);
        let aim = thrower.aim_target(target, &options.walls, &options.aim, &mut arm)?;
        adapting.observe(&mut thrower, &aim)?;
        // The throw again at the video's rate, for its frames (the same landing).
        let captured = capture(&thrown_on, &Actuation::mirrored(aim.tau()), sim_rate_hz)?;
        let predicted = [aim.solution.predicted[0], aim.solution.predicted[1]];
        let mut animation = ThrowAnimation::new(
            captured,
            &thrown_on,
            Some(aim.goal),
            Some(predicted),
            region.cloned(),
        );
        if aim.geometry.is_some() {
            animation = animation.with_target(*target, options.walls.clone());
        }
        let landing = animation.landing_point_m();
        let meeting = animation.meeting().cloned();
        let error_mm = meeting.as_ref().map_or_else(
            || 1e3 * miss_m(&animation.capture().outcome, aim.goal),
            |m| m.miss_mm,
        );
        let thrown = VideoThrow {
            goal: aim.goal,
            kind: target.kind(),
            tau: aim.tau(),
            landing,
            error_mm,
            meeting,
        };
        throws.push((animation, thrown));
    }
    Ok(throws)
}

const TEXT: Color32 = Color32::from_rgb(230, 235, 240);
const LANDING: Color32 = Color32::from_rgb(120, 230, 140);

/// What the video adds over the scene: which throw, the playback speed, the error, and on
/// the last frame every landing with its error.
struct Overlay {
    throw: Option<(usize, usize)>,
    slowmo: f64,
    error_mm: Option<f64>,
    landings: Vec<([f64; 2], [f64; 3], f64)>,
}

impl Overlay {
    fn draw(&self, painter: &egui::Painter, rect: egui::Rect, camera: &Camera) {
        let mut lines = Vec::new();
        match self.throw {
            Some((i, n)) => lines.push(format!("throw {i} of {n}   speed x{}", self.slowmo)),
            None => lines.push(format!("{} throws", self.landings.len())),
        }
        if let Some(error) = self.error_mm {
            lines.push(format!("landing error {error:.1} mm"));
        }
        for (k, (goal, _, error)) in self.landings.iter().enumerate() {
            lines.push(format!(
                "{}: goal ({:.2}, {:.2}) m  error {error:.1} mm",
                k + 1,
                goal[0],
                goal[1]
            ));
        }
        let font = FontId::monospace(16.0);
        let line_height = 20.0;
        let bottom = rect.left_bottom() + Vec2::new(10.0, -10.0);
        for (k, line) in lines.iter().rev().enumerate() {
            painter.text(
                bottom - Vec2::new(0.0, k as f32 * line_height),
                Align2::LEFT_BOTTOM,
                line,
                font.clone(),
                TEXT,
            );
        }
        for (k, (_, landing, _)) in self.landings.iter().enumerate() {
            if let Some(p) = camera.project(rect, *landing) {
                painter.circle(p, 5.0, LANDING, Stroke::new(1.0, Color32::BLACK));
                painter.text(
                    p + Vec2::new(7.0, -7.0),
                    Align2::LEFT_BOTTOM,
                    format!("{}", k + 1),
                    FontId::monospace(13.0),
                    TEXT,
                );
            }
        }
    }
}
