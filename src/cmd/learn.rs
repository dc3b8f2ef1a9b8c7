//! `elastoss learn`: a thrower for an arm (dataset, model, inverse, check) in one resumable
//! run.

use super::args::{JsonArg, ScenarioArg, ThreadsArg};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::learn::{learn, LearnOptions};
use elastoss::solve::evaluate::MAX_GOALS;
use std::path::PathBuf;

/// Learn a thrower for an arm: its grid of throws, the amortised inverse, throws aimed over the
/// workspace with a pilot model, the direct model on both and a check on fresh goals, written
/// to DIR (DIR/model.json is the thrower, for --model)
///
/// Resumable like `reproduce`: the same command again reuses what is done. A folder holding
/// another arm's thrower is refused unless --force.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// The thrower's folder
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[arg(long, value_name = "L1,L2,...", allow_hyphen_values = true,
          value_parser = parse::levels,
          help = format!("Grid levels of every actuation value, at most {} [default: the \
                          paper's levels scaled to the arm's tau bound]",
                         elastoss::dataset::MAX_LEVELS))]
    pub levels: Option<parse::Levels>,
    // Checked here: the library's check comes after the grid and the training.
    #[arg(long, value_name = "N",
          value_parser = parse::count_up_to(MAX_GOALS, "each goal is solved, thrown and kept in memory"),
          help = format!("Goals of the check (Table 2 on this arm, open loop and refined), 1 to \
                          {MAX_GOALS} [default: 300]"))]
    pub goals: Option<usize>,
    /// Seeds the split, the training, the check's goals and the searches [default: 1]
    #[arg(long, value_name = "S", value_parser = parse::number::<u64>)]
    pub seed: Option<u64>,
    #[arg(long, value_name = "K", value_parser = parse::at_least_one,
          help = format!("Networks averaged into the direct model, at most {} [default: 4]",
                         elastoss::model::MAX_MEMBERS))]
    pub members: Option<usize>,
    #[arg(long, value_name = "N", value_parser = parse::number::<usize>,
          help = format!("Epochs at most of the direct model's and the inverse's training, 1 to \
                          {} [default: 2500]", elastoss::model::MAX_EPOCHS))]
    pub max_epochs: Option<usize>,
    /// Early-stopping patience in epochs [default: 100]
    #[arg(long, value_name = "N", value_parser = parse::number::<usize>)]
    pub patience: Option<usize>,
    /// Run the paper's 12-configuration sweep first and train the ensemble of its best
    #[arg(long)]
    pub sweep: bool,
    /// Also train the release model (DIR/release.json, the direct model's configuration) for
    /// targets off the ground: points at heights, boxes, walls, moving targets
    #[arg(long)]
    pub release: bool,
    #[arg(long, value_name = "N",
          value_parser = parse::at_most(elastoss::learn::MAX_AIMED_THROWS, "each is kept in memory"),
          help = format!("Throws at a pilot model's solutions for goals over the workspace \
                          (half of them in the paper's category A, a quarter each in B and C), \
                          trained on with the grid (the model then knows the arm where the \
                          searches solve); a quarter are thrown, the others their mirror \
                          images; 0 to {}; 0: the grid alone, as the paper [default: {}]",
                         elastoss::learn::MAX_AIMED_THROWS, elastoss::learn::AIMED_THROWS))]
    pub aimed_throws: Option<usize>,
    /// Only continue an earlier run in DIR (refused when there is none)
    #[arg(long)]
    pub resume: bool,
    /// Replace a thrower of another arm, or another grid, found in DIR
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("levels", "--levels"),
    ("goals", "--goals"),
    ("members", "--members"),
    ("max_epochs", "--max-epochs"),
    ("patience", "--patience"),
    ("aimed throws", "--aimed-throws"),
    ("threads", "--threads"),
];

pub fn run(args: Args) -> Outcome {
    let scenario = args.scenario.load()?;
    let mut options = LearnOptions::new(&scenario, args.out, args.threads.count());
    if let Some(levels) = args.levels {
        options.levels = levels.0;
    }
    options.check_goals = args.goals.unwrap_or(options.check_goals);
    options.seed = args.seed.unwrap_or(options.seed);
    options.config.members = args.members.unwrap_or(options.config.members);
    options.config.max_epochs = args.max_epochs.unwrap_or(options.config.max_epochs);
    options.config.patience = args.patience.unwrap_or(options.config.patience);
    options.sweep = args.sweep;
    options.release = args.release;
    options.aimed_throws = args.aimed_throws.unwrap_or(options.aimed_throws);
    options.resume = args.resume;
    options.force = args.force;
    // The grid's limits before the folder is claimed (the library checks them at its dataset
    // stage, after writing DIR/arm.json).
    elastoss::dataset::Grid::new(options.levels.clone(), scenario.actuation.tau_bound)?;
    elastoss::interrupt::install_ctrl_c_handler();
    let report = learn(&scenario, &options, elastoss::interrupt::stop_flag())
        .map_err(|e| Failure::forceable(e, ""))?;
    if args.output.json {
        let stages: serde_json::Map<String, serde_json::Value> = report
            .stages
            .iter()
            .map(|s| {
                (
                    s.name.clone(),
                    serde_json::json!({"seconds": s.seconds, "reused": s.reused, "what": s.what}),
                )
            })
            .collect();
        return output::json(&serde_json::json!({
            "dir": report.dir,
            "model": report.model,
            "inverse": report.inverse,
            "seconds": report.seconds,
            "stages": stages,
            "d_m": report.d_m,
            "aimed_throws": report.aimed_throws,
            "open_loop_categories": report.open_loop_categories,
            "categories": report.refined_categories,
        }));
    }
    for s in &report.stages {
        let how = if s.reused { "reused" } else { "computed" };
        outln!("{:<10} {:>9.1} s  {how:<8}  {}", s.name, s.seconds, s.what);
    }
    let (open, refined) = (
        report.open_loop_categories["all"],
        report.refined_categories["all"],
    );
    outln!(
        "check on {} goals: open loop mean {:.3} mm ({:.4} % of d), max {:.3} mm ({:.4} %); refined max {:.4} mm ({:.5} %)",
        report.check_goals,
        open.mean_mm,
        open.mean_percent,
        open.max_mm,
        open.max_percent,
        refined.max_mm,
        refined.max_percent
    );
    outln!(
        "thrower written to {} ({:.1} s); report {}",
        report.model.display(),
        report.seconds,
        report.dir.join("report.md").display()
    );
    Ok(())
}
