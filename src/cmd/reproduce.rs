//! `elastoss reproduce`: the paper's experiment end to end, resumable stage by stage.

use super::args::{JsonArg, ScenarioArg, ThreadsArg};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::reproduce::{reproduce, ReproduceOptions};
use std::path::PathBuf;

/// Run the paper's experiment end to end and write DIR/report.md: the dataset, the
/// workspace, the sweep, the ensemble, the inverse and Table 2
///
/// Finished stages are kept in DIR/manifest.json with checksums: the same command again
/// reuses every stage whose inputs and outputs are unchanged, and an interrupted run resumes.
/// The defaults are the paper's experiment (about 4 minutes on 2 cores on a quiet day);
/// --quick is a minute's version for trying it out (its numbers are not the paper's
/// experiment).
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// The run's folder [default: reproduce, or reproduce-quick with --quick]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// 3 levels (729 throws), at most 1000 epochs with patience 50, 300 goals, 2 members
    #[arg(long)]
    pub quick: bool,
    #[arg(long, value_name = "L1,L2,...", allow_hyphen_values = true,
          value_parser = parse::levels,
          help = format!("Grid levels of every actuation value, at most {} [default: \
                          0.5,0.3,0.1,-0.1,-0.3,-0.5; with --quick 0.5,0,-0.5]",
                         elastoss::dataset::MAX_LEVELS))]
    pub levels: Option<parse::Levels>,
    #[arg(long, value_name = "N", value_parser = parse::number::<usize>,
          help = format!("Epochs at most per configuration, 1 to {} [default: 2500; with \
                          --quick 1000]", elastoss::model::MAX_EPOCHS))]
    pub max_epochs: Option<usize>,
    /// Early-stopping patience in epochs [default: 100; with --quick 50]
    #[arg(long, value_name = "N", value_parser = parse::number::<usize>)]
    pub patience: Option<usize>,
    #[arg(long, value_name = "N", value_parser = parse::number::<usize>,
          help = format!("Goals of Table 2, 1 to {} [default: 1502; with --quick 300]",
                         elastoss::solve::evaluate::MAX_GOALS))]
    pub goals: Option<usize>,
    /// Seeds the split, the training, the goals and the searches [default: 1]
    #[arg(long, value_name = "S", value_parser = parse::number::<u64>)]
    pub seed: Option<u64>,
    #[arg(long, value_name = "K", value_parser = parse::at_least_one,
          help = format!("Networks averaged into the final model (1: the sweep's best alone), \
                          at most {} [default: 8; with --quick 2]", elastoss::model::MAX_MEMBERS))]
    pub members: Option<usize>,
    #[command(flatten)]
    pub threads: ThreadsArg,
    /// Use a folder that holds other files (not an earlier run of `reproduce`)
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("levels", "--levels"),
    ("max_epochs", "--max-epochs"),
    ("patience", "--patience"),
    ("goals", "--goals"),
    ("members", "--members"),
    ("threads", "--threads"),
];

pub fn run(args: Args) -> Outcome {
    let scenario = args.scenario.load()?;
    let out = args.out.clone().unwrap_or_else(|| {
        if args.quick {
            "reproduce-quick"
        } else {
            "reproduce"
        }
        .into()
    });
    // An earlier run's folder resumes; a folder of other files is not taken over.
    if !out.join("manifest.json").exists() {
        elastoss::files::check_output(&out, &[], elastoss::files::Product::Folder, args.force)
            .map_err(|e| {
                if e.kind() == elastoss::ErrorKind::Exists {
                    Failure::Library(elastoss::Error::of_kind(
                        e.kind(),
                        format!(
                            "--out: {e} (not an earlier run of reproduce; pass --force to use it)"
                        ),
                    ))
                } else {
                    Failure::usage("--out", e)
                }
            })?;
    }
    let threads = args.threads.count();
    let defaults = if args.quick {
        ReproduceOptions::quick(out, threads)
    } else {
        ReproduceOptions::full(out, threads)
    };
    let options = ReproduceOptions {
        levels: args.levels.map_or(defaults.levels.clone(), |l| l.0),
        max_epochs: args.max_epochs.unwrap_or(defaults.max_epochs),
        patience: args.patience.unwrap_or(defaults.patience),
        goals: args.goals.unwrap_or(defaults.goals),
        seed: args.seed.unwrap_or(defaults.seed),
        members: args.members.unwrap_or(defaults.members),
        ..defaults
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let report = reproduce(&scenario, &options, elastoss::interrupt::stop_flag())?;
    let path = options.out.join("report.md");
    if args.output.json {
        return output::json(&serde_json::json!({
            "report": path,
            "seconds": report.total_seconds,
            "stages": report.stages,
        }));
    }
    for s in &report.stages {
        let how = if s.reused { "reused" } else { "computed" };
        outln!("{:<10} {:>9.1} s  {how:<8}  {}", s.name, s.seconds, s.what);
    }
    outln!(
        "report written to {} ({:.1} s)",
        path.display(),
        report.total_seconds
    );
    Ok(())
}
