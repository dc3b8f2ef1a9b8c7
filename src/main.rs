//! The `elastoss` command line: parses arguments and calls the library.

use elastoss::actuation::{parse_tau, Actuation};
use elastoss::cli::{parse_point, Flags};
use elastoss::dataset::{self, workspace, Dataset, GenerateOptions, Shard};
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, Extent};
use elastoss::{Error, Result};
use std::process::ExitCode;

const HELP: &str = "\
elastoss: a soft arm (Cosserat rod) that learns to throw

usage: elastoss <command> [flags]   (--json prints the result as one JSON object)

  app        the workbench window (also plain `elastoss`): click a target, watch the throw
  app --headless --target x,y [--target ...] [--screenshot F.png] [--size WxH] [--speed S]
             [--pause-at T] [--refine] [--cold-start] [--no-record]   the same workbench without a window

  throw      --scenario F --tau a1,a2,a3,b1,b2,b3 [--tau-ru ...]   simulate one throw
  dataset    --scenario F --out D.csv [--levels 0.5,0.3,...] [--shard K/N] [--resume] [--threads N]
  merge      --out D.csv SHARD.csv...                                 join shards
  train      --data D.csv --out M.json [--units 64] [--activation relu|tanh|sigmoid]
             [--normalization zscore|rescaling] [--seed S] [--max-epochs N] [--patience N] [--sweep]
             [--weight-average-decay 0.999] [--learning-rate 1e-3] [--final-learning-rate LR]
             [--members K]   K networks from other starts averaged into one (an ensemble)
  train      --inverse --data D.csv --out INV.json [--model M.json] [--rows canonical|all] [--cell-m 0.02]
             [same network flags]                                     the goal -> tau network
             [--split-out SPLIT.json]
  solve      --model M.json --scenario F --target x,y [--refine] [--data D.csv] [--throw-nearest]
             [--inverse PATH|shipped]
  evaluate   --model M.json --scenario F [--data D.csv] --goals 1502 --seed S [--refine] [--report DIR]
             [--inverse PATH|shipped]
  workspace  --data D.csv [--figure F.png]                           workspace statistics and Figure 3c
  record     --scenario F --tau a1,...,b3 [--tau-ru ...] [--target x,y] --out R.rrd [--rate HZ]
             [--open-at start|landing] [--connect [ADDR]] [--spawn]  one throw as a Rerun recording
  reproduce  [--scenario F] [--out DIR] [--quick] [--levels ...] [--max-epochs N] [--patience N]
             [--goals N] [--seed S] [--threads N] [--members 8]
                                                the paper's experiment end to end: DIR/report.md
  video      --targets 'x,y;x,y' --out V.mp4 [--model M.json] [--scenario F] [--fps 60]
             [--size 1920x1080] [--slowmo 0.25] [--camera orbit|side|top] [--gif]
             [--iterations N] [--seed S]                            an off-screen demo video
  help     this text

--scenario takes a scenario file, or `paper` for the embedded preset (the default).";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("elastoss: {err}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[String]) -> Result<()> {
    let (command, rest) = match args.split_first() {
        Some((command, rest)) => (command.as_str(), rest),
        None => ("app", &[][..]),
    };
    match command {
        "throw" => throw_command(rest),
        "dataset" => dataset_command(rest),
        "merge" => merge_command(rest),
        "workspace" => workspace_command(rest),
        "train" => train_command(rest),
        "solve" => solve_command(rest),
        "evaluate" => evaluate_command(rest),
        "record" => record_command(rest),
        "reproduce" => reproduce_command(rest),
        "learn" => learn_command(rest),
        "app" => app_command(rest),
        "video" => video_command(rest),
        "help" | "--help" | "-h" => {
            println!("{HELP}");
            Ok(())
        }
        other => Err(Error::new(format!(
            "'{other}' is not a command (see `elastoss help`)"
        ))),
    }
}

fn load_scenario(flags: &Flags) -> Result<Scenario> {
    match flags.value("--scenario") {
        None | Some("paper") => Ok(Scenario::paper()),
        Some(path) => Scenario::load(path.as_ref()),
    }
}

fn print_json(value: &serde_json::Value) {
    println!("{value}");
}

/// `--tau` and `--tau-ru` (which defaults to `-tau`), checked against the scenario's bound.
fn actuation_flags(flags: &Flags, scenario: &Scenario) -> Result<Actuation> {
    let forward = parse_tau("--tau", flags.required("--tau")?)?;
    let run_up = match flags.value("--tau-ru") {
        Some(text) => parse_tau("--tau-ru", text)?,
        None => forward.map(|v| -v),
    };
    let actuation = Actuation { run_up, forward };
    actuation.check_bounds(scenario.actuation.tau_bound)?;
    Ok(actuation)
}

fn throw_command(args: &[String]) -> Result<()> {
    let flags = Flags::parse(
        "throw",
        args,
        &["--scenario", "--tau", "--tau-ru"],
        &["--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let actuation = actuation_flags(&flags, &scenario)?;
    let outcome = throw(&scenario, &actuation, Extent::ToEnd)?;
    if flags.switch("--json") {
        print_json(&serde_json::json!({
            "landing": outcome.landing_point_m,
            "release_position": outcome.release.position_m,
            "release_velocity": outcome.release.velocity_m_s,
            "steps": outcome.steps,
            "release_s": outcome.release.time_s,
            "flight_time_s": outcome.flight_time_s,
            "tip_end": outcome.tip_end_m,
        }));
    } else {
        let [x, y, z] = outcome.landing_point_m;
        let [px, py, pz] = outcome.release.position_m;
        let [vx, vy, vz] = outcome.release.velocity_m_s;
        println!("landing point     ({x:.6}, {y:.6}, {z:.6}) m");
        println!(
            "release at {:.4} s ({px:.6}, {py:.6}, {pz:.6}) m, velocity ({vx:.4}, {vy:.4}, {vz:.4}) m/s",
            outcome.release.time_s
        );
        println!("flight time       {:.4} s", outcome.flight_time_s);
        println!("steps simulated   {}", outcome.steps);
    }
    Ok(())
}

fn threads(flags: &Flags) -> Result<usize> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = flags.number("--threads", all)?;
    if threads == 0 {
        return Err(Error::new("--threads: must be at least 1"));
    }
    Ok(threads)
}

fn dataset_command(args: &[String]) -> Result<()> {
    let flags = Flags::parse(
        "dataset",
        args,
        &["--scenario", "--out", "--levels", "--shard", "--threads"],
        &["--resume", "--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let levels = match flags.value("--levels") {
        Some(text) => dataset::parse_levels(text)?,
        None => dataset::PAPER_LEVELS.to_vec(),
    };
    let options = GenerateOptions {
        out: flags.required("--out")?.into(),
        levels,
        shard: flags.value("--shard").map(Shard::parse).transpose()?,
        resume: flags.switch("--resume"),
        threads: threads(&flags)?,
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let report = dataset::generate(&scenario, &options, elastoss::interrupt::stop_flag())?;
    if flags.switch("--json") {
        print_json(&serde_json::json!({
            "rows": report.rows,
            "seconds": report.seconds,
            "path": report.path,
            "computed": report.computed,
        }));
    } else {
        println!(
            "{} rows in {} ({} computed now) in {:.1} s",
            report.rows,
            report.path.display(),
            report.computed,
            report.seconds
        );
    }
    Ok(())
}

fn merge_command(args: &[String]) -> Result<()> {
    let flags = Flags::parse("merge", args, &["--out"], &["--json"])?;
    let out = flags.required("--out")?;
    let shards: Vec<std::path::PathBuf> = flags.positional.iter().map(Into::into).collect();
    let rows = dataset::merge(out.as_ref(), &shards)?;
    if flags.switch("--json") {
        print_json(&serde_json::json!({ "rows": rows, "path": out }));
    } else {
        println!("{rows} rows in {out}");
    }
    Ok(())
}

fn workspace_command(args: &[String]) -> Result<()> {
    let flags = Flags::parse("workspace", args, &["--data", "--figure"], &["--json"])?;
    let data = Dataset::load(flags.required("--data")?.as_ref())?;
    let stats = workspace::workspace_stats(&data)?;
    let figure = flags
        .path("--figure")
        .unwrap_or_else(|| data.path.with_extension("workspace.png"));
    workspace::workspace_figure(&data, &stats, &figure)?;
    if flags.switch("--json") {
        let mut json = serde_json::to_value(stats).expect("stats serialise");
        json["figure"] = serde_json::json!(figure);
        print_json(&json);
    } else {
        println!("rows                          {}", stats.rows);
        println!(
            "d (half side of the square)   {:.4} m   (paper: {} m)",
            stats.d_m,
            workspace::PAPER_D_M
        );
        println!(
            "farthest landing (diagonal)   {:.4} m   (paper: {} m)",
            stats.farthest_landing_m,
            workspace::PAPER_FARTHEST_LANDING_M
        );
        println!(
            "arm's own reach (diagonal)    {:.4} m   (paper: {} m)",
            stats.reach_m,
            workspace::PAPER_REACH_M
        );
        println!(
            "workspace growth              {:.1} %   (paper: ~{} %)",
            stats.growth_percent,
            workspace::PAPER_GROWTH_PERCENT
        );
        println!(
            "farthest landing from base    {:.4} m",
            stats.farthest_landing_from_base_m
        );
        println!(
            "arm's reach from base         {:.4} m",
            stats.reach_from_base_m
        );
    }
    Ok(())
}

fn train_command(args: &[String]) -> Result<()> {
    use elastoss::model::{self, TrainConfig};
    let flags = Flags::parse(
        "train",
        args,
        &[
            "--data",
            "--out",
            "--units",
            "--activation",
            "--normalization",
            "--seed",
            "--max-epochs",
            "--patience",
            "--weight-average-decay",
            "--learning-rate",
            "--final-learning-rate",
            "--members",
            "--split-out",
            "--model",
            "--scenario",
            "--rows",
            "--cell-m",
        ],
        &["--sweep", "--json", "--inverse"],
    )?;
    let data = Dataset::load(flags.required("--data")?.as_ref())?;
    let out = std::path::PathBuf::from(flags.required("--out")?);
    let defaults = TrainConfig::default();
    let base = TrainConfig {
        units: flags.number("--units", defaults.units)?,
        activation: match flags.value("--activation") {
            Some(text) => text
                .parse()
                .map_err(|e: Error| Error::new(format!("--activation: {e}")))?,
            None => defaults.activation,
        },
        normalization: match flags.value("--normalization") {
            Some(text) => text
                .parse()
                .map_err(|e: Error| Error::new(format!("--normalization: {e}")))?,
            None => defaults.normalization,
        },
        seed: flags.number("--seed", defaults.seed)?,
        max_epochs: flags.number("--max-epochs", defaults.max_epochs)?,
        patience: flags.number("--patience", defaults.patience)?,
        weight_average_decay: flags
            .number("--weight-average-decay", defaults.weight_average_decay)?,
        learning_rate: flags.number("--learning-rate", defaults.learning_rate)?,
        members: flags.number("--members", defaults.members)?,
        final_learning_rate: match flags.value("--final-learning-rate") {
            Some(_) => Some(flags.number("--final-learning-rate", 0.0)?),
            None => None,
        },
        ..defaults
    };
    if let Some(path) = flags.path("--split-out") {
        // The train/test rows `fit` uses, for comparing other trainers on the same split.
        model::Split::new(data.rows.len(), model::TEST_FRACTION, base.seed)?.save(&path)?;
    }
    if flags.switch("--inverse") {
        return train_inverse_command(&flags, &data, &out, &base);
    }
    let configs = if flags.switch("--sweep") {
        model::sweep_configurations(&base)
    } else {
        vec![base]
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let sweep = model::run_sweep(&data, &configs, None, elastoss::interrupt::stop_flag())?;
    sweep.best_model.save(&out)?;
    if flags.switch("--sweep") {
        let table = serde_json::to_string_pretty(&sweep.results).expect("results serialise");
        elastoss::files::write_atomically(&out.with_extension("sweep.json"), table.as_bytes())?;
        model::sweep_figure(&out.with_extension("sweep.png"), &sweep.results)?;
    }
    if flags.switch("--json") {
        if flags.switch("--sweep") {
            print_json(&serde_json::to_value(&sweep.results).expect("results serialise"));
        } else {
            print_json(&serde_json::to_value(&sweep.results[0]).expect("results serialise"));
        }
    } else {
        for r in &sweep.results {
            println!(
                "{:<24} test mean {:.3} mm, max {:.3} mm, {} epochs in {:.1} s",
                r.configuration, r.test_mean_mm, r.test_max_mm, r.epochs, r.seconds
            );
        }
        println!("model written to {}", out.display());
    }
    Ok(())
}

/// `train --inverse`: the goal -> tau network on the same data and split.
fn train_inverse_command(
    flags: &Flags,
    data: &Dataset,
    out: &std::path::Path,
    config: &elastoss::model::TrainConfig,
) -> Result<()> {
    use elastoss::model::{self, InverseRows};
    if flags.switch("--sweep") {
        return Err(Error::new("--sweep: not available with --inverse"));
    }
    let scenario = load_scenario(flags)?;
    let direct = load_model(flags, &scenario, Some(data))?;
    let rows = match flags.value("--rows").unwrap_or("canonical") {
        "all" => InverseRows::All,
        "canonical" => match InverseRows::DEFAULT {
            InverseRows::Canonical { cell_m } => InverseRows::Canonical {
                cell_m: positive_number(flags, "--cell-m", cell_m)?,
            },
            InverseRows::All => InverseRows::All,
        },
        other => {
            return Err(Error::new(format!(
                "--rows: unknown \"{other}\" (expected all or canonical)"
            )))
        }
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let stop = elastoss::interrupt::stop_flag();
    let mut bar = model::EpochBar::new(
        &format!("train inverse {}", model::label(config)),
        config.max_epochs,
    );
    let inverse = model::fit_inverse(
        data,
        &direct,
        scenario.actuation.tau_bound,
        rows,
        config,
        &mut |p| bar.update(p),
        stop,
    )?;
    let info = inverse.training.clone().expect("training info");
    bar.finish();
    inverse.save(out)?;
    let metrics = inverse.metrics.expect("test metrics");
    if flags.switch("--json") {
        print_json(&serde_json::json!({
            "configuration": model::label(config),
            "direction": "inverse",
            "rows": info.train_rows + info.validation_rows,
            "test_mean_mm": metrics.test_mean_mm,
            "test_max_mm": metrics.test_max_mm,
            "epochs": info.epochs,
            "best_epoch": info.best_epoch,
            "seconds": info.seconds,
        }));
    } else {
        println!(
            "inverse {} on {} rows: test miss through the direct model mean {:.3} mm, max {:.3} mm, {} epochs in {:.1} s",
            model::label(config),
            info.train_rows + info.validation_rows,
            metrics.test_mean_mm,
            metrics.test_max_mm,
            info.epochs,
            info.seconds
        );
        println!("inverse model written to {}", out.display());
    }
    Ok(())
}

/// A flag's value as a finite number > 0.
fn positive_number(flags: &Flags, flag: &str, default: f64) -> Result<f64> {
    let v: f64 = flags.number(flag, default)?;
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::new(format!("{flag}: must be a number > 0, got {v}")));
    }
    Ok(v)
}

/// The model, with a warning when it was trained on other data than `data`.
fn load_model(
    flags: &Flags,
    scenario: &Scenario,
    data: Option<&Dataset>,
) -> Result<elastoss::model::Model> {
    let (path, model) = match flags.value("--model") {
        Some(path) => (path, elastoss::model::Model::load(path.as_ref())?),
        None => ("the shipped model", elastoss::model::Model::shipped()),
    };
    if let (Some(data), Some(trained_on)) = (data, &model.trained_on) {
        if trained_on.checksum != data.checksum {
            eprintln!(
                "elastoss: warning: {path} was trained on {} ({}), not on {} ({})",
                trained_on.data,
                trained_on.checksum,
                data.path.display(),
                data.checksum
            );
        }
        if let Some(sidecar) = &data.sidecar {
            if &sidecar.scenario != scenario {
                eprintln!(
                    "elastoss: warning: {} was made with scenario '{}', not with the scenario in use ('{}')",
                    data.path.display(),
                    sidecar.scenario.name,
                    scenario.name
                );
            }
        }
    }
    Ok(model)
}

/// The region goals must lie in: the dataset's when given, else the one the model records.
fn reachable_region(
    data: Option<&Dataset>,
    model: &elastoss::model::Model,
) -> Result<workspace::ReachableRegion> {
    match (data, &model.workspace) {
        (Some(data), _) => workspace::ReachableRegion::of_dataset(data),
        (None, Some(region)) => Ok(region.clone()),
        (None, None) => Err(Error::new(
            "--data: needed, the model file records no workspace",
        )),
    }
}

fn solve_options(flags: &Flags) -> Result<elastoss::solve::goal::SolveOptions> {
    let defaults = elastoss::solve::goal::SolveOptions::default();
    Ok(elastoss::solve::goal::SolveOptions {
        iterations: flags.number("--iterations", defaults.iterations)?,
        seed: flags.number("--seed", defaults.seed)?,
        ..defaults
    })
}

fn solve_command(args: &[String]) -> Result<()> {
    use elastoss::solve::aim::{AimOptions, Outside, Thrower};
    let flags = Flags::parse(
        "solve",
        args,
        &[
            "--model",
            "--scenario",
            "--target",
            "--data",
            "--iterations",
            "--seed",
            "--inverse",
        ],
        &["--refine", "--throw-nearest", "--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let target = elastoss::cli::parse_point("--target", flags.required("--target")?)?;
    let data = flags
        .path("--data")
        .map(|p| Dataset::load(&p))
        .transpose()?;
    let model = load_model(&flags, &scenario, data.as_ref())?;
    let region = reachable_region(data.as_ref(), &model)?;
    let inverse = load_inverse(&flags)?;
    let options = AimOptions {
        solve: solve_options(&flags)?,
        refine: flags.switch("--refine"),
        outside: if flags.switch("--throw-nearest") {
            Outside::ThrowNearest
        } else {
            Outside::Refuse
        },
        throw_inverse_alone: inverse.is_some(),
        ..AimOptions::default()
    };
    let thrower = Thrower::new(scenario, model, inverse, Some(region))?;
    let aim = thrower.aim(target, &options).map_err(|e| match e.kind() {
        elastoss::ErrorKind::Invalid if e.message().starts_with("target: ") => Error::new(format!(
            "--{} (add --throw-nearest to throw there)",
            e.message()
        )),
        _ => e,
    })?;
    if let Some(moved) = aim.moved_m {
        eprintln!(
            "elastoss: ({}, {}) is unreachable; throwing at the nearest reachable point ({:.3}, {:.3}), {moved:.3} m away",
            target[0], target[1], aim.goal[0], aim.goal[1]
        );
    }
    let solution = &aim.solution;
    let open = &aim.open_loop;
    let d_m = aim.d_m;
    if flags.switch("--json") {
        let mut json = serde_json::json!({
            "tau": aim.tau(),
            "tau_ru": aim.tau().map(|v| -v),
            "predicted": solution.predicted,
            "landing": aim.landing(),
            "error_mm": aim.error_mm(),
            "solve_ms": solution.solve_ms,
            "goal": aim.goal,
            "category": aim.category.to_string(),
            "predicted_miss_mm": 1e3 * solution.predicted_miss_m,
        });
        if let Some(r) = &aim.refined {
            json["open_loop"] = serde_json::json!({
                "tau": open.tau,
                "landing": open.outcome.landing_point_m,
                "error_mm": open.error_mm,
            });
            json["refine_throws"] = serde_json::json!(r.throws);
        }
        if let Some(alone) = &aim.inverse_alone {
            json["inverse"] = serde_json::to_value(alone).expect("an inverse throw serialises");
            json["evaluations"] = serde_json::json!(solution.evaluations);
        }
        print_json(&json);
    } else {
        let fmt = |t: &[f64; 6]| {
            t.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "goal              ({:.4}, {:.4}) m, category {}",
            aim.goal[0], aim.goal[1], aim.category
        );
        if let Some(alone) = &aim.inverse_alone {
            println!(
                "inverse tau       ({})  in {:.4} ms",
                fmt(&alone.tau),
                alone.inverse_ms
            );
            println!(
                "inverse landing   ({:.4}, {:.4}) m, error {:.3} mm (the inverse alone; the search starts there)",
                alone.landing[0], alone.landing[1], alone.error_mm
            );
        }
        println!(
            "tau               ({})  found in {:.2} ms",
            fmt(&solution.tau),
            solution.solve_ms
        );
        println!(
            "predicted landing ({:.4}, {:.4}) m",
            solution.predicted[0], solution.predicted[1]
        );
        println!(
            "simulated landing ({:.4}, {:.4}) m, error {:.3} mm ({:.4} % of d)",
            open.outcome.landing_point_m[0],
            open.outcome.landing_point_m[1],
            open.error_mm,
            0.1 * open.error_mm / d_m
        );
        if let Some(r) = &aim.refined {
            let error_mm = 1e3 * r.miss_m;
            println!(
                "refined tau       ({}) after {} throws",
                fmt(&r.tau),
                r.throws
            );
            println!(
                "refined landing   ({:.4}, {:.4}) m, error {error_mm:.4} mm ({:.5} % of d)",
                r.landing[0],
                r.landing[1],
                0.1 * error_mm / d_m
            );
        }
    }
    Ok(())
}

fn evaluate_command(args: &[String]) -> Result<()> {
    use elastoss::solve::evaluate::{table_2, write_figures, EvaluateOptions};
    let flags = Flags::parse(
        "evaluate",
        args,
        &[
            "--model",
            "--scenario",
            "--data",
            "--goals",
            "--seed",
            "--threads",
            "--iterations",
            "--report",
            "--inverse",
        ],
        &["--refine", "--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let data = flags
        .path("--data")
        .map(|p| Dataset::load(&p))
        .transpose()?;
    let model = load_model(&flags, &scenario, data.as_ref())?;
    let region = reachable_region(data.as_ref(), &model)?;
    let options = EvaluateOptions {
        goals: flags.number("--goals", 1502)?,
        seed: flags.number("--seed", 0)?,
        refine: flags.switch("--refine"),
        threads: threads(&flags)?,
        solve: solve_options(&flags)?,
        // The report times clicks past the rim too.
        rim_targets: if flags.value("--report").is_some() {
            200
        } else {
            0
        },
        ..EvaluateOptions::default()
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let thrower =
        elastoss::solve::aim::Thrower::new(scenario, model, load_inverse(&flags)?, Some(region))?;
    let evaluation =
        elastoss::solve::evaluate::evaluate(&thrower, &options, elastoss::interrupt::stop_flag())?;
    if let Some(dir) = flags.path("--report") {
        let json = serde_json::to_string_pretty(&evaluation).expect("an evaluation serialises");
        std::fs::create_dir_all(&dir).map_err(|e| Error::io("create", &dir, e))?;
        elastoss::files::write_atomically(&dir.join("evaluation.json"), json.as_bytes())?;
        write_figures(&evaluation, &dir)?;
    }
    if flags.switch("--json") {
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
        print_json(&json);
    } else {
        println!(
            "d = {:.4} m, {} goals, median solve {:.3} ms (max {:.2} ms)",
            evaluation.d_m,
            evaluation.goals.len(),
            evaluation.solve_ms_median,
            evaluation.solve_ms_max
        );
        print!("{}", table_2("open loop", &evaluation.categories));
        if let Some(refined) = &evaluation.refined_categories {
            print!("{}", table_2("refined on the simulator", refined));
        }
        if let Some(inverse) = &evaluation.inverse {
            print!(
                "{}",
                table_2(
                    &format!(
                        "inverse model alone (median {:.4} ms per goal)",
                        inverse.inverse_ms_median
                    ),
                    &inverse.categories
                )
            );
            print!(
                "{}",
                table_2(
                    &format!(
                        "Basin-Hopping warm-started by the inverse (median solve {:.3} ms, max {:.2} ms; median evaluations {} warm vs {} cold)",
                        inverse.warm_solve_ms_median,
                        inverse.warm_solve_ms_max,
                        inverse.warm_evaluations_median,
                        inverse.cold_evaluations_median
                    ),
                    &inverse.warm_categories
                )
            );
        }
        if let Some(rim) = &evaluation.rim {
            println!(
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
    }
    Ok(())
}

/// `--inverse PATH|shipped`: the inverse model, when asked for.
fn load_inverse(flags: &Flags) -> Result<Option<elastoss::model::InverseModel>> {
    use elastoss::model::InverseModel;
    match flags.value("--inverse") {
        None => Ok(None),
        Some("shipped") => Ok(Some(InverseModel::shipped())),
        Some(path) => InverseModel::load(path.as_ref()).map(Some),
    }
}

fn record_command(args: &[String]) -> Result<()> {
    use elastoss::record::{self, Live, OpenAt, RecordOptions};
    // `--connect` takes an optional address: a bare one means the viewer's default.
    let args: Vec<String> = args
        .iter()
        .enumerate()
        .map(|(i, arg)| {
            let bare =
                arg == "--connect" && args.get(i + 1).is_none_or(|next| next.starts_with("--"));
            if bare {
                format!("--connect={}", record::DEFAULT_VIEWER_ADDR)
            } else {
                arg.clone()
            }
        })
        .collect();
    let flags = Flags::parse(
        "record",
        &args,
        &[
            "--scenario",
            "--tau",
            "--tau-ru",
            "--target",
            "--out",
            "--rate",
            "--connect",
            "--open-at",
            "--model",
            "--iterations",
            "--seed",
        ],
        &["--spawn", "--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let goal = flags
        .value("--target")
        .map(|text| parse_point("--target", text))
        .transpose()?;
    let mut notes = Vec::new();
    let actuation = match (goal, flags.value("--tau")) {
        // A target alone: the solver picks the actuation on the model.
        (Some(target), None) => {
            let model = load_model(&flags, &scenario, None)?;
            let thrower = elastoss::solve::aim::Thrower::new(scenario.clone(), model, None, None)?;
            let options = elastoss::solve::aim::AimOptions {
                solve: solve_options(&flags)?,
                ..Default::default()
            };
            let aim = thrower.aim(target, &options).map_err(|e| {
                if e.message().starts_with("target: ") {
                    Error::new(format!("--{}", e.message()))
                } else {
                    e
                }
            })?;
            notes.extend(aim.notes());
            let solution = aim.solution;
            Actuation::mirrored(solution.tau)
        }
        _ => actuation_flags(&flags, &scenario)?,
    };
    let live = match (flags.value("--connect"), flags.switch("--spawn")) {
        (Some(_), true) => {
            return Err(Error::new("--connect and --spawn: give one of them"));
        }
        (Some(addr), false) => Some(Live::Connect(addr.to_string())),
        (None, true) => Some(Live::Spawn),
        (None, false) => None,
    };
    let out = flags.path("--out");
    if out.is_none() && live.is_none() {
        return Err(Error::new(
            "--out: required by `elastoss record` (unless streaming with --connect or --spawn)",
        ));
    }
    let options = RecordOptions {
        frame_rate_hz: flags.number("--rate", record::DEFAULT_FRAME_RATE_HZ)?,
        live,
        open_at: match flags.value("--open-at") {
            Some(text) => OpenAt::parse("--open-at", text)?,
            None => OpenAt::Start,
        },
    };
    let report = record::record_throw_with(
        &scenario,
        &actuation,
        goal,
        &notes,
        out.as_deref(),
        &options,
    )?;
    let recorded = &report.throws[0];
    if flags.switch("--json") {
        print_json(&serde_json::json!({
            "path": report.path,
            "landing": recorded.outcome.landing_point_m,
            "error_mm": recorded.error_mm,
            "rod_frames": recorded.rod_frames,
        }));
    } else {
        match &report.path {
            Some(path) => println!("recording         {}", path.display()),
            None => println!("recording         streamed to the viewer"),
        }
        let [x, y, z] = recorded.outcome.landing_point_m;
        println!("landing point     ({x:.6}, {y:.6}, {z:.6}) m");
        if let Some(error) = recorded.error_mm {
            println!("error             {error:.1} mm");
        }
        println!("rod frames        {}", recorded.rod_frames);
    }
    Ok(())
}

/// `WxH` for `flag`, two positive integers.
fn parse_size(flag: &str, text: &str) -> Result<[u32; 2]> {
    let parsed = text.split_once('x').and_then(|(w, h)| {
        let (w, h) = (w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?);
        (w >= 320 && h >= 240 && w <= 8192 && h <= 8192).then_some([w, h])
    });
    parsed.ok_or_else(|| {
        Error::new(format!(
            "{flag}: expected WxH in pixels (320x240 to 8192x8192), got '{text}'"
        ))
    })
}

fn app_command(args: &[String]) -> Result<()> {
    use elastoss::app::{headless, native, WorkbenchConfig};
    let flags = Flags::parse(
        "app",
        args,
        &[
            "--scenario",
            "--target",
            "--screenshot",
            "--size",
            "--speed",
            "--pause-at",
            "--iterations",
        ],
        &[
            "--headless",
            "--json",
            "--refine",
            "--cold-start",
            "--no-record",
        ],
    )?;
    let mut config = WorkbenchConfig::shipped(if flags.switch("--no-record") {
        None
    } else {
        Some("recordings".into())
    });
    if let Some(path) = flags.value("--scenario").filter(|p| *p != "paper") {
        config.scenario = Scenario::load(path.as_ref())?;
        config.scenario_source = path.to_string();
    }
    if !flags.switch("--headless") {
        for flag in [
            "--target",
            "--screenshot",
            "--size",
            "--speed",
            "--pause-at",
            "--json",
        ] {
            if flags.value(flag).is_some() || flags.switch(flag) {
                return Err(Error::new(format!("{flag}: only with --headless")));
            }
        }
        if let Some(path) = native::run_window(config)? {
            eprintln!("elastoss: session recording written to {}", path.display());
        }
        return Ok(());
    }
    let targets = flags
        .values("--target")
        .iter()
        .map(|t| parse_point("--target", t))
        .collect::<Result<Vec<_>>>()?;
    let defaults = headless::HeadlessOptions::default();
    let speed = flags.number("--speed", defaults.speed)?;
    if !(speed.is_finite() && (elastoss::app::SLOWEST_SPEED..=1.0).contains(&speed)) {
        return Err(Error::new(format!(
            "--speed: must be between {} and 1 (real time), got {speed}",
            elastoss::app::SLOWEST_SPEED
        )));
    }
    let pause_at_s = flags
        .value("--pause-at")
        .map(|_| flags.number("--pause-at", 0.0f64))
        .transpose()?;
    if pause_at_s.is_some_and(|t| !(t.is_finite() && t >= 0.0)) {
        return Err(Error::new(
            "--pause-at: must be a time >= 0 s into the throw",
        ));
    }
    let options = headless::HeadlessOptions {
        targets,
        size: match flags.value("--size") {
            Some(text) => parse_size("--size", text)?,
            None => defaults.size,
        },
        screenshot: flags.path("--screenshot"),
        pause_at_s,
        speed,
        settings: elastoss::app::SolverSettings {
            refine: flags.switch("--refine"),
            iterations: flags.number(
                "--iterations",
                elastoss::app::SolverSettings::default().iterations,
            )?,
            warm_start: !flags.switch("--cold-start"),
        },
        ..defaults
    };
    let report = headless::run_headless(config, &options)?;
    if flags.switch("--json") {
        print_json(&serde_json::to_value(&report).expect("a report serialises"));
    } else {
        for t in &report.throws {
            println!(
                "goal ({:.4}, {:.4}) m  category {}  landing ({:.4}, {:.4}) m  error {:.2} mm  solve {:.2} ms  click to first frame {:.1} ms",
                t.goal[0], t.goal[1], t.category, t.landing[0], t.landing[1], t.error_mm, t.solve_ms, t.click_to_first_frame_ms
            );
        }
        if let Some(path) = &report.screenshot {
            println!("screenshot        {}", path.display());
        }
        if let Some(path) = &report.recording {
            println!("recording         {}", path.display());
        }
    }
    Ok(())
}

fn reproduce_command(args: &[String]) -> Result<()> {
    use elastoss::reproduce::{reproduce, ReproduceOptions};
    let flags = Flags::parse(
        "reproduce",
        args,
        &[
            "--scenario",
            "--out",
            "--levels",
            "--max-epochs",
            "--patience",
            "--goals",
            "--seed",
            "--threads",
            "--members",
        ],
        &["--quick", "--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let quick = flags.switch("--quick");
    let out = flags.path("--out").unwrap_or_else(|| {
        if quick {
            "reproduce-quick"
        } else {
            "reproduce"
        }
        .into()
    });
    let defaults = if quick {
        ReproduceOptions::quick(out, threads(&flags)?)
    } else {
        ReproduceOptions::full(out, threads(&flags)?)
    };
    let options = ReproduceOptions {
        levels: match flags.value("--levels") {
            Some(text) => dataset::parse_levels(text)?,
            None => defaults.levels.clone(),
        },
        max_epochs: flags.number("--max-epochs", defaults.max_epochs)?,
        patience: flags.number("--patience", defaults.patience)?,
        goals: flags.number("--goals", defaults.goals)?,
        seed: flags.number("--seed", defaults.seed)?,
        members: flags.number("--members", defaults.members)?,
        ..defaults
    };
    if options.members == 0 {
        return Err(Error::new("--members: must be at least 1"));
    }
    elastoss::interrupt::install_ctrl_c_handler();
    let report = reproduce(&scenario, &options, elastoss::interrupt::stop_flag())?;
    let path = options.out.join("report.md");
    if flags.switch("--json") {
        print_json(&serde_json::json!({
            "report": path,
            "seconds": report.total_seconds,
            "stages": report.stages,
        }));
    } else {
        for s in &report.stages {
            let how = if s.reused { "reused" } else { "computed" };
            println!("{:<10} {:>9.1} s  {how:<8}  {}", s.name, s.seconds, s.what);
        }
        println!(
            "report written to {} ({:.1} s)",
            path.display(),
            report.total_seconds
        );
    }
    Ok(())
}

fn learn_command(args: &[String]) -> Result<()> {
    use elastoss::learn::{learn, LearnOptions};
    let flags = Flags::parse(
        "learn",
        args,
        &[
            "--scenario",
            "--out",
            "--threads",
            "--levels",
            "--goals",
            "--seed",
            "--members",
        ],
        &["--sweep", "--resume", "--force", "--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let out = flags
        .path("--out")
        .ok_or_else(|| Error::new("--out: required by `elastoss learn`"))?;
    let mut options = LearnOptions::new(&scenario, out, threads(&flags)?);
    if let Some(text) = flags.value("--levels") {
        options.levels = dataset::parse_levels(text)?;
    }
    options.check_goals = flags.number("--goals", options.check_goals)?;
    options.seed = flags.number("--seed", options.seed)?;
    options.config.members = flags.number("--members", options.config.members)?;
    options.sweep = flags.switch("--sweep");
    options.resume = flags.switch("--resume");
    options.force = flags.switch("--force");
    elastoss::interrupt::install_ctrl_c_handler();
    let report = learn(&scenario, &options, elastoss::interrupt::stop_flag()).map_err(|e| {
        if e.kind() == elastoss::ErrorKind::Exists {
            Error::new(format!("{e} (pass --force to replace it)"))
        } else {
            e
        }
    })?;
    if flags.switch("--json") {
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
        print_json(&serde_json::json!({
            "dir": report.dir,
            "model": report.model,
            "inverse": report.inverse,
            "seconds": report.seconds,
            "stages": stages,
            "d_m": report.d_m,
            "open_loop_categories": report.open_loop_categories,
            "categories": report.refined_categories,
        }));
    } else {
        for s in &report.stages {
            let how = if s.reused { "reused" } else { "computed" };
            println!("{:<10} {:>9.1} s  {how:<8}  {}", s.name, s.seconds, s.what);
        }
        let all = |c: &std::collections::BTreeMap<
            String,
            elastoss::solve::evaluate::CategoryStats,
        >| c["all"];
        let (open, refined) = (
            all(&report.open_loop_categories),
            all(&report.refined_categories),
        );
        println!(
            "check on {} goals: open loop mean {:.3} mm ({:.4} % of d), max {:.3} mm ({:.4} %); refined max {:.4} mm ({:.5} %)",
            report.check_goals,
            open.mean_mm,
            open.mean_percent,
            open.max_mm,
            open.max_percent,
            refined.max_mm,
            refined.max_percent
        );
        println!(
            "thrower written to {} ({:.1} s); report {}",
            report.model.display(),
            report.seconds,
            report.dir.join("report.md").display()
        );
    }
    Ok(())
}

fn video_command(args: &[String]) -> Result<()> {
    use elastoss::video::{self, CameraPreset, VideoFormat, VideoOptions};
    let flags = Flags::parse(
        "video",
        args,
        &[
            "--model",
            "--scenario",
            "--targets",
            "--out",
            "--fps",
            "--size",
            "--slowmo",
            "--camera",
            "--iterations",
            "--seed",
        ],
        &["--gif", "--json"],
    )?;
    let targets = video::parse_targets(flags.required("--targets")?)?;
    let out = flags
        .path("--out")
        .ok_or_else(|| Error::new("--out: required by `elastoss video`"))?;
    let format = if flags.switch("--gif") {
        VideoFormat::Gif
    } else {
        VideoFormat::Mp4
    };
    let extension = out.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !extension.eq_ignore_ascii_case(format.extension()) {
        return Err(Error::new(format!(
            "--out: {} should end in .{} for {} (add --gif for a GIF)",
            out.display(),
            format.extension(),
            if format == VideoFormat::Gif {
                "a GIF"
            } else {
                "an H.264 MP4"
            },
        )));
    }
    let scenario = load_scenario(&flags)?;
    let mut options = VideoOptions::new(targets, out);
    options.model = load_model(&flags, &scenario, None)?;
    options.scenario = scenario;
    options.format = format;
    // GIF delays are hundredths of a second: 25 fps is its natural rate.
    let default_fps = if format == VideoFormat::Gif { 25 } else { 60 };
    options.fps = flags.number("--fps", default_fps)?;
    if let Some(size) = flags.value("--size") {
        options.size_px = video::parse_size(size)?;
    }
    options.slowmo = flags.number("--slowmo", options.slowmo)?;
    if let Some(camera) = flags.value("--camera") {
        options.camera = CameraPreset::parse("--camera", camera)?;
    }
    options.aim.solve = solve_options(&flags)?;
    elastoss::interrupt::install_ctrl_c_handler();
    let report = video::render_video(&options)?;
    if flags.switch("--json") {
        print_json(&serde_json::json!({
            "path": report.path,
            "frames": report.frames,
            "seconds": report.seconds,
            "throws": report.throws,
            "wall_s": report.wall_s,
        }));
    } else {
        println!("video             {}", report.path.display());
        println!(
            "frames            {} ({:.2} s at {} fps), made in {:.1} s",
            report.frames, report.seconds, options.fps, report.wall_s
        );
        for (k, t) in report.throws.iter().enumerate() {
            println!(
                "throw {}           goal ({:.3}, {:.3}) m, error {:.1} mm",
                k + 1,
                t.goal[0],
                t.goal[1],
                t.error_mm
            );
        }
    }
    Ok(())
}
