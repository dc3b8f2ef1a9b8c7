//! One throw: the arm winds up, swings, releases the object at `release_s`, and the object
//! flies ballistically to the ground plane. This is the one place the throw model lives;
//! the dataset, solver, recordings, workbench and videos all call [`throw`] or [`throw_observed`].

use crate::actuation::{Actuation, ElementCouples, TimeProfile};
use crate::rod::{Rod, RodBatch, RodModel};
use crate::scenario::Scenario;
use crate::Result;
use serde::Serialize;

/// The object's state when it leaves the tip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReleaseState {
    /// Release time from the start of the run-up.
    pub time_s: f64,
    pub position_m: [f64; 3],
    pub velocity_m_s: [f64; 3],
}

/// How long to simulate the rod.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extent {
    /// Stop at the release: enough for the landing point.
    ToRelease,
    /// Go on to the end of the forward phase (for display and the arm's own reach).
    ToEnd,
}

/// What one throw gives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThrowOutcome {
    pub release: ReleaseState,
    /// Where the object meets the ground plane.
    pub landing_point_m: [f64; 3],
    /// Time from release to landing.
    pub flight_time_s: f64,
    /// The tip at the end of the forward phase (with [`Extent::ToEnd`]).
    pub tip_end_m: Option<[f64; 3]>,
    /// Steps simulated.
    pub steps: usize,
}

/// The ballistic flight from `release` to the plane z = `ground_z_m` under gravity g along -z:
/// t_f = (v_z + sqrt(v_z^2 + 2 g (z_0 - z_ground))) / g. Returns (landing point, t_f).
pub fn landing_point(
    release: &ReleaseState,
    gravity_m_s2: f64,
    ground_z_m: f64,
) -> ([f64; 3], f64) {
    let [x0, y0, z0] = release.position_m;
    let [vx, vy, vz] = release.velocity_m_s;
    let g = gravity_m_s2;
    let flight = (vz + (vz * vz + 2.0 * g * (z0 - ground_z_m)).sqrt()) / g;
    ([x0 + vx * flight, y0 + vy * flight, ground_z_m], flight)
}

/// The object's position on its flight `t_s` seconds after release.
pub fn flight_position(release: &ReleaseState, gravity_m_s2: f64, t_s: f64) -> [f64; 3] {
    let [x0, y0, z0] = release.position_m;
    let [vx, vy, vz] = release.velocity_m_s;
    [
        x0 + vx * t_s,
        y0 + vy * t_s,
        z0 + vz * t_s - 0.5 * gravity_m_s2 * t_s * t_s,
    ]
}

/// An arm that throws an actuation set and reports where the object landed: the simulator
/// of a scenario ([`SimulatedArm`]), or an arm observed from outside. The goal pipeline and
/// the refinement throw through it, so they never care which.
pub trait Arm {
    /// Throws `actuation` and returns what was observed.
    fn throw(&mut self, actuation: &Actuation) -> Result<ThrowOutcome>;
}

/// The simulator of a scenario as an [`Arm`], simulated to `extent`.
#[derive(Debug, Clone, Copy)]
pub struct SimulatedArm<'a> {
    pub scenario: &'a Scenario,
    pub extent: Extent,
}

impl<'a> SimulatedArm<'a> {
    /// The scenario's simulator, stopped at the release (enough for the landing).
    pub fn new(scenario: &'a Scenario) -> SimulatedArm<'a> {
        SimulatedArm {
            scenario,
            extent: Extent::ToRelease,
        }
    }
}

impl Arm for SimulatedArm<'_> {
    fn throw(&mut self, actuation: &Actuation) -> Result<ThrowOutcome> {
        throw(self.scenario, actuation, self.extent)
    }
}

/// Simulates one throw. The scenario must be valid ([`Scenario::validate`]).
pub fn throw(scenario: &Scenario, actuation: &Actuation, extent: Extent) -> Result<ThrowOutcome> {
    run(scenario, actuation, extent, usize::MAX, |_| {})
}

/// Simulates throws of one scenario, [`RodBatch::throws`] at a time in one batched rod (the
/// last batch padded with throws at rest). Each outcome equals [`throw`]'s for the same
/// actuation bit for bit, errors included; a throw that diverges fails alone.
pub fn throw_many(
    scenario: &Scenario,
    actuations: &[Actuation],
    extent: Extent,
) -> Vec<Result<ThrowOutcome>> {
    actuations
        .chunks(RodBatch::throws())
        .flat_map(|batch| throw_batch(scenario, batch, extent))
        .collect()
}

/// At most [`RodBatch::throws`] throws as one batch: the loop of [`run`], lane by lane.
fn throw_batch(
    scenario: &Scenario,
    batch: &[Actuation],
    extent: Extent,
) -> Vec<Result<ThrowOutcome>> {
    let k = RodBatch::throws();
    assert!(batch.len() <= k, "at most one batch");
    let n = scenario.rod.elements;
    let dt = scenario.time_step_s;
    let profile = TimeProfile::new(scenario);
    // The two sets' couples in the batch's layout (element e of throw l at k e + l; zero for
    // the lanes past the batch, which hold rods at rest).
    let mut run_up = [vec![0.0; n * k], vec![0.0; n * k]];
    let mut forward = [vec![0.0; n * k], vec![0.0; n * k]];
    for (lane, actuation) in batch.iter().enumerate() {
        let sets = [
            (&mut run_up, &actuation.run_up),
            (&mut forward, &actuation.forward),
        ];
        for (laid_out, tau) in sets {
            let couples = ElementCouples::new(scenario, tau);
            for e in 0..n {
                laid_out[0][e * k + lane] = couples.d1[e];
                laid_out[1][e * k + lane] = couples.d2[e];
            }
        }
    }
    let mut rods = RodBatch::new(RodModel::new(scenario));

    let release_step = scenario.release_step();
    let last_step = last_step(scenario, extent);
    let mut failed: Vec<Option<crate::Error>> = (0..batch.len()).map(|_| None).collect();
    let mut release: Vec<Option<ReleaseState>> = vec![None; batch.len()];
    let mut weights = (f64::NAN, f64::NAN);
    for step in 0..=last_step {
        if step == release_step {
            for (lane, state) in release.iter_mut().enumerate() {
                *state = Some(ReleaseState {
                    time_s: rods.time_s(),
                    position_m: rods.tip_position(lane),
                    velocity_m_s: rods.tip_velocity(lane),
                });
            }
        }
        if step == last_step || failed.iter().all(Option::is_some) {
            break;
        }
        let now = profile.weights((step as f64 + 0.5) * dt);
        if now != weights {
            weights = now;
            let (w_ru, w_fw) = now;
            let (d1, d2) = rods.couples_mut();
            for (couple, axis) in [(d1, 0), (d2, 1)] {
                let entries = couple.iter_mut().zip(&run_up[axis]).zip(&forward[axis]);
                for ((couple, run_up), forward) in entries {
                    // As `run` computes it, so that a lane equals its single throw.
                    *couple = w_ru * run_up + w_fw * forward;
                }
            }
        }
        for (lane, e) in rods.step() {
            if lane < batch.len() && failed[lane].is_none() {
                failed[lane] = Some(e);
            }
        }
    }
    (0..batch.len())
        .map(|lane| {
            if let Some(e) = failed[lane].take() {
                return Err(e);
            }
            let tip_end = (extent == Extent::ToEnd).then(|| rods.tip_position(lane));
            Ok(outcome(scenario, release[lane], tip_end, last_step))
        })
        .collect()
}

/// Simulates one throw and shows the rod to `observer` at about `frame_rate_hz` of simulated
/// time (every round(1 / (rate dt)) steps, from step 0). The outcome equals [`throw`]'s.
pub fn throw_observed(
    scenario: &Scenario,
    actuation: &Actuation,
    extent: Extent,
    frame_rate_hz: f64,
    observer: &mut dyn FnMut(&Rod),
) -> Result<ThrowOutcome> {
    let every = frame_interval_steps(scenario, frame_rate_hz);
    run(scenario, actuation, extent, every, observer)
}

/// Steps between observed frames for a frame rate.
pub fn frame_interval_steps(scenario: &Scenario, frame_rate_hz: f64) -> usize {
    ((1.0 / (frame_rate_hz * scenario.time_step_s)).round() as usize).max(1)
}

fn run<O: FnMut(&Rod)>(
    scenario: &Scenario,
    actuation: &Actuation,
    extent: Extent,
    frame_every: usize,
    mut observe: O,
) -> Result<ThrowOutcome> {
    let n = scenario.rod.elements;
    let dt = scenario.time_step_s;
    let profile = TimeProfile::new(scenario);
    let run_up = ElementCouples::new(scenario, &actuation.run_up);
    let forward = ElementCouples::new(scenario, &actuation.forward);
    let mut couple_d1 = vec![0.0; n];
    let mut couple_d2 = vec![0.0; n];
    let mut rod = Rod::new(RodModel::new(scenario));

    let release_step = scenario.release_step();
    let last_step = last_step(scenario, extent);
    let mut release = None;
    let mut weights = (f64::NAN, f64::NAN);
    for step in 0..=last_step {
        if step % frame_every == 0 {
            observe(&rod);
        }
        if step == release_step {
            release = Some(ReleaseState {
                time_s: rod.time_s(),
                position_m: rod.tip_position(),
                velocity_m_s: rod.tip_velocity(),
            });
        }
        if step == last_step {
            break;
        }
        // Loads are evaluated at the middle of the step, as position Verlet does.
        let now = profile.weights((step as f64 + 0.5) * dt);
        if now != weights {
            weights = now;
            let (w_ru, w_fw) = now;
            for e in 0..n {
                couple_d1[e] = w_ru * run_up.d1[e] + w_fw * forward.d1[e];
                couple_d2[e] = w_ru * run_up.d2[e] + w_fw * forward.d2[e];
            }
        }
        rod.step(&couple_d1, &couple_d2)?;
    }
    let tip_end = (extent == Extent::ToEnd).then(|| rod.tip_position());
    Ok(outcome(scenario, release, tip_end, last_step))
}

/// The last step simulated for `extent`.
fn last_step(scenario: &Scenario, extent: Extent) -> usize {
    match extent {
        Extent::ToRelease => scenario.release_step(),
        Extent::ToEnd => scenario.end_step().max(scenario.release_step()),
    }
}

/// A throw's outcome from its release state (taken at the release step) and the flight.
fn outcome(
    scenario: &Scenario,
    release: Option<ReleaseState>,
    tip_end_m: Option<[f64; 3]>,
    steps: usize,
) -> ThrowOutcome {
    let release = release.expect("the release step is within the simulated steps");
    let (landing_point_m, flight_time_s) =
        landing_point(&release, scenario.gravity_m_s2, scenario.ground_z_m);
    ThrowOutcome {
        release,
        landing_point_m,
        flight_time_s,
        tip_end_m,
        steps,
    }
}
