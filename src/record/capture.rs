//! Runs one throw and keeps what a recording shows: the rod at the display rate, with the
//! quantities plotted beside it, and the throw's outcome. The simulation is cheap
//! (milliseconds), so it is run to completion before anything is logged: a failed throw then
//! leaves no recording behind.

use super::metrics;
use crate::actuation::{Actuation, Tau, TimeProfile};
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
    /// The tip's velocity (node n).
    pub tip_velocity_m_s: [f64; 3],
    /// The six control values the arm receives at `time_s` ([`metrics::control_values`]).
    pub controls: Tau,
    /// The rod's bending and twist energy ([`metrics::bending_energy_j`]).
    pub bending_energy_j: f64,
}

impl RodFrame {
    /// |v_tip| in m/s.
    pub fn tip_speed_m_s(&self) -> f64 {
        metrics::speed_m_s(self.tip_velocity_m_s)
    }
}

/// A simulated throw with its frames.
#[derive(Debug, Clone)]
pub struct Capture {
    pub frames: Vec<RodFrame>,
    pub outcome: ThrowOutcome,
}

/// Simulates the throw to the end of the forward phase (the arm's follow-through is part of
/// what a viewer wants to see) and keeps the rod at about `frame_rate_hz` of simulated time.
/// The outcome is [`crate::throw::throw`]'s with [`Extent::ToEnd`], bit for bit.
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
    let profile = TimeProfile::new(scenario);
    let mut frames = Vec::new();
    // The observer only reads the rod: the throw is the same as without it.
    let outcome = throw_observed(
        scenario,
        actuation,
        Extent::ToEnd,
        frame_rate_hz,
        &mut |rod| {
            let time_s = rod.time_s();
            let frame = RodFrame {
                time_s,
                nodes_m: rod.positions(),
                tip_velocity_m_s: rod.tip_velocity(),
                controls: metrics::control_values(&profile, actuation, time_s),
                bending_energy_j: metrics::rod_bending_energy_j(rod),
            };
            on_frame(&frame);
            frames.push(frame);
        },
    )?;
    Ok(Capture { frames, outcome })
}
