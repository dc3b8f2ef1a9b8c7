//! The `elastoss` command line. The commands are in `src/cmd` (clap definitions, one module
//! per subcommand); the work is the library's.

mod cmd;

fn main() -> std::process::ExitCode {
    cmd::main()
}
