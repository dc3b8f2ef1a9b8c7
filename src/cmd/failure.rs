//! How a command ends when it does not succeed, and the one-line messages: a usage error
//! names the flag and the reason (exit 2), a failure says what failed (exit 1), an
//! interrupted run what was kept (exit 130).
//!
//! The library names fields, not flags ("levels: 0.7 is outside the bound ..."); each command
//! lists the fields its flags set, and [`Failure::reworded`] puts the flag in their place
//! ("--levels: 0.7 is outside the bound ...").

use clap::error::{ContextKind, ContextValue, ErrorKind};
use std::fmt::Display;

/// Exit code of a usage error (clap's and the shells' convention).
pub const USAGE: u8 = 2;
/// Exit code of a failed command.
pub const FAILED: u8 = 1;
/// Exit code of an interrupted command (128 + SIGINT).
pub const INTERRUPTED: u8 = 130;

/// Library fields and the flags that set them: ("levels", "--levels").
pub type Fields = &'static [(&'static str, &'static str)];

/// Why a command stopped.
#[derive(Debug)]
pub enum Failure {
    /// Bad input on the command line: "--flag: reason".
    Usage(String),
    /// The library refused or failed; reworded with the command's flags before it is printed.
    Library(elastoss::Error),
    /// Stdout was closed by its reader (`elastoss help | head -1`): nothing more to say.
    ClosedStdout,
}

impl Failure {
    /// A usage error about `flag`.
    pub fn usage(flag: &str, reason: impl Display) -> Failure {
        Failure::Usage(format!("{flag}: {reason}"))
    }

    /// A library error in the command's terms: a message about one of `fields` ("field:
    /// reason") becomes a usage error about its flag, and a field quoted in the message
    /// ("pass `resume` to continue it") becomes the flag. Other failures are left as they are.
    pub fn reworded(self, fields: &[(&str, &str)]) -> Failure {
        let Failure::Library(err) = self else {
            return self;
        };
        let mut message = err.message().to_string();
        let mut about_a_flag = false;
        for (field, flag) in fields {
            if let Some(reason) = message.strip_prefix(&format!("{field}: ")) {
                message = format!("{flag}: {reason}");
                about_a_flag = true;
            }
            message = message.replace(&format!("`{field}`"), flag);
        }
        if err.is_interrupted() {
            Failure::Library(elastoss::Error::interrupted(message))
        } else if about_a_flag {
            Failure::Usage(message)
        } else {
            Failure::Library(elastoss::Error::of_kind(err.kind(), message))
        }
    }

    /// The exit code.
    pub fn code(&self) -> u8 {
        match self {
            Failure::Usage(_) => USAGE,
            Failure::Library(err) if err.is_interrupted() => INTERRUPTED,
            Failure::Library(_) => FAILED,
            Failure::ClosedStdout => 0,
        }
    }

    /// The line for stderr, if any.
    pub fn message(&self) -> Option<String> {
        match self {
            Failure::Usage(message) => Some(message.clone()),
            Failure::Library(err) => Some(err.message().to_string()),
            Failure::ClosedStdout => None,
        }
    }
}

impl Failure {
    /// A library failure, with the `--force` hint when it refused to replace an existing
    /// output (`ErrorKind::Exists`); `about` (e.g. "--out: ") goes before the message.
    pub fn forceable(err: elastoss::Error, about: &str) -> Failure {
        if err.kind() == elastoss::ErrorKind::Exists {
            Failure::Library(elastoss::Error::of_kind(
                err.kind(),
                format!("{about}{err} (pass --force to replace it)"),
            ))
        } else {
            Failure::Library(err)
        }
    }
}

impl From<elastoss::Error> for Failure {
    fn from(err: elastoss::Error) -> Failure {
        Failure::Library(err)
    }
}

/// A command's result.
pub type Outcome = Result<(), Failure>;

/// A clap parse error as one line naming the flag, in the words of the earlier parser
/// ("--tau: missing value", "--tua: not a flag of `elastoss throw`"). `command` is the
/// subcommand's definition (or the top level's), `path` its name ("elastoss throw").
pub fn clap_line(err: &clap::Error, command: &clap::Command, path: &str) -> String {
    let arg = || flag_of(err.get(ContextKind::InvalidArg));
    let value = || match err.get(ContextKind::InvalidValue) {
        Some(ContextValue::String(v)) => Some(v.clone()),
        _ => None,
    };
    let see = format!("see `{path} --help`");
    let line = match err.kind() {
        ErrorKind::ValueValidation => arg().map(|flag| {
            let reason = std::error::Error::source(err)
                .map(|e| e.to_string())
                .unwrap_or_else(|| "invalid value".to_string());
            format!("{flag}: {reason}")
        }),
        ErrorKind::InvalidValue => arg().map(|flag| match value() {
            Some(v) if v.is_empty() => format!("{flag}: missing value"),
            Some(v) => match err.get(ContextKind::ValidValue) {
                Some(ContextValue::Strings(valid)) => {
                    format!("{flag}: '{v}' is not one of {}", valid.join(", "))
                }
                _ => format!("{flag}: '{v}' is not a valid value"),
            },
            None => format!("{flag}: missing value"),
        }),
        ErrorKind::TooManyValues => arg().map(|flag| {
            let takes_values = command
                .get_arguments()
                .find(|a| a.get_long().is_some_and(|l| flag == format!("--{l}")))
                .is_some_and(|a| a.get_action().takes_values());
            match (takes_values, value()) {
                (false, _) => format!("{flag}: takes no value"),
                (true, Some(v)) => format!("{flag}: unexpected value '{v}'"),
                (true, None) => format!("{flag}: too many values"),
            }
        }),
        ErrorKind::UnknownArgument => arg().map(|given| {
            let suggestion = match err.get(ContextKind::SuggestedArg) {
                Some(ContextValue::String(s)) => format!("did you mean {s}? "),
                _ => String::new(),
            };
            if given.starts_with('-') {
                format!("{given}: not a flag of `{path}` ({suggestion}{see})")
            } else {
                format!("'{given}': unexpected argument of `{path}` ({suggestion}{see})")
            }
        }),
        ErrorKind::InvalidSubcommand => match err.get(ContextKind::InvalidSubcommand) {
            Some(ContextValue::String(name)) => {
                let suggestion = match err.get(ContextKind::SuggestedSubcommand) {
                    Some(ContextValue::Strings(s)) if !s.is_empty() => {
                        format!("did you mean '{}'? ", s[0])
                    }
                    _ => String::new(),
                };
                Some(format!(
                    "'{name}' is not a command ({suggestion}see `elastoss help`)"
                ))
            }
            _ => None,
        },
        ErrorKind::MissingRequiredArgument => match err.get(ContextKind::InvalidArg) {
            Some(ContextValue::Strings(missing)) if !missing.is_empty() => {
                let flags: Vec<String> = missing.iter().map(|m| flags_in(m)).collect();
                let always = missing.len() == 1
                    && command
                        .get_arguments()
                        .any(|a| a.is_required_set() && names(a).contains(&flags[0]));
                Some(if always {
                    format!("{}: required by `{path}`", flags[0])
                } else {
                    format!(
                        "{}: required with the flags given ({see})",
                        flags.join(", ")
                    )
                })
            }
            _ => None,
        },
        ErrorKind::ArgumentConflict => {
            arg().map(|flag| match flag_of(err.get(ContextKind::PriorArg)) {
                Some(prior) if prior == flag => format!("{flag}: given more than once"),
                Some(prior) => format!("{flag}: cannot be used with {prior}"),
                None => format!("{flag}: cannot be used with the other flags given"),
            })
        }
        _ => None,
    };
    line.unwrap_or_else(|| first_line(err))
}

/// How clap names `arg` in its errors: "--tau", or "<SHELL>" for a positional.
fn names(arg: &clap::Arg) -> Vec<String> {
    let mut names: Vec<String> = arg
        .get_long()
        .map(|l| format!("--{l}"))
        .into_iter()
        .collect();
    if arg.is_positional() {
        names.extend(
            arg.get_value_names()
                .unwrap_or_default()
                .iter()
                .map(|n| format!("<{n}>")),
        );
        names.push(format!("<{}>", arg.get_id().as_str().to_uppercase()));
    }
    names
}

/// "--tau" of clap's "--tau <A1,...>"; the name alone of a positional "<SHARD.csv>...".
fn flag_of(value: Option<&ContextValue>) -> Option<String> {
    match value {
        Some(ContextValue::String(s)) => Some(flags_in(s)),
        Some(ContextValue::Strings(s)) if !s.is_empty() => Some(flags_in(&s[0])),
        _ => None,
    }
}

/// The flags named in one of clap's argument descriptions: "--tau <TAU>" is "--tau",
/// "<--tau <TAU>|--target <X,Y>>" (a group) is "--tau or --target".
fn flags_in(text: &str) -> String {
    let flags: Vec<&str> = text
        .split(['<', '>', '|', ' '])
        .filter(|t| t.starts_with("--"))
        .collect();
    match flags.as_slice() {
        [] => text.trim_end_matches("...").to_string(),
        [one] => one.to_string(),
        many => many.join(" or "),
    }
}

/// Clap's own message, first line, without "error: ".
fn first_line(err: &clap::Error) -> String {
    let rendered = err.render().to_string();
    let line = rendered.lines().next().unwrap_or("bad arguments");
    line.strip_prefix("error: ").unwrap_or(line).to_string()
}
