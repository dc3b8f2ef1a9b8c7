//! Click-to-first-frame and solve times of the headless workbench for random clicks in a
//! square around the base, outside the reachable workspace included (the measure:
//! 200 clicks in a square of 5 m side). Prints one JSON object.
//!
//!   cargo run --release --example click_latency [CLICKS] [SIDE_M] [SEED]

use elastoss::app::headless::{run_headless, HeadlessOptions};
use elastoss::app::WorkbenchConfig;
use elastoss::render::camera::Camera;
use elastoss::solve::evaluate::median;
use elastoss::target::Target;
use rand::{Rng, SeedableRng};

fn main() -> elastoss::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, default: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(default);
    let (clicks, side_m, seed) = (arg(0, 200.0) as usize, arg(1, 5.0), arg(2, 1.0) as u64);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let half = 0.5 * side_m;
    let targets: Vec<Target> = (0..clicks)
        .map(|_| Target::Ground([rng.random_range(-half..half), rng.random_range(-half..half)]))
        .collect();
    // Straight down from far enough that the whole square is in view.
    let camera = Camera {
        distance_m: 1.6 * side_m + 2.0,
        ..Camera::top()
    };
    let options = HeadlessOptions {
        targets,
        size: [1800, 1400],
        camera: Some(camera),
        // The throws play fast: only the click's answer is measured.
        speed: 1.0,
        frame_dt_s: 0.1,
        ..HeadlessOptions::default()
    };
    let report = run_headless(WorkbenchConfig::shipped(None), &options)?;
    let click: Vec<f64> = report
        .throws
        .iter()
        .map(|t| t.click_to_first_frame_ms)
        .collect();
    let solve: Vec<f64> = report.throws.iter().map(|t| t.solve_ms).collect();
    let outside = report.throws.iter().filter(|t| t.goal != t.target).count();
    let max = |v: &[f64]| v.iter().fold(0.0f64, |m, &x| m.max(x));
    println!(
        "{}",
        serde_json::json!({
            "clicks": report.throws.len(),
            "outside_workspace": outside,
            "square_m": side_m,
            "click_to_first_frame_ms_median": median(&click),
            "click_to_first_frame_ms_max": max(&click),
            "solve_ms_median": median(&solve),
            "solve_ms_max": max(&solve),
        })
    );
    Ok(())
}
