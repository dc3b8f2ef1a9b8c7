//! Rerun recordings (.rrd) of throws, in the entity layout of the interface spec: the rod and
//! its tip on the `sim_time` timeline, the release and its velocity, the flight, the landing,
//! the time series of the throw (tip speed, the six control values the arm receives, the
//! rod's bending energy, the release speed and angle, the error against the goal) and a text
//! log, with a blueprint that opens the viewer on the scene beside its series.
//!
//! - [`record_throw`]: one throw to a file; [`record_throw_with`] adds a live viewer and the
//!   display rate.
//! - [`Session`]: several throws in one recording, each below `throws/N/` on its own stretch
//!   of `sim_time` and at N on the `throw` timeline; [`record_session`] records a list of
//!   throws that way.
//!
//! A recording is complete (footer written, file renamed from its temporary name) when the
//! call that finishes it returns.

mod blueprint;
mod capture;
mod metrics;
mod scene;
mod stream;
mod style;

pub use capture::{capture, capture_streamed, Capture, RodFrame};
pub use metrics::{
    bending_energy_j, control_values, elevation_deg, rod_bending_energy_j, speed_m_s, CONTROL_NAMES,
};
pub use scene::{error_mm, THROW_TIMELINE, TIMELINE};
pub use stream::{viewer_on_path, Live, DEFAULT_VIEWER_ADDR};

use crate::actuation::Actuation;
use crate::scenario::Scenario;
use crate::solve::aim::Geometry;
use crate::throw::ThrowOutcome;
use crate::{Error, Result};
use scene::{Summary, ThrowScene};
use std::path::{Path, PathBuf};
use stream::Stream;

/// The default display rate: one rod frame per millisecond of simulated time.
pub const DEFAULT_FRAME_RATE_HZ: f64 = 1000.0;

/// The highest display rate: a rod frame every 0.1 ms of simulated time (every step of the
/// paper's simulation); every frame is kept in memory until the recording is written.
pub const MAX_FRAME_RATE_HZ: f64 = 10_000.0;

/// The least time between the end of one throw of a session and the start of the next on
/// `sim_time`; throws start on whole seconds, so that the time reads as throw and offset.
pub const SESSION_GAP_S: f64 = 0.25;

/// How a recording is made.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordOptions {
    /// Rod frames per second of simulated time (at least 1 kHz shows the swing smoothly).
    pub frame_rate_hz: f64,
    /// A live viewer to stream to as well.
    pub live: Option<Live>,
    /// Where the viewer's time cursor opens.
    pub open_at: OpenAt,
}

/// Where the viewer opens on the `sim_time` timeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OpenAt {
    /// The start of the run-up, paused: press play to watch the throw.
    #[default]
    Start,
    /// The landing (the viewer follows to the last time): the whole throw at a glance, as in
    /// the README's screenshot. In a session, the last throw's landing.
    Landing,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            frame_rate_hz: DEFAULT_FRAME_RATE_HZ,
            live: None,
            open_at: OpenAt::Start,
        }
    }
}

/// What was recorded of one throw.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedThrow {
    pub outcome: ThrowOutcome,
    /// Rod frames logged on `sim_time`.
    pub rod_frames: usize,
    /// Landing minus goal distance, when there is a goal.
    pub error_mm: Option<f64>,
    /// Where the throw's run-up starts on `sim_time` (0 alone; later throws of a session
    /// follow each other).
    pub start_s: f64,
    /// Where its last logged time is on `sim_time`: the landing, or the end of the forward
    /// phase if that is later.
    pub end_s: f64,
    /// |v| at the release.
    pub release_speed_m_s: f64,
    /// The release velocity's elevation above the horizontal, atan2(v_z, |v_xy|).
    pub release_elevation_deg: f64,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// The .rrd file (none when only streamed to a viewer).
    pub path: Option<PathBuf>,
    pub throws: Vec<RecordedThrow>,
}

/// One throw of [`record_session`].
#[derive(Debug, Clone, PartialEq)]
pub struct SessionThrow {
    pub actuation: Actuation,
    /// The goal the landing error is measured against.
    pub goal: Option<[f64; 2]>,
    /// The solver's result lines, logged at the throw's start.
    pub notes: Vec<String>,
}

/// Records one throw to the file `out`, at the default display rate.
pub fn record_throw(
    scenario: &Scenario,
    actuation: &Actuation,
    goal: Option<[f64; 2]>,
    notes: &[String],
    out: &Path,
) -> Result<RecordReport> {
    record_throw_with(
        scenario,
        actuation,
        goal,
        notes,
        Some(out),
        &RecordOptions::default(),
    )
}

/// Records one throw to `out` and/or the live viewer of `options`.
pub fn record_throw_with(
    scenario: &Scenario,
    actuation: &Actuation,
    goal: Option<[f64; 2]>,
    notes: &[String],
    out: Option<&Path>,
    options: &RecordOptions,
) -> Result<RecordReport> {
    record_one(scenario, actuation, goal, None, notes, out, options)
}

/// Records one throw aimed at a target off the ground (a point at a height, a box, a moving
/// target, walls): the target as static geometry (`world/target` at its height, the box and
/// the walls as `Boxes3D` at `world/box` and `world/walls`, a moving target's track at
/// `world/target/track`), the meeting's figures in the log.
pub fn record_aimed_throw(
    scenario: &Scenario,
    actuation: &Actuation,
    geometry: &Geometry,
    notes: &[String],
    out: Option<&Path>,
    options: &RecordOptions,
) -> Result<RecordReport> {
    record_one(
        scenario,
        actuation,
        None,
        Some(geometry),
        notes,
        out,
        options,
    )
}

fn record_one(
    scenario: &Scenario,
    actuation: &Actuation,
    goal: Option<[f64; 2]>,
    geometry: Option<&Geometry>,
    notes: &[String],
    out: Option<&Path>,
    options: &RecordOptions,
) -> Result<RecordReport> {
    check_options(options)?;
    let capture = capture::capture(scenario, actuation, options.frame_rate_hz)?;
    let duration = landed_s(&capture.outcome);
    let stream = Stream::open("throw", out, options.live.as_ref())?;
    let camera = blueprint::camera_for(capture.outcome.landing_point_m, scenario.ground_z_m);
    blueprint::send_throw(stream.rec(), duration, options.open_at, camera).map_err(stream_error)?;
    let scene = ThrowScene {
        scenario,
        actuation,
        goal,
        geometry,
        notes,
        frame_rate_hz: options.frame_rate_hz,
        number: None,
        start_s: 0.0,
    };
    scene::log_throw(stream.rec(), "", &scene, &capture).map_err(stream_error)?;
    let recorded = recorded(&scene, &capture);
    let path = stream.finish()?;
    Ok(RecordReport {
        path,
        throws: vec![recorded],
    })
}

/// Records `throws` of one scenario as a session (see [`Session`]) to `out` and/or the live
/// viewer of `options`. Every throw is simulated before anything is written: a throw that
/// fails leaves no recording.
pub fn record_session(
    scenario: &Scenario,
    throws: &[SessionThrow],
    out: Option<&Path>,
    options: &RecordOptions,
) -> Result<RecordReport> {
    check_options(options)?;
    if throws.is_empty() {
        return Err(Error::invalid(
            "throws",
            "a session recording needs at least one throw",
        ));
    }
    let captures = throws
        .iter()
        .enumerate()
        .map(|(n, throw)| {
            capture::capture(scenario, &throw.actuation, options.frame_rate_hz)
                .map_err(|e| e.context(format!("throw {n}")))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut session = Session::create(out, options)?;
    for (throw, capture) in throws.iter().zip(&captures) {
        session.log_captured(
            scenario,
            &throw.actuation,
            throw.goal,
            None,
            &throw.notes,
            capture,
        )?;
    }
    session.finish()
}

/// Parses goals on the ground as `x,y;x,y;...` (metres), e.g. for the throws of a session;
/// empty entries (a trailing `;`) are skipped, as the video's targets are.
pub fn parse_targets(text: &str) -> Result<Vec<[f64; 2]>> {
    let entries: Vec<&str> = text
        .split(';')
        .map(str::trim)
        .filter(|entry| !entry.is_empty())
        .collect();
    if entries.is_empty() {
        return Err(Error::invalid(
            "targets",
            format!("expected x,y goals separated by ';', got '{text}'"),
        ));
    }
    entries
        .iter()
        .enumerate()
        .map(|(n, entry)| {
            let numbers: Option<Vec<f64>> = entry
                .split(',')
                .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
                .collect();
            match numbers.as_deref() {
                Some(&[x, y]) => Ok([x, y]),
                _ => Err(Error::invalid(
                    format!("target {n}"),
                    format!("'{entry}' is not x,y (two finite numbers in metres)"),
                )),
            }
        })
        .collect()
}

/// Several throws in one recording (the workbench's session, [`record_session`]): throw N is
/// logged below `throws/N/` with the layout of a single throw (its target and landing
/// labelled N), on its own stretch of `sim_time` (throws follow each other, each starting on
/// a whole second at least [`SESSION_GAP_S`] after the previous one's last time) and at N on
/// the `throw` timeline; its scene is cleared when the next throw starts. `session/` holds an
/// overview of every target and landing. The layout is sent when the session finishes, as
/// its views name each throw.
pub struct Session {
    stream: Stream,
    options: RecordOptions,
    throws: Vec<RecordedThrow>,
    summaries: Vec<Summary>,
}

impl Session {
    /// Opens a session recording to `out` and/or the live viewer of `options`.
    pub fn create(out: Option<&Path>, options: &RecordOptions) -> Result<Session> {
        check_options(options)?;
        let stream = Stream::open("session", out, options.live.as_ref())?;
        // The views' axes are taken at their origins: the throws' and the overview's.
        let z_up = re_sdk_types::archetypes::ViewCoordinates::RIGHT_HAND_Z_UP();
        for origin in ["/", "/throws", "/session"] {
            stream
                .rec()
                .log_static(origin, &z_up)
                .map_err(stream_error)?;
        }
        Ok(Session {
            stream,
            options: options.clone(),
            throws: Vec::new(),
            summaries: Vec::new(),
        })
    }

    /// Simulates and logs the next throw (numbered from 0).
    pub fn add_throw(
        &mut self,
        scenario: &Scenario,
        actuation: &Actuation,
        goal: Option<[f64; 2]>,
        notes: &[String],
    ) -> Result<&RecordedThrow> {
        self.add_aimed_throw(scenario, actuation, goal, None, notes)
    }

    /// [`Session::add_throw`] of a throw at a target off the ground (`geometry`): the target,
    /// a box and the walls shown with the throw (cleared when the next starts), the meeting's
    /// figures in its log.
    pub fn add_aimed_throw(
        &mut self,
        scenario: &Scenario,
        actuation: &Actuation,
        goal: Option<[f64; 2]>,
        geometry: Option<&Geometry>,
        notes: &[String],
    ) -> Result<&RecordedThrow> {
        let capture = capture::capture(scenario, actuation, self.options.frame_rate_hz)?;
        self.log_captured(scenario, actuation, goal, geometry, notes, &capture)
    }

    /// Logs the next throw from its capture (made at the session's display rate).
    fn log_captured(
        &mut self,
        scenario: &Scenario,
        actuation: &Actuation,
        goal: Option<[f64; 2]>,
        geometry: Option<&Geometry>,
        notes: &[String],
        capture: &Capture,
    ) -> Result<&RecordedThrow> {
        let number = self.throws.len();
        let start_s = self
            .throws
            .last()
            .map_or(0.0, |last| (last.end_s + SESSION_GAP_S).ceil());
        let rec = self.stream.rec();
        if number > 0 {
            rec.set_duration_secs(TIMELINE, start_s);
            rec.set_time_sequence(THROW_TIMELINE, number as i64);
            scene::clear_scene(
                rec,
                &format!("throws/{}/", number - 1),
                &self.summaries[number - 1],
            )
            .map_err(stream_error)?;
        }
        let scene = ThrowScene {
            scenario,
            actuation,
            // A target off the ground is drawn by its geometry (at its height), not as a goal
            // on the ground.
            goal: goal.filter(|_| geometry.is_none()),
            geometry,
            notes,
            frame_rate_hz: self.options.frame_rate_hz,
            number: Some(number),
            start_s,
        };
        scene::log_throw(rec, &format!("throws/{number}/"), &scene, capture)
            .map_err(stream_error)?;
        self.summaries.push(Summary {
            goal,
            landing_m: capture.outcome.landing_point_m,
            geometry: geometry.map_or_else(Vec::new, scene::geometry_entities),
        });
        scene::log_overview(rec, &self.summaries).map_err(stream_error)?;
        self.throws.push(recorded(&scene, capture));
        Ok(self.throws.last().expect("just pushed"))
    }

    /// The throws logged so far.
    pub fn throws(&self) -> &[RecordedThrow] {
        &self.throws
    }

    /// Sends the layout and completes the recording. Dropping a session without finishing it
    /// removes its file.
    pub fn finish(self) -> Result<RecordReport> {
        let landings: Vec<[f64; 3]> = self.summaries.iter().map(|s| s.landing_m).collect();
        let ground_z = landings.last().map_or(0.0, |l| l[2]);
        let mut ground: Vec<[f64; 2]> = landings.iter().map(|l| [l[0], l[1]]).collect();
        ground.extend(self.summaries.iter().filter_map(|s| s.goal));
        blueprint::send_session(
            self.stream.rec(),
            self.throws.len(),
            self.options.open_at,
            blueprint::camera_for_all(&landings, ground_z),
            blueprint::camera_from_above(&ground, ground_z),
        )
        .map_err(stream_error)?;
        let path = self.stream.finish()?;
        Ok(RecordReport {
            path,
            throws: self.throws,
        })
    }
}

fn check_options(options: &RecordOptions) -> Result<()> {
    let rate = options.frame_rate_hz;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::invalid(
            "display rate",
            format!("must be a positive number of frames per second, got {rate}"),
        ));
    }
    if rate > MAX_FRAME_RATE_HZ {
        return Err(Error::invalid(
            "display rate",
            format!(
                "{rate} is more than the limit of {MAX_FRAME_RATE_HZ} frames per second (a rod \
                 frame every 0.1 ms of simulated time; each is kept in memory)"
            ),
        ));
    }
    Ok(())
}

fn landed_s(outcome: &ThrowOutcome) -> f64 {
    outcome.release.time_s + outcome.flight_time_s
}

fn recorded(scene: &ThrowScene, capture: &Capture) -> RecordedThrow {
    let outcome = capture.outcome;
    let velocity = outcome.release.velocity_m_s;
    let last_frame_s = capture.frames.last().map_or(0.0, |f| f.time_s);
    RecordedThrow {
        outcome,
        rod_frames: capture.frames.len(),
        error_mm: scene
            .goal
            .map(|goal| error_mm(outcome.landing_point_m, goal)),
        start_s: scene.start_s,
        end_s: scene.start_s + landed_s(&outcome).max(last_frame_s),
        release_speed_m_s: speed_m_s(velocity),
        release_elevation_deg: elevation_deg(velocity),
    }
}

fn stream_error(err: re_sdk::RecordingStreamError) -> Error {
    Error::new(format!("recording: {}", err.to_string().replace('\n', " ")))
}
