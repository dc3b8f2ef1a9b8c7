//! `elastoss throw`: one throw of the given actuation.

use super::args::{JsonArg, ScenarioArg};
use super::failure::{Fields, Outcome};
use super::{output, parse};
use elastoss::actuation::{Actuation, Tau};
use elastoss::throw::{throw, Extent};

/// Simulate one throw: run-up, forward swing, release, flight to the ground
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// The forward actuation set, six numbers within the scenario's bound
    #[arg(long, value_name = "a1,a2,a3,b1,b2,b3", allow_hyphen_values = true,
          value_parser = parse::tau)]
    pub tau: Tau,
    /// The run-up actuation set [default: -tau]
    #[arg(long, value_name = "a1,a2,a3,b1,b2,b3", allow_hyphen_values = true,
          value_parser = parse::tau)]
    pub tau_ru: Option<Tau>,
    #[command(flatten)]
    pub output: JsonArg,
}

/// The actuation's fields and their flags.
pub const FIELDS: Fields = &[("forward", "--tau"), ("run_up", "--tau-ru")];

/// `--tau` and `--tau-ru` (default `-tau`) as an actuation, within `bound`.
pub fn actuation(tau: Tau, tau_ru: Option<Tau>, bound: f64) -> elastoss::Result<Actuation> {
    let actuation = Actuation {
        run_up: tau_ru.unwrap_or(tau.map(|v| -v)),
        forward: tau,
    };
    actuation.check_bounds(bound)?;
    Ok(actuation)
}

pub fn run(args: Args) -> Outcome {
    let scenario = args.scenario.load()?;
    let actuation = actuation(args.tau, args.tau_ru, scenario.actuation.tau_bound)?;
    let outcome = throw(&scenario, &actuation, Extent::ToEnd)?;
    if args.output.json {
        return output::json(&serde_json::json!({
            "landing": outcome.landing_point_m,
            "release_position": outcome.release.position_m,
            "release_velocity": outcome.release.velocity_m_s,
            "steps": outcome.steps,
            "release_s": outcome.release.time_s,
            "flight_time_s": outcome.flight_time_s,
            "tip_end": outcome.tip_end_m,
            "tau": output::tau(actuation.forward),
            "tau_ru": output::tau(actuation.run_up),
        }));
    }
    let [x, y, z] = outcome.landing_point_m;
    let [px, py, pz] = outcome.release.position_m;
    let [vx, vy, vz] = outcome.release.velocity_m_s;
    outln!("landing point     ({x:.6}, {y:.6}, {z:.6}) m");
    outln!(
        "release at {:.4} s ({px:.6}, {py:.6}, {pz:.6}) m, velocity ({vx:.4}, {vy:.4}, {vz:.4}) m/s",
        outcome.release.time_s
    );
    outln!("flight time       {:.4} s", outcome.flight_time_s);
    outln!("steps simulated   {}", outcome.steps);
    Ok(())
}
