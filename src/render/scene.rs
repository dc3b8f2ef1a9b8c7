//! The 3D scene of a throw, drawn with egui's painter through a [`Camera`] (only egui shapes:
//! the window and the off-screen rasteriser show the same picture).
//!
//! The API (stable; the workbench and the video renderer both use exactly this):
//! - [`ThrowAnimation::new`] takes a simulated throw ([`Capture`]: the rod at the display rate
//!   and the outcome), the scenario, the goal, the model's predicted landing and the reachable
//!   region. [`ThrowAnimation::at`] gives the [`SceneAt`] at any time t of the throw (seconds
//!   from the start of the run-up, clamped to [0, [`ThrowAnimation::duration_s`]]): the rod
//!   interpolated between frames, the object with the tip until the release, then on its
//!   ballistic flight, then on the ground with the miss shown.
//! - [`SceneAt::idle`] is the scene before any throw: the arm hanging at rest.
//! - [`draw_scene`]`(painter, rect, camera, &scene)` draws into `rect`: ground plane with a
//!   grid and distance rings, the reachable region shaded and outlined, the base, the arm as a
//!   tube of its radius (and its shadow), the targets, the release point with its velocity
//!   arrow, the flight path, the landing point and the miss.
//!
//! Fields of [`SceneAt`] are public so a caller may add targets (e.g. earlier goals) before
//! drawing.

pub use super::camera::{Camera, Ray};
use crate::dataset::workspace::{category, ReachableRegion};
use crate::record::{Capture, RodFrame};
use crate::scenario::Scenario;
use crate::target::{Flight, Target, TargetReport, Wall};
use crate::throw::{flight_position, ReleaseState};
use egui::{Align2, Color32, FontId, Mesh, Painter, Pos2, Rect, Shape, Stroke, Vec2};
use std::sync::Arc;

/// How long the velocity arrow's length stands for: the distance flown in this time.
pub const VELOCITY_ARROW_S: f64 = 0.1;
/// Points along a drawn flight path.
const FLIGHT_SAMPLES: usize = 48;

/// Where the thrown object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Carried by the tip (before the release).
    Held,
    /// Flying ballistically.
    Flying,
    /// On the ground.
    Landed,
}

/// A simulated throw, ready to be shown at any time.
#[derive(Debug, Clone)]
pub struct ThrowAnimation {
    capture: Capture,
    ground_z_m: f64,
    gravity_m_s2: f64,
    rod_radius_m: f64,
    goal: Option<[f64; 2]>,
    predicted_landing_m: Option<[f64; 2]>,
    region: Option<Arc<ReachableRegion>>,
    /// The target when it is more than a ground point, with the walls standing and how the
    /// throw met it ([`ThrowAnimation::with_target`]).
    placed: Option<Target>,
    walls: Vec<Wall>,
    meeting: Option<TargetReport>,
    /// Where the object comes to rest before the ground (a box's floor, a point's height):
    /// seconds after the release, and the point.
    stop: Option<(f64, [f64; 3])>,
}

/// The scene at one time: everything [`draw_scene`] shows.
#[derive(Debug, Clone)]
pub struct SceneAt {
    /// Time from the start of the run-up.
    pub time_s: f64,
    pub ground_z_m: f64,
    pub rod_radius_m: f64,
    /// The arm's nodes, base to tip.
    pub rod_nodes_m: Vec<[f64; 3]>,
    /// The object (none in the idle scene).
    pub object_m: Option<[f64; 3]>,
    pub phase: Phase,
    /// The release, once it has happened.
    pub release: Option<ReleaseState>,
    /// The flight so far, from the release point to the object.
    pub flight_path_m: Vec<[f64; 3]>,
    /// The landing point, once landed.
    pub landing_m: Option<[f64; 3]>,
    /// The current throw's goal.
    pub goal: Option<[f64; 2]>,
    /// Where the model predicted the landing.
    pub predicted_landing_m: Option<[f64; 2]>,
    /// Other targets to mark (earlier goals, queued goals).
    pub targets: Vec<[f64; 2]>,
    /// The ground the dataset's throws reach.
    pub region: Option<Arc<ReachableRegion>>,
    /// The current throw's target when it is more than a ground point (a point at a height,
    /// a box, a moving target); drawn instead of the goal's ground marker.
    pub placed: Option<Target>,
    /// Walls standing in the scene.
    pub walls: Vec<Wall>,
    /// How the throw met its target (shown once it has come down): miss, clearances.
    pub meeting: Option<TargetReport>,
}

impl SceneAt {
    /// The arm hanging straight down at rest from the base, no object: the scene before any
    /// throw.
    pub fn idle(scenario: &Scenario, region: Option<Arc<ReachableRegion>>) -> SceneAt {
        let n = scenario.rod.elements;
        let rod_nodes_m = (0..=n)
            .map(|k| [0.0, 0.0, -scenario.rod.length_m * k as f64 / n as f64])
            .collect();
        SceneAt {
            time_s: 0.0,
            ground_z_m: scenario.ground_z_m,
            rod_radius_m: scenario.rod.radius_m,
            rod_nodes_m,
            object_m: None,
            phase: Phase::Held,
            release: None,
            flight_path_m: Vec::new(),
            landing_m: None,
            goal: None,
            predicted_landing_m: None,
            targets: Vec::new(),
            region,
            placed: None,
            walls: Vec::new(),
            meeting: None,
        }
    }

    /// The arm's tip.
    pub fn tip_m(&self) -> [f64; 3] {
        *self.rod_nodes_m.last().expect("a rod has nodes")
    }

    /// Landing minus goal on the ground plane, once landed with a goal; for a placed target,
    /// the miss of its hit point (see [`Target::meet`]).
    pub fn miss_m(&self) -> Option<f64> {
        let landing = self.landing_m?;
        if let (Some(_), Some(meeting)) = (self.placed, &self.meeting) {
            return Some(1e-3 * meeting.miss_mm);
        }
        let goal = self.goal?;
        Some((landing[0] - goal[0]).hypot(landing[1] - goal[1]))
    }

    /// Where the miss is measured from: the goal at the target's height, or where a moving
    /// target was when the object came down.
    pub fn aimed_point_m(&self) -> Option<[f64; 3]> {
        let goal = self.goal?;
        match self.placed {
            Some(Target::Moving { .. }) => {
                let at = self.meeting.as_ref()?.target_at_arrival_m?;
                Some([at[0], at[1], self.ground_z_m])
            }
            Some(t) => Some([goal[0], goal[1], t.height_m(self.ground_z_m)]),
            None => Some([goal[0], goal[1], self.ground_z_m]),
        }
    }
}

impl ThrowAnimation {
    /// An animation of `capture` (simulated with `scenario`), aimed at `goal`.
    pub fn new(
        capture: Capture,
        scenario: &Scenario,
        goal: Option<[f64; 2]>,
        predicted_landing_m: Option<[f64; 2]>,
        region: Option<Arc<ReachableRegion>>,
    ) -> ThrowAnimation {
        assert!(
            !capture.frames.is_empty(),
            "a capture holds at least the first frame"
        );
        ThrowAnimation {
            capture,
            ground_z_m: scenario.ground_z_m,
            gravity_m_s2: scenario.gravity_m_s2,
            rod_radius_m: scenario.rod.radius_m,
            goal,
            predicted_landing_m,
            region,
            placed: None,
            walls: Vec::new(),
            meeting: None,
            stop: None,
        }
    }

    /// The animation of a throw at `target` with `walls` standing: the target and walls drawn,
    /// how the throw met them shown after it came down, and the object resting on a box's
    /// floor or at a point's height when it got there (clearing the rim, for a box).
    pub fn with_target(mut self, target: Target, walls: Vec<Wall>) -> ThrowAnimation {
        let outcome = &self.capture.outcome;
        let flight = Flight {
            gravity_m_s2: self.gravity_m_s2,
            ground_z_m: self.ground_z_m,
            release_time_s: outcome.release.time_s,
        };
        let meeting = TargetReport::of(&target, &walls, outcome, &flight);
        self.stop = meeting.as_ref().and_then(|m| {
            let rests = match target {
                Target::Point(_) => true,
                Target::Box(_) => m
                    .box_clearance_mm
                    .is_some_and(|c| c.iter().all(|&c| c > 0.0)),
                Target::Ground(_) | Target::Moving { .. } => false,
            };
            rests.then_some((m.flight_s, m.arrival_m))
        });
        self.placed = (!matches!(target, Target::Ground(_))).then_some(target);
        self.walls = walls;
        self.meeting = meeting;
        self
    }

    /// How the throw met its target, for a throw [`ThrowAnimation::with_target`].
    pub fn meeting(&self) -> Option<&TargetReport> {
        self.meeting.as_ref()
    }

    /// The simulated throw.
    pub fn capture(&self) -> &Capture {
        &self.capture
    }

    pub fn goal(&self) -> Option<[f64; 2]> {
        self.goal
    }

    pub fn release_s(&self) -> f64 {
        self.capture.outcome.release.time_s
    }

    /// When the object comes to rest: on the ground, or at its target before it.
    pub fn landing_s(&self) -> f64 {
        let flight_s = self
            .stop
            .map_or(self.capture.outcome.flight_time_s, |s| s.0);
        self.release_s() + flight_s
    }

    /// Where the object comes to rest.
    pub fn landing_point_m(&self) -> [f64; 3] {
        self.stop
            .map_or(self.capture.outcome.landing_point_m, |s| s.1)
    }

    /// The end of the animation: the later of the landing and the arm's last frame.
    pub fn duration_s(&self) -> f64 {
        let last_frame = self.capture.frames.last().expect("frames").time_s;
        self.landing_s().max(last_frame)
    }

    /// The arm's nodes at `t_s`, interpolated linearly between the two nearest frames.
    pub fn rod_at(&self, t_s: f64) -> Vec<[f64; 3]> {
        rod_between_frames(&self.capture.frames, t_s)
    }

    /// The object's position at `t_s`.
    pub fn object_at(&self, t_s: f64) -> [f64; 3] {
        let release = &self.capture.outcome.release;
        if t_s < release.time_s {
            *self.rod_at(t_s).last().expect("nodes")
        } else if t_s < self.landing_s() {
            flight_position(release, self.gravity_m_s2, t_s - release.time_s)
        } else {
            self.landing_point_m()
        }
    }

    /// The scene at `t_s` (clamped to the animation).
    pub fn at(&self, t_s: f64) -> SceneAt {
        let t = t_s.clamp(0.0, self.duration_s());
        let outcome = &self.capture.outcome;
        let release = outcome.release;
        let phase = if t < release.time_s {
            Phase::Held
        } else if t < self.landing_s() {
            Phase::Flying
        } else {
            Phase::Landed
        };
        let flight_path_m = if phase == Phase::Held {
            Vec::new()
        } else {
            let flown = (t.min(self.landing_s()) - release.time_s).max(0.0);
            (0..=FLIGHT_SAMPLES)
                .map(|k| {
                    let s = flown * k as f64 / FLIGHT_SAMPLES as f64;
                    flight_position(&release, self.gravity_m_s2, s)
                })
                .collect()
        };
        SceneAt {
            time_s: t,
            ground_z_m: self.ground_z_m,
            rod_radius_m: self.rod_radius_m,
            rod_nodes_m: self.rod_at(t),
            object_m: Some(self.object_at(t)),
            phase,
            release: (phase != Phase::Held).then_some(release),
            flight_path_m,
            landing_m: (phase == Phase::Landed).then_some(self.landing_point_m()),
            goal: self.goal,
            predicted_landing_m: self.predicted_landing_m,
            targets: Vec::new(),
            region: self.region.clone(),
            placed: self.placed,
            walls: self.walls.clone(),
            meeting: (phase == Phase::Landed)
                .then(|| self.meeting.clone())
                .flatten(),
        }
    }

    /// The tip's speed over time, (t, |v|) from the frames' finite differences (at the
    /// midpoints of consecutive frames), for plotting.
    pub fn tip_speed_m_s(&self) -> Vec<[f64; 2]> {
        self.capture
            .frames
            .windows(2)
            .filter_map(|w| {
                let (a, b) = (&w[0], &w[1]);
                let dt = b.time_s - a.time_s;
                let (p, q) = (a.nodes_m.last()?, b.nodes_m.last()?);
                let d =
                    ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)).sqrt();
                (dt > 0.0).then(|| [0.5 * (a.time_s + b.time_s), d / dt])
            })
            .collect()
    }
}

/// The arm's nodes at `t_s` from `frames` (in time order, at least one), interpolated
/// linearly between the two nearest; held at the first and last frame outside them.
pub fn rod_between_frames(frames: &[RodFrame], t_s: f64) -> Vec<[f64; 3]> {
    let after = frames.partition_point(|f| f.time_s <= t_s);
    if after == 0 {
        return frames[0].nodes_m.clone();
    }
    if after == frames.len() {
        return frames[after - 1].nodes_m.clone();
    }
    let (a, b) = (&frames[after - 1], &frames[after]);
    let s = (t_s - a.time_s) / (b.time_s - a.time_s);
    a.nodes_m
        .iter()
        .zip(&b.nodes_m)
        .map(|(p, q)| std::array::from_fn(|k| p[k] + s * (q[k] - p[k])))
        .collect()
}

/// Colours of the scene (fixed, independent of the UI theme, so that pictures are stable).
mod palette {
    use egui::Color32;
    pub const SKY: Color32 = Color32::from_rgb(24, 28, 36);
    pub const GROUND: Color32 = Color32::from_rgb(44, 50, 58);
    pub const GRID: Color32 = Color32::from_rgb(66, 74, 84);
    pub const RING: Color32 = Color32::from_rgb(96, 108, 122);
    pub const CATEGORY_RING: Color32 = Color32::from_rgb(150, 140, 90);
    pub const REGION_FILL: Color32 = Color32::from_rgba_premultiplied(30, 60, 40, 70);
    pub const REGION_EDGE: Color32 = Color32::from_rgb(90, 170, 110);
    pub const LABEL: Color32 = Color32::from_rgb(170, 180, 190);
    pub const BASE: Color32 = Color32::from_rgb(140, 140, 150);
    pub const ARM: Color32 = Color32::from_rgb(230, 140, 60);
    pub const ARM_EDGE: Color32 = Color32::from_rgb(90, 50, 20);
    pub const SHADOW: Color32 = Color32::from_rgb(32, 36, 42);
    pub const OBJECT: Color32 = Color32::from_rgb(80, 170, 255);
    pub const FLIGHT: Color32 = Color32::from_rgb(80, 170, 255);
    pub const VELOCITY: Color32 = Color32::from_rgb(250, 220, 80);
    pub const GOAL: Color32 = Color32::from_rgb(240, 70, 70);
    pub const OTHER_TARGET: Color32 = Color32::from_rgb(150, 90, 90);
    pub const PREDICTED: Color32 = Color32::from_rgb(200, 120, 240);
    pub const LANDING: Color32 = Color32::from_rgb(120, 230, 140);
    pub const MISS: Color32 = Color32::from_rgb(255, 255, 255);
    pub const BOX_FACE: Color32 = Color32::from_rgba_premultiplied(60, 40, 40, 90);
    pub const WALL_FACE: Color32 = Color32::from_rgba_premultiplied(70, 70, 80, 110);
    pub const WALL_EDGE: Color32 = Color32::from_rgb(190, 190, 205);
    pub const TRACK: Color32 = Color32::from_rgb(200, 110, 110);
}

/// Half side of the drawn ground square: 1.5 d rounded up to 0.5 m (2 m without a region).
pub fn ground_half_side_m(scene: &SceneAt) -> f64 {
    let d = scene.region.as_ref().map_or(1.3, |r| r.d_m);
    ((1.5 * d) / 0.5).ceil() * 0.5
}

/// Draws `scene` into `rect` of `painter` as seen by `camera`.
pub fn draw_scene(painter: &Painter, rect: Rect, camera: &Camera, scene: &SceneAt) {
    let painter = painter.with_clip_rect(rect.intersect(painter.clip_rect()));
    let view = View {
        painter: &painter,
        rect,
        camera,
        ground_z_m: scene.ground_z_m,
    };
    painter.rect_filled(rect, 0.0, palette::SKY);
    draw_ground(&view, scene);
    if let Some(region) = &scene.region {
        draw_region(&view, region);
    }
    draw_rings(&view, scene);
    draw_shadow(&view, scene);
    for &target in &scene.targets {
        view.target_marker(target, palette::OTHER_TARGET, 0.04);
    }
    for wall in &scene.walls {
        draw_wall(&view, wall);
    }
    match (scene.placed, scene.goal) {
        (Some(target), _) => draw_placed(&view, &target, scene.time_s),
        (None, Some(goal)) => view.target_marker(goal, palette::GOAL, 0.06),
        (None, None) => {}
    }
    if let Some(p) = scene.predicted_landing_m {
        view.diamond(p, palette::PREDICTED);
    }
    draw_flight(&view, scene);
    draw_base(&view);
    draw_arm(&view, scene);
    if let Some(object) = scene.object_m {
        let radius = (view.camera.points_per_metre(rect, object) * 0.035).max(3.0);
        if let Some(p) = view.camera.project(rect, object) {
            painter.circle(p, radius, palette::OBJECT, Stroke::new(1.0, Color32::BLACK));
        }
    }
    if let Some(release) = &scene.release {
        draw_release(&view, release);
    }
    draw_caption(&view, scene);
}

struct View<'a> {
    painter: &'a Painter,
    rect: Rect,
    camera: &'a Camera,
    ground_z_m: f64,
}

impl View<'_> {
    fn ground(&self, p: [f64; 2]) -> [f64; 3] {
        [p[0], p[1], self.ground_z_m]
    }

    fn project(&self, p: [f64; 3]) -> Option<Pos2> {
        self.camera.project(self.rect, p)
    }

    fn segment(&self, a: [f64; 3], b: [f64; 3], stroke: Stroke) {
        if let Some(points) = self.camera.project_segment(self.rect, a, b) {
            self.painter.line_segment(points, stroke);
        }
    }

    fn polyline(&self, points: &[[f64; 3]], stroke: Stroke) {
        for w in points.windows(2) {
            self.segment(w[0], w[1], stroke);
        }
    }

    /// A circle on the ground (the rings: 96 segments, smooth at any size).
    fn ground_circle(&self, centre: [f64; 2], radius_m: f64, stroke: Stroke) {
        self.circle_at(self.ground(centre), radius_m, 96, stroke);
    }

    /// A target: a ring with a cross, `radius_m` on the ground.
    fn target_marker(&self, p: [f64; 2], color: Color32, radius_m: f64) {
        self.marker_at(self.ground(p), color, radius_m);
    }

    /// A ring with a cross, `radius_m`, level at the height of `p`.
    fn marker_at(&self, p: [f64; 3], color: Color32, radius_m: f64) {
        let stroke = Stroke::new(2.0, color);
        self.circle_at(p, radius_m, 48, stroke);
        self.circle_at(p, 0.5 * radius_m, 48, stroke);
        let r = 1.4 * radius_m;
        self.segment([p[0] - r, p[1], p[2]], [p[0] + r, p[1], p[2]], stroke);
        self.segment([p[0], p[1] - r, p[2]], [p[0], p[1] + r, p[2]], stroke);
    }

    /// A level circle about `centre` of `segments` segments.
    fn circle_at(&self, centre: [f64; 3], radius_m: f64, segments: usize, stroke: Stroke) {
        let points: Vec<[f64; 3]> = (0..=segments)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / segments as f64;
                [
                    centre[0] + radius_m * a.cos(),
                    centre[1] + radius_m * a.sin(),
                    centre[2],
                ]
            })
            .collect();
        self.polyline(&points, stroke);
    }

    /// A filled quad (when all four corners are in front of the camera) with its outline.
    fn quad(&self, corners: [[f64; 3]; 4], fill: Color32, stroke: Stroke) {
        if let [Some(a), Some(b), Some(c), Some(d)] = corners.map(|p| self.project(p)) {
            self.painter
                .add(Shape::convex_polygon(vec![a, b, c, d], fill, Stroke::NONE));
        }
        self.polyline(
            &[corners[0], corners[1], corners[2], corners[3], corners[0]],
            stroke,
        );
    }

    fn diamond(&self, p: [f64; 2], color: Color32) {
        let r = 0.04;
        let corners = [
            [p[0] + r, p[1]],
            [p[0], p[1] + r],
            [p[0] - r, p[1]],
            [p[0], p[1] - r],
            [p[0] + r, p[1]],
        ]
        .map(|c| self.ground(c));
        self.polyline(&corners, Stroke::new(1.5, color));
    }

    fn label(&self, at: [f64; 3], anchor: Align2, text: &str, size: f32, color: Color32) {
        if let Some(p) = self.project(at) {
            self.painter
                .text(p, anchor, text, FontId::proportional(size), color);
        }
    }
}

fn draw_ground(view: &View, scene: &SceneAt) {
    let h = ground_half_side_m(scene);
    let corners = [[-h, -h], [h, -h], [h, h], [-h, h]].map(|c| view.project(view.ground(c)));
    if let [Some(a), Some(b), Some(c), Some(d)] = corners {
        view.painter.add(Shape::convex_polygon(
            vec![a, b, c, d],
            palette::GROUND,
            Stroke::NONE,
        ));
    }
    let stroke = Stroke::new(1.0, palette::GRID);
    let lines = (2.0 * h / 0.25).round() as i32;
    for k in 0..=lines {
        let v = -h + 0.25 * k as f64;
        view.segment(view.ground([v, -h]), view.ground([v, h]), stroke);
        view.segment(view.ground([-h, v]), view.ground([h, v]), stroke);
    }
    // The axes through the base's projection.
    let axis = Stroke::new(1.5, palette::RING);
    view.segment(view.ground([-h, 0.0]), view.ground([h, 0.0]), axis);
    view.segment(view.ground([0.0, -h]), view.ground([0.0, h]), axis);
    view.label(
        view.ground([h, 0.0]),
        Align2::LEFT_CENTER,
        " x",
        13.0,
        palette::LABEL,
    );
    view.label(
        view.ground([0.0, h]),
        Align2::LEFT_CENTER,
        " y",
        13.0,
        palette::LABEL,
    );
}

fn draw_rings(view: &View, scene: &SceneAt) {
    let h = ground_half_side_m(scene);
    let rings = (h / 0.5).floor() as usize;
    for k in 1..=rings {
        let r = 0.5 * k as f64;
        view.ground_circle([0.0, 0.0], r, Stroke::new(1.0, palette::RING));
        let a = std::f64::consts::FRAC_PI_4;
        view.label(
            view.ground([r * a.cos(), -r * a.sin()]),
            Align2::LEFT_TOP,
            &format!("{r} m"),
            11.0,
            palette::LABEL,
        );
    }
    // The category boundaries A | B | C at d/2 and d.
    if let Some(region) = &scene.region {
        let d = region.d_m;
        for (r, name) in [(0.5 * d, "A|B"), (d, "B|C")] {
            view.ground_circle([0.0, 0.0], r, Stroke::new(1.5, palette::CATEGORY_RING));
            view.label(
                view.ground([
                    -r * std::f64::consts::FRAC_1_SQRT_2,
                    r * std::f64::consts::FRAC_1_SQRT_2,
                ]),
                Align2::RIGHT_BOTTOM,
                name,
                11.0,
                palette::CATEGORY_RING,
            );
        }
    }
}

/// The covered cells shaded in one mesh (a quad per run of cells along a row), and the
/// region's outline.
fn draw_region(view: &View, region: &ReachableRegion) {
    let at = |i: usize, j: usize| view.ground(region.grid_point(i as f64, j as f64));
    let mut mesh = Mesh::default();
    for &[j, first, last] in &region.runs {
        let quad = [
            at(first, j),
            at(last + 1, j),
            at(last + 1, j + 1),
            at(first, j + 1),
        ]
        .map(|p| view.project(p));
        if let [Some(a), Some(b), Some(c), Some(d)] = quad {
            let base = mesh.vertices.len() as u32;
            for p in [a, b, c, d] {
                mesh.colored_vertex(p, palette::REGION_FILL);
            }
            mesh.add_triangle(base, base + 1, base + 2);
            mesh.add_triangle(base, base + 2, base + 3);
        }
    }
    view.painter.add(Shape::mesh(mesh));
    let stroke = Stroke::new(1.5, palette::REGION_EDGE);
    for &[a, b] in region.outline() {
        view.segment(view.ground(a), view.ground(b), stroke);
    }
}

/// The base: a mount plate at the origin and a plumb line to its projection on the ground.
fn draw_base(view: &View) {
    let plate: Vec<[f64; 3]> = (0..=32)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 32.0;
            [0.08 * a.cos(), 0.08 * a.sin(), 0.0]
        })
        .collect();
    let points: Vec<Pos2> = plate.iter().filter_map(|&p| view.project(p)).collect();
    if points.len() == plate.len() {
        view.painter.add(Shape::convex_polygon(
            points,
            palette::BASE,
            Stroke::new(1.0, Color32::BLACK),
        ));
    }
    view.segment(
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.12],
        Stroke::new(4.0, palette::BASE),
    );
    let dash = Stroke::new(1.0, palette::RING);
    let steps = 30;
    for k in (0..steps).step_by(2) {
        let z = |k: usize| view.ground_z_m * k as f64 / steps as f64;
        view.segment([0.0, 0.0, z(k)], [0.0, 0.0, z(k + 1)], dash);
    }
}

fn draw_shadow(view: &View, scene: &SceneAt) {
    let shadow: Vec<[f64; 3]> = scene
        .rod_nodes_m
        .iter()
        .map(|p| view.ground([p[0], p[1]]))
        .collect();
    view.polyline(&shadow, Stroke::new(4.0, palette::SHADOW));
}

/// The arm as a tube: each element a segment as wide as the rod's diameter at its depth, with
/// round joints, over a dark outline.
fn draw_arm(view: &View, scene: &SceneAt) {
    let nodes = &scene.rod_nodes_m;
    let width = |p: [f64; 3]| {
        (2.0 * scene.rod_radius_m as f32 * view.camera.points_per_metre(view.rect, p)).max(2.0)
    };
    for (color, extra) in [(palette::ARM_EDGE, 2.0), (palette::ARM, 0.0)] {
        for w in nodes.windows(2) {
            let mid = std::array::from_fn(|k| 0.5 * (w[0][k] + w[1][k]));
            view.segment(w[0], w[1], Stroke::new(width(mid) + extra, color));
        }
        for &p in nodes {
            if let Some(s) = view.project(p) {
                view.painter
                    .circle_filled(s, 0.5 * (width(p) + extra), color);
            }
        }
    }
}

fn draw_flight(view: &View, scene: &SceneAt) {
    view.polyline(&scene.flight_path_m, Stroke::new(2.0, palette::FLIGHT));
    if let Some(landing) = scene.landing_m {
        view.marker_at(landing, palette::LANDING, 0.03);
        if let (Some(aimed), Some(miss)) = (scene.aimed_point_m(), scene.miss_m()) {
            view.segment(landing, aimed, Stroke::new(1.5, palette::MISS));
            let mut text = format!("  miss {:.1} mm", 1e3 * miss);
            if let Some(m) = &scene.meeting {
                if let Some([rim, floor]) = m.box_clearance_mm {
                    text += &format!("\n  inside the walls by {rim:.0} mm at the rim, {floor:.0} mm at the floor");
                }
                for c in m.wall_clearance_mm.iter().flatten() {
                    text += &format!("\n  {c:.0} mm over the wall");
                }
            }
            view.label(landing, Align2::LEFT_BOTTOM, &text, 13.0, palette::MISS);
        }
    }
}

/// A wall: its face from the ground to its top, outlined.
fn draw_wall(view: &View, wall: &Wall) {
    let (g, h) = (view.ground_z_m, view.ground_z_m + wall.height_m);
    let [a, b] = [wall.from, wall.to];
    view.quad(
        [
            [a[0], a[1], g],
            [b[0], b[1], g],
            [b[0], b[1], h],
            [a[0], a[1], h],
        ],
        palette::WALL_FACE,
        Stroke::new(1.5, palette::WALL_EDGE),
    );
}

/// A target more than a ground point: a point at its height (a ring, with a plumb line to
/// its spot on the ground), an open box (its four walls, the floor outlined, a plumb line when
/// it stands above the ground), a moving target where it is at `time_s` with its track.
fn draw_placed(view: &View, target: &Target, time_s: f64) {
    let goal_stroke = Stroke::new(2.0, palette::GOAL);
    let plumb = |p: [f64; 3]| {
        if p[2] > view.ground_z_m {
            view.segment(
                p,
                view.ground([p[0], p[1]]),
                Stroke::new(1.0, palette::GOAL),
            );
            view.target_marker([p[0], p[1]], palette::OTHER_TARGET, 0.02);
        }
    };
    match *target {
        Target::Ground(p) => view.target_marker(p, palette::GOAL, 0.06),
        Target::Point(p) => {
            plumb(p);
            view.marker_at(p, palette::GOAL, 0.06);
        }
        Target::Box(b) => {
            let [x, y, z] = b.floor_m;
            let (w, d) = (0.5 * b.width_m, 0.5 * b.depth_m);
            let rim = b.rim_z_m();
            let corners = [
                [x - w, y - d],
                [x + w, y - d],
                [x + w, y + d],
                [x - w, y + d],
            ];
            plumb([x, y, z]);
            view.quad(
                corners.map(|c| [c[0], c[1], z]),
                palette::BOX_FACE,
                goal_stroke,
            );
            for k in 0..4 {
                let (p, q) = (corners[k], corners[(k + 1) % 4]);
                view.quad(
                    [
                        [p[0], p[1], z],
                        [q[0], q[1], z],
                        [q[0], q[1], rim],
                        [p[0], p[1], rim],
                    ],
                    palette::BOX_FACE,
                    goal_stroke,
                );
            }
            view.marker_at([x, y, z], palette::GOAL, 0.25 * w.min(d));
        }
        Target::Moving { start_m, .. } => {
            let now = target.moving_at(time_s).unwrap_or(start_m);
            view.segment(
                view.ground(start_m),
                view.ground(now),
                Stroke::new(1.5, palette::TRACK),
            );
            view.target_marker(now, palette::GOAL, 0.06);
        }
    }
}

fn draw_release(view: &View, release: &ReleaseState) {
    let p = release.position_m;
    let v = release.velocity_m_s;
    let head = std::array::from_fn(|k| p[k] + VELOCITY_ARROW_S * v[k]);
    let stroke = Stroke::new(2.5, palette::VELOCITY);
    if let (Some(a), Some(b)) = (view.project(p), view.project(head)) {
        view.painter.arrow(a, b - a, stroke);
        view.painter.circle_stroke(a, 5.0, stroke);
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        view.painter.text(
            b + Vec2::new(6.0, 0.0),
            Align2::LEFT_CENTER,
            format!("release {speed:.2} m/s"),
            FontId::proportional(13.0),
            palette::VELOCITY,
        );
    }
}

fn draw_caption(view: &View, scene: &SceneAt) {
    let phase = match (scene.object_m, scene.phase) {
        (None, _) => "at rest",
        (Some(_), Phase::Held) => "swing",
        (Some(_), Phase::Flying) => "flight",
        (Some(_), Phase::Landed) => "landed",
    };
    let mut text = format!("t = {:.3} s  {phase}", scene.time_s);
    if let (Some(goal), Some(region)) = (scene.goal, &scene.region) {
        text += &format!(
            "   goal ({:.3}, {:.3}) m, category {}",
            goal[0],
            goal[1],
            category(goal, region.d_m)
        );
    }
    view.painter.text(
        view.rect.left_top() + Vec2::new(8.0, 6.0),
        Align2::LEFT_TOP,
        text,
        FontId::monospace(13.0),
        palette::LABEL,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuation::Actuation;

    fn animation() -> ThrowAnimation {
        let scenario = Scenario::paper();
        let capture = crate::record::capture(
            &scenario,
            &Actuation::mirrored([0.3, -0.2, 0.1, 0.2, 0.0, -0.1]),
            500.0,
        )
        .unwrap();
        ThrowAnimation::new(capture, &scenario, Some([0.5, 0.5]), None, None)
    }

    #[test]
    fn the_object_rides_the_tip_then_flies_then_lands() {
        let a = animation();
        let before = a.at(0.5 * a.release_s());
        assert_eq!(before.phase, Phase::Held);
        assert_eq!(before.object_m, Some(before.tip_m()));
        assert!(before.release.is_none() && before.landing_m.is_none());
        let flying = a.at(0.5 * (a.release_s() + a.landing_s()));
        assert_eq!(flying.phase, Phase::Flying);
        assert!(flying.object_m.unwrap()[2] > a.capture().outcome.landing_point_m[2]);
        assert!(flying.flight_path_m.len() > 2);
        let end = a.at(a.duration_s() + 1.0);
        assert_eq!(end.phase, Phase::Landed);
        assert_eq!(end.landing_m, Some(a.capture().outcome.landing_point_m));
        assert!(end.miss_m().is_some());
        // The flight path ends where the object lands.
        let last = *end.flight_path_m.last().unwrap();
        let landing = a.capture().outcome.landing_point_m;
        assert!((0..3).all(|k| (last[k] - landing[k]).abs() < 1e-9));
    }

    /// A box around where the throw comes down through z = -1.3 m: the object rests on its
    /// floor (not on the ground below), at the arrival's time, and the scene reports the
    /// clearances; a box beside it is missed and the object falls on to the ground.
    #[test]
    fn the_object_rests_in_a_box_it_enters() {
        let plain = animation();
        let release = plain.capture().outcome.release;
        let state = crate::target::constant_state(&release);
        let [x, y, t] =
            crate::target::descent_through(&state, Scenario::paper().gravity_m_s2, -1.3)
                .unwrap()
                .map(|d| d.value);
        let open_box = |cx: f64| {
            Target::Box(crate::target::OpenBox {
                floor_m: [cx, y, -1.3],
                width_m: 0.3,
                depth_m: 0.3,
                wall_height_m: 0.05,
            })
        };
        let a = animation().with_target(open_box(x), Vec::new());
        // Within 1e-9 s and m: the same closed-form flight as `descent_through`.
        assert!((a.landing_s() - (release.time_s + t)).abs() < 1e-9);
        assert!(a.landing_s() < plain.landing_s());
        let end = a.at(a.duration_s());
        let rest = end.landing_m.unwrap();
        assert!((rest[0] - x).abs() < 1e-9 && (rest[2] + 1.3).abs() < 1e-12);
        let meeting = end.meeting.as_ref().unwrap();
        assert!(meeting.clear && end.miss_m().unwrap() < 0.15);
        let missed = animation().with_target(open_box(x + 1.0), Vec::new());
        assert!(!missed.meeting().unwrap().clear);
        assert_eq!(missed.landing_s(), plain.landing_s());
        assert_eq!(
            missed.at(missed.duration_s()).landing_m,
            Some(plain.capture().outcome.landing_point_m)
        );
    }

    #[test]
    fn the_rod_is_interpolated_between_frames() {
        let a = animation();
        let frames = &a.capture().frames;
        let (f0, f1) = (&frames[40], &frames[41]);
        let mid = a.rod_at(0.5 * (f0.time_s + f1.time_s));
        let tip = |n: &[[f64; 3]]| *n.last().unwrap();
        let expected: [f64; 3] =
            std::array::from_fn(|k| 0.5 * (tip(&f0.nodes_m)[k] + tip(&f1.nodes_m)[k]));
        assert!((0..3).all(|k| (tip(&mid)[k] - expected[k]).abs() < 1e-12));
        assert_eq!(a.rod_at(f0.time_s), f0.nodes_m);
    }

    #[test]
    fn tip_speed_peaks_near_the_release() {
        let a = animation();
        let speeds = a.tip_speed_m_s();
        let peak = speeds.iter().map(|s| s[1]).fold(0.0, f64::max);
        let release = a.capture().outcome.release.velocity_m_s;
        let release_speed = release.iter().map(|v| v * v).sum::<f64>().sqrt();
        // The finite difference at 500 Hz averages over 2 ms: within 10 % of the speed at the
        // release, and the release is not faster than the fastest moment.
        let near = speeds
            .iter()
            .min_by(|p, q| {
                (p[0] - a.release_s())
                    .abs()
                    .total_cmp(&(q[0] - a.release_s()).abs())
            })
            .unwrap();
        assert!((near[1] - release_speed).abs() < 0.1 * release_speed);
        assert!(peak >= 0.9 * release_speed);
    }
}
