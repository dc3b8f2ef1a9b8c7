//! `elastoss record`: one throw as a Rerun recording, to a file and/or a live viewer.

use super::args::{
    check_quick_output, ArmArg, JsonArg, ModelArg, OutsideArg, SolverArgs, TargetArgs,
};
use super::failure::{Failure, Fields, Outcome};
use super::throw::actuation;
use super::{output, parse};
use elastoss::actuation::Tau;
use elastoss::record::{self, Live, OpenAt, RecordOptions};
use elastoss::solve::aim::Thrower;
use std::path::PathBuf;

/// Where the viewer opens on the `sim_time` timeline.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenAtArg {
    /// The start of the run-up, paused: press play to watch the throw
    Start,
    /// The landing: the whole throw at a glance
    Landing,
}

impl From<OpenAtArg> for OpenAt {
    fn from(o: OpenAtArg) -> OpenAt {
        match o {
            OpenAtArg::Start => OpenAt::Start,
            OpenAtArg::Landing => OpenAt::Landing,
        }
    }
}

/// Record one throw as a Rerun recording (.rrd): the rod, the release, the flight, the
/// landing and its error, with a layout for the viewer
///
/// With --tau the given actuation is thrown (--target is then the goal the error is measured
/// against); with --target alone the solver picks the actuation on the model, with the
/// solver flags of `elastoss solve`, and its result goes into the recording's log. With
/// --targets, several throws in one recording, each on its own stretch of the timeline.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("what").args(["tau", "target", "in_box", "moving", "targets"]).required(true).multiple(true)))]
pub struct Args {
    #[command(flatten)]
    pub scenario: ArmArg,
    /// The forward actuation set to throw, six numbers within the scenario's bound
    #[arg(long, value_name = "a1,a2,a3,b1,b2,b3", allow_hyphen_values = true,
          value_parser = parse::tau,
          conflicts_with_all = ["model", "iterations", "seed", "refine", "inverse", "cold_start",
                                "throw_nearest", "in_box", "moving", "wall", "release_model"])]
    pub tau: Option<Tau>,
    /// The run-up actuation set [default: -tau]
    #[arg(long, value_name = "a1,a2,a3,b1,b2,b3", allow_hyphen_values = true,
          value_parser = parse::tau, requires = "tau")]
    pub tau_ru: Option<Tau>,
    /// The goal, solved for when given alone (with --tau, the ground goal the error is
    /// measured against); a point at a height, a --box, a --moving target and --wall are
    /// recorded as static geometry
    #[command(flatten)]
    pub aimed: TargetArgs,
    #[arg(long, value_name = "x,y;x,y", allow_hyphen_values = true, value_parser = parse::targets,
          conflicts_with_all = ["tau", "target", "in_box", "moving", "wall"],
          help = format!("Several goals, \"x,y;x,y;...\" (at most {}): each solved on the model \
                          and thrown, one after the other in one recording (a session: \
                          `throws/N/`, a `throw` timeline)", parse::MAX_TARGETS))]
    pub targets: Option<parse::Targets>,
    #[command(flatten)]
    pub model: ModelArg,
    #[command(flatten)]
    pub solver: SolverArgs,
    #[command(flatten)]
    pub outside: OutsideArg,
    /// The arm actually thrown, a scenario file standing in for hardware (never read by the
    /// solver): the throws recorded are its own; with --targets each throw's landing
    /// identifies it for the next, whose answer is corrected on the identified arm
    #[arg(long, value_name = "R.json", conflicts_with = "tau")]
    pub real_arm: Option<PathBuf>,
    /// The recording to write (complete when the command returns); optional when streaming
    #[arg(long, value_name = "R.rrd", required_unless_present_any = ["connect", "spawn"])]
    pub out: Option<PathBuf>,
    #[arg(long, value_name = "HZ", default_value_t = record::DEFAULT_FRAME_RATE_HZ,
          value_parser = parse::number::<f64>,
          help = format!("Rod frames per second of simulated time shown (at most {})",
                         record::MAX_FRAME_RATE_HZ))]
    pub rate: f64,
    /// Where the viewer opens
    #[arg(long, value_enum, default_value_t = OpenAtArg::Start)]
    pub open_at: OpenAtArg,
    /// Also stream to a running viewer at ADDR (host:port or a rerun+http:// URL) [default
    /// address: 127.0.0.1:9876]
    #[arg(long, value_name = "ADDR", num_args = 0..=1,
          default_missing_value = record::DEFAULT_VIEWER_ADDR, conflicts_with = "spawn")]
    pub connect: Option<String>,
    /// Also start a viewer (`rerun` on PATH) and stream to it
    #[arg(long)]
    pub spawn: bool,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("forward", "--tau"),
    ("run_up", "--tau-ru"),
    ("target", "--target"),
    ("display rate", "--rate"),
    ("box", "--box"),
    ("moving", "--moving"),
    ("wall", "--wall"),
    ("release model", "--release-model"),
    ("real arm", "--real-arm"),
];

pub fn run(args: Args) -> Outcome {
    if let Some(out) = &args.out {
        let read = args.model.files();
        let mut inputs: Vec<&std::path::Path> = read.iter().map(PathBuf::as_path).collect();
        inputs.extend(args.scenario.file());
        inputs.extend(args.solver.inverse_file());
        inputs.extend(args.aimed.release_model.as_deref());
        inputs.extend(args.real_arm.as_deref());
        check_quick_output(out, &inputs, "--out")?;
    }
    if let Some(targets) = &args.targets {
        return session(&args, &targets.0);
    }
    let aimed = args.aimed.aimed();
    if aimed.is_some() && args.tau.is_none() && args.aimed.needs_release() {
        return aimed_throw(&args);
    }
    let goal = match aimed {
        Some(elastoss::target::Target::Ground(p)) => Some(p),
        Some(_) => {
            return Err(Failure::usage(
                "--target",
                "with --tau, a goal on the ground only (x,y): the solver aims at the others",
            ))
        }
        None => None,
    };
    let mut notes = Vec::new();
    let (scenario, actuation) = match (args.tau, goal) {
        (Some(tau), _) => {
            let scenario = args.scenario.or_paper()?;
            let actuation = actuation(tau, args.tau_ru, scenario.actuation.tau_bound)?;
            (scenario, actuation)
        }
        // A target alone: the solver picks the actuation on the model, for the model's arm.
        (None, Some(target)) => {
            let model = args.model.open(None)?;
            let scenario = args.scenario.for_model(&model, None)?;
            let inverse = args.solver.inverse(&args.model, &model)?;
            let mut thrower = Thrower::new(scenario.clone(), model, inverse, None)?;
            thrower.real_arm = real_arm(&args)?;
            args.outside.check(&thrower, target, "--target")?;
            let aim = thrower.aim(target, &args.solver.aim_options(&args.outside))?;
            notes.extend(aim.notes());
            notes.extend(real_arm_note(&thrower));
            (
                thrower.thrown_arm().clone(),
                elastoss::actuation::Actuation::mirrored(aim.tau()),
            )
        }
        (None, None) => unreachable!("clap requires --tau or --target"),
    };
    let (options, live_flag) = record_options(&args);
    let report = record::record_throw_with(
        &scenario,
        &actuation,
        goal,
        &notes,
        args.out.as_deref(),
        &options,
    )
    .map_err(|e| Failure::from(e).reworded(&[("live", live_flag)]))?;
    let recorded = &report.throws[0];
    if args.output.json {
        return output::json(&serde_json::json!({
            "path": report.path,
            "landing": recorded.outcome.landing_point_m,
            "error_mm": recorded.error_mm,
            "rod_frames": recorded.rod_frames,
            "tau": output::tau(actuation.forward),
            "tau_ru": output::tau(actuation.run_up),
        }));
    }
    match &report.path {
        Some(path) => outln!("recording         {}", path.display()),
        None => outln!("recording         streamed to the viewer"),
    }
    let [x, y, z] = recorded.outcome.landing_point_m;
    outln!("landing point     ({x:.6}, {y:.6}, {z:.6}) m");
    if let Some(error) = recorded.error_mm {
        outln!("error             {error:.1} mm");
    }
    outln!("rod frames        {}", recorded.rod_frames);
    Ok(())
}

/// A target off the ground (or with walls): aimed at through the release model, recorded with
/// the target as static geometry.
fn aimed_throw(args: &Args) -> Outcome {
    let aimed = args.aimed.aimed().expect("a target");
    let model = args.model.open(None)?;
    let scenario = args.scenario.for_model(&model, None)?;
    let inverse = args.solver.inverse(&args.model, &model)?;
    let release = args.aimed.needed_release(&args.model, &model)?;
    let mut thrower = Thrower::new(scenario, model, inverse, None)?;
    if let Some(release) = release {
        thrower = thrower.with_release(release);
    }
    thrower.real_arm = real_arm(args)?;
    let options = elastoss::solve::aim::AimOptions {
        margin_m: args.aimed.margin,
        ..args.solver.aim_options(&args.outside)
    };
    let mut arm = elastoss::throw::SimulatedArm::new(thrower.thrown_arm());
    let aim = thrower.aim_target(&aimed, &args.aimed.wall, &options, &mut arm)?;
    let geometry = aim.geometry.as_ref().expect("a target off the ground");
    let actuation = elastoss::actuation::Actuation::mirrored(aim.tau());
    let (record_options, live_flag) = record_options(args);
    let mut notes = aim.notes();
    notes.extend(real_arm_note(&thrower));
    let report = record::record_aimed_throw(
        thrower.thrown_arm(),
        &actuation,
        geometry,
        &notes,
        args.out.as_deref(),
        &record_options,
    )
    .map_err(|e| Failure::from(e).reworded(&[("live", live_flag)]))?;
    let last = geometry.last();
    if args.output.json {
        return output::json(&serde_json::json!({
            "path": report.path,
            "landing": last.map(|r| r.arrival_m),
            "error_mm": last.map(|r| r.miss_mm),
            "meeting": last,
            "rod_frames": report.throws[0].rod_frames,
            "tau": output::tau(actuation.forward),
            "tau_ru": output::tau(actuation.run_up),
        }));
    }
    match &report.path {
        Some(path) => outln!("recording         {}", path.display()),
        None => outln!("recording         streamed to the viewer"),
    }
    if let Some(r) = last {
        let [x, y, z] = r.arrival_m;
        outln!(
            "came down through z = {z:.3} m at ({x:.4}, {y:.4}) m, miss {:.3} mm, {}",
            r.miss_mm,
            if r.clear {
                "clear"
            } else {
                "a constraint broken"
            }
        );
    }
    Ok(())
}

/// The real arm of `--real-arm`, if given.
fn real_arm(args: &Args) -> Result<Option<elastoss::scenario::Scenario>, Failure> {
    Ok(args
        .real_arm
        .as_deref()
        .map(elastoss::scenario::Scenario::load)
        .transpose()?)
}

/// A line for the log of a throw made on a real arm.
fn real_arm_note(thrower: &Thrower) -> Option<String> {
    let real = thrower.real_arm.as_ref()?;
    Some(format!(
        "thrown on the real arm '{}' (hidden from the solver{})",
        real.name,
        match &thrower.identified {
            Some(_) =>
                "; the model's answer corrected on the arm identified from the throws before",
            None => "",
        }
    ))
}

/// The recording's options, and the flag a failure of the live viewer is about.
fn record_options(args: &Args) -> (RecordOptions, &'static str) {
    let (live, live_flag) = match (&args.connect, args.spawn) {
        (Some(addr), _) => (Some(Live::Connect(addr.clone())), "--connect"),
        (None, true) => (Some(Live::Spawn), "--spawn"),
        (None, false) => (None, "--out"),
    };
    let options = RecordOptions {
        frame_rate_hz: args.rate,
        live,
        open_at: args.open_at.into(),
    };
    (options, live_flag)
}

/// `--targets`: each goal aimed at through the goal pipeline, all thrown into one session.
fn session(args: &Args, targets: &[[f64; 2]]) -> Outcome {
    let model = args.model.open(None)?;
    let scenario = args.scenario.for_model(&model, None)?;
    let inverse = args.solver.inverse(&args.model, &model)?;
    let mut thrower = Thrower::new(scenario, model, inverse, None)?;
    thrower.real_arm = real_arm(args)?;
    let aim_options = args.solver.aim_options(&args.outside);
    let mut throws = Vec::new();
    let mut aims = Vec::new();
    let mut adapting = elastoss::solve::real_arm::Adapting::default();
    for &target in targets {
        args.outside.check(&thrower, target, "--targets")?;
        let aim = thrower.aim(target, &aim_options)?;
        let mut notes = aim.notes();
        notes.extend(real_arm_note(&thrower));
        throws.push(record::SessionThrow {
            actuation: elastoss::actuation::Actuation::mirrored(aim.tau()),
            goal: Some(aim.goal),
            notes,
        });
        // On a real arm, its landing identifies it for the next throw.
        adapting.observe(&mut thrower, &aim)?;
        aims.push(aim);
    }
    let (options, live_flag) = record_options(args);
    let report =
        record::record_session(thrower.thrown_arm(), &throws, args.out.as_deref(), &options)
            .map_err(|e| Failure::from(e).reworded(&[("live", live_flag)]))?;
    if args.output.json {
        let throws: Vec<serde_json::Value> = report
            .throws
            .iter()
            .zip(&aims)
            .map(|(recorded, aim)| {
                serde_json::json!({
                    "goal": aim.goal,
                    "landing": recorded.outcome.landing_point_m,
                    "error_mm": recorded.error_mm,
                    "rod_frames": recorded.rod_frames,
                    "start_s": recorded.start_s,
                    "tau": output::tau(aim.tau()),
                    "tau_ru": output::tau(aim.tau().map(|v| -v)),
                })
            })
            .collect();
        return output::json(&serde_json::json!({ "path": report.path, "throws": throws }));
    }
    match &report.path {
        Some(path) => outln!("recording         {}", path.display()),
        None => outln!("recording         streamed to the viewer"),
    }
    for (k, (recorded, aim)) in report.throws.iter().zip(&aims).enumerate() {
        outln!(
            "throw {k:<2} at {:>5.2} s  goal ({:.4}, {:.4}) m  landing ({:.4}, {:.4}) m  error {:.3} mm",
            recorded.start_s,
            aim.goal[0],
            aim.goal[1],
            recorded.outcome.landing_point_m[0],
            recorded.outcome.landing_point_m[1],
            recorded.error_mm.unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
