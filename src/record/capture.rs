//! Runs one throw and keeps what a recording shows: the rod at the display rate and the
//! throw's outcome. The simulation is cheap (milliseconds), so it is run to completion before
//! anything is logged: a failed throw then leaves no recording behind.

use crate::actuation::Actuation;
use crate::scenario::Scenario;
use crate::throw::{throw_observed, Extent, ThrowOutcome};
use crate::Result;

/// One displayed frame of the rod.
#[derive(Debug, Clone, PartialEq)]
pub struct RodFrame {
    /// Simulated time from the start of the run-up.
    pub time_s: f64,
    /// Node positions, base to tip (elements + 1 of them).
    pub nodes_m: Vec<[f64; 3]>,
}

/// A simulated throw with its frames.
#[derive(Debug, Clone)]
pub struct Capture {
    pub frames: Vec<RodFrame>,
    pub outcome: ThrowOutcome,
}

/// Simulates the throw to the end of the forward phase (the arm's follow-through is part of
/// what a viewer wants to see) and keeps the rod at about `frame_rate_hz` of simulated time.
pub fn capture(scenario: &Scenario, actuation: &Actuation, frame_rate_hz: f64) -> Result<Capture> {
    capture_streamed(scenario, actuation, frame_rate_hz, &mut |_| {})
}

/// [`capture`], showing each frame to `on_frame` as soon as it is simulated (the workbench
/// starts its playback before the throw is finished).
pub fn capture_streamed(
    scenario: &Scenario,
    actuation: &Actuation,
    frame_rate_hz: f64,
    on_frame: &mut dyn FnMut(&RodFrame),
) -> Result<Capture> {
    let mut frames = Vec::new();
    let outcome = throw_observed(
        scenario,
        actuation,
        Extent::ToEnd,
        frame_rate_hz,
        &mut |rod| {
            let frame = RodFrame {
                time_s: rod.time_s(),
                nodes_m: rod.positions(),
            };
            on_frame(&frame);
            frames.push(frame);
        },
    )?;
    Ok(Capture { frames, outcome })
}
