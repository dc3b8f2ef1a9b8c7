//! The rod against closed-form mechanics. Each test states its tolerance.

use elastoss::rod::{Rod, RodModel};
use elastoss::scenario::Scenario;
use std::f64::consts::PI;

/// The paper rod without gravity and with the given damping.
fn free_rod_model(damping_per_s: f64) -> RodModel {
    let mut model = RodModel::new(&Scenario::paper());
    model.gravity_m_s2 = 0.0;
    model.damping_per_s = damping_per_s;
    model
}

fn run(rod: &mut Rod, steps: usize, couple_d1: &[f64], couple_d2: &[f64]) {
    for _ in 0..steps {
        rod.step(couple_d1, couple_d2)
            .expect("the rod stays finite");
    }
}

/// A clamped rod under a constant couple M about d1 at its tip settles into an arc of
/// curvature M / (E I): every Voronoi curvature and the tip position within 1 %.
#[test]
fn tip_couple_bends_the_rod_into_an_arc_of_curvature_m_over_ei() {
    let model = free_rod_model(10.0);
    let n = model.elements;
    let ei = model.bend_stiffness[0];
    let curvature = 1.0; // 1/m: the tip turns through about 57 degrees
    let couple = curvature * ei;
    let mut couple_d1 = vec![0.0; n];
    couple_d1[n - 1] = couple;
    let zeros = vec![0.0; n];
    let dt = model.time_step_s;
    let mut rod = Rod::new(model);
    run(&mut rod, (4.0 / dt) as usize, &couple_d1, &zeros);

    let mut worst = 0.0f64;
    for j in 0..n - 1 {
        let kappa = rod.curvature(j);
        worst = worst.max((kappa[0] - curvature).abs() / curvature);
        assert!(
            (kappa[0] - curvature).abs() < 0.01 * curvature,
            "Voronoi {j}: kappa = {kappa:?}, expected {curvature} about d1"
        );
        assert!(
            kappa[1].abs() < 1e-9 && kappa[2].abs() < 1e-9,
            "no bending about d2, no twist"
        );
    }
    // The arc from the origin, starting along -z and turning toward +y.
    let length = 1.0;
    let expected = [
        0.0,
        (1.0 - (curvature * length).cos()) / curvature,
        -(curvature * length).sin() / curvature,
    ];
    let tip = rod.tip_position();
    let miss = ((tip[0] - expected[0]).powi(2)
        + (tip[1] - expected[1]).powi(2)
        + (tip[2] - expected[2]).powi(2))
    .sqrt();
    eprintln!("arc: worst curvature error {worst:.3e} (relative), tip off the arc by {miss:.3e} m");
    // The tip's 1 % offset is the discretisation's (the clamped element 0 stays straight, so
    // the turning starts at node 1): the nodes themselves sit on the discrete arc, the polygon
    // whose element e points at angle e kappa l_hat from -z, to 0.1 mm.
    let l_hat = length / n as f64;
    let mut node = [0.0f64; 3];
    for i in 1..=n {
        let angle = (i - 1) as f64 * curvature * l_hat;
        node = [
            0.0,
            node[1] + l_hat * angle.sin(),
            node[2] - l_hat * angle.cos(),
        ];
        let p = rod.node_position(i);
        let off = (p[1] - node[1]).hypot(p[2] - node[2]).hypot(p[0]);
        assert!(off < 1e-4, "node {i} is {off} m off the discrete arc");
    }
    assert!(
        miss < 0.01 * length,
        "tip {tip:?} vs the arc's end {expected:?}"
    );
}

/// First bending mode of a clamped-free beam: phi(s) = cosh(bs) - cos(bs) - c (sinh(bs) - sin(bs)).
fn first_mode(s: f64, beta: f64) -> (f64, f64) {
    let c = ((beta).cosh() + (beta).cos()) / ((beta).sinh() + (beta).sin());
    let x = beta * s;
    let value = x.cosh() - x.cos() - c * (x.sinh() - x.sin());
    let slope = beta * (x.sinh() + x.sin() - c * (x.cosh() - x.cos()));
    (value, slope)
}

/// Sets a small velocity field in the shape of the first mode, toward +y.
fn excite_first_mode(rod: &mut Rod, tip_speed: f64) {
    let n = rod.model().elements;
    let l_hat = rod.model().element_length_m;
    let beta = 1.875_104_068_711_961;
    let (tip_value, _) = first_mode(1.0, beta);
    for i in 1..=n {
        let (value, _) = first_mode(i as f64 * l_hat, beta);
        rod.set_node_velocity(i, [0.0, tip_speed * value / tip_value, 0.0]);
    }
    for e in 1..n {
        let (_, slope) = first_mode((e as f64 + 0.5) * l_hat, beta);
        // A section turning toward +y turns positively about d1.
        rod.set_angular_velocity(e, [tip_speed * slope / tip_value, 0.0, 0.0]);
    }
}

/// The first free-oscillation frequency (no gravity, no damping) of the paper rod with
/// `elements` elements, measured from upward zero crossings of the tip over about three
/// periods, and the Euler-Bernoulli value 1.875^2 sqrt(E I / (rho A L^4)), in rad/s.
fn first_frequency(elements: usize) -> (f64, f64) {
    let mut scenario = Scenario::paper();
    scenario.rod.elements = elements;
    let mut model = RodModel::new(&scenario);
    model.gravity_m_s2 = 0.0;
    model.damping_per_s = 0.0;
    let dt = model.time_step_s;
    let area = PI * scenario.rod.radius_m.powi(2);
    let ei = model.bend_stiffness[0];
    let rho_a = scenario.rod.density_kg_m3 * area;
    let expected =
        1.875_104_068_711_961f64.powi(2) * (ei / (rho_a * scenario.rod.length_m.powi(4))).sqrt();

    let mut rod = Rod::new(model);
    excite_first_mode(&mut rod, 1e-3);
    let zeros = vec![0.0; elements];
    let mut crossings = Vec::new();
    let mut previous = rod.tip_position()[1];
    let steps = (3.5 * 2.0 * PI / expected / dt) as usize;
    for step in 1..=steps {
        rod.step(&zeros, &zeros).unwrap();
        let y = rod.tip_position()[1];
        if previous < 0.0 && y >= 0.0 {
            // Linear interpolation inside the step.
            crossings.push((step as f64 - y / (y - previous)) * dt);
        }
        previous = y;
    }
    assert!(crossings.len() >= 3, "crossings at {crossings:?}");
    let periods = crossings.len() - 1;
    let period = (crossings[periods] - crossings[0]) / periods as f64;
    (2.0 * PI / period, expected)
}

/// Small free oscillations at the first Euler-Bernoulli frequency, within 2 %.
///
/// The discrete rod is a little stiffer than the continuum beam: the clamp holds element 0
/// rigid, so the free span starts near the first element's centre and the frequency is about
/// (L / (L - l_hat / 2))^2 higher (2 % at 50 elements). That offset must shrink with the
/// element length: at 100 elements it is at most 60 % of the 50-element one.
#[test]
fn small_oscillations_at_the_first_euler_bernoulli_frequency() {
    let (measured, expected) = first_frequency(50);
    let relative = (measured - expected) / expected;
    eprintln!(
        "50 elements: omega {measured:.5} rad/s, Euler-Bernoulli {expected:.5} rad/s ({:+.3} %)",
        100.0 * relative
    );
    assert!(relative.abs() < 0.02, "omega {measured} vs {expected}");

    let (fine, _) = first_frequency(100);
    let fine_relative = (fine - expected) / expected;
    eprintln!(
        "100 elements: omega {fine:.5} rad/s ({:+.3} %)",
        100.0 * fine_relative
    );
    assert!(
        fine_relative.abs() < 0.6 * relative.abs(),
        "the offset converges with resolution: {fine_relative} vs {relative}"
    );
}

/// Without damping or forcing (and without gravity), a rod set swinging keeps its energy
/// within 0.1 % at every millisecond over one second of large motion.
#[test]
fn energy_is_conserved_without_damping_or_forcing() {
    let model = free_rod_model(0.0);
    let n = model.elements;
    let dt = model.time_step_s;
    let mut rod = Rod::new(model);
    excite_first_mode(&mut rod, 1.0);
    let initial = rod.energy().total();
    assert!(initial > 0.1, "the rod moves: {initial} J");
    let zeros = vec![0.0; n];
    let per_ms = (1e-3 / dt).round() as usize;
    let mut worst = 0.0f64;
    let mut most_strain = 0.0f64;
    for _ in 0..1000 {
        run(&mut rod, per_ms, &zeros, &zeros);
        let energy = rod.energy();
        worst = worst.max((energy.total() - initial).abs() / initial);
        most_strain = most_strain.max(energy.bend_twist / initial);
    }
    eprintln!("initial {initial:.6} J, worst relative drift {worst:.3e}");
    assert!(
        most_strain > 0.5,
        "the motion exchanges kinetic and bending energy"
    );
    assert!(worst < 1e-3, "energy drifted by {:.4} %", 100.0 * worst);
}
