//! A progress bar on stderr: count, rate and time left; redrawn at most ten times a second.
//!
//! On a terminal it redraws one line in place; otherwise (logs, CI) it prints a plain line
//! every ten seconds, so long jobs stay visible without flooding the log.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// A progress bar for `total` units of work.
pub struct Progress {
    label: String,
    unit: String,
    total: u64,
    start: Instant,
    last_draw: Option<Instant>,
    terminal: bool,
    enabled: bool,
    done_before: u64,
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
            note: String::new(),
        }
    }

    /// Reports `done` units finished in all; draws if it is time to.
    pub fn update(&mut self, done: u64) {
        let interval = if self.terminal {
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

    fn draw(&self, done: u64, last: bool) {
        if !self.enabled {
            return;
        }
        let elapsed = self.start.elapsed().as_secs_f64();
        let fresh = done.saturating_sub(self.done_before) as f64;
        let rate = if elapsed > 0.0 { fresh / elapsed } else { 0.0 };
        let left = self.total.saturating_sub(done) as f64;
        let eta = if rate > 0.0 {
            format_duration(left / rate)
        } else {
            "?".to_string()
        };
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
