//! The `elastoss` command line: parses arguments and calls the library.

use elastoss::actuation::{parse_tau, Actuation};
use elastoss::cli::Flags;
use elastoss::dataset::{self, workspace, Dataset, GenerateOptions, Shard};
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, Extent};
use elastoss::{Error, Result};
use std::process::ExitCode;

const HELP: &str = "\
elastoss: a soft arm (Cosserat rod) that learns to throw

usage: elastoss <command> [flags]   (--json prints the result as one JSON object)

  throw      --scenario F --tau a1,a2,a3,b1,b2,b3 [--tau-ru ...]   simulate one throw
  dataset    --scenario F --out D.csv [--levels 0.5,0.3,...] [--shard K/N] [--resume] [--threads N]
  merge      --out D.csv SHARD.csv...                                 join shards
  workspace  --data D.csv [--figure F.png]                           workspace statistics and Figure 3c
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
        None => ("help", &[][..]),
    };
    match command {
        "throw" => throw_command(rest),
        "dataset" => dataset_command(rest),
        "merge" => merge_command(rest),
        "workspace" => workspace_command(rest),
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

fn throw_command(args: &[String]) -> Result<()> {
    let flags = Flags::parse(
        "throw",
        args,
        &["--scenario", "--tau", "--tau-ru"],
        &["--json"],
    )?;
    let scenario = load_scenario(&flags)?;
    let forward = parse_tau("--tau", flags.required("--tau")?)?;
    let run_up = match flags.value("--tau-ru") {
        Some(text) => parse_tau("--tau-ru", text)?,
        None => forward.map(|v| -v),
    };
    let actuation = Actuation { run_up, forward };
    actuation.check_bounds(scenario.actuation.tau_bound)?;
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
            "d (half side of the square)   {:.4} m   (paper: 1.256 m)",
            stats.d_m
        );
        println!(
            "farthest landing (diagonal)   {:.4} m   (paper: 3.55 m)",
            stats.farthest_landing_m
        );
        println!(
            "arm's own reach (diagonal)    {:.4} m   (paper: 1.37 m)",
            stats.reach_m
        );
        println!(
            "workspace growth              {:.1} %   (paper: ~260 %)",
            stats.growth_percent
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
