//! The workbench's background thread: solves each goal on the model, simulates the throw,
//! refines it when asked, and logs it to the session's recording. Results stream back as they
//! come (the solve, then the simulated throw, then the refined one), so the UI can start the
//! playback as soon as the first throw is simulated, and never waits on this thread.

use crate::actuation::Actuation;
use crate::dataset::workspace::ReachableRegion;
use crate::identify::{Identified, Observation};
use crate::model::{InverseModel, Model, ReleaseModel};
use crate::record::{self, Capture, RecordOptions, RodFrame, Session};
use crate::scenario::Scenario;
use crate::solve::aim::{AimOptions, Geometry, Outside, Thrower};
use crate::solve::goal::{Refinement, Solution, SolveOptions};
use crate::target::{Target, Wall};
use crate::throw::{Arm, SimulatedArm, ThrowOutcome};
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::Instant;

/// Rod frames per streamed chunk: 10 ms of the throw at the display rate, simulated in a few
/// milliseconds, so the playback starts long before the throw is finished.
const STREAM_CHUNK_FRAMES: usize = 10;

/// Solver settings chosen in the side panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Correct the throw on the simulator after the open-loop solve.
    pub refine: bool,
    /// Basin-Hopping iterations at most.
    pub iterations: usize,
    /// Start the search from the amortised inverse's answer (the shipped goal -> tau network)
    /// rather than the centre of the box: fewer model evaluations, most at the workspace's rim.
    pub warm_start: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            refine: false,
            iterations: SolveOptions::default().iterations,
            warm_start: true,
        }
    }
}

/// Work for the thread.
pub(crate) enum Job {
    Throw {
        id: u64,
        /// What the user placed; a ground point outside the workspace is moved to the nearest
        /// reachable point.
        target: Target,
        /// The walls standing.
        walls: Vec<Wall>,
        scenario: Arc<Scenario>,
        settings: SolverSettings,
        /// Woken after each result.
        repaint: egui::Context,
    },
    /// Throw with another model from the next job on (the workbench learnt or found the
    /// thrower of the arm in use).
    UseModel {
        model: Arc<Model>,
        /// Boxed: an inverse is far larger than the other jobs.
        inverse: Option<Box<InverseModel>>,
        /// For targets off the ground.
        release: Option<Box<ReleaseModel>>,
    },
    /// Complete the session's recording file (it goes on recording afterwards).
    Save {
        open_viewer: bool,
        repaint: egui::Context,
    },
    /// Where a throw landed on the real arm, typed in by hand (`app --typed-landings`).
    Observe {
        observation: Observation,
        repaint: egui::Context,
    },
}

/// What the thread sends back.
pub(crate) enum Update {
    Solved {
        id: u64,
        /// The goal aimed at (the target, or the nearest reachable point).
        goal: [f64; 2],
        solution: Solution,
    },
    /// Rod frames of the throw being simulated, in order, before it is complete.
    Frames {
        id: u64,
        frames: Vec<RodFrame>,
    },
    Simulated {
        id: u64,
        capture: Capture,
        simulate_ms: f64,
    },
    Refined {
        id: u64,
        /// Boxed: a refinement carries its best throw's whole outcome.
        refinement: Box<Refinement>,
        capture: Capture,
    },
    Failed {
        id: u64,
        message: String,
    },
    Recorded {
        id: u64,
        result: Result<Option<PathBuf>, String>,
    },
    Saved {
        result: Result<PathBuf, String>,
        open_viewer: bool,
    },
    /// This many throws have been observed on the real arm: a fit on them is coming.
    Identifying {
        observations: usize,
    },
    /// The real arm identified anew from the throws observed on it so far.
    Identified {
        observations: usize,
        /// The fit, or why there is none (too few throws, a failed fit).
        fit: Result<Option<Box<Identified>>, String>,
    },
}

/// What the throws on the real arm showed, shared with the thread that identifies it.
#[derive(Default)]
struct Observed {
    observations: Vec<Observation>,
    /// The last fit's arm.
    identified: Option<Scenario>,
}

/// The arm thrown when it is not the model's (`app --real-arm`). Its identification runs on a
/// thread of its own, so that throws go on meanwhile (with the last fit); a fit that finds new
/// observations when it is done fits again.
pub(crate) struct RealArm {
    /// The hidden arm thrown on; `None`: real hardware, whose landings are typed in (the
    /// throws are then simulated on the model's arm, as what is expected).
    pub scenario: Option<Scenario>,
    observed: Arc<std::sync::Mutex<Observed>>,
    fitting: Option<std::thread::JoinHandle<()>>,
}

impl RealArm {
    pub fn new(scenario: Option<Scenario>) -> RealArm {
        RealArm {
            scenario,
            observed: Arc::default(),
            fitting: None,
        }
    }

    /// The arm identified so far.
    fn identified(&self) -> Option<Scenario> {
        lock(&self.observed).identified.clone()
    }

    /// Adds `observed` throws and makes sure a fit will take them in.
    fn observe(
        &mut self,
        observed: Vec<Observation>,
        nominal: &Scenario,
        updates: &Sender<Update>,
        repaint: &egui::Context,
    ) {
        let count = {
            let mut shared = lock(&self.observed);
            shared.observations.extend(observed);
            shared.observations.len()
        };
        let _ = updates.send(Update::Identifying {
            observations: count,
        });
        if self.fitting.as_ref().is_some_and(|t| !t.is_finished()) {
            // The fit going on looks again when it is done.
            return;
        }
        let (shared, nominal) = (self.observed.clone(), nominal.clone());
        let (updates, repaint) = (updates.clone(), repaint.clone());
        self.fitting = Some(std::thread::spawn(move || loop {
            let (observations, start) = {
                let s = lock(&shared);
                (s.observations.clone(), s.identified.clone())
            };
            let fit = identify_real(&nominal, &observations, start.as_ref());
            let done = {
                let mut s = lock(&shared);
                if let Ok(Some(fit)) = &fit {
                    s.identified = Some(fit.scenario.clone());
                }
                s.observations.len() == observations.len()
            };
            let _ = updates.send(Update::Identified {
                observations: observations.len(),
                fit,
            });
            repaint.request_repaint();
            if done {
                return;
            }
        }));
    }
}

fn lock(observed: &std::sync::Mutex<Observed>) -> std::sync::MutexGuard<'_, Observed> {
    observed.lock().unwrap_or_else(|e| e.into_inner())
}

impl Drop for RealArm {
    /// Waits for the fit going on (it ends by itself).
    fn drop(&mut self) {
        if let Some(t) = self.fitting.take() {
            let _ = t.join();
        }
    }
}

/// A throw as the session recording keeps it, to log it again into a fresh file after a save.
struct Logged {
    scenario: Arc<Scenario>,
    actuation: Actuation,
    goal: [f64; 2],
    /// The target and walls, when more than a ground point.
    geometry: Option<Geometry>,
    notes: Vec<String>,
}

/// The session's recording: `recordings/session-<unix seconds>.rrd`, opened with its first
/// throw. A save finishes the file and opens it again with the same throws, so that later
/// throws are added to it.
struct Recording {
    path: Option<PathBuf>,
    session: Option<Session>,
    logged: Vec<Logged>,
}

impl Recording {
    /// Logs a throw; `None` when recordings are off.
    fn add(&mut self, throw: Logged) -> Result<Option<PathBuf>, String> {
        let Some(path) = self.path.clone() else {
            return Ok(None);
        };
        if self.session.is_none() {
            self.session = Some(self.reopen(&path)?);
        }
        let session = self.session.as_mut().expect("just opened");
        session
            .add_aimed_throw(
                &throw.scenario,
                &throw.actuation,
                Some(throw.goal),
                throw.geometry.as_ref(),
                &throw.notes,
            )
            .map_err(|e| e.to_string())?;
        self.logged.push(throw);
        Ok(Some(path))
    }

    /// A new session file at `path` holding the throws logged so far.
    fn reopen(&self, path: &std::path::Path) -> Result<Session, String> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let mut session =
            Session::create(Some(path), &RecordOptions::default()).map_err(|e| e.to_string())?;
        for t in &self.logged {
            session
                .add_aimed_throw(
                    &t.scenario,
                    &t.actuation,
                    Some(t.goal),
                    t.geometry.as_ref(),
                    &t.notes,
                )
                .map_err(|e| e.to_string())?;
        }
        Ok(session)
    }

    fn save(&mut self) -> Result<PathBuf, String> {
        let Some(path) = self.path.clone() else {
            return Err("recordings are off".to_string());
        };
        let Some(session) = self.session.take() else {
            return Err("nothing recorded yet: throw first".to_string());
        };
        session.finish().map_err(|e| e.to_string())?;
        self.session = Some(self.reopen(&path)?);
        Ok(path)
    }

    /// Completes the file on exit.
    fn finish(&mut self) {
        if let Some(session) = self.session.take() {
            if let Err(err) = session.finish() {
                eprintln!("elastoss: recording: {err}");
            }
        }
    }
}

/// What the thread starts with.
pub(crate) struct Start {
    pub model: Arc<Model>,
    pub inverse: Option<InverseModel>,
    pub release: Option<ReleaseModel>,
    pub region: Option<Arc<ReachableRegion>>,
    pub recording_path: Option<PathBuf>,
    pub real_arm: Option<RealArm>,
}

/// Runs jobs until the sending side is dropped, then completes the recording.
pub(crate) fn run(start: Start, jobs: Receiver<Job>, updates: Sender<Update>) {
    let Start {
        model,
        inverse,
        release,
        region,
        recording_path,
        mut real_arm,
    } = start;
    // The thrower's scenario is replaced by each job's (the Load button changes it).
    let mut thrower = Thrower::new(
        Scenario::paper(),
        (*model).clone(),
        inverse,
        region.map(|r| (*r).clone()),
    )
    .map(|t| with_release(t, release));
    let mut recording = Recording {
        path: recording_path,
        session: None,
        logged: Vec::new(),
    };
    for job in jobs {
        match job {
            Job::Throw {
                id,
                target,
                walls,
                scenario,
                settings,
                repaint,
            } => {
                let send = |update: Update| {
                    let _ = updates.send(update);
                    repaint.request_repaint();
                };
                // On a real arm the throws are its own, and what they show identifies it.
                let thrown_on = match real_arm.as_ref().and_then(|r| r.scenario.as_ref()) {
                    Some(hidden) => Arc::new(hidden.clone()),
                    None => scenario.clone(),
                };
                let mut observed = Vec::new();
                let thrown = match &mut thrower {
                    Ok(thrower) => {
                        if thrower.scenario != *scenario {
                            thrower.scenario = (*scenario).clone();
                        }
                        thrower.identified = real_arm.as_ref().and_then(RealArm::identified);
                        let arm = ArmOf {
                            scenario: &thrown_on,
                            observed: &mut observed,
                        };
                        throw_at(id, thrower, arm, &target, &walls, settings, &send)
                    }
                    Err(e) => Err(e.to_string()),
                };
                // Announced before the throw is done, so that the fit is waited for.
                if let (Some(real), Ok(thrower)) = (&mut real_arm, &thrower) {
                    // Typed-in landings are observed when they are typed (Job::Observe).
                    if !observed.is_empty() && real.scenario.is_some() {
                        real.observe(observed, &thrower.scenario, &updates, &repaint);
                    }
                }
                match thrown {
                    Ok((goal, actuation, geometry, notes)) => {
                        let result = recording.add(Logged {
                            scenario: thrown_on,
                            actuation,
                            goal,
                            geometry,
                            notes,
                        });
                        send(Update::Recorded { id, result });
                    }
                    Err(message) => send(Update::Failed { id, message }),
                }
            }
            Job::UseModel {
                model,
                inverse,
                release,
            } => {
                let region = model.workspace.clone();
                let inverse = inverse.map(|inverse| *inverse);
                thrower = Thrower::new(Scenario::paper(), (*model).clone(), inverse, region)
                    .map(|t| with_release(t, release.map(|r| *r)));
            }
            Job::Observe {
                observation,
                repaint,
            } => {
                if let (Some(real), Ok(thrower)) = (&mut real_arm, &thrower) {
                    real.observe(vec![observation], &thrower.scenario, &updates, &repaint);
                }
            }
            Job::Save {
                open_viewer,
                repaint,
            } => {
                let result = recording.save();
                let _ = updates.send(Update::Saved {
                    result,
                    open_viewer,
                });
                repaint.request_repaint();
            }
        }
    }
    recording.finish();
}

fn with_release(thrower: Thrower, release: Option<ReleaseModel>) -> Thrower {
    match release {
        Some(release) => thrower.with_release(release),
        None => thrower,
    }
}

/// The real arm identified from `observations`, starting from the last fit (all four
/// parameters from three throws on, fewer before).
fn identify_real(
    nominal: &Scenario,
    observations: &[Observation],
    start: Option<&Scenario>,
) -> Result<Option<Box<Identified>>, String> {
    let (fit, _) = crate::solve::real_arm::identified_with_all(nominal, observations, start)
        .map_err(|e| e.to_string())?;
    Ok(fit.map(Box::new))
}

/// The arm a throw is made on (the model's, or the real arm), and the observations of it.
struct ArmOf<'a> {
    scenario: &'a Scenario,
    observed: &'a mut Vec<Observation>,
}

/// The arm of the workbench: the first throw of a goal (the open loop) is simulated with its
/// frames streamed to the UI; the refinement's throws are simulated to the release only. Every
/// throw's landing is observed.
struct StreamingArm<'a> {
    id: u64,
    scenario: &'a Scenario,
    send: &'a dyn Fn(Update),
    streamed: bool,
    observed: &'a mut Vec<Observation>,
}

impl Arm for StreamingArm<'_> {
    fn throw(&mut self, actuation: &Actuation) -> crate::Result<ThrowOutcome> {
        let outcome = self.throw_unobserved(actuation)?;
        let landing = outcome.landing_point_m;
        self.observed.push(Observation {
            actuation: *actuation,
            landing_m: [landing[0], landing[1]],
        });
        Ok(outcome)
    }
}

impl StreamingArm<'_> {
    fn throw_unobserved(&mut self, actuation: &Actuation) -> crate::Result<ThrowOutcome> {
        if self.streamed {
            return SimulatedArm::new(self.scenario).throw(actuation);
        }
        self.streamed = true;
        let (id, send) = (self.id, self.send);
        let started = Instant::now();
        let mut chunk = Vec::with_capacity(STREAM_CHUNK_FRAMES);
        let capture = record::capture_streamed(
            self.scenario,
            actuation,
            record::DEFAULT_FRAME_RATE_HZ,
            &mut |frame| {
                chunk.push(frame.clone());
                if chunk.len() == STREAM_CHUNK_FRAMES {
                    let frames =
                        std::mem::replace(&mut chunk, Vec::with_capacity(STREAM_CHUNK_FRAMES));
                    send(Update::Frames { id, frames });
                }
            },
        )?;
        let outcome = capture.outcome;
        send(Update::Simulated {
            id,
            capture,
            simulate_ms: started.elapsed().as_secs_f64() * 1e3,
        });
        Ok(outcome)
    }
}

/// What a throw leaves for the recording: the goal aimed at, the actuation finally thrown,
/// the target's geometry (off the ground) and the notes.
type Thrown = ([f64; 2], Actuation, Option<Geometry>, Vec<String>);

/// Aims at `target` with `walls` standing through the goal pipeline (a ground point outside
/// the workspace is moved to the nearest reachable point; any other target out of reach is
/// refused with the reason), sending each result as it comes.
fn throw_at(
    id: u64,
    thrower: &Thrower,
    arm: ArmOf<'_>,
    target: &Target,
    walls: &[Wall],
    settings: SolverSettings,
    send: &dyn Fn(Update),
) -> Result<Thrown, String> {
    let options = AimOptions {
        solve: SolveOptions {
            iterations: settings.iterations,
            ..SolveOptions::default()
        },
        warm_start: settings.warm_start,
        refine: settings.refine,
        outside: Outside::ThrowNearest,
        ..AimOptions::default()
    };
    let scenario = arm.scenario;
    let mut arm = StreamingArm {
        id,
        scenario,
        send,
        streamed: false,
        observed: arm.observed,
    };
    let aim = thrower
        .aim_target_on(target, walls, &options, &mut arm, &mut |goal, solution| {
            send(Update::Solved {
                id,
                goal,
                solution: solution.clone(),
            })
        })
        .map_err(|e| e.to_string())?;
    let notes = aim.notes();
    let geometry = aim.geometry;
    let Some(refinement) = aim.refined else {
        return Ok((
            aim.goal,
            Actuation::mirrored(aim.open_loop.tau),
            geometry,
            notes,
        ));
    };
    let refined = Actuation::mirrored(refinement.tau);
    let capture = record::capture(scenario, &refined, record::DEFAULT_FRAME_RATE_HZ)
        .map_err(|e| e.to_string())?;
    send(Update::Refined {
        id,
        refinement: Box::new(refinement),
        capture,
    });
    Ok((aim.goal, refined, geometry, notes))
}
