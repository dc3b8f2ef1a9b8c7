//! `elastoss app` (and plain `elastoss`): the workbench, in a window or headless.

use super::args::{strip, ArmArg, ModelArg};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::app::{headless, native, SolverSettings, WorkbenchConfig, SLOWEST_SPEED};
use elastoss::solve::goal::SolveOptions;
use elastoss::target::{Target, Wall};
use std::path::PathBuf;

/// The workbench (also plain `elastoss`): click a target on the ground, watch the arm throw
/// at it
///
/// With --headless the same workbench runs without a window on synthetic input: each --target
/// is clicked where the camera shows it, each throw plays to its end, and the window can be
/// rendered off-screen (--screenshot). Targets outside the reachable workspace are moved to
/// the nearest reachable point. The search starts from the shipped inverse's answer unless
/// --cold-start. Every throw is logged to recordings/session-<time>.rrd unless --no-record.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Run without a window, on the synthetic clicks of --target
    #[arg(long)]
    pub headless: bool,
    /// With --headless: a point to click, in metres: x,y on the ground, or x,y,z where the
    /// object comes down through the height z (repeat for several throws)
    #[arg(long, value_name = "x,y[,z]", allow_hyphen_values = true, requires = "headless",
          value_parser = |t: &str| Target::parse_point("--target", t).map_err(strip("--target")))]
    pub target: Vec<Target>,
    /// With --headless: an open box to throw into, placed with the box tool after the
    /// --target throws: floor centre x,y,z, width (along x), depth (along y), wall height, in
    /// metres; repeat for several
    #[arg(long = "box", value_name = "x,y,z,width,depth,wall_height", allow_hyphen_values = true,
          requires = "headless",
          value_parser = |t: &str| Target::parse_box("--box", t).map_err(strip("--box")))]
    pub in_box: Vec<Target>,
    /// With --headless: a target moving on the ground, placed with the moving tool after the
    /// boxes: x,y when the run-up starts, vx,vy in m/s; repeat for several
    #[arg(long, value_name = "x,y,vx,vy", allow_hyphen_values = true, requires = "headless",
          value_parser = |t: &str| Target::parse_moving("--moving", t).map_err(strip("--moving")))]
    pub moving: Vec<Target>,
    /// With --headless: a wall dragged along the ground from x1,y1 to x2,y2, height metres
    /// high, before the first throw; every throw clears it; repeat for several
    #[arg(long, value_name = "x1,y1,x2,y2,height", allow_hyphen_values = true,
          requires = "headless",
          value_parser = |t: &str| Wall::parse("--wall", t).map_err(strip("--wall")))]
    pub wall: Vec<Wall>,
    /// With --headless: write the rendered window, after the last throw, as a PNG
    #[arg(long, value_name = "F.png", requires = "headless")]
    pub screenshot: Option<PathBuf>,
    #[arg(long, value_name = "WxH", value_parser = parse::size, requires = "headless",
          help = format!("With --headless: the window's size in pixels, each side 1 to {} \
                          [default: 1440x900]", parse::MAX_SIDE_PX))]
    pub size: Option<[u32; 2]>,
    /// With --headless: playback speed, from 0.05 (slow motion) to 1 (real time) [default: 1]
    #[arg(long, value_name = "S", value_parser = speed, requires = "headless")]
    pub speed: Option<f64>,
    /// With --headless: stop the last throw at T seconds into it (a picture mid-throw)
    #[arg(long, value_name = "T", value_parser = parse::non_negative, requires = "headless")]
    pub pause_at: Option<f64>,
    #[command(flatten)]
    pub model: ModelArg,
    /// The arm: a scenario file, or `paper`. Another arm than the model's is thrown with its
    /// own thrower when one was learnt (in --throwers); otherwise it is shown, not thrown,
    /// and the workbench offers to learn it [default: the model's arm]
    #[arg(long, value_name = "F")]
    pub scenario: Option<String>,
    /// The folder of learnt throwers: the workbench learns the thrower of an arm into, and
    /// finds it in, DIR/<arm name>-<digest>/
    #[arg(long, value_name = "DIR", default_value = "throwers")]
    pub throwers: PathBuf,
    /// Correct each throw on the simulator after the open-loop throw
    #[arg(long)]
    pub refine: bool,
    /// Basin-Hopping iterations at most
    #[arg(long, value_name = "N", default_value_t = SolveOptions::default().iterations,
          value_parser = parse::number::<usize>)]
    pub iterations: usize,
    /// Start each search at the centre of the actuation box, not from the shipped inverse's
    /// answer
    #[arg(long)]
    pub cold_start: bool,
    /// Do not write the session recording (recordings/session-<time>.rrd)
    #[arg(long)]
    pub no_record: bool,
    /// The arm actually thrown, a scenario file standing in for hardware (never read by the
    /// solver): each throw's landing is observed, the arm identified anew from them, and the
    /// model's answers corrected on the identified arm before the next throw
    #[arg(long, value_name = "R.json")]
    pub real_arm: Option<PathBuf>,
    /// The arm is real hardware: each throw is shown as the model expects it, and where it
    /// landed is typed in (the Real arm panel); those landings identify the arm, and the model's
    /// answers are corrected on it
    #[arg(long, conflicts_with_all = ["real_arm", "headless"])]
    pub typed_landings: bool,
    /// With --headless: print the throws, the screenshot and the recording as one JSON object
    #[arg(long, requires = "headless")]
    pub json: bool,
}

pub const FIELDS: Fields = &[
    ("real arm", "--real-arm"),
    ("targets", "--target"),
    ("walls", "--wall"),
    ("size", "--size"),
];

/// A playback speed in [SLOWEST_SPEED, 1].
fn speed(text: &str) -> Result<f64, String> {
    let v: f64 = parse::number(text)?;
    if v.is_finite() && (SLOWEST_SPEED..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "must be between {SLOWEST_SPEED} and 1 (real time), got {v}"
        ))
    }
}

pub fn run(args: Args) -> Outcome {
    let mut config = WorkbenchConfig::shipped(if args.no_record {
        None
    } else {
        Some("recordings".into())
    });
    if let Some(shot) = &args.screenshot {
        let read = args.model.files();
        let mut inputs: Vec<&std::path::Path> = read.iter().map(PathBuf::as_path).collect();
        inputs.extend(
            args.scenario
                .as_deref()
                .filter(|s| *s != "paper")
                .map(std::path::Path::new),
        );
        inputs.extend(args.real_arm.as_deref());
        super::args::check_quick_output(shot, &inputs, "--screenshot")?;
    }
    if let Some(path) = &args.model.model {
        config.model = args.model.open(None)?;
        config.model_source = path.display().to_string();
        config.inverse = args.model.inverse(&config.model)?;
        config.release = elastoss::model::ReleaseModel::beside(path, &config.model)?;
    }
    // The model's own arm unless another is named (shown, but not thrown, when it differs).
    let arm = ArmArg {
        scenario: args.scenario.clone(),
    };
    match arm.given()? {
        Some(scenario) => {
            config.scenario_source = args.scenario.clone().unwrap_or_default();
            config.scenario = scenario;
        }
        None => {
            config.scenario = arm.for_model(&config.model, None)?;
            config.scenario_source = match config.model.arm() {
                Some(_) => "the model's arm".to_string(),
                None => "paper preset".to_string(),
            };
        }
    }
    config.throwers_dir = args.throwers.clone();
    config.typed_landings = args.typed_landings;
    config.real_arm = args
        .real_arm
        .as_deref()
        .map(elastoss::scenario::Scenario::load)
        .transpose()?;
    let settings = SolverSettings {
        refine: args.refine,
        iterations: args.iterations,
        warm_start: !args.cold_start,
    };
    if !args.headless {
        let recorded = native::run_window(config, settings).map_err(|e| {
            Failure::Library(elastoss::Error::of_kind(
                e.kind(),
                format!(
                    "{e}: run it headless with `elastoss app --headless --target x,y --screenshot F.png [--json]`, or use the command-line commands (`elastoss help`)"
                ),
            ))
        })?;
        if let Some(path) = recorded {
            eprintln!("elastoss: session recording written to {}", path.display());
        }
        return Ok(());
    }
    let defaults = headless::HeadlessOptions::default();
    let mut targets = args.target;
    targets.extend(args.in_box);
    targets.extend(args.moving);
    let options = headless::HeadlessOptions {
        targets,
        walls: args.wall,
        size: args.size.unwrap_or(defaults.size),
        screenshot: args.screenshot,
        pause_at_s: args.pause_at,
        speed: args.speed.unwrap_or(defaults.speed),
        settings,
        ..defaults
    };
    let report = headless::run_headless(config, &options)?;
    if args.json {
        return output::json(&serde_json::to_value(&report).expect("a report serialises"));
    }
    for t in &report.throws {
        outln!(
            "goal ({:.4}, {:.4}) m  category {}  landing ({:.4}, {:.4}) m  error {:.2} mm  solve {:.2} ms  click to first frame {:.1} ms",
            t.goal[0], t.goal[1], t.category, t.landing[0], t.landing[1], t.error_mm, t.solve_ms, t.click_to_first_frame_ms
        );
    }
    if let Some(path) = &report.screenshot {
        outln!("screenshot        {}", path.display());
    }
    if let Some(path) = &report.recording {
        outln!("recording         {}", path.display());
    }
    Ok(())
}
