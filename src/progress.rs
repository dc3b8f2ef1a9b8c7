//! Progress of long work: count, rate and time left, as a bar on stderr or, inside
//! [`reporting_to`], as [`ProgressUpdate`]s to a sink (the workbench shows them in its panel).
//!
//! On a terminal the bar redraws one line in place at most ten times a second; otherwise
//! (logs, CI) it prints a plain line every ten seconds, so long jobs stay visible without
//! flooding the log. A sink gets at most ten updates a second, and the last one.
//!
//! The sink belongs to the thread that installs it: the long jobs (dataset, training,
//! evaluation) report on their calling thread ([`crate::parallel`] hands progress back to it),
//! so everything a call such as [`crate::learn::learn`] does reaches the sink of the thread
//! that called it, and nothing of another thread's work does.

use std::cell::RefCell;
use std::io::{IsTerminal, Write};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One report of a piece of work's progress.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgressUpdate {
    /// The stage of a run ([`crate::stages::Run::stage`]'s name, e.g. "dataset", "model"), or
    /// "" outside one.
    pub stage: String,
    /// What is being counted: the bar's label ("dataset", "train inverse", ...), or for the
    /// start of a stage the stage's description.
    pub label: String,
    /// The unit counted ("rows", "epochs", "goals"); "" at the start of a stage.
    pub unit: String,
    /// Units finished in all, resumed ones included.
    pub done: u64,
    /// Units in all (0 at the start of a stage, before any count is known).
    pub total: u64,
    /// Units that were finished by an earlier, interrupted run and taken over.
    pub resumed: u64,
    /// Seconds left at this run's rate so far; `None` until a rate is known.
    pub eta_s: Option<f64>,
    /// The last update of this piece of work.
    pub finished: bool,
}

impl ProgressUpdate {
    /// The share done, in [0, 1] (0 while the total is unknown).
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            (self.done.min(self.total) as f64) / self.total as f64
        }
    }
}

/// Where progress goes instead of stderr.
pub type ProgressSink = Arc<dyn Fn(&ProgressUpdate) + Send + Sync>;

/// The sink of this thread and the stage being run.
struct Reporting {
    sink: ProgressSink,
    stage: String,
}

thread_local! {
    static REPORTING: RefCell<Option<Reporting>> = const { RefCell::new(None) };
}

/// Restores the thread's previous sink when `reporting_to` ends, unwinding included.
struct Restore(Option<Reporting>);

impl Drop for Restore {
    fn drop(&mut self) {
        let previous = self.0.take();
        REPORTING.with(|r| *r.borrow_mut() = previous);
    }
}

/// Runs `work` with every progress of this thread (bars and stage starts) reported to `sink`
/// instead of stderr.
pub fn reporting_to<T>(sink: ProgressSink, work: impl FnOnce() -> T) -> T {
    let previous = REPORTING.with(|r| {
        r.borrow_mut().replace(Reporting {
            sink,
            stage: String::new(),
        })
    });
    let _restore = Restore(previous);
    work()
}

/// The start of stage `stage` of a run, described by `line` (e.g. "learn: model: computing
/// (...)"), with `what` the stage's own description: reported to this thread's sink (done 0
/// of 0), or printed as `line` on stderr without one. Later updates carry the stage's name.
pub fn start_stage(stage: &str, what: &str, line: &str) {
    let sink = REPORTING.with(|r| {
        r.borrow_mut().as_mut().map(|reporting| {
            reporting.stage = stage.to_string();
            reporting.sink.clone()
        })
    });
    match sink {
        Some(sink) => sink(&ProgressUpdate {
            stage: stage.to_string(),
            label: what.to_string(),
            unit: String::new(),
            done: 0,
            total: 0,
            resumed: 0,
            eta_s: None,
            finished: false,
        }),
        None => eprintln!("{line}"),
    }
}

/// This thread's sink and stage, if one is installed.
fn current_sink() -> Option<(ProgressSink, String)> {
    REPORTING.with(|r| {
        r.borrow()
            .as_ref()
            .map(|reporting| (reporting.sink.clone(), reporting.stage.clone()))
    })
}

/// A progress bar for `total` units of work: drawn on stderr, or reported to the sink of the
/// thread that made it (see [`reporting_to`]).
pub struct Progress {
    label: String,
    unit: String,
    total: u64,
    start: Instant,
    last_draw: Option<Instant>,
    terminal: bool,
    enabled: bool,
    done_before: u64,
    /// The sink and stage of the thread that made the bar, if any.
    sink: Option<(ProgressSink, String)>,
    /// Extra text after the counts (e.g. the current loss).
    pub note: String,
}

impl Progress {
    /// A bar labelled `label`, counting `unit`s, starting at `done_before` (resumed work).
    pub fn new(label: &str, unit: &str, total: u64, done_before: u64) -> Progress {
        Progress {
            label: label.to_string(),
            unit: unit.to_string(),
            total,
            start: Instant::now(),
            last_draw: None,
            terminal: std::io::stderr().is_terminal(),
            enabled: std::env::var_os("ELASTOSS_QUIET").is_none(),
            done_before,
            sink: current_sink(),
            note: String::new(),
        }
    }

    /// Reports `done` units finished in all; draws if it is time to.
    pub fn update(&mut self, done: u64) {
        let interval = if self.terminal || self.sink.is_some() {
            Duration::from_millis(100)
        } else {
            Duration::from_secs(10)
        };
        if self.last_draw.is_some_and(|t| t.elapsed() < interval) {
            return;
        }
        self.last_draw = Some(Instant::now());
        self.draw(done, false);
    }

    /// Draws the final state and ends the line.
    pub fn finish(&mut self, done: u64) {
        self.draw(done, true);
    }

    /// Units per second in this run (resumed units not counted).
    fn rate(&self, done: u64) -> f64 {
        let elapsed = self.start.elapsed().as_secs_f64();
        let fresh = done.saturating_sub(self.done_before) as f64;
        if elapsed > 0.0 {
            fresh / elapsed
        } else {
            0.0
        }
    }

    /// Seconds left at this run's rate, once it is known.
    fn eta_s(&self, done: u64) -> Option<f64> {
        let rate = self.rate(done);
        (rate > 0.0).then(|| self.total.saturating_sub(done) as f64 / rate)
    }

    fn draw(&self, done: u64, last: bool) {
        if let Some((sink, stage)) = &self.sink {
            sink(&ProgressUpdate {
                stage: stage.clone(),
                label: self.label.clone(),
                unit: self.unit.clone(),
                done,
                total: self.total,
                resumed: self.done_before,
                eta_s: if last { Some(0.0) } else { self.eta_s(done) },
                finished: last,
            });
            return;
        }
        if !self.enabled {
            return;
        }
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = self.rate(done);
        let eta = self.eta_s(done).map_or("?".to_string(), format_duration);
        let width = 30;
        let filled = (width as u64 * done.min(self.total))
            .checked_div(self.total)
            .map_or(width, |f| f as usize);
        let bar: String = "#".repeat(filled) + &"-".repeat(width - filled);
        let line = format!(
            "{} [{bar}] {done}/{} {}  {rate:.1}/s  {} {}  {}",
            self.label,
            self.total,
            self.unit,
            if last { "took" } else { "left" },
            if last { format_duration(elapsed) } else { eta },
            self.note
        );
        let mut err = std::io::stderr().lock();
        if self.terminal {
            let _ = write!(err, "\r\x1b[2K{line}");
            if last {
                let _ = writeln!(err);
            }
        } else {
            let _ = writeln!(err, "{line}");
        }
        let _ = err.flush();
    }
}

/// "1h02m", "3m07s" or "12.3s".
pub fn format_duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "?".to_string();
    }
    let s = seconds.round() as u64;
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{seconds:.1}s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// Inside `reporting_to`, the stage start and the bar's counts go to the sink with the
    /// stage's name; after it, the thread reports to stderr again, and another thread's bars
    /// never reach the sink.
    #[test]
    fn a_sink_gets_the_stage_and_the_counts_of_its_own_thread_only() {
        let seen: Arc<Mutex<Vec<ProgressUpdate>>> = Arc::default();
        let sink: ProgressSink = {
            let seen = seen.clone();
            Arc::new(move |u: &ProgressUpdate| seen.lock().unwrap().push(u.clone()))
        };
        reporting_to(sink, || {
            start_stage(
                "dataset",
                "729 throws",
                "learn: dataset: computing (729 throws)",
            );
            let mut bar = Progress::new("dataset", "rows", 10, 4);
            bar.update(5);
            std::thread::spawn(|| Progress::new("other", "rows", 3, 0).finish(3))
                .join()
                .unwrap();
            bar.finish(10);
        });
        assert!(current_sink().is_none(), "the sink is removed afterwards");
        let seen = seen.lock().unwrap();
        let counts: Vec<(&str, &str, u64, u64, u64, bool)> = seen
            .iter()
            .map(|u| {
                (
                    u.stage.as_str(),
                    u.unit.as_str(),
                    u.done,
                    u.total,
                    u.resumed,
                    u.finished,
                )
            })
            .collect();
        assert_eq!(
            counts,
            [
                ("dataset", "", 0, 0, 0, false),
                ("dataset", "rows", 5, 10, 4, false),
                ("dataset", "rows", 10, 10, 4, true),
            ]
        );
        assert_eq!(seen[0].label, "729 throws");
        assert_eq!(seen[2].eta_s, Some(0.0));
        assert!((seen[1].fraction() - 0.5).abs() < 1e-12);
    }
}
