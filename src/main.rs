//! The `elastoss` command line: parses arguments and calls the library.

use elastoss::actuation::{parse_tau, Actuation};
use elastoss::cli::Flags;
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, Extent};
use elastoss::{Error, Result};
use std::process::ExitCode;

const HELP: &str = "\
elastoss: a soft arm (Cosserat rod) that learns to throw

usage: elastoss <command> [flags]   (--json prints the result as one JSON object)

  throw    --scenario F --tau a1,a2,a3,b1,b2,b3 [--tau-ru ...]   simulate one throw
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
