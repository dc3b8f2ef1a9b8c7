//! A small command-line flag reader: `--flag value`, `--flag=value` and switches.
//!
//! Every command declares the flags it takes; anything else is refused with a one-line
//! message naming the flag.

use crate::{Error, Result};
use std::collections::HashMap;
use std::path::PathBuf;

/// The flags given to one command.
#[derive(Debug, Default)]
pub struct Flags {
    command: String,
    values: HashMap<String, Vec<String>>,
    switches: Vec<String>,
    /// Arguments that are not flags, in order.
    pub positional: Vec<String>,
}

impl Flags {
    /// Reads `args` for `command`, which takes the `valued` flags (each followed by a value)
    /// and the `switches` (no value).
    pub fn parse(
        command: &str,
        args: &[String],
        valued: &[&str],
        switches: &[&str],
    ) -> Result<Flags> {
        let mut flags = Flags {
            command: command.to_string(),
            ..Flags::default()
        };
        let mut iter = args.iter();
        while let Some(arg) = iter.next() {
            if !arg.starts_with("--") || arg == "--" {
                flags.positional.push(arg.clone());
                continue;
            }
            let (name, inline) = match arg.split_once('=') {
                Some((name, value)) => (name, Some(value.to_string())),
                None => (arg.as_str(), None),
            };
            if valued.contains(&name) {
                let value = match inline {
                    Some(value) => value,
                    None => iter
                        .next()
                        .cloned()
                        .ok_or_else(|| Error::new(format!("{name}: missing value")))?,
                };
                flags
                    .values
                    .entry(name.to_string())
                    .or_default()
                    .push(value);
            } else if switches.contains(&name) {
                if inline.is_some() {
                    return Err(Error::new(format!("{name}: takes no value")));
                }
                flags.switches.push(name.to_string());
            } else {
                return Err(Error::new(format!(
                    "{name}: not a flag of `elastoss {command}` (see `elastoss help`)"
                )));
            }
        }
        Ok(flags)
    }

    /// The value of `flag`, if given (the last one if given more than once).
    pub fn value(&self, flag: &str) -> Option<&str> {
        self.values
            .get(flag)
            .and_then(|v| v.last())
            .map(String::as_str)
    }

    /// Every value of a flag that may repeat.
    pub fn values(&self, flag: &str) -> &[String] {
        self.values.get(flag).map(Vec::as_slice).unwrap_or(&[])
    }

    /// The value of a required flag.
    pub fn required(&self, flag: &str) -> Result<&str> {
        self.value(flag)
            .ok_or_else(|| Error::new(format!("{flag}: required by `elastoss {}`", self.command)))
    }

    /// Whether a switch was given.
    pub fn switch(&self, flag: &str) -> bool {
        self.switches.iter().any(|s| s == flag)
    }

    /// A path flag.
    pub fn path(&self, flag: &str) -> Option<PathBuf> {
        self.value(flag).map(PathBuf::from)
    }

    /// A number flag, with a default.
    pub fn number<T: std::str::FromStr>(&self, flag: &str, default: T) -> Result<T> {
        match self.value(flag) {
            None => Ok(default),
            Some(text) => text
                .parse()
                .map_err(|_| Error::new(format!("{flag}: '{text}' is not a valid number"))),
        }
    }
}

/// Parses "x,y" for `flag` as two finite numbers.
pub fn parse_point(flag: &str, text: &str) -> Result<[f64; 2]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(Error::new(format!(
            "{flag}: expected x,y (two comma-separated numbers in metres), got '{text}'"
        )));
    }
    let mut point = [0.0; 2];
    for (slot, part) in point.iter_mut().zip(parts) {
        *slot = part
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| Error::new(format!("{flag}: '{part}' is not a finite number")))?;
    }
    Ok(point)
}
