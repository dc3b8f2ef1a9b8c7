//! What the commands print on stdout. A closed stdout (its reader went away, as in
//! `elastoss help | head -1`) is not an error: the command stops quietly with exit 0, where
//! `println!` would panic.

use super::failure::Failure;
use std::fmt;
use std::io::Write;

/// Writes `text` as it is.
pub fn text(text: &str) -> Result<(), Failure> {
    write_all(text.as_bytes())
}

/// Writes bytes as they are (a completion script).
pub fn bytes(bytes: &[u8]) -> Result<(), Failure> {
    write_all(bytes)
}

/// Writes one line (what [`outln!`](crate::cmd) expands to).
pub fn line(args: fmt::Arguments) -> Result<(), Failure> {
    let mut text = args.to_string();
    text.push('\n');
    write_all(text.as_bytes())
}

/// An actuation set for the JSON: zeros as 0, never -0 (`-tau` of a zero is -0.0, and the
/// same throw should print the same whichever way its run-up was given).
pub fn tau(tau: [f64; 6]) -> [f64; 6] {
    tau.map(|v| v + 0.0)
}

/// Writes `value` as one JSON object on one line.
pub fn json(value: &serde_json::Value) -> Result<(), Failure> {
    line(format_args!("{value}"))
}

fn write_all(bytes: &[u8]) -> Result<(), Failure> {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(bytes).and_then(|()| stdout.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::ClosedStdout),
        Err(e) => Err(Failure::Library(elastoss::Error::of_kind(
            elastoss::ErrorKind::Io,
            format!("cannot write to stdout: {e}"),
        ))),
    }
}
