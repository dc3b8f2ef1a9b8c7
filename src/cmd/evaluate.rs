//! `elastoss evaluate`: the paper's Table 2 over random reachable goals.

use super::args::{
    check_quick_output, ArmArg, InverseSource, JsonArg, ModelArg, SearchArgs, ThreadsArg,
};
use super::failure::{Failure, Fields, Outcome};
use super::solve::reachable_region;
use super::{output, parse};
use elastoss::dataset::Dataset;
use elastoss::files::{check_output, Product};
use elastoss::model::dataset_region_at;
use elastoss::plot::Series;
use elastoss::solve::aim::Thrower;
use elastoss::solve::anywhere::{
    evaluate_boxes, evaluate_targets, BoxEvaluation, BoxOptions, GoalKind,
};
use elastoss::solve::evaluate::{table_2, write_figures, EvaluateOptions};
use elastoss::solve::real_arm::{evaluate_real_arm, CurvePoint, RealArmEvaluation, RealArmOptions};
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
    /// Table 2 at this height instead of the ground: goals where the object comes down through
    /// z (metres), d and categories of the region there; through the release model
    #[arg(long, value_name = "Z", allow_hyphen_values = true, value_parser = parse::finite,
          conflicts_with_all = ["boxes", "target_speed", "inverse"])]
    pub target_height: Option<f64>,
    /// Table 2 for targets on the ground moving at this speed (m/s, random directions), met
    /// where they are at the landing; through the release model
    #[arg(long, value_name = "V", value_parser = parse::non_negative,
          conflicts_with_all = ["boxes", "inverse"])]
    pub target_speed: Option<f64>,
    /// Drop into N random reachable open boxes instead (square, --box-size wide, --box-wall
    /// high, floors at --box-floor): hits, and the reasons of the misses
    #[arg(long, value_name = "N", value_parser = parse::number::<usize>, conflicts_with = "inverse")]
    pub boxes: Option<usize>,
    /// With --boxes: the boxes' side, in metres
    #[arg(long, value_name = "S", default_value_t = 0.14, value_parser = parse::positive, requires = "boxes")]
    pub box_size: f64,
    /// With --boxes: the height of the boxes' walls, in metres
    #[arg(long, value_name = "H", default_value_t = 0.10, value_parser = parse::positive, requires = "boxes")]
    pub box_wall: f64,
    /// With --boxes: the height of the boxes' floors [default: the ground]
    #[arg(long, value_name = "Z", allow_hyphen_values = true, value_parser = parse::finite, requires = "boxes")]
    pub box_floor: Option<f64>,
    /// The release model for targets off the ground [default: release.json beside the model;
    /// with the shipped model, the shipped one]
    #[arg(long, value_name = "R.json")]
    pub release_model: Option<PathBuf>,
    /// The arm actually thrown, a scenario file standing in for hardware (never read by the
    /// solver): --observe throws are observed on it, the arm identified from them, then Table
    /// 2 on fresh goals it reaches (landings of random actuations on it), each solved on the
    /// model and corrected on the identified arm before it is thrown; with the learning curve
    #[arg(long, value_name = "R.json",
          conflicts_with_all = ["boxes", "target_height", "target_speed", "inverse", "data"])]
    pub real_arm: Option<PathBuf>,
    /// With --real-arm: the throws observed before the table
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = parse::number::<usize>,
          requires = "real_arm")]
    pub observe: usize,
    /// With --real-arm: the parameters identified, from stiffness, damping, torque and release
    /// [default: all four]
    #[arg(long, value_name = "P1,P2,...", value_delimiter = ',', requires = "real_arm",
          value_parser = super::identify::parameter)]
    pub fit: Vec<elastoss::identify::Parameter>,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("goals", "--goals"),
    ("threads", "--threads"),
    ("release model", "--release-model"),
    ("box", "--boxes"),
    ("box size", "--box-size"),
    ("target", "--target-height"),
    ("real arm", "--real-arm"),
    ("observations", "--observe"),
    ("parameters", "--fit"),
];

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
        inputs.extend(args.release_model.as_deref());
        check_output(dir, &inputs, Product::Folder, true)
            .map_err(|e| Failure::usage("--report", e))?;
        inputs.extend(args.real_arm.as_deref());
        let written: &[&str] = if args.boxes.is_some() {
            &["boxes.json", "boxes.png", "box_clearance.png"]
        } else if args.real_arm.is_some() {
            &["real_arm.json", "learning_curve.png"]
        } else {
            &["evaluation.json"]
        };
        for name in written {
            check_quick_output(&dir.join(name), &inputs, "--report")?;
        }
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
    let off_ground =
        args.target_height.is_some() || args.target_speed.is_some() || args.boxes.is_some();
    let release = match off_ground {
        true => Some(args.model.release(
            args.release_model.as_deref(),
            &model,
            "goals off the ground",
        )?),
        false => None,
    };
    let mut thrower = Thrower::new(scenario, model, inverse, Some(region))?;
    if let Some(release) = release {
        thrower = thrower.with_release(release);
    }
    if let Some(data) = &data {
        // The dataset's own release states give the regions at the heights exactly.
        let heights = [
            args.target_height,
            args.boxes
                .map(|_| args.box_floor.unwrap_or(thrower.scenario.ground_z_m)),
            args.boxes
                .map(|_| args.box_floor.unwrap_or(thrower.scenario.ground_z_m) + args.box_wall),
        ];
        for z in heights.into_iter().flatten() {
            if z != thrower.scenario.ground_z_m {
                let region = dataset_region_at(data, thrower.scenario.gravity_m_s2, z)?;
                thrower.remember_region_at(z, region);
            }
        }
    }
    let stop = elastoss::interrupt::stop_flag();
    if let Some(path) = &args.real_arm {
        let mut parameters = args.fit.clone();
        parameters.sort();
        parameters.dedup();
        let real = RealArmOptions {
            real_arm: elastoss::scenario::Scenario::load(path)?,
            observe: args.observe,
            evaluate: options,
            parameters: if parameters.is_empty() {
                elastoss::identify::Parameter::ALL.to_vec()
            } else {
                parameters
            },
        };
        let evaluation = evaluate_real_arm(&mut thrower, &real, stop)?;
        return real_arm_output(&args, &evaluation);
    }
    if let Some(count) = args.boxes {
        let boxes = BoxOptions {
            boxes: count,
            size_m: args.box_size,
            wall_height_m: args.box_wall,
            floor_z_m: args.box_floor.unwrap_or(thrower.scenario.ground_z_m),
        };
        let evaluation = evaluate_boxes(&thrower, &boxes, &options, stop)?;
        return boxes_output(&args, &evaluation);
    }
    let evaluation = match (args.target_height, args.target_speed) {
        (Some(z), _) => evaluate_targets(&thrower, GoalKind::AtHeight(z), &options, stop)?,
        (None, Some(v)) => evaluate_targets(&thrower, GoalKind::Moving(v), &options, stop)?,
        (None, None) => elastoss::solve::evaluate::evaluate(&thrower, &options, stop)?,
    };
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
        if let Some(z) = args.target_height {
            json["target_height_m"] = serde_json::json!(z);
        }
        if let Some(v) = args.target_speed {
            json["target_speed_m_s"] = serde_json::json!(v);
        }
        return output::json(&json);
    }
    if let Some(z) = args.target_height {
        outln!("goals at z = {z} m (where the object comes down through that height)");
    }
    if let Some(v) = args.target_speed {
        outln!("goals on the ground moving at {v} m/s (met where they are at the landing)");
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

/// `evaluate --real-arm`: the JSON (Table 2's, with the learning curve and what was
/// identified), the report's real_arm.json and learning curve figure, or the tables.
fn real_arm_output(args: &Args, e: &RealArmEvaluation) -> Outcome {
    let mut json = serde_json::to_value(e).expect("an evaluation serialises");
    // Table 2's fields as evaluate gives them: `categories` refined when refined.
    json["categories"] = serde_json::to_value(
        e.refined_categories
            .as_ref()
            .unwrap_or(&e.open_loop_categories),
    )
    .expect("stats serialise");
    if let Some(dir) = &args.report {
        let text = serde_json::to_string_pretty(&json).expect("an evaluation serialises");
        std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
        elastoss::files::write_atomically(&dir.join("real_arm.json"), text.as_bytes())?;
        let series = |label: &str, f: fn(&CurvePoint) -> f64| Series {
            label: label.to_string(),
            points: e
                .learning_curve
                .iter()
                .map(|p| (p.observations as f64, f(p)))
                .collect(),
        };
        elastoss::plot::log_series_figure(
            &dir.join("learning_curve.png"),
            &format!("open loop on '{}', fresh goals", e.real_arm),
            "observed throws",
            "error (% of d)",
            &[
                series("mean", |p| p.mean_percent),
                series("max", |p| p.max_percent),
            ],
        )?;
    }
    if args.output.json {
        return output::json(&json);
    }
    outln!(
        "real arm '{}': {} throws observed, then {} fresh goals it reaches (d = {:.4} m of the model's workspace)",
        e.real_arm,
        e.observe,
        e.open_loop_categories["all"].throws,
        e.d_m
    );
    outln!("learning curve (open loop on the fresh goals, % of d):");
    for p in &e.learning_curve {
        outln!(
            "  {:>4} observed  mean {:.4}  max {:.4}  (fitted: {})",
            p.observations,
            p.mean_percent,
            p.max_percent,
            if p.fitted.is_empty() {
                "nothing, the model's arm".to_string()
            } else {
                p.fitted.join(", ")
            }
        );
    }
    if let Some(fit) = &e.identified {
        outln!(
            "identified from the {} observed throws ({} iterations, {} simulated throws):",
            fit.observations,
            fit.iterations,
            fit.throws
        );
        for line in super::identify::parameter_lines(fit) {
            outln!("{line}");
        }
    }
    for warning in &e.warnings {
        eprintln!("elastoss: warning: {warning}");
    }
    if let Some(c) = &e.identified_check {
        outln!(
            "identified arm vs real arm on the {} fresh actuations: mean {:.3} mm, max {:.3} mm ({:.4} % of d)",
            c.actuations, c.mean_mm, c.max_mm, c.max_percent
        );
    }
    output::text(&table_2(
        "open loop, after the observations",
        &e.open_loop_categories,
    ))?;
    if let Some(refined) = &e.refined_categories {
        output::text(&table_2(
            &format!(
                "refined on the real arm (median {} throws per goal)",
                e.refine_throws_median.unwrap_or(f64::NAN)
            ),
            refined,
        ))?;
    }
    Ok(())
}

/// `evaluate --boxes`: the JSON, the report's boxes.json, or the lines.
fn boxes_output(args: &Args, evaluation: &BoxEvaluation) -> Outcome {
    if let Some(dir) = &args.report {
        let json = serde_json::to_string_pretty(evaluation).expect("an evaluation serialises");
        std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
        elastoss::files::write_atomically(&dir.join("boxes.json"), json.as_bytes())?;
        elastoss::solve::anywhere::write_box_figures(evaluation, dir)?;
    }
    if args.output.json {
        // Every box's throw goes to the report's boxes.json, not to the terminal.
        let mut json = serde_json::to_value(evaluation).expect("an evaluation serialises");
        json.as_object_mut().expect("an object").remove("throws");
        return output::json(&json);
    }
    let e = evaluation;
    outln!(
        "{} boxes of {:.3} m with {:.3} m walls, floors at z = {} m (d there {:.4} m)",
        e.boxes,
        e.box_size_m,
        e.wall_height_m,
        e.floor_z_m,
        e.d_m
    );
    let reasons = |m: &std::collections::BTreeMap<String, usize>| {
        m.iter()
            .map(|(why, n)| format!("{n} {why}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    outln!(
        "open loop: {} hits ({:.2} %){}",
        e.open_loop_hits,
        100.0 * e.open_loop_hits as f64 / e.boxes as f64,
        if e.open_loop_misses.is_empty() {
            String::new()
        } else {
            format!("; misses: {}", reasons(&e.open_loop_misses))
        }
    );
    if let Some(throws) = e.refine_throws_median {
        outln!(
            "refined:   {} hits ({:.2} %), median {throws} refining throws{}",
            e.hits,
            100.0 * e.hits as f64 / e.boxes as f64,
            if e.misses.is_empty() {
                String::new()
            } else {
                format!("; misses: {}", reasons(&e.misses))
            }
        );
    }
    outln!(
        "clearance inside the walls over the hits: min {:.1} mm, median {:.1} mm; median solve {:.2} ms",
        e.clearance_mm_min,
        e.clearance_mm_median,
        e.solve_ms_median
    );
    Ok(())
}
