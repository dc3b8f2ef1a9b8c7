//! Scenario files: the embedded preset, and every refusal names its field and reason.

use elastoss::scenario::{Scenario, PAPER_JSON};

#[test]
fn the_embedded_preset_is_the_spec_preset() {
    let scenario = Scenario::paper();
    assert_eq!(scenario.name, "paper");
    assert_eq!(scenario.rod.elements, 50);
    assert_eq!(scenario.time_step_s, 2.5e-5);
    assert_eq!(scenario.release_step(), 4200);
    assert_eq!(scenario.end_step(), 8000);
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("data/paper.json")).unwrap();
    let ours: serde_json::Value = serde_json::from_str(PAPER_JSON).unwrap();
    assert_eq!(
        ours, reference,
        "assets/scenarios/paper.json equals the shared preset"
    );
}

/// The paper preset as JSON with one field replaced.
fn with(path: &[&str], value: serde_json::Value) -> String {
    let mut json: serde_json::Value = serde_json::from_str(PAPER_JSON).unwrap();
    let mut slot = &mut json;
    for key in path {
        slot = &mut slot[*key];
    }
    *slot = value;
    json.to_string()
}

fn refusal(text: &str) -> String {
    Scenario::from_json(text, "test.json")
        .unwrap_err()
        .to_string()
}

#[test]
fn each_unsimulable_scenario_is_refused_with_field_and_reason() {
    use serde_json::json;
    let cases = [
        (
            with(&["rod", "length_m"], json!(0.0)),
            "rod.length_m",
            "must be positive",
        ),
        (
            with(&["rod", "radius_m"], json!(-0.01)),
            "rod.radius_m",
            "must be positive",
        ),
        (
            with(&["rod", "density_kg_m3"], json!(0.0)),
            "rod.density_kg_m3",
            "must be positive",
        ),
        (
            with(&["rod", "youngs_modulus_pa"], json!(-1.0)),
            "rod.youngs_modulus_pa",
            "must be positive",
        ),
        (
            with(&["rod", "shear_modulus_pa"], json!(0.0)),
            "rod.shear_modulus_pa",
            "must be positive",
        ),
        (
            with(&["rod", "damping_per_s"], json!(-1.0)),
            "rod.damping_per_s",
            "must not be negative",
        ),
        (
            with(&["rod", "elements"], json!(2)),
            "rod.elements",
            "fewer than 3",
        ),
        (
            with(&["gravity_m_s2"], json!(0.0)),
            "gravity_m_s2",
            "must be positive",
        ),
        (
            with(&["time_step_s"], json!(5e-4)),
            "time_step_s",
            "above the explicit stability bound 2.000e-4 s",
        ),
        (
            with(&["time_step_s"], json!(0.0)),
            "time_step_s",
            "must be positive",
        ),
        (
            with(&["release_s"], json!(0.25)),
            "release_s",
            "after the end of the forward phase",
        ),
        (
            with(&["ground_z_m"], json!(-0.5)),
            "ground_z_m",
            "not below the tip",
        ),
        (
            with(&["actuation", "ramp_s"], json!(0.5)),
            "actuation.ramp_s",
            "longer than the shorter phase",
        ),
        (
            with(&["actuation", "tau_bound"], json!(0.0)),
            "actuation.tau_bound",
            "must be positive",
        ),
        (
            with(&["actuation", "run_up_s"], json!(-0.1)),
            "actuation.run_up_s",
            "must be positive",
        ),
        (
            with(&["actuation", "torque_density_scale_nm_per_m"], json!(0.0)),
            "actuation.torque_density_scale_nm_per_m",
            "must be positive",
        ),
        (with(&["name"], json!(" ")), "name", "must not be empty"),
        (
            with(&["rod", "elements"], json!(2.5)),
            "elements",
            "invalid type",
        ),
        (
            with(&["rod", "colour"], json!("red")),
            "colour",
            "unknown field",
        ),
        (
            PAPER_JSON.replace("\"release_s\": 0.105,", ""),
            "release_s",
            "missing field",
        ),
        (
            "{ not json".to_string(),
            "test.json",
            "key must be a string",
        ),
    ];
    for (text, field, reason) in cases {
        let message = refusal(&text);
        assert!(message.starts_with("scenario test.json: "), "{message}");
        assert!(
            message.contains(field) && message.contains(reason),
            "expected {field} / {reason}: {message}"
        );
        assert!(!message.contains('\n'), "one line: {message}");
    }
}

#[test]
fn non_finite_values_are_refused() {
    let mut scenario = Scenario::paper();
    scenario.ground_z_m = f64::NAN;
    let message = scenario.validate().unwrap_err().to_string();
    assert_eq!(message, "ground_z_m: NaN is not a finite number");
    let mut scenario = Scenario::paper();
    scenario.rod.length_m = f64::INFINITY;
    assert!(scenario
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("rod.length_m: inf is not a finite"));
}

#[test]
fn a_missing_file_names_the_path() {
    let message = Scenario::load("no/such/scenario.json".as_ref())
        .unwrap_err()
        .to_string();
    assert!(
        message.starts_with("cannot read no/such/scenario.json"),
        "{message}"
    );
}
