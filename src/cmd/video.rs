//! `elastoss video`: an off-screen demo video of throws at several goals.

use super::args::{check_quick_output, strip, ArmArg, JsonArg, ModelArg, OutsideArg, SolverArgs};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::solve::aim::Thrower;
use elastoss::target::{Target, Wall};
use elastoss::video::{self, CameraPreset, VideoFormat, VideoOptions};
use std::path::PathBuf;

/// The camera a video is seen through: the workbench's presets.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraArg {
    Orbit,
    Side,
    Top,
}

impl From<CameraArg> for CameraPreset {
    fn from(c: CameraArg) -> CameraPreset {
        match c {
            CameraArg::Orbit => CameraPreset::Orbit,
            CameraArg::Side => CameraPreset::Side,
            CameraArg::Top => CameraPreset::Top,
        }
    }
}

/// Make a demo video: each goal solved and thrown, drawn off-screen with the workbench's
/// scene, slowed down, with each landing's error, ending on all the landings
///
/// H.264 in MP4 (plays in browsers and players), or a looping GIF with --gif. The file
/// appears only when complete; Ctrl-C stops without leaving one. The goals are aimed at with
/// the solver flags of `elastoss solve`; targets off the ground (--target x,y,z, --box,
/// --moving, --wall) as `elastoss solve` aims at them, after the --targets, and drawn with
/// the throw.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[arg(long, value_name = "x,y;x,y", allow_hyphen_values = true,
          value_parser = parse::targets,
          required_unless_present_any = ["target", "in_box", "moving"],
          help = format!("The goals on the ground, in metres, thrown in order (at most {})",
                         parse::MAX_TARGETS))]
    pub targets: Option<parse::Targets>,
    /// A point to throw at: x,y on the ground, or x,y,z where the object comes down through
    /// the height z (repeat for several; thrown after --targets)
    #[arg(long, value_name = "x,y[,z]", allow_hyphen_values = true,
          value_parser = |t: &str| Target::parse_point("--target", t).map_err(strip("--target")))]
    pub target: Vec<Target>,
    /// An open box to throw into: floor centre x,y,z, width (x), depth (y), wall height, in
    /// metres (repeat for several; thrown after the points)
    #[arg(long = "box", value_name = "x,y,z,width,depth,wall_height", allow_hyphen_values = true,
          value_parser = |t: &str| Target::parse_box("--box", t).map_err(strip("--box")))]
    pub in_box: Vec<Target>,
    /// A target moving on the ground: x,y when the run-up starts, vx,vy in m/s (repeat for
    /// several; thrown last)
    #[arg(long, value_name = "x,y,vx,vy", allow_hyphen_values = true,
          value_parser = |t: &str| Target::parse_moving("--moving", t).map_err(strip("--moving")))]
    pub moving: Vec<Target>,
    /// A wall from x1,y1 to x2,y2, height metres high, standing for every throw: each passes
    /// above it (repeat for several)
    #[arg(long, value_name = "x1,y1,x2,y2,height", allow_hyphen_values = true,
          value_parser = |t: &str| Wall::parse("--wall", t).map_err(strip("--wall")))]
    pub wall: Vec<Wall>,
    /// The release model that aims at targets off the ground [default: release.json beside
    /// the model; with the shipped model, the shipped one]
    #[arg(long, value_name = "R.json")]
    pub release_model: Option<PathBuf>,
    /// The arm actually thrown, a scenario file standing in for hardware (never read by the
    /// solver): each throw's landing identifies it, and the next answer is corrected on the
    /// identified arm
    #[arg(long, value_name = "R.json")]
    pub real_arm: Option<PathBuf>,
    /// The video to write (.mp4, or .gif with --gif)
    #[arg(long, value_name = "V.mp4")]
    pub out: PathBuf,
    /// Write a looping GIF instead of an H.264 MP4
    #[arg(long)]
    pub gif: bool,
    #[arg(long, value_name = "N", value_parser = parse::number::<u32>,
          help = format!("Frames per second, at most {} with --gif (its delays are hundredths \
                          of a second); the video at most {} frames [default: 60; 25 with --gif]",
                         elastoss::video::MAX_GIF_FPS, elastoss::video::MAX_FRAMES))]
    pub fps: Option<u32>,
    #[arg(long, value_name = "WxH", default_value = "1920x1080", value_parser = parse::size,
          help = format!("Frame size in pixels, each side 1 to {} (even for H.264)",
                         parse::MAX_SIDE_PX))]
    pub size: [u32; 2],
    /// Playback speed in (0, 1]: 0.25 shows one simulated second in four of video
    #[arg(long, value_name = "S", default_value_t = 0.25, value_parser = parse::number::<f64>)]
    pub slowmo: f64,
    /// The camera
    #[arg(long, value_enum, default_value_t = CameraArg::Orbit)]
    pub camera: CameraArg,
    #[command(flatten)]
    pub model: ModelArg,
    #[command(flatten)]
    pub scenario: ArmArg,
    #[command(flatten)]
    pub solver: SolverArgs,
    #[command(flatten)]
    pub outside: OutsideArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = &[
    ("targets", "--targets"),
    ("target", "--target"),
    ("wall", "--wall"),
    ("real arm", "--real-arm"),
    ("slowmo", "--slowmo"),
    ("size_px", "--size"),
    ("fps", "--fps"),
    ("model", "--model"),
    ("inverse", "--inverse"),
];

pub fn run(args: Args) -> Outcome {
    let format = if args.gif {
        VideoFormat::Gif
    } else {
        VideoFormat::Mp4
    };
    let extension = args.out.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !extension.eq_ignore_ascii_case(format.extension()) {
        return Err(Failure::usage(
            "--out",
            format!(
                "{} should end in .{} for {} (add --gif for a GIF)",
                args.out.display(),
                format.extension(),
                if format == VideoFormat::Gif {
                    "a GIF"
                } else {
                    "an H.264 MP4"
                },
            ),
        ));
    }
    let read = args.model.files();
    let mut inputs: Vec<&std::path::Path> = read.iter().map(PathBuf::as_path).collect();
    inputs.extend(args.scenario.file());
    inputs.extend(args.solver.inverse_file());
    inputs.extend(args.release_model.as_deref());
    inputs.extend(args.real_arm.as_deref());
    check_quick_output(&args.out, &inputs, "--out")?;
    let model = args.model.open(None)?;
    let scenario = args.scenario.for_model(&model, None)?;
    let inverse = args.solver.inverse(&args.model, &model)?;
    // Unreachable goals are refused before any frame is drawn, naming the flag.
    let thrower = Thrower::new(scenario.clone(), model.clone(), None, None)?;
    let ground = args.targets.map_or_else(Vec::new, |t| t.0);
    for &target in &ground {
        args.outside.check(&thrower, target, "--targets")?;
    }
    let mut targets: Vec<Target> = ground.into_iter().map(Target::Ground).collect();
    targets.extend(args.target);
    targets.extend(args.in_box);
    targets.extend(args.moving);
    let off_ground =
        !args.wall.is_empty() || targets.iter().any(|t| !matches!(t, Target::Ground(_)));
    let release = match off_ground {
        true => Some(args.model.release(
            args.release_model.as_deref(),
            &model,
            "targets off the ground and walls",
        )?),
        false => None,
    };
    let mut options = VideoOptions::new(targets, args.out);
    options.walls = args.wall;
    options.release = release;
    options.real_arm = args
        .real_arm
        .as_deref()
        .map(elastoss::scenario::Scenario::load)
        .transpose()?;
    options.model = model;
    options.scenario = scenario;
    options.inverse = inverse;
    options.aim = args.solver.aim_options(&args.outside);
    options.format = format;
    // GIF delays are hundredths of a second: 25 fps is its natural rate.
    options.fps = args
        .fps
        .unwrap_or(if format == VideoFormat::Gif { 25 } else { 60 });
    options.size_px = args.size;
    options.slowmo = args.slowmo;
    options.camera = args.camera.into();
    elastoss::interrupt::install_ctrl_c_handler();
    let report = video::render_video(&options)?;
    if args.output.json {
        let throws: Vec<serde_json::Value> = report
            .throws
            .iter()
            .map(|t| {
                let mut json = serde_json::to_value(t).expect("a throw serialises");
                json["tau_ru"] = serde_json::json!(output::tau(t.tau.map(|v| -v)));
                json
            })
            .collect();
        return output::json(&serde_json::json!({
            "path": report.path,
            "frames": report.frames,
            "seconds": report.seconds,
            "throws": throws,
            "wall_s": report.wall_s,
        }));
    }
    outln!("video             {}", report.path.display());
    outln!(
        "frames            {} ({:.2} s at {} fps), made in {:.1} s",
        report.frames,
        report.seconds,
        options.fps,
        report.wall_s
    );
    for (k, t) in report.throws.iter().enumerate() {
        outln!(
            "throw {}           {} ({:.3}, {:.3}) m, error {:.1} mm{}",
            k + 1,
            if t.kind == "ground" { "goal" } else { t.kind },
            t.goal[0],
            t.goal[1],
            t.error_mm,
            match &t.meeting {
                Some(m) if m.clear => ", every constraint met",
                Some(_) => ", a constraint broken",
                None => "",
            }
        );
    }
    Ok(())
}
