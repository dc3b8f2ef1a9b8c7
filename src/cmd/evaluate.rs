//! `elastoss evaluate`: the paper's Table 2 over random reachable goals.

use super::args::{
    check_quick_output, ArmArg, InverseSource, JsonArg, ModelArg, SearchArgs, ThreadsArg,
};
use super::failure::{Failure, Fields, Outcome};
use super::solve::reachable_region;
use super::{output, parse};
use elastoss::dataset::Dataset;
use elastoss::files::{check_output, Product};
use elastoss::solve::aim::Thrower;
use elastoss::solve::evaluate::{table_2, write_figures, EvaluateOptions};
use elastoss::Error;
use std::path::PathBuf;

/// The paper's Table 2: goals drawn uniformly over the reachable workspace, each solved on the
/// model and thrown, errors by category (A: r < d/2, B: d/2 <= r < d, C: r >= d)
///
/// Each goal's search starts at the centre of the box (cold); with --inverse two more rows:
/// the inverse's answer alone, and the search warm-started from it.
#[derive(clap::Args, Debug)]
#[command(mut_arg("seed", |a| a.help("Seeds the goals drawn and their searches")))]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArg,
    #[command(flatten)]
    pub scenario: ArmArg,
    /// The dataset whose landings bound the reachable workspace [default: the workspace the
    /// model file records]
    #[arg(long, value_name = "D.csv")]
    pub data: Option<PathBuf>,
    #[arg(long, value_name = "N", default_value_t = EvaluateOptions::default().goals,
          value_parser = parse::number::<usize>,
          help = format!("Goals drawn (1 to {})", elastoss::solve::evaluate::MAX_GOALS))]
    pub goals: usize,
    #[command(flatten)]
    pub search: SearchArgs,
    /// Refine each throw on the simulator (the table then gives the refined errors, and the
    /// open-loop ones beside them)
    #[arg(long)]
    pub refine: bool,
    /// Also evaluate this amortised inverse (a file, or `shipped`): alone, and as the
    /// search's warm start
    #[arg(long, value_name = "PATH|shipped", value_parser = InverseSource::parse)]
    pub inverse: Option<InverseSource>,
    /// Write DIR/evaluation.json (every goal) and the figures (Figure 7, error histograms,
    /// solve times); also times 200 targets past the workspace's rim
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[("goals", "--goals"), ("threads", "--threads")];

pub fn run(args: Args) -> Outcome {
    if let Some(dir) = &args.report {
        // The report's folder holds quick products: never an input, never a non-folder.
        let read = args.model.files();
        let sidecar = args.data.as_deref().map(elastoss::dataset::sidecar_path);
        let mut inputs: Vec<&std::path::Path> = read.iter().map(PathBuf::as_path).collect();
        inputs.extend(args.data.as_deref());
        inputs.extend(sidecar.as_deref());
        inputs.extend(args.scenario.file());
        if let Some(InverseSource::File(path)) = &args.inverse {
            inputs.push(path);
        }
        check_output(dir, &inputs, Product::Folder, true)
            .map_err(|e| Failure::usage("--report", e))?;
        check_quick_output(&dir.join("evaluation.json"), &inputs, "--report")?;
    }
    let data = args.data.as_deref().map(Dataset::load).transpose()?;
    let model = args.model.open(data.as_ref())?;
    let scenario = args.scenario.for_model(&model, data.as_ref())?;
    let region = reachable_region(data.as_ref(), &model)?;
    let inverse = args.inverse.as_ref().map(InverseSource::load).transpose()?;
    let options = EvaluateOptions {
        goals: args.goals,
        // The seed draws the goals and seeds their searches.
        seed: args.search.seed,
        refine: args.refine,
        threads: args.threads.count(),
        solve: args.search.options(),
        // The report times clicks past the rim too.
        rim_targets: if args.report.is_some() { 200 } else { 0 },
        ..EvaluateOptions::default()
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let thrower = Thrower::new(scenario, model, inverse, Some(region))?;
    let evaluation =
        elastoss::solve::evaluate::evaluate(&thrower, &options, elastoss::interrupt::stop_flag())?;
    if let Some(dir) = &args.report {
        let json = serde_json::to_string_pretty(&evaluation).expect("an evaluation serialises");
        std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
        elastoss::files::write_atomically(&dir.join("evaluation.json"), json.as_bytes())?;
        write_figures(&evaluation, dir)?;
    }
    if args.output.json {
        let mut json = serde_json::json!({
            "d_m": evaluation.d_m,
            "categories": evaluation.categories,
            "solve_ms_median": evaluation.solve_ms_median,
            "solve_ms_max": evaluation.solve_ms_max,
        });
        if let Some(refined) = &evaluation.refined_categories {
            json["open_loop_categories"] = json["categories"].clone();
            json["categories"] = serde_json::to_value(refined).expect("stats serialise");
        }
        if let Some(inverse) = &evaluation.inverse {
            json["inverse"] = serde_json::to_value(inverse).expect("stats serialise");
        }
        if let Some(rim) = &evaluation.rim {
            json["rim"] = serde_json::to_value(rim).expect("stats serialise");
        }
        return output::json(&json);
    }
    outln!(
        "d = {:.4} m, {} goals, median solve {:.3} ms (max {:.2} ms)",
        evaluation.d_m,
        evaluation.goals.len(),
        evaluation.solve_ms_median,
        evaluation.solve_ms_max
    );
    output::text(&table_2("open loop", &evaluation.categories))?;
    if let Some(refined) = &evaluation.refined_categories {
        output::text(&table_2("refined on the simulator", refined))?;
    }
    if let Some(inverse) = &evaluation.inverse {
        output::text(&table_2(
            &format!(
                "inverse model alone (median {:.4} ms per goal)",
                inverse.inverse_ms_median
            ),
            &inverse.categories,
        ))?;
        output::text(&table_2(
            &format!(
                "Basin-Hopping warm-started by the inverse (median solve {:.3} ms, max {:.2} ms; median evaluations {} warm vs {} cold)",
                inverse.warm_solve_ms_median,
                inverse.warm_solve_ms_max,
                inverse.warm_evaluations_median,
                inverse.cold_evaluations_median
            ),
            &inverse.warm_categories,
        ))?;
    }
    if let Some(rim) = &evaluation.rim {
        outln!(
            "{} targets past the rim (square of {:.2} m): solve median {:.2} ms, max {:.2} ms; moved {:.3} m (median) to the nearest reachable point; error mean {:.3} mm, max {:.3} mm",
            rim.targets,
            rim.square_m,
            rim.solve_ms_median,
            rim.solve_ms_max,
            rim.moved_m_median,
            rim.error_mm_mean,
            rim.error_mm_max
        );
    }
    Ok(())
}
