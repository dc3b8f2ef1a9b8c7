//! The workbench's background thread: solves each goal on the model, simulates the throw,
//! refines it when asked, and logs it to the session's recording. Results stream back as they
//! come (the solve, then the simulated throw, then the refined one), so the UI can start the
//! playback as soon as the first throw is simulated, and never waits on this thread.

use crate::actuation::{Actuation, Tau};
use crate::dataset::workspace::ReachableRegion;
use crate::model::{InverseModel, Model, Predictor};
use crate::record::{self, Capture, RecordOptions, RodFrame, Session};
use crate::scenario::Scenario;
use crate::solve::goal::{refine, GoalSolver, Refinement, Solution, SolveOptions};
use crate::solve::goal::{REFINE_MAX_THROWS, REFINE_TOLERANCE_OF_D};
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
        goal: [f64; 2],
        scenario: Arc<Scenario>,
        settings: SolverSettings,
        /// Woken after each result.
        repaint: egui::Context,
    },
    /// Complete the session's recording file (it goes on recording afterwards).
    Save {
        open_viewer: bool,
        repaint: egui::Context,
    },
}

/// What the thread sends back.
pub(crate) enum Update {
    Solved {
        id: u64,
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
        refinement: Refinement,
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
}

/// A throw as the session recording keeps it, to log it again into a fresh file after a save.
struct Logged {
    scenario: Arc<Scenario>,
    actuation: Actuation,
    goal: [f64; 2],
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
            .add_throw(
                &throw.scenario,
                &throw.actuation,
                Some(throw.goal),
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
                .add_throw(&t.scenario, &t.actuation, Some(t.goal), &t.notes)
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

/// Runs jobs until the sending side is dropped, then completes the recording.
pub(crate) fn run(
    model: Arc<Model>,
    region: Option<Arc<ReachableRegion>>,
    recording_path: Option<PathBuf>,
    jobs: Receiver<Job>,
    updates: Sender<Update>,
) {
    let predictor = Predictor::new(&model);
    let inverse = InverseModel::shipped();
    let mut recording = Recording {
        path: recording_path,
        session: None,
        logged: Vec::new(),
    };
    for job in jobs {
        match job {
            Job::Throw {
                id,
                goal,
                scenario,
                settings,
                repaint,
            } => {
                let send = |update: Update| {
                    let _ = updates.send(update);
                    repaint.request_repaint();
                };
                let d_m = region.as_ref().map(|r| r.d_m);
                let solver = Solver {
                    predictor: &predictor,
                    inverse: &inverse,
                };
                match throw_at(id, &solver, &scenario, goal, settings, d_m, &send) {
                    Ok((actuation, notes)) => {
                        let result = recording.add(Logged {
                            scenario,
                            actuation,
                            goal,
                            notes,
                        });
                        send(Update::Recorded { id, result });
                    }
                    Err(message) => send(Update::Failed { id, message }),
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

/// The networks a throw is solved with.
struct Solver<'a> {
    predictor: &'a Predictor,
    inverse: &'a InverseModel,
}

/// Solves, simulates and (when asked) refines one throw, sending each result as it comes.
/// Returns the actuation finally thrown and the notes for the recording.
fn throw_at(
    id: u64,
    models: &Solver,
    scenario: &Scenario,
    goal: [f64; 2],
    settings: SolverSettings,
    d_m: Option<f64>,
    send: &dyn Fn(Update),
) -> Result<(Actuation, Vec<String>), String> {
    let options = SolveOptions {
        iterations: settings.iterations,
        ..SolveOptions::default()
    };
    let mut solver = GoalSolver::new(models.predictor, scenario.actuation.tau_bound, &options)
        .map_err(|e| e.to_string())?;
    if settings.warm_start {
        solver = solver.with_inverse(models.inverse);
    }
    let solution = solver.solve(goal, &[]).map_err(|e| e.to_string())?;
    let tau: Tau = solution.tau;
    let mut notes = vec![format!(
        "solver: Basin-Hopping on the model ({} iterations at most, {}), {:.3} ms, {} local minimisations, predicted landing ({:.4}, {:.4}) m",
        settings.iterations,
        if settings.warm_start {
            "warm-started by the amortised inverse"
        } else {
            "cold start"
        },
        solution.solve_ms,
        solution.local_minimizations,
        solution.predicted[0],
        solution.predicted[1]
    )];
    send(Update::Solved {
        id,
        solution: solution.clone(),
    });
    let started = Instant::now();
    let actuation = Actuation::mirrored(tau);
    let mut chunk = Vec::with_capacity(STREAM_CHUNK_FRAMES);
    let capture = record::capture_streamed(
        scenario,
        &actuation,
        record::DEFAULT_FRAME_RATE_HZ,
        &mut |frame| {
            chunk.push(frame.clone());
            if chunk.len() == STREAM_CHUNK_FRAMES {
                let frames = std::mem::replace(&mut chunk, Vec::with_capacity(STREAM_CHUNK_FRAMES));
                send(Update::Frames { id, frames });
            }
        },
    )
    .map_err(|e| e.to_string())?;
    let simulate_ms = started.elapsed().as_secs_f64() * 1e3;
    let outcome = capture.outcome;
    send(Update::Simulated {
        id,
        capture,
        simulate_ms,
    });
    if !settings.refine {
        return Ok((actuation, notes));
    }
    let tolerance_m = REFINE_TOLERANCE_OF_D * d_m.unwrap_or(1.0);
    let refinement = refine(
        scenario,
        &mut solver,
        goal,
        tau,
        &outcome,
        tolerance_m,
        REFINE_MAX_THROWS,
    )
    .map_err(|e| e.to_string())?;
    let refined = Actuation::mirrored(refinement.tau);
    let capture = record::capture(scenario, &refined, record::DEFAULT_FRAME_RATE_HZ)
        .map_err(|e| e.to_string())?;
    notes.push(format!(
        "refined on the simulator: {} throws, miss {:.3} mm",
        refinement.throws,
        1e3 * refinement.miss_m
    ));
    send(Update::Refined {
        id,
        refinement,
        capture,
    });
    Ok((refined, notes))
}
