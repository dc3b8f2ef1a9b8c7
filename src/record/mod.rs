//! Rerun recordings (.rrd) of throws, in the entity layout of the interface spec: the rod and
//! its tip on the `sim_time` timeline, the release and its velocity, the flight, the landing,
//! the error against the goal and a text log, with a blueprint that opens the viewer on the
//! scene, the error series and the log.
//!
//! - [`record_throw`]: one throw to a file; [`record_throw_with`] adds a live viewer and the
//!   display rate.
//! - [`Session`]: several throws in one recording, each below `throws/N/`.
//!
//! A recording is complete (footer written, file renamed from its temporary name) when the
//! call that finishes it returns.

mod blueprint;
mod capture;
mod scene;
mod stream;
mod style;

pub use capture::{capture, capture_streamed, Capture, RodFrame};
pub use scene::{error_mm, TIMELINE};
pub use stream::{viewer_on_path, Live, DEFAULT_VIEWER_ADDR};

use crate::actuation::Actuation;
use crate::scenario::Scenario;
use crate::throw::ThrowOutcome;
use crate::{Error, Result};
use scene::ThrowScene;
use std::path::{Path, PathBuf};
use stream::Stream;

/// The default display rate: one rod frame per millisecond of simulated time.
pub const DEFAULT_FRAME_RATE_HZ: f64 = 1000.0;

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
    /// the README's screenshot.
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
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// The .rrd file (none when only streamed to a viewer).
    pub path: Option<PathBuf>,
    pub throws: Vec<RecordedThrow>,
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
    check_options(options)?;
    let capture = capture::capture(scenario, actuation, options.frame_rate_hz)?;
    let duration = landed_s(&capture.outcome);
    let stream = Stream::open("throw", out, options.live.as_ref())?;
    let camera = blueprint::camera_for(capture.outcome.landing_point_m, scenario.ground_z_m);
    blueprint::send(
        stream.rec(),
        "/world",
        Some(duration),
        options.open_at,
        Some(camera),
    )
    .map_err(stream_error)?;
    let scene = ThrowScene {
        scenario,
        actuation,
        goal,
        notes,
        frame_rate_hz: options.frame_rate_hz,
    };
    scene::log_throw(stream.rec(), "", &scene, &capture).map_err(stream_error)?;
    let recorded = recorded(&scene, &capture);
    let path = stream.finish()?;
    Ok(RecordReport {
        path,
        throws: vec![recorded],
    })
}

/// Several throws in one recording (the workbench's session): throw N is logged below
/// `throws/N/` with the layout of a single throw, its `sim_time` from its own run-up.
pub struct Session {
    stream: Stream,
    options: RecordOptions,
    throws: Vec<RecordedThrow>,
}

impl Session {
    /// Opens a session recording to `out` and/or the live viewer of `options`.
    pub fn create(out: Option<&Path>, options: &RecordOptions) -> Result<Session> {
        check_options(options)?;
        let stream = Stream::open("session", out, options.live.as_ref())?;
        // The throws' `world`s sit side by side below `throws/`: the view's axes are given at
        // its origin too.
        stream
            .rec()
            .log_static(
                "/",
                &re_sdk_types::archetypes::ViewCoordinates::RIGHT_HAND_Z_UP(),
            )
            .map_err(stream_error)?;
        blueprint::send(stream.rec(), "/", None, options.open_at, None).map_err(stream_error)?;
        Ok(Session {
            stream,
            options: options.clone(),
            throws: Vec::new(),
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
        let capture = capture::capture(scenario, actuation, self.options.frame_rate_hz)?;
        let scene = ThrowScene {
            scenario,
            actuation,
            goal,
            notes,
            frame_rate_hz: self.options.frame_rate_hz,
        };
        let prefix = format!("throws/{}/", self.throws.len());
        scene::log_throw(self.stream.rec(), &prefix, &scene, &capture).map_err(stream_error)?;
        self.throws.push(recorded(&scene, &capture));
        Ok(self.throws.last().expect("just pushed"))
    }

    /// The throws logged so far.
    pub fn throws(&self) -> &[RecordedThrow] {
        &self.throws
    }

    /// Completes the recording. Dropping a session without finishing it removes its file.
    pub fn finish(self) -> Result<RecordReport> {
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
        return Err(Error::new(format!(
            "display rate: must be a positive number of frames per second, got {rate}"
        )));
    }
    Ok(())
}

fn landed_s(outcome: &ThrowOutcome) -> f64 {
    outcome.release.time_s + outcome.flight_time_s
}

fn recorded(scene: &ThrowScene, capture: &Capture) -> RecordedThrow {
    RecordedThrow {
        outcome: capture.outcome,
        rod_frames: capture.frames.len(),
        error_mm: scene
            .goal
            .map(|goal| error_mm(capture.outcome.landing_point_m, goal)),
    }
}

fn stream_error(err: re_sdk::RecordingStreamError) -> Error {
    Error::new(format!("recording: {}", err.to_string().replace('\n', " ")))
}
