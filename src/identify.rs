//! Identifying the arm: its physical parameters fitted to throws observed on it, by least
//! squares through the simulator.
//!
//! A real arm never matches its scenario file. Given throws seen on it (their actuation sets
//! and where they landed), [`identify`] finds the scenario whose simulated landings match
//! them best, moving only the parameters asked for ([`Parameter`]) by Levenberg-Marquardt:
//! the continuous ones on log scale (a factor on the nominal value, forward differences of
//! 0.01 %), the release as a shift in time steps (the landing moves smoothly with the release
//! time; a trial is thrown at the nearest whole step, the derivative is the difference of one
//! step), then the release polished by single steps. Every landing is simulated ([`throw_many`], batched), so the fit is exact
//! to the throw model; the uncertainties are the Gauss-Newton covariance sigma^2 (J^T J)^-1
//! with sigma^2 the residual variance, and two parameters whose estimates correlate beyond
//! [`INSEPARABLE_CORRELATION`] are reported as not separated by the observations.

use crate::actuation::{Actuation, Tau};
use crate::scenario::Scenario;
use crate::throw::{throw_many, Arm, Extent, ThrowOutcome};
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// The most observations one fit reads (each is simulated once per trial parameter set).
pub const MAX_OBSERVATIONS: usize = 10_000;

/// Correlation of two estimates above which the observations are said not to separate them.
pub const INSEPARABLE_CORRELATION: f64 = 0.98;

/// Moves of the fitted release by a whole step, each with its own fit of the continuous
/// parameters, at most (see [`identify`]).
const RELEASE_MOVES: usize = 8;

/// Iterations at most of the continuous parameters' fit at a neighbouring release step: it
/// starts next to its minimum (a step is a small change for them), and most neighbours are
/// worse, so their fits are kept short.
const NEIGHBOUR_ITERATIONS: usize = 10;

/// The observations' rms miss in mm below which a fit cut at its iteration limit is not
/// reported as still improving (a nanometre: far below any landing measurement).
const SETTLED_MM: f64 = 1e-6;

/// One throw seen on the arm: what was thrown and where it landed on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub actuation: Actuation,
    pub landing_m: [f64; 2],
}

/// The columns an observation file must have: the dataset's names for the actuation sets and
/// the landing on the ground.
const REQUIRED: [&str; 14] = [
    "tau_ru_a1",
    "tau_ru_a2",
    "tau_ru_a3",
    "tau_ru_b1",
    "tau_ru_b2",
    "tau_ru_b3",
    "tau_a1",
    "tau_a2",
    "tau_a3",
    "tau_b1",
    "tau_b2",
    "tau_b3",
    "landing_x",
    "landing_y",
];

/// Reads an observation file: CSV with a header naming at least the columns `tau_ru_a1` ..
/// `tau_b3`, `landing_x` and `landing_y` (the dataset's names; other columns, such as
/// `landing_z` or the release state, are read past), one throw per row. Refuses, naming the file, line and column, a missing column, a value
/// that is not a finite number, an empty file and more than [`MAX_OBSERVATIONS`] rows.
pub fn read_observations(path: &Path) -> Result<Vec<Observation>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io("open", path, e))?;
    let mut lines = std::io::BufReader::new(file).lines();
    let at = |line: usize| format!("{}:{line}", path.display());
    let header = match lines.next() {
        Some(line) => line.map_err(|e| Error::io("read", path, e))?,
        None => return Err(Error::invalid(path.display(), "is empty (no header)")),
    };
    let names: Vec<&str> = header
        .trim_end_matches('\r')
        .split(',')
        .map(str::trim)
        .collect();
    let mut columns = [0usize; 14];
    for (column, name) in columns.iter_mut().zip(REQUIRED) {
        *column = names.iter().position(|n| *n == name).ok_or_else(|| {
            Error::invalid(
                at(1),
                format!("has no column '{name}' (an observation needs tau_ru_a1..tau_b3, landing_x, landing_y)"),
            )
        })?;
    }
    let mut observations = Vec::new();
    for (index, line) in lines.enumerate() {
        let line_no = index + 2;
        let line = line.map_err(|e| Error::io("read", path, e))?;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() {
            continue;
        }
        if observations.len() == MAX_OBSERVATIONS {
            return Err(Error::invalid(
                path.display(),
                format!("has more than the limit of {MAX_OBSERVATIONS} observations"),
            ));
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut values = [0.0; 14];
        for ((value, &column), name) in values.iter_mut().zip(&columns).zip(REQUIRED) {
            let text = fields
                .get(column)
                .ok_or_else(|| Error::invalid(at(line_no), format!("has no value for '{name}'")))?;
            *value = text
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::invalid(
                        at(line_no),
                        format!("'{name}' = '{text}' is not a finite number"),
                    )
                })?;
        }
        let tau = |offset: usize| -> Tau { std::array::from_fn(|k| values[offset + k]) };
        observations.push(Observation {
            actuation: Actuation {
                run_up: tau(0),
                forward: tau(6),
            },
            landing_m: [values[12], values[13]],
        });
    }
    if observations.is_empty() {
        return Err(Error::invalid(path.display(), "holds no observation"));
    }
    Ok(observations)
}

/// The columns [`ObservedArm`] writes: the dataset's names for the actuation sets, the landing
/// and the release state.
pub const OBSERVATION_HEADER: &str = "tau_ru_a1,tau_ru_a2,tau_ru_a3,tau_ru_b1,tau_ru_b2,tau_ru_b3,\
tau_a1,tau_a2,tau_a3,tau_b1,tau_b2,tau_b3,landing_x,landing_y,landing_z,\
release_x,release_y,release_z,release_vx,release_vy,release_vz";

/// An arm whose throws are appended to an observation file as they are made, one row each
/// ([`OBSERVATION_HEADER`]; the header starts a new or empty file): what a session on a real
/// arm leaves for [`identify`].
pub struct ObservedArm<'a> {
    arm: &'a mut dyn Arm,
    path: PathBuf,
}

impl<'a> ObservedArm<'a> {
    /// Observes `arm` into `path`; refuses a file that has other columns (its rows would not
    /// line up) or is not a regular file.
    pub fn new(arm: &'a mut dyn Arm, path: &Path) -> Result<ObservedArm<'a>> {
        crate::files::check_replaceable(path)?;
        if let Ok(text) = std::fs::read_to_string(path) {
            if let Some(header) = text.lines().next() {
                if header.trim_end_matches('\r') != OBSERVATION_HEADER {
                    return Err(Error::invalid(
                        path.display(),
                        "has other columns than the observations written here; give a new file",
                    ));
                }
            }
        }
        Ok(ObservedArm {
            arm,
            path: path.to_path_buf(),
        })
    }
}

impl Arm for ObservedArm<'_> {
    fn throw(&mut self, actuation: &Actuation) -> Result<ThrowOutcome> {
        let outcome = self.arm.throw(actuation)?;
        let mut line = String::new();
        let empty = std::fs::metadata(&self.path).map_or(true, |m| m.len() == 0);
        if empty {
            line.push_str(OBSERVATION_HEADER);
            line.push('\n');
        }
        let values = actuation
            .inputs()
            .into_iter()
            .chain(outcome.landing_point_m)
            .chain(outcome.release.position_m)
            .chain(outcome.release.velocity_m_s);
        let row: Vec<String> = values.map(|v| v.to_string()).collect();
        line.push_str(&row.join(","));
        line.push('\n');
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .map_err(|e| Error::io("open", &self.path, e))?;
        // One write per row: a crash can cut at most the last row (which the reader names).
        file.write_all(line.as_bytes())
            .and_then(|()| file.sync_data())
            .map_err(|e| Error::io("write", &self.path, e))?;
        Ok(outcome)
    }
}

/// A physical parameter the fit may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Parameter {
    /// Young's modulus, with the shear modulus in proportion (the material's Poisson ratio
    /// kept).
    Stiffness,
    /// The damper's rate.
    Damping,
    /// The torque density scale k.
    Torque,
    /// The release time, in whole time steps.
    Release,
}

impl Parameter {
    /// Every parameter, the default fit.
    pub const ALL: [Parameter; 4] = [
        Parameter::Stiffness,
        Parameter::Damping,
        Parameter::Torque,
        Parameter::Release,
    ];

    /// The short name (`stiffness`, `damping`, `torque`, `release`).
    pub fn name(self) -> &'static str {
        match self {
            Parameter::Stiffness => "stiffness",
            Parameter::Damping => "damping",
            Parameter::Torque => "torque",
            Parameter::Release => "release",
        }
    }

    /// The parameter of a short name.
    pub fn from_name(name: &str) -> Option<Parameter> {
        Parameter::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The scenario field the value is reported as.
    pub fn field(self) -> &'static str {
        match self {
            Parameter::Stiffness => "youngs_modulus_pa",
            Parameter::Damping => "damping_per_s",
            Parameter::Torque => "torque_density_scale_nm_per_m",
            Parameter::Release => "release_s",
        }
    }

    /// The value in `scenario`.
    pub fn value(self, scenario: &Scenario) -> f64 {
        match self {
            Parameter::Stiffness => scenario.rod.youngs_modulus_pa,
            Parameter::Damping => scenario.rod.damping_per_s,
            Parameter::Torque => scenario.actuation.torque_density_scale_nm_per_m,
            Parameter::Release => scenario.release_s,
        }
    }
}

/// What to fit.
#[derive(Debug, Clone)]
pub struct IdentifyOptions {
    /// The parameters moved; the others keep the nominal arm's values.
    pub parameters: Vec<Parameter>,
    /// Levenberg-Marquardt iterations at most.
    pub max_iterations: usize,
    /// Worker threads for the trial throws.
    pub threads: usize,
    /// Where the fit starts: an earlier fit of the same arm (its values of the parameters
    /// fitted); `None`: the nominal arm.
    pub start: Option<Scenario>,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            parameters: Parameter::ALL.to_vec(),
            max_iterations: 30,
            threads: 1,
            start: None,
        }
    }
}

/// What the fit found.
#[derive(Debug, Clone, Serialize)]
pub struct Identified {
    /// The fitted arm: the nominal scenario with the fitted values, named `<name>-identified`.
    pub scenario: Scenario,
    /// The fitted values, by scenario field.
    pub parameters: BTreeMap<String, f64>,
    /// One standard deviation of each fitted value, by field (the release: its resolution,
    /// one time step, when the fit is exact to within it).
    pub uncertainties: BTreeMap<String, f64>,
    /// Root mean square of the fitted arm's landing misses on the observations, in mm.
    pub residual_mm: f64,
    /// The largest of those misses, in mm.
    pub max_residual_mm: f64,
    /// The nominal arm's root mean square miss on the same observations, in mm.
    pub nominal_residual_mm: f64,
    pub observations: usize,
    pub iterations: usize,
    /// Simulated throws the fit took.
    pub throws: usize,
    /// Pairs of parameters the observations do not separate, and other caveats.
    pub warnings: Vec<String>,
}

/// The continuous parameters' log factors and the release step, applied to `nominal`.
fn arm(
    nominal: &Scenario,
    continuous: &[Parameter],
    log_factors: &[f64],
    release_step: usize,
) -> Scenario {
    let mut arm = nominal.clone();
    for (parameter, log_factor) in continuous.iter().zip(log_factors) {
        let factor = log_factor.exp();
        match parameter {
            Parameter::Stiffness => {
                arm.rod.youngs_modulus_pa = nominal.rod.youngs_modulus_pa * factor;
                arm.rod.shear_modulus_pa = nominal.rod.shear_modulus_pa * factor;
            }
            Parameter::Damping => arm.rod.damping_per_s = nominal.rod.damping_per_s * factor,
            Parameter::Torque => {
                arm.actuation.torque_density_scale_nm_per_m =
                    nominal.actuation.torque_density_scale_nm_per_m * factor
            }
            Parameter::Release => unreachable!("the release is fitted in whole steps"),
        }
    }
    arm.release_s = release_step as f64 * nominal.time_step_s;
    arm
}

/// The landing misses (x and y, metres) of `arm` on the observations, or `None` when the arm
/// is not valid or a throw diverges (a trial that is then refused).
fn residuals(arm: &Scenario, observations: &[Observation]) -> Option<DVector<f64>> {
    arm.validate().ok()?;
    let actuations: Vec<Actuation> = observations.iter().map(|o| o.actuation).collect();
    let outcomes = throw_many(arm, &actuations, Extent::ToRelease);
    let mut r = DVector::zeros(2 * observations.len());
    for (k, (outcome, observed)) in outcomes.into_iter().zip(observations).enumerate() {
        let landing = outcome.ok()?.landing_point_m;
        r[2 * k] = landing[0] - observed.landing_m[0];
        r[2 * k + 1] = landing[1] - observed.landing_m[1];
    }
    Some(r)
}

/// A trial: its unknowns (log factors, then the release shift in steps when fitted), the
/// release step it was thrown with, misses and cost.
#[derive(Debug, Clone)]
struct Trial {
    x: Vec<f64>,
    release_step: usize,
    r: DVector<f64>,
    cost: f64,
}

/// Fits `options.parameters` of `nominal` to `observations` (see the module docs).
pub fn identify(
    nominal: &Scenario,
    observations: &[Observation],
    options: &IdentifyOptions,
) -> Result<Identified> {
    nominal.validate()?;
    if observations.is_empty() {
        return Err(Error::invalid("observations", "none given"));
    }
    if options.parameters.is_empty() {
        return Err(Error::invalid("parameters", "none to fit"));
    }
    let continuous: Vec<Parameter> = Parameter::ALL
        .into_iter()
        .filter(|p| *p != Parameter::Release && options.parameters.contains(p))
        .collect();
    let fit_release = options.parameters.contains(&Parameter::Release);
    let unknowns = continuous.len() + usize::from(fit_release);
    if 2 * observations.len() <= unknowns {
        return Err(Error::invalid(
            "observations",
            format!(
                "{} observations give {} numbers, not more than the {unknowns} parameters to fit",
                observations.len(),
                2 * observations.len()
            ),
        ));
    }
    let nominal_step = nominal.release_step() as f64;
    let k = continuous.len();
    // The release step of unknowns `x` (its shift is x[k] when fitted), never before step 1.
    let step_of = |x: &[f64]| -> usize {
        if fit_release {
            (nominal_step + x[k]).round().max(1.0) as usize
        } else {
            nominal.release_step()
        }
    };
    let throws = std::cell::Cell::new(0);
    // All trials of one round at once, on the worker threads.
    let evaluate = |trials: Vec<Vec<f64>>| -> Vec<Option<Trial>> {
        throws.set(throws.get() + trials.len() * observations.len());
        let never = std::sync::atomic::AtomicBool::new(false);
        crate::parallel::map_with(
            trials.len(),
            options.threads,
            &never,
            || (),
            |_, t| {
                let x = &trials[t];
                let release_step = step_of(x);
                let r = residuals(
                    &arm(nominal, &continuous, &x[..k], release_step),
                    observations,
                )?;
                Some(Trial {
                    x: x.clone(),
                    release_step,
                    cost: r.norm_squared(),
                    r,
                })
            },
            |_| {},
        )
    };
    // The differences of each unknown: 0.01 % for a factor, one step for the release.
    let steps: Vec<f64> = (0..unknowns)
        .map(|j| if j < k { 1e-4 } else { 1.0 })
        .collect();
    // `best`'s unknowns with the release moved `by` whole steps from the step it was thrown at.
    let release_moved = |best: &Trial, by: f64| -> Vec<f64> {
        let mut x = best.x.clone();
        x[k] = best.release_step as f64 + by - nominal_step;
        x
    };
    // The Jacobian of the misses in the first `columns` unknowns (all, or the continuous ones).
    let jacobian_in = |best: &Trial, columns: usize| -> Result<DMatrix<f64>> {
        let probes = (0..columns)
            .map(|j| {
                if j == k {
                    return release_moved(best, steps[j]);
                }
                let mut x = best.x.clone();
                x[j] += steps[j];
                x
            })
            .collect();
        let mut jacobian = DMatrix::zeros(best.r.len(), columns);
        for (j, probe) in evaluate(probes).into_iter().enumerate() {
            let probe = probe
                .ok_or_else(|| Error::new("a throw diverged while probing the fit's Jacobian"))?;
            jacobian.set_column(j, &((&probe.r - &best.r) / steps[j]));
        }
        Ok(jacobian)
    };
    let Some(nominal_trial) = evaluate(vec![vec![0.0; unknowns]]).pop().flatten() else {
        return Err(Error::new(
            "the nominal arm diverges on an observed actuation: nothing to fit from",
        ));
    };
    let nominal_cost = nominal_trial.cost;
    // From the start given, when it is valid and no worse than the nominal arm.
    let mut best = nominal_trial;
    if let Some(start) = &options.start {
        let mut x: Vec<f64> = continuous
            .iter()
            .map(|p| (p.value(start) / p.value(nominal)).ln())
            .collect();
        if fit_release {
            x.push(start.release_step() as f64 - nominal_step);
        }
        if x.iter().all(|v| v.is_finite()) {
            if let Some(trial) = evaluate(vec![x]).pop().flatten() {
                if trial.cost <= best.cost {
                    best = trial;
                }
            }
        }
    }
    // Levenberg-Marquardt from `start` for at most `max_iterations`: with the release free
    // (a continuous shift, thrown at the nearest step, and the steps either side tried after
    // each iteration), or held at `start`'s step (only the continuous unknowns move). Returns
    // the best trial, the iterations run and whether it stopped at `max_iterations` still
    // improving.
    let levenberg_marquardt =
        |start: Trial, release_free: bool, max_iterations: usize| -> Result<(Trial, usize, bool)> {
            let free = if release_free { unknowns } else { k };
            let mut best = start;
            let mut lambda = 1e-3;
            let mut iterations = 0;
            while iterations < max_iterations && best.cost > 0.0 {
                iterations += 1;
                let before = best.cost;
                let jacobian = jacobian_in(&best, free)?;
                let a = jacobian.transpose() * &jacobian;
                let g = jacobian.transpose() * &best.r;
                // Damp the Gauss-Newton step until it lowers the cost.
                for _ in 0..12 {
                    let mut damped = a.clone();
                    for j in 0..free {
                        damped[(j, j)] += lambda * a[(j, j)].max(f64::MIN_POSITIVE);
                    }
                    let Some(step) = damped.lu().solve(&(-&g)) else {
                        lambda *= 10.0;
                        continue;
                    };
                    let mut x = best.x.clone();
                    for (x, s) in x.iter_mut().zip(step.iter()) {
                        *x += s;
                    }
                    match evaluate(vec![x]).pop().flatten() {
                        Some(trial) if trial.cost < best.cost => {
                            best = trial;
                            lambda = (lambda / 3.0).max(1e-12);
                            break;
                        }
                        _ => lambda *= 4.0,
                    }
                }
                if release_free && fit_release {
                    // The nearest whole steps either side of the one thrown.
                    let probes = [-1.0, 1.0]
                        .into_iter()
                        .map(|by| release_moved(&best, by))
                        .collect();
                    if let Some(better) = evaluate(probes)
                        .into_iter()
                        .flatten()
                        .filter(|t| t.cost < best.cost)
                        .min_by(|a, b| a.cost.total_cmp(&b.cost))
                    {
                        best = better;
                    }
                }
                if before - best.cost <= 1e-12 * before {
                    return Ok((best, iterations, false));
                }
            }
            let stalled = best.cost > 0.0;
            Ok((best, iterations, stalled))
        };
    let (mut best, mut iterations, mut stalled) =
        levenberg_marquardt(best, true, options.max_iterations)?;
    if fit_release {
        // Near the optimum a whole release step is made up for by the continuous parameters
        // (stiffness most), so the fit can settle a step away from the arm's release: the step
        // either side, each with its own fit of the continuous parameters, may hold a lower
        // minimum that no single step from here reaches. Moved while one is lower.
        for _ in 0..RELEASE_MOVES {
            let neighbours = evaluate([-1.0, 1.0].map(|by| release_moved(&best, by)).to_vec());
            let mut moved = false;
            for start in neighbours.into_iter().flatten() {
                let (trial, more, cut) = levenberg_marquardt(
                    start,
                    false,
                    options.max_iterations.min(NEIGHBOUR_ITERATIONS),
                )?;
                iterations += more;
                if trial.cost < best.cost {
                    best = trial;
                    stalled = cut;
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
    }
    // The Jacobian at the optimum, the release's column included.
    let jacobian = jacobian_in(&best, unknowns)?;

    // The covariance at the optimum, on its Jacobian (the release's column included, so that
    // its correlation with the others counts).
    let n = best.r.len();
    let mut warnings = Vec::new();
    let dof = n.saturating_sub(unknowns).max(1);
    let variance = best.cost / dof as f64;
    let mut parameters = BTreeMap::new();
    let mut uncertainties = BTreeMap::new();
    let fitted = arm(nominal, &continuous, &best.x[..k], best.release_step);
    let names: Vec<Parameter> = continuous
        .iter()
        .copied()
        .chain(fit_release.then_some(Parameter::Release))
        .collect();
    let a = jacobian.transpose() * &jacobian;
    match a.try_inverse() {
        Some(inverse) => {
            for (i, parameter) in names.iter().enumerate() {
                let sd = (variance * inverse[(i, i)]).max(0.0).sqrt();
                let sd = match parameter {
                    // A shift in steps; never finer than the step itself.
                    Parameter::Release => (sd * nominal.time_step_s).max(nominal.time_step_s),
                    _ => parameter.value(&fitted) * sd,
                };
                uncertainties.insert(parameter.field().to_string(), sd);
                for (j, other) in names.iter().enumerate().skip(i + 1) {
                    let correlation = inverse[(i, j)] / (inverse[(i, i)] * inverse[(j, j)]).sqrt();
                    if correlation.abs() > INSEPARABLE_CORRELATION {
                        warnings.push(format!(
                            "the observations do not separate {} and {} (correlation {correlation:.3}): throw more varied actuations",
                            parameter.name(),
                            other.name()
                        ));
                    }
                }
            }
        }
        None => warnings.push(
            "the observations do not determine the parameters (a singular fit): throw more varied actuations"
                .to_string(),
        ),
    }
    for parameter in &continuous {
        parameters.insert(parameter.field().to_string(), parameter.value(&fitted));
    }
    if fit_release {
        parameters.insert(Parameter::Release.field().to_string(), fitted.release_s);
    }
    let rms = |cost: f64| 1e3 * (cost / observations.len() as f64).sqrt();
    // A fit that still creeps at a nanometre's miss has nothing left to find.
    if stalled && rms(best.cost) > SETTLED_MM {
        warnings.push(format!(
            "stopped after {} iterations, still improving",
            options.max_iterations
        ));
    }
    let misses: Vec<f64> = (0..observations.len())
        .map(|k| best.r[2 * k].hypot(best.r[2 * k + 1]))
        .collect();
    let mut scenario = fitted;
    scenario.name = format!("{}-identified", nominal.name);
    scenario.validate()?;
    Ok(Identified {
        scenario,
        parameters,
        uncertainties,
        residual_mm: rms(best.cost),
        max_residual_mm: 1e3 * misses.iter().cloned().fold(0.0, f64::max),
        nominal_residual_mm: rms(nominal_cost),
        observations: observations.len(),
        iterations,
        throws: throws.get(),
        warnings,
    })
}
