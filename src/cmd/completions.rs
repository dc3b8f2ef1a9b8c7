//! `elastoss completions`: a shell's completion script, from the command line's definitions.

use super::failure::Outcome;
use super::output;
use clap::CommandFactory;
use clap_complete::Shell;

/// Print the completion script of a shell, e.g. `elastoss completions bash >
/// ~/.local/share/bash-completion/completions/elastoss`
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The shell
    #[arg(value_enum)]
    pub shell: Shell,
}

pub fn run(args: Args) -> Outcome {
    let mut script = Vec::new();
    clap_complete::generate(
        args.shell,
        &mut super::Cli::command(),
        "elastoss",
        &mut script,
    );
    output::bytes(&script)
}
