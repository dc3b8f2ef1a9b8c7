//! Learning a thrower for the arm in use, from the workbench: [`crate::learn::learn`] (the
//! same stages as `elastoss learn`) on a thread of its own, its progress reported through
//! [`crate::progress::reporting_to`] into the side panel instead of stderr, stopped by the
//! panel's Cancel (the learn folder keeps what is done, and Learn again continues it).
//!
//! The UI thread only reads a channel each frame: it never waits on the learning thread,
//! except when the workbench is dropped (it then raises the stop flag and joins).

use crate::learn::{learn, LearnOptions, LearnReport};
use crate::progress::{ProgressSink, ProgressUpdate};
use crate::scenario::Scenario;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

/// What the learning thread sends back.
pub(super) enum LearnUpdate {
    Progress(ProgressUpdate),
    /// Boxed: a report is large beside a progress update.
    Done(Box<crate::Result<LearnReport>>),
}

/// A learn run in the background.
pub(super) struct Learning {
    /// The arm being learnt.
    pub scenario: Arc<Scenario>,
    /// Its thrower's folder.
    pub dir: PathBuf,
    /// The stages this run goes through, in order (for "stage k of n").
    pub stages: Vec<&'static str>,
    /// The latest progress reported.
    pub progress: Option<ProgressUpdate>,
    pub started: Instant,
    stop: Arc<AtomicBool>,
    updates: Receiver<LearnUpdate>,
    thread: Option<JoinHandle<()>>,
}

impl Learning {
    /// Starts `learn(scenario, options)` on its own thread; `repaint` is woken with each update.
    pub fn start(
        scenario: Arc<Scenario>,
        options: LearnOptions,
        repaint: egui::Context,
    ) -> std::io::Result<Learning> {
        let (tx, updates) = mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let dir = options.out.clone();
        let stages = crate::learn::stages(&options);
        let thread = {
            let (scenario, stop) = (scenario.clone(), stop.clone());
            std::thread::Builder::new()
                .name("elastoss-learn".to_string())
                .spawn(move || {
                    let sink: ProgressSink = {
                        let (tx, repaint) = (tx.clone(), repaint.clone());
                        Arc::new(move |update: &ProgressUpdate| {
                            let _ = tx.send(LearnUpdate::Progress(update.clone()));
                            repaint.request_repaint();
                        })
                    };
                    let result =
                        crate::progress::reporting_to(sink, || learn(&scenario, &options, &stop));
                    let _ = tx.send(LearnUpdate::Done(Box::new(result)));
                    repaint.request_repaint();
                })?
        };
        Ok(Learning {
            scenario,
            dir,
            stages,
            progress: None,
            started: Instant::now(),
            stop,
            updates,
            thread: Some(thread),
        })
    }

    /// Takes in the updates so far; the run's result once it has ended.
    pub fn receive(&mut self) -> Option<crate::Result<LearnReport>> {
        while let Ok(update) = self.updates.try_recv() {
            match update {
                LearnUpdate::Progress(p) => self.progress = Some(p),
                LearnUpdate::Done(result) => {
                    if let Some(thread) = self.thread.take() {
                        let _ = thread.join();
                    }
                    return Some(*result);
                }
            }
        }
        None
    }

    /// Asks the run to stop at its next safe point (between throws, epochs or goals).
    pub fn cancel(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Whether Cancel was pressed.
    pub fn cancelling(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The stage being run, as "k of n" (1-based), once a stage has started.
    pub fn stage_index(&self) -> Option<(usize, usize)> {
        let stage = &self.progress.as_ref()?.stage;
        let k = self.stages.iter().position(|s| s == stage)?;
        Some((k + 1, self.stages.len()))
    }
}

impl Drop for Learning {
    /// Stops the run and waits for it: what is done stays in the folder for the next time.
    fn drop(&mut self) {
        self.cancel();
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The learn options for `scenario`'s arm into `dir`: `template` (the workbench config's, for
/// tests and small runs) with its folder replaced, or `elastoss learn`'s defaults on every core.
pub(super) fn options_for(
    scenario: &Scenario,
    dir: PathBuf,
    template: Option<&LearnOptions>,
) -> LearnOptions {
    match template {
        Some(template) => LearnOptions {
            out: dir,
            ..template.clone()
        },
        None => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            LearnOptions::new(scenario, dir, cores)
        }
    }
}
