//! The Rust half of `scripts/compare_solve.sh`: Basin-Hopping on a model for goals from a JSON
//! file, one thread, printing per-goal time and residual (the model's miss) as JSON.
//!
//!   solve_goals goals MODEL.json N SEED OUT.json   draw N goals over the model's workspace
//!   solve_goals solve MODEL.json GOALS.json TOL    solve them, stopping below TOL metres

use elastoss::model::{Model, Predictor};
use elastoss::solve::evaluate::median;
use elastoss::solve::goal::{GoalSolver, SolveOptions};
use rand::SeedableRng;

fn main() -> elastoss::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = || {
        elastoss::Error::new("usage: solve_goals goals MODEL N SEED OUT | solve MODEL GOALS TOL")
    };
    let model = Model::load(args.get(1).ok_or_else(usage)?.as_ref())?;
    match args.first().map(String::as_str) {
        Some("goals") => {
            let region = model.workspace.clone().ok_or_else(usage)?;
            let n: usize = args.get(2).and_then(|a| a.parse().ok()).ok_or_else(usage)?;
            let seed: u64 = args.get(3).and_then(|a| a.parse().ok()).ok_or_else(usage)?;
            let goals = region.sample(n, &mut rand::rngs::StdRng::seed_from_u64(seed));
            let out = args.get(4).ok_or_else(usage)?;
            std::fs::write(out, serde_json::to_string(&goals).unwrap())
                .map_err(|e| elastoss::Error::io("write", out.as_ref(), e))?;
        }
        Some("solve") => {
            let path = args.get(2).ok_or_else(usage)?;
            let text = std::fs::read_to_string(path)
                .map_err(|e| elastoss::Error::io("read", path.as_ref(), e))?;
            let goals: Vec<[f64; 2]> =
                serde_json::from_str(&text).map_err(|e| elastoss::Error::new(e.to_string()))?;
            let tol: f64 = args.get(3).and_then(|a| a.parse().ok()).ok_or_else(usage)?;
            let predictor = Predictor::new(&model);
            let options = SolveOptions {
                predicted_miss_tolerance_m: tol,
                ..SolveOptions::default()
            };
            let mut solver = GoalSolver::new(&predictor, 0.5, &options)?;
            let mut times = Vec::new();
            let mut residuals = Vec::new();
            for goal in &goals {
                let s = solver.solve(*goal, &[])?;
                times.push(s.solve_ms);
                residuals.push(s.predicted_miss_m);
            }
            println!(
                "{}",
                serde_json::json!({
                    "solver": "elastoss Basin-Hopping + projected L-BFGS",
                    "miss_tol_m": tol,
                    "goals": goals.len(),
                    "median_solve_ms": median(&times),
                    "max_solve_ms": times.iter().fold(0.0f64, |m, &t| m.max(t)),
                    "median_residual_m": median(&residuals),
                    "max_residual_m": residuals.iter().fold(0.0f64, |m, &r| m.max(r)),
                })
            );
        }
        _ => return Err(usage()),
    }
    Ok(())
}
