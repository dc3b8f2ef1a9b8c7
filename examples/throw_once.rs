//! Runs one paper throw to the end and prints its landing point (for profiling).
use elastoss::actuation::Actuation;
use elastoss::scenario::Scenario;
use elastoss::throw::{throw, Extent};

fn main() {
    let scenario = Scenario::paper();
    let actuation = Actuation::mirrored([0.5, -0.3, 0.1, -0.1, 0.3, -0.5]);
    let outcome = throw(&scenario, &actuation, Extent::ToRelease).expect("the throw runs");
    println!("{:?}", outcome.landing_point_m);
}
