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

  throw      --scenario F --tau a1,a2,a3,b1,b2,b3 [--tau-ru ...]   simulate one throw
  dataset    --scenario F --out D.csv [--levels 0.5,0.3,...] [--shard K/N] [--resume] [--threads N]
  merge      --out D.csv SHARD.csv...                                 join shards
  workspace  --data D.csv [--figure F.png]                           workspace statistics and Figure 3c
  record     --scenario F --tau a1,...,b3 [--tau-ru ...] [--target x,y] --out R.rrd [--rate HZ]
             [--open-at start|landing] [--connect [ADDR]] [--spawn]  one throw as a Rerun recording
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
        "record" => record_command(rest),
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
        ],
        &["--spawn", "--json"],
    )?;
    if flags.value("--target").is_some() && flags.value("--tau").is_none() {
        return Err(Error::new(
            "--target: for now only together with --tau (the goal the error is measured \
             against); choosing the actuation for a target is not wired up yet",
        ));
    }
    let scenario = load_scenario(&flags)?;
    let actuation = actuation_flags(&flags, &scenario)?;
    let goal = flags
        .value("--target")
        .map(|text| parse_point("--target", text))
        .transpose()?;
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
    let report =
        record::record_throw_with(&scenario, &actuation, goal, &[], out.as_deref(), &options)?;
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
