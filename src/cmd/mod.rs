//! The command line: clap definitions, one module per subcommand, each with an `Args` struct
//! (its doc comments are the help) and a `run` that calls the library. Flag groups shared by
//! several commands are in [`args`], value parsers in [`parse`], the one-line errors and
//! exit codes in [`failure`], stdout in [`output`].
//!
//! Paths inside start with `crate::cmd` or `super`, so that tests/cli.rs can include this
//! module tree as it is and derive its checks from the same definitions.

/// `println!` for the commands: a closed stdout ends the command quietly, where `println!`
/// would panic.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cmd::output::line(format_args!($($arg)*))?
    };
}

pub mod args;
pub mod failure;
pub mod output;
pub mod parse;

pub mod completions;
pub mod dataset;
pub mod evaluate;
pub mod identify;
pub mod learn;
pub mod merge;
pub mod reproduce;
pub mod solve;
pub mod throw;
pub mod train;
pub mod workspace;

#[cfg(feature = "workbench")]
pub mod app;
#[cfg(feature = "recording")]
pub mod record;
#[cfg(feature = "video")]
pub mod video;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use failure::{Failure, Outcome};
use std::ffi::OsString;
use std::process::ExitCode;

const AFTER_HELP: &str = "\
Every command prints its result as one JSON object on stdout with --json; progress and logs \
go to stderr. --scenario takes a scenario file, or `paper` for the embedded preset of the \
paper's arm; --model a model file (default: the shipped model, trained for the paper's arm). \
A model knows the arm it was trained for: the commands that throw with one use that arm, and \
`elastoss learn` makes a thrower for another. Bad input gets one line naming the flag and \
exit code 2, a failure exit code 1, Ctrl-C exit code 130.

`elastoss help CMD` or `elastoss CMD --help` for a command's flags.";

/// elastoss: a soft arm (Cosserat rod) that learns to throw
#[derive(Parser, Debug)]
#[command(name = "elastoss", version, after_help = AFTER_HELP, max_term_width = 100)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands (those of features left out of the build are absent).
#[derive(Subcommand, Debug)]
pub enum Command {
    #[cfg(feature = "workbench")]
    App(app::Args),
    Throw(throw::Args),
    Dataset(dataset::Args),
    Merge(merge::Args),
    Workspace(workspace::Args),
    Train(train::Args),
    Solve(solve::Args),
    Evaluate(evaluate::Args),
    #[cfg(feature = "recording")]
    Record(record::Args),
    Reproduce(reproduce::Args),
    Learn(learn::Args),
    Identify(identify::Args),
    #[cfg(feature = "video")]
    Video(video::Args),
    Completions(completions::Args),
}

/// Parses the arguments, runs the command and prints its failure in one line.
pub fn main() -> ExitCode {
    let argv: Vec<OsString> = std::env::args_os().collect();
    let outcome = match parse(&argv) {
        Ok(Some(command)) => run(command),
        Ok(None) => Ok(()),
        Err(failure) => Err(failure),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            if let Some(message) = failure.message() {
                eprintln!("elastoss: {message}");
            }
            ExitCode::from(failure.code())
        }
    }
}

/// The command to run; `None` when clap printed what was asked (help, version).
pub fn parse(argv: &[OsString]) -> Result<Option<Command>, Failure> {
    let cli = Cli::command();
    match cli.clone().try_get_matches_from(argv) {
        Ok(matches) => {
            let parsed = Cli::from_arg_matches(&matches).map_err(|e| usage(&e, &cli, argv))?;
            match parsed.command {
                Some(command) => Ok(Some(command)),
                None => default_command(),
            }
        }
        // --help, help CMD, --version: on stdout, exit 0.
        Err(e) if !e.use_stderr() => {
            output::text(&e.render().to_string())?;
            Ok(None)
        }
        Err(e) => Err(usage(&e, &cli, argv)),
    }
}

/// Plain `elastoss`: the workbench, when it is built in.
fn default_command() -> Result<Option<Command>, Failure> {
    #[cfg(feature = "workbench")]
    {
        let app = Cli::try_parse_from(["elastoss", "app"]).expect("`elastoss app` parses");
        Ok(app.command)
    }
    #[cfg(not(feature = "workbench"))]
    {
        Err(Failure::Usage(
            "a command is needed (see `elastoss help`)".to_string(),
        ))
    }
}

/// A parse error as one line, about the subcommand the arguments name.
fn usage(err: &clap::Error, cli: &clap::Command, argv: &[OsString]) -> Failure {
    let sub = argv
        .iter()
        .skip(1)
        .filter_map(|a| a.to_str())
        .find_map(|a| cli.find_subcommand(a));
    let line = match sub {
        Some(sub) => failure::clap_line(err, sub, &format!("elastoss {}", sub.get_name())),
        None => failure::clap_line(err, cli, "elastoss"),
    };
    Failure::Usage(line)
}

/// Runs a command; the library's errors are reworded with its flags.
pub fn run(command: Command) -> Outcome {
    match command {
        #[cfg(feature = "workbench")]
        Command::App(args) => app::run(args).map_err(|f| f.reworded(app::FIELDS)),
        Command::Throw(args) => throw::run(args).map_err(|f| f.reworded(throw::FIELDS)),
        Command::Dataset(args) => dataset::run(args).map_err(|f| f.reworded(dataset::FIELDS)),
        Command::Merge(args) => merge::run(args),
        Command::Workspace(args) => workspace::run(args),
        Command::Train(args) => train::run(args).map_err(|f| f.reworded(train::FIELDS)),
        Command::Solve(args) => solve::run(args).map_err(|f| f.reworded(solve::FIELDS)),
        Command::Evaluate(args) => evaluate::run(args).map_err(|f| f.reworded(evaluate::FIELDS)),
        #[cfg(feature = "recording")]
        Command::Record(args) => record::run(args).map_err(|f| f.reworded(record::FIELDS)),
        Command::Reproduce(args) => reproduce::run(args).map_err(|f| f.reworded(reproduce::FIELDS)),
        Command::Learn(args) => learn::run(args).map_err(|f| f.reworded(learn::FIELDS)),
        Command::Identify(args) => identify::run(args).map_err(|f| f.reworded(identify::FIELDS)),
        #[cfg(feature = "video")]
        Command::Video(args) => video::run(args).map_err(|f| f.reworded(video::FIELDS)),
        Command::Completions(args) => completions::run(args),
    }
}
