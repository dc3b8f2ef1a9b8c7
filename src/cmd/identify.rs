//! `elastoss identify`: the arm's physical parameters fitted to throws observed on it.

use super::args::{ForceArg, JsonArg, ModelArg, ThreadsArg};
use super::failure::{Failure, Fields, Outcome};
use super::output;
use elastoss::identify::{identify, read_observations, IdentifyOptions, Parameter};
use std::path::PathBuf;

/// Fit the arm's parameters (stiffness, damping, torque scale, release time) to throws observed
/// on it, by least squares through the simulator; FITTED.json is the fitted scenario file
///
/// The nominal arm is the model's. The fit reports each value with one standard deviation, how
/// well the fitted arm reproduces the observed landings, and which parameters the observations
/// do not separate. `elastoss learn --scenario FITTED.json` then makes a thrower for it.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArg,
    #[arg(long, value_name = "OBS.csv",
          help = format!("Throws observed on the arm: CSV with the dataset's column names, at \
                          least tau_ru_a1..tau_b3, landing_x, landing_y; one throw per row, at \
                          most {}", elastoss::identify::MAX_OBSERVATIONS))]
    pub observations: PathBuf,
    /// The fitted arm, a scenario file
    #[arg(long, value_name = "FITTED.json")]
    pub out: PathBuf,
    /// The parameters to fit, from stiffness (Young's and shear moduli together), damping,
    /// torque (the torque density scale) and release (in whole time steps); the others keep
    /// the model's arm's values [default: all four]
    #[arg(long, value_name = "P1,P2,...", value_delimiter = ',', value_parser = parameter)]
    pub fit: Vec<Parameter>,
    #[command(flatten)]
    pub force: ForceArg,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[("observations", "--observations"), ("parameters", "--fit")];

/// A parameter's name.
pub fn parameter(text: &str) -> Result<Parameter, String> {
    Parameter::from_name(text.trim()).ok_or_else(|| {
        let names: Vec<&str> = Parameter::ALL.iter().map(|p| p.name()).collect();
        format!("'{text}' is not one of {}", names.join(", "))
    })
}

/// The fitted values with one standard deviation, a line each.
pub fn parameter_lines(fit: &elastoss::identify::Identified) -> Vec<String> {
    fit.parameters
        .iter()
        .map(|(field, value)| {
            let sd = fit.uncertainties.get(field).copied().unwrap_or(f64::NAN);
            let value = if (1e-3..1e4).contains(&value.abs()) {
                format!("{value:.6}")
            } else {
                format!("{value:.6e}")
            };
            format!("  {field:<32} {value:>14} +- {sd:.2e}")
        })
        .collect()
}

pub fn run(args: Args) -> Outcome {
    let model = args.model.open(None)?;
    let nominal = model.arm_for(None).map_err(Failure::Library)?.scenario;
    let inputs: Vec<&std::path::Path> = args
        .model
        .model
        .iter()
        .map(PathBuf::as_path)
        .chain([args.observations.as_path()])
        .collect();
    args.force.check(&args.out, &inputs, "--out")?;
    let observations = read_observations(&args.observations)?;
    let mut options = IdentifyOptions {
        threads: args.threads.count(),
        ..IdentifyOptions::default()
    };
    if !args.fit.is_empty() {
        options.parameters = args.fit.clone();
        options.parameters.sort();
        options.parameters.dedup();
    }
    let fit = identify(&nominal, &observations, &options)?;
    let text = serde_json::to_vec_pretty(&fit.scenario).expect("a scenario serialises");
    elastoss::files::write_atomically(&args.out, &text)?;
    let d_m = model.workspace.as_ref().map(|w| w.d_m);
    let mut warnings = fit.warnings.clone();
    let unfitted: Vec<&str> = Parameter::ALL
        .iter()
        .filter(|p| !options.parameters.contains(p))
        .map(|p| p.name())
        .collect();
    let unfitted = if unfitted.is_empty() {
        String::new()
    } else {
        format!(" ({})", unfitted.join(", "))
    };
    // The goal for an identified arm: its landings within 0.05 % of d of the real arm's.
    if let Some(d) = d_m.filter(|&d| fit.residual_mm > 0.5 * d) {
        warnings.push(format!(
            "the fitted arm still misses the observed landings by {:.3} mm rms ({:.3} % of d): \
             the arm differs in what was not fitted{} or cannot be (length, radius, density, \
             elements, ramps); fit more, or measure those into the scenario, then `elastoss \
             learn` on it",
            fit.residual_mm,
            0.1 * fit.residual_mm / d,
            unfitted
        ));
    }
    for warning in &warnings {
        eprintln!("elastoss: warning: {warning}");
    }
    if args.output.json {
        return output::json(&serde_json::json!({
            "parameters": fit.parameters,
            "uncertainties": fit.uncertainties,
            "residual_mm": fit.residual_mm,
            "max_residual_mm": fit.max_residual_mm,
            "nominal_residual_mm": fit.nominal_residual_mm,
            "residual_percent_of_d": d_m.map(|d| 0.1 * fit.residual_mm / d),
            "observations": fit.observations,
            "iterations": fit.iterations,
            "throws": fit.throws,
            "warnings": warnings,
            "out": args.out,
        }));
    }
    outln!(
        "fitted '{}' to {} observed throws ({} iterations, {} simulated throws):",
        nominal.name,
        fit.observations,
        fit.iterations,
        fit.throws
    );
    for line in parameter_lines(&fit) {
        outln!("{line}");
    }
    let of_d = |mm: f64| d_m.map_or(String::new(), |d| format!(" ({:.4} % of d)", 0.1 * mm / d));
    outln!(
        "landing misses on the observations: rms {:.4} mm{}, max {:.4} mm (the model's arm: rms {:.3} mm{})",
        fit.residual_mm,
        of_d(fit.residual_mm),
        fit.max_residual_mm,
        fit.nominal_residual_mm,
        of_d(fit.nominal_residual_mm)
    );
    outln!(
        "fitted arm written to {} (`elastoss learn --scenario {} --out DIR` makes its thrower)",
        args.out.display(),
        args.out.display()
    );
    Ok(())
}
