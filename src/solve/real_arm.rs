//! Throwing on an arm the model does not know: a few observed throws, the arm identified from
//! them, and the model's answers corrected on the identified arm before they are thrown.
//!
//! [`evaluate_real_arm`] measures it the way `evaluate --real-arm R.json --observe N` reports:
//! 1. fresh goals the real arm can reach: the landings of random actuations thrown on it that
//!    lie in the model's workspace (drawn once, before anything is observed);
//! 2. N observation throws at goals drawn over the workspace, each aimed with what is known so
//!    far (the arm identified at the last point of the learning curve) and thrown on the real
//!    arm; their landings are the observations;
//! 3. at each point of the learning curve (0, 1, 2, 5, 10, 20, 50, ... observations, and N), the
//!    arm identified from the observations so far ([`identify`]: the first 2n - 1 of the
//!    parameters for n < 3, so that the fit is never underdetermined) and the fresh goals
//!    thrown open loop with the model's solutions corrected on that arm
//!    ([`Thrower::identified`]): the errors on the real arm;
//! 4. after the N observations, Table 2 on the fresh goals (open loop, and refined on the real
//!    arm with `refine`), and how well the identified arm reproduces the real arm's landings
//!    of the fresh actuations.

use super::aim::{AimOptions, Outside, Thrower};
use super::evaluate::{evaluate_goals, median, CategoryStats, EvaluateOptions};
use crate::actuation::{Actuation, Tau};
use crate::identify::{identify, Identified, IdentifyOptions, Observation, Parameter};
use crate::scenario::Scenario;
use crate::throw::{throw_many, Extent};
use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

/// The parameters fitted first when the observations are too few for all: the torque scale
/// moves every landing most, the damping correlates with it and is fitted last.
const FEWEST_FIRST: [Parameter; 4] = [
    Parameter::Torque,
    Parameter::Stiffness,
    Parameter::Release,
    Parameter::Damping,
];

/// Random actuations drawn per fresh goal wanted, at most, before giving up (most land in the
/// workspace).
const DRAWS_PER_GOAL: usize = 20;

/// What to measure.
#[derive(Debug, Clone)]
pub struct RealArmOptions {
    /// The arm thrown, standing in for hardware: the solver never reads it.
    pub real_arm: Scenario,
    /// Observation throws before the table.
    pub observe: usize,
    /// The table's goals, its seed, refinement, threads and search (as `evaluate`).
    pub evaluate: EvaluateOptions,
    /// The parameters identified (all four by default).
    pub parameters: Vec<Parameter>,
}

/// One point of the learning curve: the fresh goals' open-loop errors on the real arm after
/// `observations` observed throws.
#[derive(Debug, Clone, Serialize)]
pub struct CurvePoint {
    pub observations: usize,
    /// The parameters identified at this point (none at 0: the model's own arm).
    pub fitted: Vec<&'static str>,
    pub mean_mm: f64,
    pub max_mm: f64,
    pub mean_percent: f64,
    pub max_percent: f64,
}

/// How well the identified arm reproduces the real arm on actuations it did not see.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifiedCheck {
    /// The fresh goals' random actuations, thrown on both arms.
    pub actuations: usize,
    pub mean_mm: f64,
    pub max_mm: f64,
    pub max_percent: f64,
}

/// What [`evaluate_real_arm`] measured.
#[derive(Debug, Clone, Serialize)]
pub struct RealArmEvaluation {
    pub d_m: f64,
    pub real_arm: String,
    pub observe: usize,
    /// The fresh goals after the N observations, open loop.
    pub open_loop_categories: BTreeMap<String, CategoryStats>,
    /// And refined on the real arm, when asked for.
    pub refined_categories: Option<BTreeMap<String, CategoryStats>>,
    /// Real-arm throws per goal the refinement took (median).
    pub refine_throws_median: Option<f64>,
    pub learning_curve: Vec<CurvePoint>,
    /// The arm identified from all the observations (none without observations).
    pub identified: Option<Identified>,
    pub identified_check: Option<IdentifiedCheck>,
    /// Each observation throw's miss of the goal it was aimed at, in mm.
    pub observation_errors_mm: Vec<f64>,
    /// Median simulated throws of the identified arm spent correcting a solution.
    pub correction_throws_median: Option<f64>,
    pub solve_ms_median: f64,
    pub solve_ms_max: f64,
    /// What the numbers do not say by themselves: parameters the observations do not
    /// separate, and a real arm the identified parameters cannot match.
    pub warnings: Vec<String>,
}

/// The identified arm should land fresh actuations within this fraction of d of the real
/// arm's landings (0.05 %); beyond it, the arm differs in what is not identified.
pub const IDENTIFIED_TOLERANCE_OF_D: f64 = 5e-4;

/// The numbers of observations the learning curve is measured at: 0, 1, 2, 5, 10, 20, 50, ...
/// up to `observe`, and `observe` itself.
pub fn curve_points(observe: usize) -> Vec<usize> {
    let mut points = vec![0];
    let mut decade = 1;
    'out: loop {
        for step in [1, 2, 5] {
            let n = step * decade;
            if n > observe {
                break 'out;
            }
            points.push(n);
        }
        decade *= 10;
    }
    if points.last() != Some(&observe) {
        points.push(observe);
    }
    points
}

/// The parameters to fit from `n` observations (2n numbers): all asked for when n >= 3, else
/// the first 2n - 1 of them in the order of [`FEWEST_FIRST`].
pub fn parameters_for(n: usize, asked: &[Parameter]) -> Vec<Parameter> {
    let ordered: Vec<Parameter> = FEWEST_FIRST
        .into_iter()
        .filter(|p| asked.contains(p))
        .collect();
    let room = (2 * n).saturating_sub(1);
    ordered.into_iter().take(room).collect()
}

/// Goals the real arm reaches, from random actuations thrown on it.
struct FreshGoals {
    goals: Vec<[f64; 2]>,
    /// The actuation of each goal, and its landing on the real arm.
    taus: Vec<Tau>,
    landings: Vec<[f64; 3]>,
}

/// Fresh goals the real arm reaches: landings of random actuations (uniform in the box) on the
/// real arm that lie in the model's workspace, and those actuations.
fn fresh_goals(
    thrower: &Thrower,
    real_arm: &Scenario,
    goals: usize,
    seed: u64,
) -> Result<FreshGoals> {
    let bound = thrower.scenario.actuation.tau_bound;
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x7265_616c_5f61_726d);
    let (mut picked, mut taus, mut landings) = (Vec::new(), Vec::new(), Vec::new());
    let mut drawn = 0;
    while picked.len() < goals {
        if drawn >= DRAWS_PER_GOAL * goals {
            return Err(Error::invalid(
                "real arm",
                format!(
                    "only {} of {drawn} random throws of '{}' land in the model's workspace: it is too far from the model's arm to evaluate there (learn it instead)",
                    picked.len(),
                    real_arm.name
                ),
            ));
        }
        let batch: Vec<Tau> = (0..goals.min(256))
            .map(|_| std::array::from_fn(|_| rng.random_range(-bound..=bound)))
            .collect();
        drawn += batch.len();
        let actuations: Vec<Actuation> = batch.iter().map(|&t| Actuation::mirrored(t)).collect();
        for (tau, outcome) in
            batch
                .into_iter()
                .zip(throw_many(real_arm, &actuations, Extent::ToRelease))
        {
            let landing = outcome?.landing_point_m;
            let goal = [landing[0], landing[1]];
            if picked.len() < goals && thrower.region.contains(goal) {
                picked.push(goal);
                taus.push(tau);
                landings.push(landing);
            }
        }
    }
    Ok(FreshGoals {
        goals: picked,
        taus,
        landings,
    })
}

/// The arm identified from `observations` (the model's own with none), and the parameters
/// fitted: fitted from the nominal arm and, when given, from `start` (an earlier fit), the
/// better of the two.
pub fn identified_from(
    nominal: &Scenario,
    observations: &[Observation],
    asked: &[Parameter],
    threads: usize,
    start: Option<&Scenario>,
) -> Result<(Option<Identified>, Vec<&'static str>)> {
    let parameters = parameters_for(observations.len(), asked);
    if parameters.is_empty() {
        return Ok((None, Vec::new()));
    }
    let names = parameters.iter().map(|p| p.name()).collect();
    let options = IdentifyOptions {
        parameters,
        threads,
        ..IdentifyOptions::default()
    };
    let mut fit = identify(nominal, observations, &options)?;
    // The fits are ill-conditioned (damping and torque scale correlate strongly): from the
    // earlier fit too, keeping whichever reproduces the observations better.
    if let Some(start) = start {
        let options = IdentifyOptions {
            start: Some(start.clone()),
            ..options
        };
        let again = identify(nominal, observations, &options)?;
        if again.residual_mm < fit.residual_mm {
            fit = again;
        }
    }
    Ok((Some(fit), names))
}

/// [`identified_from`] with every parameter (as many as the observations allow), on every
/// core: what the throws of a session identify as they come (`solve --observations`,
/// [`Adapting`], the workbench).
pub fn identified_with_all(
    nominal: &Scenario,
    observations: &[Observation],
    start: Option<&Scenario>,
) -> Result<(Option<Identified>, Vec<&'static str>)> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    identified_from(nominal, observations, &Parameter::ALL, threads, start)
}

/// Throws on a real arm one after the other, each landing identifying the arm anew for the
/// next throw (what `record --targets` and `video` do with `--real-arm`).
#[derive(Debug, Clone, Default)]
pub struct Adapting {
    pub observations: Vec<Observation>,
}

impl Adapting {
    /// Takes in the open-loop throw of `aim` (made on `thrower`'s real arm) and identifies
    /// the arm from all the throws so far: `thrower`'s next answers are corrected on it.
    /// Nothing without a real arm.
    pub fn observe(&mut self, thrower: &mut Thrower, aim: &super::aim::Aim) -> Result<()> {
        if thrower.real_arm.is_none() {
            return Ok(());
        }
        let landing = aim.open_loop.outcome.landing_point_m;
        self.observations.push(Observation {
            actuation: Actuation::mirrored(aim.open_loop.tau),
            landing_m: [landing[0], landing[1]],
        });
        let (fit, _) = identified_with_all(
            &thrower.scenario,
            &self.observations,
            thrower.identified.as_ref(),
        )?;
        thrower.identified = fit.map(|f| f.scenario);
        Ok(())
    }
}

/// Observes, identifies and evaluates as the module documentation says, on `thrower`'s model
/// (its inverse, if any, is not used: every search starts cold, as in Table 2).
pub fn evaluate_real_arm(
    thrower: &mut Thrower,
    options: &RealArmOptions,
    stop: &AtomicBool,
) -> Result<RealArmEvaluation> {
    super::evaluate::check_goal_count(options.evaluate.goals)?;
    options.real_arm.validate()?;
    let nominal = thrower.scenario.clone();
    thrower.real_arm = Some(options.real_arm.clone());
    thrower.inverse = None;
    let d_m = thrower.region.d_m;
    let evaluate = &options.evaluate;
    let FreshGoals {
        goals,
        taus: fresh_taus,
        landings: fresh_landings,
    } = fresh_goals(thrower, &options.real_arm, evaluate.goals, evaluate.seed)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(evaluate.seed.wrapping_add(1));
    let observation_goals = thrower.region.sample(options.observe, &mut rng);
    let aim_options = AimOptions {
        solve: evaluate.solve.clone(),
        warm_start: false,
        outside: Outside::Refuse,
        ..AimOptions::default()
    };
    let open_loop_options = EvaluateOptions {
        refine: false,
        ..evaluate.clone()
    };

    let mut observations: Vec<Observation> = Vec::new();
    let mut observation_errors_mm = Vec::new();
    let mut curve = Vec::new();
    let mut identified = None;
    let mut last = None;
    for point in curve_points(options.observe) {
        // The observation throws up to this point, aimed with what is known so far.
        while observations.len() < point {
            let goal = observation_goals[observations.len()];
            let aim = thrower.aim(goal, &aim_options)?;
            observation_errors_mm.push(aim.open_loop.error_mm);
            let landing = aim.open_loop.outcome.landing_point_m;
            observations.push(Observation {
                actuation: Actuation::mirrored(aim.open_loop.tau),
                landing_m: [landing[0], landing[1]],
            });
        }
        // Each fit also starts from the last.
        let (fit, fitted) = identified_from(
            &nominal,
            &observations,
            &options.parameters,
            evaluate.threads,
            identified.as_ref().map(|f: &Identified| &f.scenario),
        )?;
        thrower.identified = fit.as_ref().map(|f| f.scenario.clone());
        let stage = format!("real arm, {point} observed");
        let last_point = point == options.observe;
        let table_options = if last_point {
            evaluate
        } else {
            &open_loop_options
        };
        let evaluation = evaluate_goals(thrower, &goals, table_options, &stage, stop)?;
        let all = evaluation.categories["all"];
        curve.push(CurvePoint {
            observations: point,
            fitted,
            mean_mm: all.mean_mm,
            max_mm: all.max_mm,
            mean_percent: all.mean_percent,
            max_percent: all.max_percent,
        });
        identified = fit;
        last = Some(evaluation);
    }
    let evaluation = last.expect("the curve has a last point");
    let identified_check = match &identified {
        Some(fit) => {
            let actuations: Vec<Actuation> =
                fresh_taus.iter().map(|&t| Actuation::mirrored(t)).collect();
            let mut misses = Vec::with_capacity(actuations.len());
            for (outcome, real) in throw_many(&fit.scenario, &actuations, Extent::ToRelease)
                .into_iter()
                .zip(&fresh_landings)
            {
                let p = outcome?.landing_point_m;
                misses.push(1e3 * (p[0] - real[0]).hypot(p[1] - real[1]));
            }
            let max_mm = misses.iter().fold(0.0f64, |m, &e| m.max(e));
            Some(IdentifiedCheck {
                actuations: misses.len(),
                mean_mm: misses.iter().sum::<f64>() / misses.len() as f64,
                max_mm,
                max_percent: 100.0 * max_mm / (1e3 * d_m),
            })
        }
        None => None,
    };
    let corrections: Vec<f64> = evaluation
        .goals
        .iter()
        .filter_map(|g| g.correction_throws.map(|n| n as f64))
        .collect();
    let correction_throws_median = (!corrections.is_empty()).then(|| median(&corrections));
    let refine_throws_median = evaluate.refine.then(|| {
        let throws: Vec<f64> = evaluation
            .goals
            .iter()
            .map(|g| g.refined_throws.unwrap_or(0) as f64)
            .collect();
        median(&throws)
    });
    let mut warnings = identified
        .as_ref()
        .map_or_else(Vec::new, |fit| fit.warnings.clone());
    if let Some(c) = identified_check
        .as_ref()
        .filter(|c| c.max_mm > 1e3 * IDENTIFIED_TOLERANCE_OF_D * d_m)
    {
        warnings.push(format!(
            "the identified arm still lands fresh throws up to {:.3} mm ({:.3} % of d) from where the real arm does: it differs in what is not identified (radius, length, density, elements, ramps): measure those into its scenario and `elastoss learn --scenario` it",
            c.max_mm, c.max_percent
        ));
    }
    Ok(RealArmEvaluation {
        d_m,
        real_arm: options.real_arm.name.clone(),
        observe: options.observe,
        open_loop_categories: evaluation.categories,
        refined_categories: evaluation.refined_categories,
        refine_throws_median,
        learning_curve: curve,
        identified,
        identified_check,
        observation_errors_mm,
        correction_throws_median,
        solve_ms_median: evaluation.solve_ms_median,
        solve_ms_max: evaluation.solve_ms_max,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_curve_is_measured_at_1_2_5_and_at_the_end() {
        assert_eq!(curve_points(0), [0]);
        assert_eq!(curve_points(1), [0, 1]);
        assert_eq!(curve_points(20), [0, 1, 2, 5, 10, 20]);
        assert_eq!(curve_points(30), [0, 1, 2, 5, 10, 20, 30]);
        assert_eq!(curve_points(100), [0, 1, 2, 5, 10, 20, 50, 100]);
    }

    #[test]
    fn few_observations_fit_fewer_parameters_than_numbers() {
        let all = Parameter::ALL;
        assert!(parameters_for(0, &all).is_empty());
        assert_eq!(parameters_for(1, &all), [Parameter::Torque]);
        assert_eq!(parameters_for(2, &all).len(), 3);
        assert_eq!(parameters_for(3, &all).len(), 4);
        assert_eq!(
            parameters_for(1, &[Parameter::Damping, Parameter::Stiffness]),
            [Parameter::Stiffness]
        );
    }
}
