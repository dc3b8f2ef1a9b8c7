//! `elastoss solve`: the actuation for a goal, found on the model, then thrown.

use super::args::{ArmArg, JsonArg, ModelArg, OutsideArg, SolverArgs, TargetArgs};
use super::failure::{Failure, Fields, Outcome};
use super::output;
use elastoss::dataset::{workspace::ReachableRegion, Dataset};
use elastoss::files::{check_output, Product};
use elastoss::identify::ObservedArm;
use elastoss::model::Model;
use elastoss::scenario::Scenario;
use elastoss::solve::aim::{AimOptions, Thrower};
use elastoss::target::{Target, TargetReport};
use elastoss::throw::{Arm, SimulatedArm};
use std::path::PathBuf;

/// Find the actuation that lands on a goal (Basin-Hopping on the model), then throw it
///
/// With the shipped model the search starts from the shipped inverse's answer (unless
/// --cold-start); an --inverse given explicitly is also thrown alone, for comparison.
/// --refine then corrects the throw on the simulator itself.
///
/// A point on the ground goes through the direct model (the paper's way); a point at a
/// height, a --box, a --moving target or any --wall go through the release model and the
/// exact flight from the release state.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("goal").args(["target", "in_box", "moving"]).required(true)))]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArg,
    #[command(flatten)]
    pub scenario: ArmArg,
    #[command(flatten)]
    pub aimed: TargetArgs,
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
    /// Append every throw on the real arm to this observation file (for `elastoss identify`);
    /// the throws already in it identify the arm first, and the model's solution is corrected
    /// on the identified arm before it is thrown
    #[arg(long, value_name = "OBS.csv", requires = "real_arm")]
    pub observations: Option<PathBuf>,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("target", "--target"),
    ("inverse", "--inverse"),
    ("box", "--box"),
    ("moving", "--moving"),
    ("wall", "--wall"),
    ("release model", "--release-model"),
];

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
    let aimed = args.aimed.aimed().expect("clap requires a target");
    let walls = &args.aimed.wall;
    let release = args.aimed.needed_release(&args.model, &model)?;
    let options = AimOptions {
        // An inverse asked for by name is also thrown alone, to compare (on the model's arm,
        // so not beside a real one; ground points only).
        throw_inverse_alone: args.solver.inverse.is_some() && real.is_none() && release.is_none(),
        margin_m: args.aimed.margin,
        ..args.solver.aim_options(&args.outside)
    };
    if let Some(path) = &args.observations {
        let inputs: Vec<&std::path::Path> = [
            &args.model.model,
            &args.data,
            &args.real_arm,
            &args.aimed.release_model,
        ]
        .into_iter()
        .flatten()
        .map(PathBuf::as_path)
        .collect();
        check_output(path, &inputs, Product::Quick, false)
            .map_err(|e| Failure::usage("--observations", e))?;
    }
    let mut thrower = Thrower::new(scenario, model, inverse, Some(region))?;
    if let Some(release) = release {
        thrower = thrower.with_release(release);
    }
    // The throws observed so far identify the arm; the solution is corrected on it.
    let mut identified_from = None;
    if let Some(path) = args.observations.as_ref().filter(|p| p.is_file()) {
        let observations = elastoss::identify::read_observations(path)?;
        let (fit, fitted) =
            elastoss::solve::real_arm::identified_with_all(&thrower.scenario, &observations, None)?;
        if let Some(fit) = fit {
            eprintln!(
                "elastoss: the model's solution is corrected on the arm identified from the {} throws in {} ({}; they land {:.3} mm rms from it)",
                observations.len(),
                path.display(),
                fitted.join(", "),
                fit.residual_mm
            );
            thrower.identified = Some(fit.scenario);
            identified_from = Some(observations.len());
        }
    }
    let target = aimed.goal();
    if let Target::Ground(p) = aimed {
        args.outside.check(&thrower, p, "--target")?;
    }
    let arm_scenario = real.as_ref().unwrap_or(&thrower.scenario);
    let mut simulated = SimulatedArm::new(arm_scenario);
    let mut observed;
    let arm: &mut dyn Arm = match &args.observations {
        Some(path) => {
            observed = ObservedArm::new(&mut simulated, path)?;
            &mut observed
        }
        None => &mut simulated,
    };
    let aim = thrower.aim_target(&aimed, walls, &options, arm)?;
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
        if let (Some(n), Some(corrected)) = (identified_from, &aim.corrected) {
            json["identified_from"] = serde_json::json!(n);
            json["corrected"] = serde_json::to_value(corrected).expect("a correction serialises");
        }
        if let Some(geometry) = &aim.geometry {
            json["target"] = serde_json::to_value(geometry.target).expect("a target serialises");
            if !geometry.walls.is_empty() {
                json["walls"] = serde_json::to_value(&geometry.walls).expect("walls serialise");
            }
            if let Some(last) = geometry.last() {
                json["landing"] = serde_json::json!(last.arrival_m);
                json["ground_landing"] = serde_json::json!(aim.landing());
                json["meeting"] = serde_json::to_value(last).expect("a report serialises");
            }
            if let (Some(open_report), Some(_)) = (&geometry.open_loop, &aim.refined) {
                json["open_loop"]["meeting"] =
                    serde_json::to_value(open_report).expect("a report serialises");
            }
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
    match &aim.geometry {
        None => {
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
        }
        Some(geometry) => {
            let [x, y, z] = solution.predicted;
            outln!(
                "predicted         through z = {z:.3} m at ({x:.4}, {y:.4}) m (the release model's flight)"
            );
            match &geometry.open_loop {
                Some(report) => meeting_lines("open loop", report, d_m)?,
                None => outln!("open loop         never came down through the target's height"),
            }
        }
    }
    if let Some(r) = &aim.refined {
        let error_mm = 1e3 * r.miss_m;
        outln!(
            "refined tau       ({}) after {} throws",
            fmt(&r.tau),
            r.throws
        );
        if let Some(report) = aim.geometry.as_ref().and_then(|g| g.refined.as_ref()) {
            meeting_lines("refined", report, d_m)?;
            return Ok(());
        }
        outln!(
            "refined landing   ({:.4}, {:.4}) m, error {error_mm:.4} mm ({:.5} % of d)",
            r.landing[0],
            r.landing[1],
            0.1 * error_mm / d_m
        );
    }
    Ok(())
}

/// How a throw met a target off the ground (`what`: open loop or refined).
fn meeting_lines(what: &str, r: &TargetReport, d_m: f64) -> Outcome {
    let [x, y, z] = r.arrival_m;
    outln!(
        "{what:<17} came down through z = {z:.3} m at ({x:.4}, {y:.4}) m, {:.3} s after the release; miss {:.3} mm ({:.4} % of d)",
        r.flight_s,
        r.miss_mm,
        0.1 * r.miss_mm / d_m
    );
    if let Some(at) = r.target_at_arrival_m {
        outln!(
            "{:<17} the moving target was at ({:.4}, {:.4}) m then",
            "",
            at[0],
            at[1]
        );
    }
    if let Some([rim, floor]) = r.box_clearance_mm {
        outln!(
            "{:<17} box: through the opening {rim:.1} mm inside the rim, on the floor {floor:.1} mm inside the walls",
            ""
        );
    }
    for (k, c) in r.wall_clearance_mm.iter().enumerate() {
        match c {
            Some(c) => outln!("{:<17} wall {}: passed {c:.1} mm above its top", "", k + 1),
            None => outln!("{:<17} wall {}: not in the flight's way", "", k + 1),
        }
    }
    outln!(
        "{:<17} {}",
        "",
        if r.clear {
            "clear: every constraint met"
        } else {
            "NOT clear: a constraint is broken"
        }
    );
    Ok(())
}
