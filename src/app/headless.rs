//! The workbench without a window: the same [`Workbench`] state and click handling, driven by
//! synthetic input at fixed times. Each target is clicked where the camera projects it on the
//! screen, each throw plays to its end in simulated time, and the window can be rendered
//! off-screen to a PNG.
//!
//! Frames advance egui's clock by a fixed step, except while the worker is still busy with a
//! throw: then frames are repeated at the same time (with a short real sleep), so the
//! playback is the same whatever the machine's speed.

use super::{Tool, Workbench, WorkbenchConfig};
use crate::render::offscreen::{save_png, OutputRenderer};
use crate::target::{Target, Wall};
use crate::{Error, Result};
use egui::{Event, Modifiers, PointerButton, Pos2, RawInput, Rect, Vec2};
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// How a headless run goes.
#[derive(Debug, Clone)]
pub struct HeadlessOptions {
    /// Targets to place, in order: a ground point is clicked; any other is placed with its
    /// tool (the panel's sizes set to its own) by a click on the ground below it.
    pub targets: Vec<Target>,
    /// Walls to stand before the first throw, each dragged along the ground with the wall
    /// tool.
    pub walls: Vec<Wall>,
    /// The window's size in points (= pixels: one pixel per point).
    pub size: [u32; 2],
    /// Where to write the rendered window.
    pub screenshot: Option<PathBuf>,
    /// Stop the last throw's playback at this time of the throw (for a picture mid-throw);
    /// `None` plays it to its end.
    pub pause_at_s: Option<f64>,
    /// Playback speed (simulated seconds per second of the UI clock).
    pub speed: f64,
    /// The UI clock's step per frame.
    pub frame_dt_s: f64,
    /// The solver settings of the side panel.
    pub settings: super::SolverSettings,
    /// Give up on a throw that takes longer than this in wall time.
    pub timeout: Duration,
    /// The camera the targets are clicked through; `None`: the workbench's own.
    pub camera: Option<crate::render::camera::Camera>,
}

impl Default for HeadlessOptions {
    fn default() -> Self {
        HeadlessOptions {
            targets: Vec::new(),
            walls: Vec::new(),
            size: [1440, 900],
            screenshot: None,
            pause_at_s: None,
            speed: 1.0,
            frame_dt_s: 1.0 / 60.0,
            settings: super::SolverSettings::default(),
            timeout: Duration::from_secs(60),
            camera: None,
        }
    }
}

/// One throw of a headless run.
#[derive(Debug, Clone, Serialize)]
pub struct HeadlessThrow {
    pub target: [f64; 2],
    /// What was placed: "ground", "point", "box" or "moving".
    pub kind: &'static str,
    /// How the throw met a target off the ground (miss, clearances), when it was one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub meeting: Option<crate::target::TargetReport>,
    pub goal: [f64; 2],
    pub category: String,
    pub predicted: [f64; 2],
    /// The forward actuation of the throw shown (the refined one when refined).
    pub tau: [f64; 6],
    /// The run-up actuation: -tau.
    pub tau_ru: [f64; 6],
    pub landing: [f64; 3],
    pub error_mm: f64,
    pub error_percent_of_d: Option<f64>,
    pub solve_ms: f64,
    pub simulate_ms: f64,
    pub refine_throws: Option<usize>,
    /// Wall time from the click's frame to the first drawn frame of the throw.
    pub click_to_first_frame_ms: f64,
}

/// What a headless run did.
#[derive(Debug, Clone, Serialize)]
pub struct HeadlessReport {
    pub throws: Vec<HeadlessThrow>,
    /// UI frames run.
    pub frames: u64,
    pub screenshot: Option<PathBuf>,
    pub recording: Option<PathBuf>,
}

/// A workbench in an egui context fed with synthetic input.
pub struct Driver {
    pub ctx: egui::Context,
    pub workbench: Workbench,
    size: Vec2,
    time_s: f64,
    pub frames: u64,
    /// The last frame's output (its shapes are what [`Driver::render`] draws).
    pub output: Option<egui::FullOutput>,
    /// Takes every frame's texture changes (the font atlas), so that any frame can be drawn.
    renderer: OutputRenderer,
}

impl Driver {
    /// A workbench of `size` points.
    pub fn new(config: WorkbenchConfig, size: [u32; 2]) -> Driver {
        let ctx = egui::Context::default();
        // The kittest harness's theme: headless pictures and snapshots look alike.
        ctx.set_theme(egui::Theme::Dark);
        Driver {
            ctx,
            workbench: Workbench::new(config),
            size: Vec2::new(size[0] as f32, size[1] as f32),
            time_s: 0.0,
            frames: 0,
            output: None,
            renderer: OutputRenderer::new(),
        }
    }

    /// Runs one frame at the current time with `events`, then moves the clock by `dt_s`.
    pub fn frame(&mut self, events: Vec<Event>, dt_s: f64) {
        let input = RawInput {
            screen_rect: Some(Rect::from_min_size(Pos2::ZERO, self.size)),
            time: Some(self.time_s),
            predicted_dt: dt_s as f32,
            events,
            ..RawInput::default()
        };
        let workbench = &mut self.workbench;
        let mut output = self.ctx.run_ui(input, |ui| workbench.ui(ui));
        self.renderer.handle_delta(&mut output.textures_delta);
        self.output = Some(output);
        self.time_s += dt_s;
        self.frames += 1;
    }

    /// A left drag from `from` to `to` in eight moves (a drag, not a click, to egui).
    pub fn drag(&mut self, from: Pos2, to: Pos2, dt_s: f64) {
        let button = |pos, pressed| Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        };
        self.frame(vec![Event::PointerMoved(from)], dt_s);
        self.frame(vec![button(from, true)], dt_s);
        for k in 1..=8 {
            let s = k as f32 / 8.0;
            self.frame(vec![Event::PointerMoved(from + s * (to - from))], dt_s);
        }
        self.frame(vec![button(to, false)], dt_s);
    }

    /// Where the ground point `p` is on screen, or an error naming `field`.
    fn on_screen(&self, p: [f64; 2], field: &str) -> Result<Pos2> {
        self.workbench.screen_point_of(p).ok_or_else(|| {
            Error::invalid(
                field,
                format!("({}, {}) is not in view of the camera", p[0], p[1]),
            )
        })
    }

    /// Sets the tool (and the panel's sizes) that places `target` by a click at its goal.
    fn choose_tool_for(&mut self, target: &Target) {
        let ground_z = self.workbench.scenario().ground_z_m;
        let placing = self.workbench.placing_mut();
        match *target {
            Target::Ground(_) => placing.tool = Tool::Ground,
            Target::Point([.., z]) => {
                placing.tool = Tool::Point;
                placing.height_m = z - ground_z;
            }
            Target::Box(b) => {
                placing.tool = Tool::Box;
                placing.height_m = b.floor_m[2] - ground_z;
                placing.box_width_m = b.width_m;
                placing.box_depth_m = b.depth_m;
                placing.box_wall_m = b.wall_height_m;
            }
            Target::Moving { velocity_m_s, .. } => {
                placing.tool = Tool::Moving;
                placing.velocity_m_s = velocity_m_s;
            }
        }
    }

    /// A left click at `pos`: the pointer moves there, presses, then releases a frame later.
    pub fn click(&mut self, pos: Pos2, dt_s: f64) {
        let button = |pressed| Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        };
        self.frame(vec![Event::PointerMoved(pos)], dt_s);
        self.frame(vec![button(true)], dt_s);
        self.frame(vec![button(false)], dt_s);
    }

    /// The last frame, rasterised on the CPU.
    pub fn render(&mut self) -> Result<image::RgbaImage> {
        let output = self
            .output
            .as_ref()
            .ok_or_else(|| Error::new("no frame has been run yet"))?;
        Ok(self.renderer.render(&self.ctx, output))
    }

    /// Repeats frames without moving the clock until the worker has finished every throw.
    pub fn wait_for_worker(&mut self, timeout: Duration) -> Result<()> {
        let started = Instant::now();
        while self.workbench.busy() {
            if started.elapsed() > timeout {
                return Err(Error::new(format!(
                    "the throw took longer than {} s",
                    timeout.as_secs()
                )));
            }
            std::thread::sleep(Duration::from_millis(1));
            self.frame(Vec::new(), 0.0);
        }
        Ok(())
    }
}

/// Clicks each target, plays each throw, and renders the last frame when asked.
pub fn run_headless(config: WorkbenchConfig, options: &HeadlessOptions) -> Result<HeadlessReport> {
    crate::render::offscreen::check_image_size("size", options.size)?;
    let dt = options.frame_dt_s;
    let mut driver = Driver::new(config, options.size);
    driver.workbench.playback_mut().speed = options.speed;
    *driver.workbench.settings_mut() = options.settings;
    if let Some(camera) = options.camera {
        *driver.workbench.camera_mut() = camera;
    }
    // Two frames lay the window out: the viewport's rectangle is known after them.
    driver.frame(Vec::new(), dt);
    driver.frame(Vec::new(), dt);
    for wall in &options.walls {
        let (from, to) = (
            driver.on_screen(wall.from, "walls")?,
            driver.on_screen(wall.to, "walls")?,
        );
        let placing = driver.workbench.placing_mut();
        placing.tool = Tool::Wall;
        placing.wall_height_m = wall.height_m;
        let before = driver.workbench.walls().len();
        driver.drag(from, to, dt);
        if driver.workbench.walls().len() != before + 1 {
            return Err(Error::invalid(
                "walls",
                driver.workbench.status().to_string(),
            ));
        }
    }
    for (k, target) in options.targets.iter().enumerate() {
        let goal = target.goal();
        let pos = driver.on_screen(goal, "targets")?;
        driver.choose_tool_for(target);
        let throws_before = driver.workbench.history().len();
        driver.click(pos, dt);
        driver.wait_for_worker(options.timeout)?;
        if driver.workbench.history().len() != throws_before + 1 {
            return Err(Error::invalid(
                "targets",
                format!("({}, {}): {}", goal[0], goal[1], driver.workbench.status()),
            ));
        }
        let last = k + 1 == options.targets.len();
        let stop_at = options.pause_at_s.filter(|_| last);
        loop {
            let playback = *driver.workbench.playback();
            if let Some(at) = stop_at {
                if playback.time_s >= at {
                    // Frames step by dt: go back to the asked time exactly.
                    let playback = driver.workbench.playback_mut();
                    playback.playing = false;
                    playback.time_s = at;
                    driver.frame(Vec::new(), dt);
                    break;
                }
            }
            if !playback.playing {
                break;
            }
            driver.frame(Vec::new(), dt);
        }
    }
    // A last frame with the pointer gone, so that no hover state shows.
    driver.frame(vec![Event::PointerGone], dt);
    let screenshot = match &options.screenshot {
        Some(path) => {
            save_png(&driver.render()?, path)?;
            Some(path.clone())
        }
        None => None,
    };
    let d_m = driver.workbench.region().map(|r| r.d_m);
    let throws = driver
        .workbench
        .history()
        .iter()
        .map(|e| HeadlessThrow {
            target: e.target,
            kind: e.placed.kind(),
            meeting: e.animation.meeting().cloned(),
            goal: e.goal,
            category: e.category.to_string(),
            predicted: [e.solution.predicted[0], e.solution.predicted[1]],
            tau: e.tau(),
            tau_ru: e.tau().map(|v| -v),
            landing: e.landing_m(),
            error_mm: e.error_mm(),
            error_percent_of_d: d_m.map(|d| 0.1 * e.error_mm() / d),
            solve_ms: e.solution.solve_ms,
            simulate_ms: e.simulate_ms,
            refine_throws: e.refinement.as_ref().map(|r| r.throws),
            click_to_first_frame_ms: e.click_to_first_frame_ms.unwrap_or(f64::NAN),
        })
        .collect();
    let recording = driver.workbench.recording_path().map(PathBuf::from);
    Ok(HeadlessReport {
        throws,
        frames: driver.frames,
        screenshot,
        recording,
    })
}
