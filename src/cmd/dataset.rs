//! `elastoss dataset`: the grid of throws, resumable, one shard of it or all.

use super::args::{ForceArg, JsonArg, ScenarioArg, ThreadsArg};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::dataset::{self, GenerateOptions, Shard};
use std::path::PathBuf;

/// The paper's levels, as `--levels` shows them.
pub const PAPER_LEVELS: &str = "0.5,0.3,0.1,-0.1,-0.3,-0.5";

/// Simulate the grid of throws: every combination of the levels in the six actuation values
///
/// Rows are appended to D.csv.partial in grid order, so an interruption (Ctrl-C, a kill)
/// leaves a prefix that --resume continues to the same bytes; D.csv and its sidecar
/// D.csv.json appear when complete.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// The dataset to write (CSV, with the sidecar D.csv.json)
    #[arg(long, value_name = "D.csv")]
    pub out: PathBuf,
    #[arg(long, value_name = "L1,L2,...", default_value = PAPER_LEVELS,
          allow_hyphen_values = true, value_parser = parse::levels,
          help = format!("Grid levels of every actuation value (levels^6 throws; at most {} levels)",
                         dataset::MAX_LEVELS))]
    pub levels: parse::Levels,
    /// Compute only part K of N of the grid (counted from 0; whole groups of mirror images, so
    /// the parts throw no more than one machine does), for `elastoss merge`
    #[arg(long, value_name = "K/N", value_parser = parse::shard)]
    pub shard: Option<Shard>,
    /// Continue the interrupted run that left D.csv.partial
    #[arg(long)]
    pub resume: bool,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub force: ForceArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("levels", "--levels"),
    ("shard", "--shard"),
    ("resume", "--resume"),
    ("threads", "--threads"),
];

pub fn run(args: Args) -> Outcome {
    // Never over the scenario file read (whether the dataset may be replaced is the
    // library's check, which knows a finished run of the same job).
    let inputs: Vec<&std::path::Path> = args.scenario.file().into_iter().collect();
    elastoss::files::check_output(&args.out, &inputs, elastoss::files::Product::Quick, true)
        .map_err(|e| Failure::usage("--out", e))?;
    let scenario = args.scenario.load()?;
    let options = GenerateOptions {
        replace: args.force.force,
        out: args.out,
        levels: args.levels.0,
        shard: args.shard,
        resume: args.resume,
        threads: args.threads.count(),
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let report = dataset::generate(&scenario, &options, elastoss::interrupt::stop_flag())
        .map_err(|e| Failure::forceable(e, ""))?;
    if args.output.json {
        return output::json(&serde_json::json!({
            "rows": report.rows,
            "seconds": report.seconds,
            "path": report.path,
            "computed": report.computed,
            "thrown": report.thrown,
        }));
    }
    outln!(
        "{} rows in {} ({} computed now, {} of them thrown, the others mirrored) in {:.1} s",
        report.rows,
        report.path.display(),
        report.computed,
        report.thrown,
        report.seconds
    );
    Ok(())
}
