//! `identify`: a hidden "real" arm, mismatched from the nominal one in every parameter that is
//! fitted, observed through its landings only; the fit must find it and reproduce its throws.

use elastoss::actuation::Actuation;
use elastoss::identify::{identify, read_observations, IdentifyOptions, Observation};
use elastoss::scenario::Scenario;
use elastoss::throw::{throw_many, Extent};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// The paper arm 6 % stiffer, 15 % more damped, with 3 % weaker torques and the release two
/// steps (0.05 ms) later: within the range (10 %, 25 %, 5 %, 2 ms).
fn real_arm() -> Scenario {
    let mut real = Scenario::paper();
    real.rod.youngs_modulus_pa *= 1.06;
    real.rod.shear_modulus_pa *= 1.06;
    real.rod.damping_per_s *= 1.15;
    real.actuation.torque_density_scale_nm_per_m *= 0.97;
    real.release_s += 2.0 * real.time_step_s;
    real.validate().unwrap();
    real
}

/// `count` random actuation sets within the bound (run-up and forward drawn apart).
fn actuations(scenario: &Scenario, count: usize, seed: u64) -> Vec<Actuation> {
    let bound = scenario.actuation.tau_bound;
    let mut rng = StdRng::seed_from_u64(seed);
    let mut tau = || std::array::from_fn(|_| rng.random_range(-bound..=bound));
    (0..count)
        .map(|_| Actuation {
            run_up: tau(),
            forward: tau(),
        })
        .collect()
}

/// Throws `actuations` on `arm` and observes where they land.
fn observe(arm: &Scenario, actuations: &[Actuation]) -> Vec<Observation> {
    throw_many(arm, actuations, Extent::ToRelease)
        .into_iter()
        .zip(actuations)
        .map(|(outcome, &actuation)| {
            let landing = outcome.unwrap().landing_point_m;
            Observation {
                actuation,
                landing_m: [landing[0], landing[1]],
            }
        })
        .collect()
}

/// From 20 observed throws the fit finds every parameter (within 0.5 %, the release to the
/// step) and the fitted arm lands fresh actuations where the real arm does, within 0.05 % of
/// the paper's d (1.27 m: 0.64 mm).
#[test]
fn twenty_throws_identify_a_mismatched_arm() {
    let nominal = Scenario::paper();
    let real = real_arm();
    let observations = observe(&real, &actuations(&nominal, 20, 17));
    let fit = identify(&nominal, &observations, &IdentifyOptions::default()).unwrap();
    eprintln!(
        "nominal rms {:.3} mm -> fitted {:.2e} mm in {} iterations, {} throws; {:?} +- {:?}; {:?}",
        fit.nominal_residual_mm,
        fit.residual_mm,
        fit.iterations,
        fit.throws,
        fit.parameters,
        fit.uncertainties,
        fit.warnings
    );
    assert!(fit.nominal_residual_mm > 20.0, "the mismatch is real");
    let close = |fitted: f64, truth: f64, what: &str| {
        assert!(
            ((fitted - truth) / truth).abs() < 5e-3,
            "{what}: fitted {fitted}, real {truth}"
        );
    };
    let s = &fit.scenario;
    close(s.rod.youngs_modulus_pa, real.rod.youngs_modulus_pa, "E");
    close(s.rod.shear_modulus_pa, real.rod.shear_modulus_pa, "G");
    close(s.rod.damping_per_s, real.rod.damping_per_s, "damping");
    close(
        s.actuation.torque_density_scale_nm_per_m,
        real.actuation.torque_density_scale_nm_per_m,
        "torque",
    );
    assert_eq!(s.release_step(), real.release_step(), "release");
    assert!(fit.residual_mm < 0.01, "rms {} mm", fit.residual_mm);
    for field in fit.parameters.keys() {
        assert!(fit.uncertainties.contains_key(field), "{field}");
    }

    let fresh = actuations(&nominal, 20, 99);
    let on_real = observe(&real, &fresh);
    let on_fitted = observe(s, &fresh);
    let tolerance_m = 0.0005 * 1.27;
    for (real, fitted) in on_real.iter().zip(&on_fitted) {
        let miss = (real.landing_m[0] - fitted.landing_m[0])
            .hypot(real.landing_m[1] - fitted.landing_m[1]);
        assert!(miss < tolerance_m, "fresh throw off by {miss} m");
    }
}

/// One release step is nearly made up for by the continuous parameters: a fit that starts one
/// step late, at the best the others can do there (a local minimum the Levenberg-Marquardt
/// steps and the single-step probes do not leave), still comes to the arm's release and
/// values, by fitting the others anew at the steps either side.
#[test]
fn a_fit_started_a_release_step_away_finds_the_release() {
    use elastoss::identify::Parameter;
    let nominal = Scenario::paper();
    let real = real_arm();
    let observations = observe(&real, &actuations(&nominal, 20, 17));
    let mut late = real.clone();
    late.release_s += real.time_step_s;
    assert_eq!(late.release_step(), real.release_step() + 1);
    let continuous = IdentifyOptions {
        parameters: vec![Parameter::Stiffness, Parameter::Damping, Parameter::Torque],
        ..IdentifyOptions::default()
    };
    let compensated = identify(&late, &observations, &continuous).unwrap();
    assert!(
        compensated.residual_mm > 0.05,
        "one step late is a real miss: {} mm rms",
        compensated.residual_mm
    );
    let fit = identify(
        &nominal,
        &observations,
        &IdentifyOptions {
            start: Some(compensated.scenario.clone()),
            ..IdentifyOptions::default()
        },
    )
    .unwrap();
    eprintln!(
        "one step late: {:.3} mm rms -> {:.2e} mm, {} iterations, {} throws",
        compensated.residual_mm, fit.residual_mm, fit.iterations, fit.throws
    );
    assert_eq!(fit.scenario.release_step(), real.release_step());
    assert!(fit.residual_mm < 0.01, "rms {} mm", fit.residual_mm);
    let relative = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(
        relative(
            fit.scenario.rod.youngs_modulus_pa,
            real.rod.youngs_modulus_pa
        ) < 5e-3
    );
}

/// An arm that differs where the fit cannot move (the element count and radius) is fitted
/// as well as it can be, and the residual says how far it stays.
#[test]
fn a_mismatch_outside_the_fit_shows_in_the_residual() {
    let nominal = Scenario::paper();
    let mut real = real_arm();
    real.rod.radius_m *= 1.1;
    real.validate().unwrap();
    let observations = observe(&real, &actuations(&nominal, 20, 5));
    let fit = identify(&nominal, &observations, &IdentifyOptions::default()).unwrap();
    eprintln!(
        "radius mismatch: nominal {:.2} mm -> fitted {:.3} mm rms",
        fit.nominal_residual_mm, fit.residual_mm
    );
    assert!(fit.residual_mm < fit.nominal_residual_mm);
    assert!(
        fit.residual_mm > 0.01,
        "a radius the fit cannot move: {} mm",
        fit.residual_mm
    );
}

/// Observation files: the dataset's columns read in any order; a missing column, a bad
/// value, an empty file refused naming the file, line and column.
#[test]
fn observation_files_are_read_and_bad_ones_refused() {
    let dir = std::env::temp_dir().join(format!("elastoss-obs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("obs.csv");
    let header = "landing_y,tau_ru_a1,tau_ru_a2,tau_ru_a3,tau_ru_b1,tau_ru_b2,tau_ru_b3,tau_a1,tau_a2,tau_a3,tau_b1,tau_b2,tau_b3,landing_x,landing_z";
    let row = "-0.25,0.1,0.2,0.3,-0.1,-0.2,-0.3,0.5,0.4,0.3,0.2,0.1,0,0.75,-1.5";
    std::fs::write(&path, format!("{header}\n{row}\n\n")).unwrap();
    let read = read_observations(&path).unwrap();
    assert_eq!(read.len(), 1);
    assert_eq!(read[0].landing_m, [0.75, -0.25]);
    assert_eq!(read[0].actuation.run_up, [0.1, 0.2, 0.3, -0.1, -0.2, -0.3]);
    assert_eq!(read[0].actuation.forward, [0.5, 0.4, 0.3, 0.2, 0.1, 0.0]);
    let cases = [
        (
            header.replace("landing_x", "landing_q"),
            row.to_string(),
            "obs.csv:1",
            "landing_x",
        ),
        (
            header.to_string(),
            row.replace("0.75", "NaN"),
            "obs.csv:2",
            "landing_x",
        ),
        (
            header.to_string(),
            row.replace("0.75", "x"),
            "obs.csv:2",
            "landing_x",
        ),
        (
            header.to_string(),
            "1,2".to_string(),
            "obs.csv:2",
            "no value",
        ),
        (
            header.to_string(),
            String::new(),
            "obs.csv",
            "no observation",
        ),
    ];
    for (header, row, place, what) in cases {
        std::fs::write(&path, format!("{header}\n{row}\n")).unwrap();
        let message = read_observations(&path).unwrap_err().to_string();
        assert!(
            message.contains(place) && message.contains(what),
            "{message}"
        );
        assert!(!message.contains('\n'), "{message}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The command line: a bad `--fit` is a usage error naming the flag; the observations file
/// is never the output; a run writes a scenario file that loads.
#[test]
fn the_command_refuses_bad_flags_and_writes_a_scenario() {
    let dir = std::env::temp_dir().join(format!("elastoss-identify-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obs = dir.join("obs.csv");
    let nominal = Scenario::paper();
    let observations = observe(&real_arm(), &actuations(&nominal, 6, 3));
    let mut text = String::from(
        "tau_ru_a1,tau_ru_a2,tau_ru_a3,tau_ru_b1,tau_ru_b2,tau_ru_b3,tau_a1,tau_a2,tau_a3,tau_b1,tau_b2,tau_b3,landing_x,landing_y\n",
    );
    for o in &observations {
        let values: Vec<String> = o
            .actuation
            .run_up
            .iter()
            .chain(&o.actuation.forward)
            .chain(&o.landing_m)
            .map(|v| v.to_string())
            .collect();
        text.push_str(&values.join(","));
        text.push('\n');
    }
    std::fs::write(&obs, &text).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .arg("identify")
            .args(args)
            .output()
            .unwrap()
    };
    let obs_arg = obs.to_str().unwrap();
    let out = dir.join("fitted.json");
    let out_arg = out.to_str().unwrap();
    let bad = run(&["--observations", obs_arg, "--out", out_arg, "--fit", "mass"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--fit"));
    let same = run(&["--observations", obs_arg, "--out", obs_arg]);
    assert_eq!(
        same.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&same.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&obs).unwrap(),
        text,
        "the observations kept"
    );
    let fitted = run(&[
        "--observations",
        obs_arg,
        "--out",
        out_arg,
        "--fit",
        "stiffness,torque",
        "--json",
    ]);
    assert!(
        fitted.status.success(),
        "{}",
        String::from_utf8_lossy(&fitted.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&fitted.stdout).unwrap();
    for key in ["parameters", "uncertainties", "residual_mm"] {
        assert!(json.get(key).is_some(), "{key} in {json}");
    }
    let scenario = Scenario::load(&out).unwrap();
    assert_eq!(scenario.name, "paper-identified");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `solve --real-arm R --observations OBS` throws on the hidden arm and appends each throw
/// (open loop and refinement) to OBS, the header once; `identify` reads the file back.
#[test]
fn throws_on_a_real_arm_are_observed_for_identify() {
    let dir = std::env::temp_dir().join(format!("elastoss-observed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let real = dir.join("real.json");
    std::fs::write(&real, serde_json::to_string(&real_arm()).unwrap()).unwrap();
    let obs = dir.join("obs.csv");
    let solve = |target: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(["solve", "--refine", "--json", "--target", target])
            .args(["--real-arm", real.to_str().unwrap()])
            .args(["--observations", obs.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let mut throws = 0;
    for target in ["0.8,-0.3", "0.5,0.4"] {
        let out = solve(target);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["real_arm"], "paper");
        throws += 1 + json["refine_throws"].as_u64().unwrap() as usize;
    }
    let text = std::fs::read_to_string(&obs).unwrap();
    assert_eq!(text.lines().count(), 1 + throws, "{text}");
    assert_eq!(text.matches("tau_ru_a1").count(), 1, "one header");
    let read = read_observations(&obs).unwrap();
    assert_eq!(read.len(), throws);
    // The rows are the real arm's landings of their actuations.
    let again = observe(
        &real_arm(),
        &read.iter().map(|o| o.actuation).collect::<Vec<_>>(),
    );
    for (row, thrown) in read.iter().zip(&again) {
        assert_eq!(row.landing_m, thrown.landing_m);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `evaluate --real-arm R --observe 5 --refine` on an arm other than the one in the identify
/// tests above (8 % stiffer, 20 % more damped, 3 % weaker, releasing 1 ms later): the model's
/// arm misses fresh goals by percents of d, five observations identify the arm, and then the
/// open loop is within the paper's fractions (mean 0.07 %, max 0.83 % of d), the identified arm
/// lands the fresh actuations where the real one does within 0.05 % of d, and refinement on
/// the real arm takes every goal within 0.01 % of d; the learning curve, the report's JSON and
/// its figure are written.
#[test]
fn five_observations_bring_the_open_loop_back_on_a_mismatched_arm() {
    let dir = std::env::temp_dir().join(format!("elastoss-real-eval-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mut real = Scenario::paper();
    real.name = "hidden".to_string();
    real.rod.youngs_modulus_pa *= 1.08;
    real.rod.shear_modulus_pa *= 1.08;
    real.rod.damping_per_s *= 1.2;
    real.actuation.torque_density_scale_nm_per_m *= 0.97;
    real.release_s += 40.0 * real.time_step_s;
    let path = dir.join("hidden.json");
    std::fs::write(&path, serde_json::to_string(&real).unwrap()).unwrap();
    let report = dir.join("report");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(["evaluate", "--goals", "24", "--seed", "5", "--observe", "5"])
        .args(["--refine", "--json", "--threads", "2"])
        .args(["--real-arm", path.to_str().unwrap()])
        .args(["--report", report.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["real_arm"], "hidden");
    // Table 2's fields as `evaluate` gives them.
    for key in [
        "d_m",
        "categories",
        "open_loop_categories",
        "solve_ms_median",
        "solve_ms_max",
    ] {
        assert!(json.get(key).is_some(), "{key} in {json}");
    }
    let curve = json["learning_curve"].as_array().unwrap();
    let points: Vec<u64> = curve
        .iter()
        .map(|p| p["observations"].as_u64().unwrap())
        .collect();
    assert_eq!(points, [0, 1, 2, 5]);
    let percent = |v: &serde_json::Value, key: &str| v[key].as_f64().unwrap();
    assert!(
        percent(&curve[0], "mean_percent") > 1.0,
        "the mismatch is real: {}",
        curve[0]
    );
    let open = &json["open_loop_categories"]["all"];
    assert_eq!(open["throws"], 24);
    assert!(percent(open, "mean_percent") <= 0.07, "{open}");
    assert!(percent(open, "max_percent") <= 0.83, "{open}");
    assert_eq!(
        percent(&curve[3], "mean_percent"),
        percent(open, "mean_percent")
    );
    let refined = &json["categories"]["all"];
    assert!(percent(refined, "max_percent") <= 0.01, "{refined}");
    assert!(json["refine_throws_median"].as_f64().unwrap() <= 2.0);
    assert!(percent(&json["identified_check"], "max_percent") <= 0.05);
    let identified = &json["identified"];
    for key in ["parameters", "uncertainties", "residual_mm"] {
        assert!(identified.get(key).is_some(), "{key} in {identified}");
    }
    assert_eq!(json["observation_errors_mm"].as_array().unwrap().len(), 5);
    assert!(report.join("real_arm.json").is_file());
    assert!(report.join("learning_curve.png").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `record --targets ... --real-arm R` and `video ... --real-arm R`: the throws are the hidden
/// arm's, and each landing identifies it for the next throw: the first misses by about a
/// decimetre, the third within a few millimetres.
#[test]
fn sessions_and_videos_on_a_real_arm_adapt_throw_by_throw() {
    let dir = std::env::temp_dir().join(format!("elastoss-real-session-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let real = dir.join("real.json");
    std::fs::write(&real, serde_json::to_string(&real_arm()).unwrap()).unwrap();
    let goals = "0.8,-0.3;0.5,0.4;-0.6,0.7";
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
            .args(args)
            .args([
                "--targets",
                goals,
                "--real-arm",
                real.to_str().unwrap(),
                "--json",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        json["throws"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["error_mm"].as_f64().unwrap())
            .collect::<Vec<f64>>()
    };
    let rrd = dir.join("session.rrd");
    let recorded = run(&["record", "--out", rrd.to_str().unwrap()]);
    let mp4 = dir.join("throws.mp4");
    let filmed = run(&[
        "video",
        "--out",
        mp4.to_str().unwrap(),
        "--size",
        "160x96",
        "--fps",
        "10",
    ]);
    for errors in [&recorded, &filmed] {
        assert!(errors[0] > 50.0, "the arm is mismatched: {errors:?}");
        assert!(errors[2] < 5.0, "{errors:?}");
    }
    // The same throws, recorded or filmed.
    assert_eq!(recorded, filmed);
    assert!(rrd.is_file() && mp4.is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}
