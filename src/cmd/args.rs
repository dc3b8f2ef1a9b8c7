//! Flag groups shared by several commands, flattened into their `Args`: the scenario, the
//! direct model, the solver, the network of `train`, the output. A new flag of a group
//! appears in every command that has the group (and in its help and completions).

use super::failure::Failure;
use super::parse;
use elastoss::dataset::Dataset;
use elastoss::model::{
    Activation, InverseModel, Model, NormalizationKind, ReleaseModel, TrainConfig,
};
use elastoss::scenario::Scenario;
use elastoss::solve::aim::{unreachable_reason, AimOptions, Outside, Reachability, Thrower};
use elastoss::solve::goal::SolveOptions;
use elastoss::solve::target::DEFAULT_MARGIN_M;
use elastoss::target::{Target, Wall};
use std::path::PathBuf;

/// `--scenario`.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArg {
    /// The scenario: a scenario file, or `paper` for the embedded preset of the paper's arm
    #[arg(long, value_name = "F", default_value = "paper")]
    pub scenario: String,
}

impl ScenarioArg {
    /// The scenario file read, if any (none for the preset).
    pub fn file(&self) -> Option<&std::path::Path> {
        scenario_file(&self.scenario)
    }

    /// The scenario file, or the preset.
    pub fn load(&self) -> elastoss::Result<Scenario> {
        match self.scenario.as_str() {
            "paper" => Ok(Scenario::paper()),
            path => Scenario::load(path.as_ref()),
        }
    }
}

/// The file `--scenario` names, unless it is the preset.
fn scenario_file(name: &str) -> Option<&std::path::Path> {
    (name != "paper").then_some(name.as_ref())
}

/// `--model`.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArg {
    /// The direct model (tau -> landing), a model file [default: the shipped model,
    /// assets/model.json, embedded]
    #[arg(long, value_name = "M.json")]
    pub model: Option<PathBuf>,
}

impl ModelArg {
    /// The files read: the model file and the inverse and release model beside it
    /// ([`ModelArg::inverse`], [`TargetArgs::release`]).
    pub fn files(&self) -> Vec<PathBuf> {
        self.model
            .iter()
            .flat_map(|path| {
                [
                    path.clone(),
                    path.with_file_name("inverse.json"),
                    path.with_file_name("release.json"),
                ]
            })
            .collect()
    }

    /// The model, with a warning on stderr when it was trained on other data than `data`, or
    /// `data` was made with another scenario.
    pub fn load(&self, scenario: &Scenario, data: Option<&Dataset>) -> elastoss::Result<Model> {
        let model = self.open(data)?;
        warn_if_data_of_another_arm(data, scenario);
        Ok(model)
    }

    /// The model, with a warning on stderr when it was trained on other data than `data`.
    pub fn open(&self, data: Option<&Dataset>) -> elastoss::Result<Model> {
        let (name, model) = match &self.model {
            Some(path) => (path.display().to_string(), Model::load(path)?),
            None => ("the shipped model".to_string(), Model::shipped()),
        };
        if let (Some(data), Some(trained_on)) = (data, &model.trained_on) {
            if trained_on.checksum != data.checksum {
                eprintln!(
                    "elastoss: warning: {name} was trained on {} ({}), not on {} ({})",
                    trained_on.data,
                    trained_on.checksum,
                    data.path.display(),
                    data.checksum
                );
            }
        }
        Ok(model)
    }

    /// The release model for targets off the ground: `explicit` (`--release-model`) when given,
    /// else the one that goes with the model (the shipped one with the shipped model,
    /// `release.json` beside a model file trained on the same data); without one, a usage error
    /// saying it is needed for `needed_for`. `model` is the model [`open`](Self::open) read.
    pub fn release(
        &self,
        explicit: Option<&std::path::Path>,
        model: &Model,
        needed_for: &str,
    ) -> Result<ReleaseModel, Failure> {
        let release = match (explicit, &self.model) {
            (Some(path), _) => Some(ReleaseModel::load(path)?),
            (None, None) => Some(ReleaseModel::shipped()),
            (None, Some(path)) => ReleaseModel::beside(path, model)?,
        };
        release.ok_or_else(|| {
            Failure::usage(
                "--release-model",
                format!(
                    "needed for {needed_for}, and none goes with the model (train one with `elastoss train --release` and save it as release.json beside the model)"
                ),
            )
        })
    }

    /// The amortised inverse that goes with the model: the shipped one with the shipped model;
    /// `inverse.json` beside a model file when it was trained on the same data (as `learn`
    /// leaves them); none otherwise.
    /// `model` is the model [`open`](Self::open) read (not read again here).
    pub fn inverse(&self, model: &Model) -> elastoss::Result<Option<InverseModel>> {
        let Some(path) = &self.model else {
            return Ok(Some(InverseModel::shipped()));
        };
        InverseModel::beside(path, model)
    }
}

/// A target anywhere (`solve`): a point (on the ground or at a height), a box or a moving
/// target, with walls to clear; and the release model that aims at them.
#[derive(clap::Args, Debug, Clone)]
pub struct TargetArgs {
    /// The goal, in metres: x,y on the ground, or x,y,z where the object comes down through
    /// the height z (the ground is the scenario's ground_z_m)
    #[arg(long, value_name = "x,y[,z]", allow_hyphen_values = true,
          value_parser = |t: &str| Target::parse_point("--target", t).map_err(strip("--target")))]
    pub target: Option<Target>,
    /// An open box to drop into: its floor's centre x,y,z, its width (along x) and depth
    /// (along y), its walls' height, in metres; the object enters through the top and lands
    /// on the floor
    #[arg(long = "box", value_name = "x,y,z,width,depth,wall_height", allow_hyphen_values = true,
          conflicts_with = "target",
          value_parser = |t: &str| Target::parse_box("--box", t).map_err(strip("--box")))]
    pub in_box: Option<Target>,
    /// A target moving on the ground: where it is when the run-up starts (x,y, metres) and its
    /// velocity (vx,vy, m/s); the object lands where it is then
    #[arg(long, value_name = "x,y,vx,vy", allow_hyphen_values = true,
          conflicts_with_all = ["target", "in_box"],
          value_parser = |t: &str| Target::parse_moving("--moving", t).map_err(strip("--moving")))]
    pub moving: Option<Target>,
    /// A wall standing on the ground from x1,y1 to x2,y2, height metres high: the flight passes
    /// above it (or around its ends); repeat for several
    #[arg(long, value_name = "x1,y1,x2,y2,height", allow_hyphen_values = true,
          value_parser = |t: &str| Wall::parse("--wall", t).map_err(strip("--wall")))]
    pub wall: Vec<Wall>,
    /// Clearance the search keeps from box walls and wall tops, in metres
    #[arg(long, value_name = "M", default_value_t = DEFAULT_MARGIN_M, value_parser = parse::non_negative)]
    pub margin: f64,
    /// The release model (actuation -> release state) that aims at targets off the ground
    /// [default: release.json beside the model; with the shipped model, the shipped one]
    #[arg(long, value_name = "R.json")]
    pub release_model: Option<PathBuf>,
}

/// A library error's message without its leading "flag: " (clap names the flag itself).
pub fn strip(flag: &'static str) -> impl Fn(elastoss::Error) -> String {
    move |e| {
        let message = e.to_string();
        message
            .strip_prefix(&format!("{flag}: "))
            .unwrap_or(&message)
            .to_string()
    }
}

impl TargetArgs {
    /// The target asked for, if any (`solve` requires one).
    pub fn aimed(&self) -> Option<Target> {
        self.target.or(self.in_box).or(self.moving)
    }

    /// Whether the release model is needed: anything but a ground point without walls.
    pub fn needs_release(&self) -> bool {
        !matches!(self.aimed(), Some(Target::Ground(_)) | None) || !self.wall.is_empty()
    }

    /// The release model when the target needs one, or why there is none.
    pub fn needed_release(
        &self,
        model_arg: &ModelArg,
        model: &Model,
    ) -> Result<Option<ReleaseModel>, Failure> {
        if !self.needs_release() {
            return Ok(None);
        }
        let release = model_arg.release(self.release_model.as_deref(), model, "this target")?;
        Ok(Some(release))
    }
}

/// A warning on stderr when `data` was made with another scenario than `scenario`.
fn warn_if_data_of_another_arm(data: Option<&Dataset>, scenario: &Scenario) {
    if let Some((data, sidecar)) = data.and_then(|d| Some((d, d.sidecar.as_ref()?))) {
        if !sidecar.scenario.differences(scenario).is_empty() {
            eprintln!(
                "elastoss: warning: {} was made with scenario '{}', not with the scenario in use ('{}')",
                data.path.display(),
                sidecar.scenario.name,
                scenario.name
            );
        }
    }
}

/// `--scenario` of the commands that throw with a model: the model's own arm by default.
#[derive(clap::Args, Debug, Clone)]
pub struct ArmArg {
    /// The arm: a scenario file, or `paper` for the preset; it must be the arm the model was
    /// trained for (a model knows only its own; `elastoss learn` makes one for another arm)
    /// [default: the model's arm]
    #[arg(long, value_name = "F")]
    pub scenario: Option<String>,
}

impl ArmArg {
    /// The scenario file read, if any.
    pub fn file(&self) -> Option<&std::path::Path> {
        self.scenario.as_deref().and_then(scenario_file)
    }

    /// The scenario named, if any.
    pub fn given(&self) -> elastoss::Result<Option<Scenario>> {
        self.scenario
            .as_deref()
            .map(|name| match name {
                "paper" => Ok(Scenario::paper()),
                path => Scenario::load(path.as_ref()),
            })
            .transpose()
    }

    /// The arm to throw `model` with: the one named, if it is the model's, else the model's
    /// own; a model file that records no arm takes the paper arm (with a note on stderr).
    /// With `data`, a warning when the data was made on another arm.
    pub fn for_model(&self, model: &Model, data: Option<&Dataset>) -> Result<Scenario, Failure> {
        let choice = model
            .arm_for(self.given()?)
            .map_err(|e| match Failure::Library(e).reworded(&[("scenario", "--scenario")]) {
                Failure::Usage(message) => Failure::Usage(format!(
                    "{message} (`elastoss learn --scenario F --out DIR`, then --model DIR/model.json)"
                )),
                other => other,
            })?;
        if let Some(note) = &choice.note {
            eprintln!("elastoss: note: {note}");
        }
        warn_if_data_of_another_arm(data, &choice.scenario);
        Ok(choice.scenario)
    }

    /// The scenario named, or the paper preset (for throws without a model).
    #[cfg(feature = "recording")]
    pub fn or_paper(&self) -> elastoss::Result<Scenario> {
        Ok(self.given()?.unwrap_or_else(Scenario::paper))
    }
}

/// Where an amortised inverse comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum InverseSource {
    /// The embedded one of the shipped model (assets/inverse.json).
    Shipped,
    File(PathBuf),
}

impl InverseSource {
    /// "shipped" or a path.
    pub fn parse(text: &str) -> Result<InverseSource, String> {
        match text {
            "" => Err("expected a file or `shipped`".to_string()),
            "shipped" => Ok(InverseSource::Shipped),
            path => Ok(InverseSource::File(path.into())),
        }
    }

    /// The inverse model.
    pub fn load(&self) -> elastoss::Result<InverseModel> {
        match self {
            InverseSource::Shipped => Ok(InverseModel::shipped()),
            InverseSource::File(path) => InverseModel::load(path),
        }
    }
}

/// Basin-Hopping on the model: `--iterations`, `--seed`.
#[derive(clap::Args, Debug, Clone)]
pub struct SearchArgs {
    /// Basin-Hopping iterations (hops) at most; the search stops earlier once the predicted
    /// miss is below 1 um
    #[arg(long, value_name = "N", default_value_t = SolveOptions::default().iterations,
          value_parser = parse::number::<usize>)]
    pub iterations: usize,
    /// Seeds Basin-Hopping's random hops
    #[arg(long, value_name = "S", default_value_t = SolveOptions::default().seed,
          value_parser = parse::number::<u64>)]
    pub seed: u64,
}

impl SearchArgs {
    /// The search's options.
    pub fn options(&self) -> SolveOptions {
        SolveOptions {
            iterations: self.iterations,
            seed: self.seed,
            ..SolveOptions::default()
        }
    }
}

/// How a goal is aimed at (solve, record, video): the search, the warm start, the refinement.
#[derive(clap::Args, Debug, Clone)]
pub struct SolverArgs {
    #[command(flatten)]
    pub search: SearchArgs,
    /// After the open-loop throw, correct tau on the simulator from the arm's own landings
    /// (until the miss is below 0.01 % of d, at most 16 throws)
    #[arg(long)]
    pub refine: bool,
    /// The amortised inverse (goal -> tau) whose answer starts the search: an inverse model
    /// file, or `shipped` [default: the one that goes with the model: `shipped` with the
    /// shipped model, inverse.json beside a --model file trained on the same data (as
    /// `elastoss learn` leaves them), else none]
    #[arg(long, value_name = "PATH|shipped", value_parser = InverseSource::parse)]
    pub inverse: Option<InverseSource>,
    /// Start the search at the centre of the actuation box, not from the inverse's answer
    #[arg(long, conflicts_with = "inverse")]
    pub cold_start: bool,
}

impl SolverArgs {
    /// The inverse file given, if any.
    #[cfg(any(feature = "video", feature = "recording"))]
    pub fn inverse_file(&self) -> Option<&std::path::Path> {
        match &self.inverse {
            Some(InverseSource::File(path)) => Some(path),
            _ => None,
        }
    }

    /// The inverse to warm-start from: the one given, else the one that goes with the model
    /// (see [`ModelArg::inverse`]); none with `--cold-start`.
    pub fn inverse(
        &self,
        model_arg: &ModelArg,
        model: &Model,
    ) -> elastoss::Result<Option<InverseModel>> {
        match (&self.inverse, self.cold_start) {
            (Some(source), _) => source.load().map(Some),
            (None, false) => model_arg.inverse(model),
            (None, true) => Ok(None),
        }
    }

    /// The goal pipeline's options; `outside`: what to do with an unreachable target.
    pub fn aim_options(&self, outside: &OutsideArg) -> AimOptions {
        AimOptions {
            solve: self.search.options(),
            warm_start: !self.cold_start,
            refine: self.refine,
            outside: outside.policy(),
            ..AimOptions::default()
        }
    }
}

/// `--throw-nearest`.
#[derive(clap::Args, Debug, Clone)]
pub struct OutsideArg {
    /// Throw a target outside the reachable workspace at the nearest reachable point instead
    /// of refusing it
    #[arg(long)]
    pub throw_nearest: bool,
}

impl OutsideArg {
    /// The goal pipeline's policy.
    pub fn policy(&self) -> Outside {
        if self.throw_nearest {
            Outside::ThrowNearest
        } else {
            Outside::Refuse
        }
    }

    /// Refuses, as a usage error of `flag`, a target the thrower cannot reach, unless
    /// `--throw-nearest` is given.
    pub fn check(&self, thrower: &Thrower, target: [f64; 2], flag: &str) -> Result<(), Failure> {
        match thrower.reachability(target) {
            Reachability::Outside {
                nearest,
                distance_m,
            } if !self.throw_nearest => Err(Failure::usage(
                flag,
                format!(
                    "{} (add --throw-nearest to throw there)",
                    unreachable_reason(target, nearest, distance_m)
                ),
            )),
            _ => Ok(()),
        }
    }
}

/// The hidden activation, as on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActivationArg {
    Relu,
    Tanh,
    Sigmoid,
}

impl From<ActivationArg> for Activation {
    fn from(a: ActivationArg) -> Activation {
        match a {
            ActivationArg::Relu => Activation::Relu,
            ActivationArg::Tanh => Activation::Tanh,
            ActivationArg::Sigmoid => Activation::Sigmoid,
        }
    }
}

/// The input normalisation, as on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormalizationArg {
    Zscore,
    Rescaling,
}

impl From<NormalizationArg> for NormalizationKind {
    fn from(n: NormalizationArg) -> NormalizationKind {
        match n {
            NormalizationArg::Zscore => NormalizationKind::Zscore,
            NormalizationArg::Rescaling => NormalizationKind::Rescaling,
        }
    }
}

/// A network and its training (`train`, direct and inverse).
#[derive(clap::Args, Debug, Clone)]
pub struct NetworkArgs {
    #[arg(long, value_name = "N", default_value_t = TrainConfig::default().units,
          value_parser = parse::number::<usize>,
          help = format!("Hidden units (the paper compares 64 and 128; at most {})",
                         elastoss::model::MAX_UNITS))]
    pub units: usize,
    /// Hidden activation
    #[arg(long, value_enum, default_value_t = ActivationArg::Relu)]
    pub activation: ActivationArg,
    /// Input normalisation (outputs are always z-scored)
    #[arg(long, value_enum, default_value_t = NormalizationArg::Zscore)]
    pub normalization: NormalizationArg,
    /// Seeds the train/test split, the initial weights and the shuffles
    #[arg(long, value_name = "S", default_value_t = TrainConfig::default().seed,
          value_parser = parse::number::<u64>)]
    pub seed: u64,
    #[arg(long, value_name = "N", default_value_t = TrainConfig::default().max_epochs,
          value_parser = parse::number::<usize>,
          help = format!("Epochs at most (1 to {})", elastoss::model::MAX_EPOCHS))]
    pub max_epochs: usize,
    /// Early stopping: epochs without a lower validation loss
    #[arg(long, value_name = "N", default_value_t = TrainConfig::default().patience,
          value_parser = parse::number::<usize>)]
    pub patience: usize,
    /// Decay per Adam step of the weights' moving average that is validated and kept (0: the
    /// raw weights)
    #[arg(long, value_name = "D", default_value_t = TrainConfig::default().weight_average_decay,
          value_parser = parse::number::<f64>)]
    pub weight_average_decay: f64,
    /// Adam's step size
    #[arg(long, value_name = "LR", default_value_t = TrainConfig::default().learning_rate,
          value_parser = parse::number::<f64>)]
    pub learning_rate: f64,
    /// Anneal the step along a cosine down to this at the last epoch [default: constant]
    #[arg(long, value_name = "LR", value_parser = parse::number::<f64>)]
    pub final_learning_rate: Option<f64>,
}

impl NetworkArgs {
    /// The training configuration (one member).
    pub fn config(&self) -> TrainConfig {
        TrainConfig {
            units: self.units,
            activation: self.activation.into(),
            normalization: self.normalization.into(),
            seed: self.seed,
            max_epochs: self.max_epochs,
            patience: self.patience,
            weight_average_decay: self.weight_average_decay,
            learning_rate: self.learning_rate,
            final_learning_rate: self.final_learning_rate,
            ..TrainConfig::default()
        }
    }

    /// The library's fields of a training configuration and their flags.
    pub const FIELDS: super::failure::Fields = &[
        ("units", "--units"),
        ("learning_rate", "--learning-rate"),
        ("final_learning_rate", "--final-learning-rate"),
        ("weight_average_decay", "--weight-average-decay"),
        ("max_epochs", "--max-epochs"),
        ("patience", "--patience"),
        ("members", "--members"),
    ];
}

/// `--json`.
#[derive(clap::Args, Debug, Clone)]
pub struct JsonArg {
    /// Print the result as one JSON object on stdout (progress and logs go to stderr)
    #[arg(long)]
    pub json: bool,
}

/// `--threads`.
#[derive(clap::Args, Debug, Clone)]
pub struct ThreadsArg {
    /// Worker threads [default: every core]; the results do not depend on it
    #[arg(long, value_name = "N", value_parser = parse::at_least_one)]
    pub threads: Option<usize>,
}

impl ThreadsArg {
    /// The threads given, or the machine's cores.
    pub fn count(&self) -> usize {
        self.threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

/// Refuses a quick output (a figure, a video, a recording) that is one of `inputs` or not a
/// regular file, before any work; an existing regular file is replaced (atomically). `flag`
/// names the output's flag.
pub fn check_quick_output(
    out: &std::path::Path,
    inputs: &[&std::path::Path],
    flag: &str,
) -> Result<(), Failure> {
    use elastoss::files::{check_output, Product};
    check_output(out, inputs, Product::Quick, false).map_err(|e| Failure::usage(flag, e))
}

/// `--force`: replace an existing long-lived output (a dataset, a model).
#[derive(clap::Args, Debug, Clone)]
pub struct ForceArg {
    /// Replace the output if it exists already (it is never one of the inputs, whatever this)
    #[arg(long)]
    pub force: bool,
}

impl ForceArg {
    /// Refuses `out` when it is one of `inputs`, not a regular file, or (without --force) an
    /// existing product that would be lost; `flag` names the output's flag.
    pub fn check(
        &self,
        out: &std::path::Path,
        inputs: &[&std::path::Path],
        flag: &str,
    ) -> Result<(), Failure> {
        use elastoss::files::{check_output, Product};
        check_output(out, inputs, Product::LongLived, self.force).map_err(|e| match e.kind() {
            elastoss::ErrorKind::Exists => Failure::forceable(e, &format!("{flag}: ")),
            _ => Failure::usage(flag, e),
        })
    }
}
