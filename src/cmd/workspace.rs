//! `elastoss workspace`: the dataset's workspace statistics and the paper's Figure 3c.

use super::args::{check_quick_output, JsonArg};
use super::failure::Outcome;
use super::output;
use elastoss::dataset::{workspace, Dataset};
use std::path::PathBuf;

/// Workspace statistics of a dataset (d, farthest landing, the arm's reach, the growth) and
/// Figure 3c as a PNG
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The dataset
    #[arg(long, value_name = "D.csv")]
    pub data: PathBuf,
    /// Where to write Figure 3c [default: D.workspace.png beside the dataset]
    #[arg(long, value_name = "F.png")]
    pub figure: Option<PathBuf>,
    #[command(flatten)]
    pub output: JsonArg,
}

pub fn run(args: Args) -> Outcome {
    let figure = args
        .figure
        .unwrap_or_else(|| args.data.with_extension("workspace.png"));
    let sidecar = elastoss::dataset::sidecar_path(&args.data);
    check_quick_output(&figure, &[&args.data, &sidecar], "--figure")?;
    let data = Dataset::load(&args.data)?;
    let stats = workspace::workspace_stats(&data)?;
    workspace::workspace_figure(&data, &stats, &figure)?;
    if args.output.json {
        let mut json = serde_json::to_value(stats).expect("stats serialise");
        json["figure"] = serde_json::json!(figure);
        return output::json(&json);
    }
    outln!("rows                          {}", stats.rows);
    outln!(
        "d (half side of the square)   {:.4} m   (paper: {} m)",
        stats.d_m,
        workspace::PAPER_D_M
    );
    outln!(
        "farthest landing (diagonal)   {:.4} m   (paper: {} m)",
        stats.farthest_landing_m,
        workspace::PAPER_FARTHEST_LANDING_M
    );
    outln!(
        "arm's own reach (diagonal)    {:.4} m   (paper: {} m)",
        stats.reach_m,
        workspace::PAPER_REACH_M
    );
    outln!(
        "workspace growth              {:.1} %   (paper: ~{} %)",
        stats.growth_percent,
        workspace::PAPER_GROWTH_PERCENT
    );
    outln!(
        "farthest landing from base    {:.4} m",
        stats.farthest_landing_from_base_m
    );
    outln!(
        "arm's reach from base         {:.4} m",
        stats.reach_from_base_m
    );
    Ok(())
}
