//! Experiment: throws where the thrower's solutions lie.
//!
//!   augment MODEL.json INVERSE.json|- N SEED OUT.csv
//! draws N goals over the model's workspace, solves each (warm start from the inverse), throws
//! the solutions on the model's arm and writes them as dataset rows.

use elastoss::model::{InverseModel, Model, Predictor};
use elastoss::solve::goal::{GoalSolver, SolveOptions};
use rand::SeedableRng;
use std::sync::atomic::AtomicBool;

fn main() -> elastoss::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let model = Model::load(args[0].as_ref())?;
    let inverse = (args[1] != "-")
        .then(|| InverseModel::load(args[1].as_ref()))
        .transpose()?;
    let n: usize = args[2].parse().unwrap();
    let seed: u64 = args[3].parse().unwrap();
    let scenario = model.arm().cloned().unwrap_or_else(elastoss::scenario::Scenario::paper);
    let region = model.workspace.clone().unwrap();
    let goals = region.sample(n, &mut rand::rngs::StdRng::seed_from_u64(seed));
    let predictor = Predictor::new(&model);
    let tau_bound = scenario.actuation.tau_bound;
    let stop = AtomicBool::new(false);
    let inverse_only = std::env::var("INVERSE_ONLY").is_ok();
    let options = SolveOptions {
        seed,
        ..SolveOptions::default()
    };
    let taus = elastoss::parallel::map_with(
        goals.len(),
        2,
        &stop,
        || {
            let solver = GoalSolver::new(&predictor, tau_bound, &options).unwrap();
            match &inverse {
                Some(inverse) => solver.with_inverse(inverse),
                None => solver,
            }
        },
        |solver, i| {
            if inverse_only {
                inverse.as_ref().unwrap().predict(goals[i])
            } else {
                solver.solve(goals[i], &[]).unwrap().tau
            }
        },
        |_| {},
    );
    let chunk = 64;
    let chunks = taus.len().div_ceil(chunk);
    let rows = elastoss::parallel::map_with(
        chunks,
        2,
        &stop,
        || (),
        |_, c| {
            let part = &taus[c * chunk..((c + 1) * chunk).min(taus.len())];
            elastoss::dataset::simulate_rows(&scenario, part)
        },
        |_| {},
    );
    let mut out = String::new();
    for row in rows.into_iter().flatten() {
        elastoss::dataset::format_row(&row?, &mut out);
    }
    std::fs::write(&args[4], out).unwrap();
    Ok(())
}
