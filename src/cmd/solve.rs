//! `elastoss solve`: the actuation for a goal, found on the model, then thrown.

use super::args::{ArmArg, JsonArg, ModelArg, OutsideArg, SolverArgs};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::dataset::{workspace::ReachableRegion, Dataset};
use elastoss::files::{check_output, Product};
use elastoss::identify::ObservedArm;
use elastoss::model::Model;
use elastoss::scenario::Scenario;
use elastoss::solve::aim::{AimOptions, Thrower};
use elastoss::throw::{Arm, SimulatedArm};
use std::path::PathBuf;

/// Find the actuation that lands on a goal (Basin-Hopping on the model), then throw it
///
/// With the shipped model the search starts from the shipped inverse's answer (unless
/// --cold-start); an --inverse given explicitly is also thrown alone, for comparison.
/// --refine then corrects the throw on the simulator itself.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArg,
    #[command(flatten)]
    pub scenario: ArmArg,
    /// The goal on the ground, in metres
    #[arg(long, value_name = "x,y", allow_hyphen_values = true, value_parser = parse::point)]
    pub target: [f64; 2],
    /// The dataset whose landings bound the reachable workspace [default: the workspace the
    /// model file records]; also warns when the model was trained on other data
    #[arg(long, value_name = "D.csv")]
    pub data: Option<PathBuf>,
    #[command(flatten)]
    pub solver: SolverArgs,
    #[command(flatten)]
    pub outside: OutsideArg,
    /// The arm actually thrown, a scenario file standing in for hardware: the solver never
    /// reads it, only the landings it produces are seen (and refined on)
    #[arg(long, value_name = "R.json")]
    pub real_arm: Option<PathBuf>,
    /// Append every throw on the real arm to this observation file (for `elastoss identify`)
    #[arg(long, value_name = "OBS.csv", requires = "real_arm")]
    pub observations: Option<PathBuf>,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[("target", "--target"), ("inverse", "--inverse")];

/// The region goals must lie in: the dataset's when given, else the one the model records.
pub fn reachable_region(data: Option<&Dataset>, model: &Model) -> Result<ReachableRegion, Failure> {
    match (data, &model.workspace) {
        (Some(data), _) => Ok(ReachableRegion::of_dataset(data)?),
        (None, Some(region)) => Ok(region.clone()),
        (None, None) => Err(Failure::usage(
            "--data",
            "needed: the model file records no workspace",
        )),
    }
}

pub fn run(args: Args) -> Outcome {
    let data = args.data.as_deref().map(Dataset::load).transpose()?;
    let model = args.model.open(data.as_ref())?;
    let scenario = args.scenario.for_model(&model, data.as_ref())?;
    let region = reachable_region(data.as_ref(), &model)?;
    let inverse = args.solver.inverse(&args.model, &model)?;
    let real = args.real_arm.as_deref().map(Scenario::load).transpose()?;
    let options = AimOptions {
        // An inverse asked for by name is also thrown alone, to compare (on the model's arm,
        // so not beside a real one).
        throw_inverse_alone: args.solver.inverse.is_some() && real.is_none(),
        ..args.solver.aim_options(&args.outside)
    };
    if let Some(path) = &args.observations {
        let inputs: Vec<&std::path::Path> = [&args.model.model, &args.data, &args.real_arm]
            .into_iter()
            .flatten()
            .map(PathBuf::as_path)
            .collect();
        check_output(path, &inputs, Product::Quick, false)
            .map_err(|e| Failure::usage("--observations", e))?;
    }
    let thrower = Thrower::new(scenario, model, inverse, Some(region))?;
    let target = args.target;
    args.outside.check(&thrower, target, "--target")?;
    let aim = match &real {
        None => thrower.aim(target, &options)?,
        Some(real) => {
            let mut simulated = SimulatedArm::new(real);
            let mut observed;
            let arm: &mut dyn Arm = match &args.observations {
                Some(path) => {
                    observed = ObservedArm::new(&mut simulated, path)?;
                    &mut observed
                }
                None => &mut simulated,
            };
            thrower.aim_on(target, &options, arm, &mut |_, _| {})?
        }
    };
    let real_arm = real.as_ref().map(|r| r.name.clone());
    if let Some(moved) = aim.moved_m {
        eprintln!(
            "elastoss: ({}, {}) is unreachable; throwing at the nearest reachable point ({:.3}, {:.3}), {moved:.3} m away",
            target[0], target[1], aim.goal[0], aim.goal[1]
        );
    }
    let solution = &aim.solution;
    let open = &aim.open_loop;
    let d_m = aim.d_m;
    if args.output.json {
        let mut json = serde_json::json!({
            "tau": output::tau(aim.tau()),
            "tau_ru": output::tau(aim.tau().map(|v| -v)),
            "predicted": solution.predicted,
            "landing": aim.landing(),
            "error_mm": aim.error_mm(),
            "solve_ms": solution.solve_ms,
            "goal": aim.goal,
            "category": aim.category.to_string(),
            "predicted_miss_mm": 1e3 * solution.predicted_miss_m,
            "warm_started": aim.warm_started,
        });
        if let Some(r) = &aim.refined {
            json["open_loop"] = serde_json::json!({
                "tau": output::tau(open.tau),
                "landing": open.outcome.landing_point_m,
                "error_mm": open.error_mm,
            });
            json["refine_throws"] = serde_json::json!(r.throws);
        }
        if let Some(alone) = &aim.inverse_alone {
            json["inverse"] = serde_json::to_value(alone).expect("an inverse throw serialises");
            json["evaluations"] = serde_json::json!(solution.evaluations);
        }
        if let Some(name) = &real_arm {
            json["real_arm"] = serde_json::json!(name);
        }
        return output::json(&json);
    }
    let fmt = |t: &[f64; 6]| {
        t.iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    outln!(
        "goal              ({:.4}, {:.4}) m, category {}",
        aim.goal[0],
        aim.goal[1],
        aim.category
    );
    if let Some(name) = &real_arm {
        outln!("real arm          '{name}' (thrown; the model knows only its own arm)");
    }
    if let Some(alone) = &aim.inverse_alone {
        outln!(
            "inverse tau       ({})  in {:.4} ms",
            fmt(&alone.tau),
            alone.inverse_ms
        );
        outln!(
            "inverse landing   ({:.4}, {:.4}) m, error {:.3} mm (the inverse alone; the search starts there)",
            alone.landing[0],
            alone.landing[1],
            alone.error_mm
        );
    }
    outln!(
        "tau               ({})  found in {:.2} ms{}",
        fmt(&solution.tau),
        solution.solve_ms,
        if aim.warm_started {
            ", warm-started by the inverse"
        } else {
            ""
        }
    );
    outln!(
        "predicted landing ({:.4}, {:.4}) m",
        solution.predicted[0],
        solution.predicted[1]
    );
    outln!(
        "simulated landing ({:.4}, {:.4}) m, error {:.3} mm ({:.4} % of d)",
        open.outcome.landing_point_m[0],
        open.outcome.landing_point_m[1],
        open.error_mm,
        0.1 * open.error_mm / d_m
    );
    if let Some(r) = &aim.refined {
        let error_mm = 1e3 * r.miss_m;
        outln!(
            "refined tau       ({}) after {} throws",
            fmt(&r.tau),
            r.throws
        );
        outln!(
            "refined landing   ({:.4}, {:.4}) m, error {error_mm:.4} mm ({:.5} % of d)",
            r.landing[0],
            r.landing[1],
            0.1 * error_mm / d_m
        );
    }
    Ok(())
}
