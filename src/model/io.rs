//! The model file (`elastoss-mlp/1` JSON, see the interfaces spec): writing and checked reading.
//!
//! Numbers are written by serde_json in shortest round-trip form and read back with its
//! `float_roundtrip` parser, so save -> load gives the same f64 bit for bit.

use super::activation::Activation;
use super::mlp::{Dense, Metrics, Model, StopReason, TrainedOn, TrainingInfo};
use super::normalization::{Normalization, NormalizationKind};
use super::train::TrainConfig;
use super::{INPUTS, OUTPUTS};
use crate::error::{Error, Result};
use serde::Serialize;
use serde_json::{Map, Value};
use std::path::Path;

/// The format string of model files.
pub const MODEL_FORMAT: &str = "elastoss-mlp/1";

impl Model {
    /// Writes the model file: to a temporary name beside `path`, then renamed over it, so a
    /// failure never leaves a half-written model. Refuses an invalid model or one without
    /// `trained_on` and `metrics`.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json()?;
        crate::files::write_atomically(path, text.as_bytes())
    }

    /// Reads and checks a model file; errors name the file, the field and the reason.
    pub fn load(path: &Path) -> Result<Model> {
        crate::files::read_parsed(path, Model::from_json)
    }

    /// The model file's text (one line of JSON and a newline).
    pub fn to_json(&self) -> Result<String> {
        self.validate()?;
        network_json(
            &NetworkRef {
                direction: Direction::Direct,
                activation: self.activation,
                input_normalization: &self.input_normalization,
                output_normalization: &self.output_normalization,
                hidden: &self.hidden,
                output: &self.output,
                trained_on: self.trained_on.as_ref(),
                metrics: self.metrics.as_ref(),
                training: self.training.as_ref(),
            },
            Extras {
                workspace: self.workspace.as_ref(),
                ..Extras::default()
            },
        )
    }

    /// Parses and checks the model file's text.
    pub fn from_json(text: &str) -> Result<Model> {
        let value: Value =
            serde_json::from_str(text).map_err(|e| Error::new(format!("not JSON: {e}")))?;
        let top = Obj::new(&value, "model")?;
        let net = read_network(&top, Direction::Direct)?;
        let workspace = match top.map.get("workspace") {
            None => None,
            Some(v) => Some(
                serde_json::from_value(v.clone())
                    .map_err(|e| Error::new(format!("workspace: {e}")))?,
            ),
        };
        let model = Model {
            workspace,
            activation: net.activation,
            input_normalization: net.input_normalization,
            output_normalization: net.output_normalization,
            hidden: net.hidden,
            output: net.output,
            trained_on: Some(net.trained_on),
            metrics: Some(net.metrics),
            training: net.training,
        };
        model.validate()?;
        Ok(model)
    }
}

/// Which way a network file maps: its `direction` field. Files without one are direct models
/// (the interfaces spec's `elastoss-mlp/1`), which is also how direct models are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Actuation (tau_ru, tau) -> landing (x, y, z): 12 inputs, 3 outputs.
    Direct,
    /// Goal (landing x, y) -> forward actuation tau: 2 inputs, 6 outputs.
    Inverse,
}

impl Direction {
    /// The name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Direct => "direct",
            Direction::Inverse => "inverse",
        }
    }

    /// (inputs, outputs) of the network.
    pub fn sizes(self) -> (usize, usize) {
        match self {
            Direction::Direct => (INPUTS, OUTPUTS),
            Direction::Inverse => (super::GOAL, super::TAU),
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Direction::Direct => "a direct model (actuation -> landing)",
            Direction::Inverse => "an inverse model (goal -> tau)",
        }
    }
}

/// The parts every network file has, borrowed for writing.
pub(super) struct NetworkRef<'a> {
    pub direction: Direction,
    pub activation: Activation,
    pub input_normalization: &'a Normalization,
    pub output_normalization: &'a Normalization,
    pub hidden: &'a Dense,
    pub output: &'a Dense,
    pub trained_on: Option<&'a TrainedOn>,
    pub metrics: Option<&'a Metrics>,
    pub training: Option<&'a TrainingInfo>,
}

/// The fields only one direction has (written when set).
#[derive(Default)]
pub(super) struct Extras<'a> {
    pub workspace: Option<&'a crate::dataset::workspace::ReachableRegion>,
    pub output_bound: Option<f64>,
    pub rows: Option<Value>,
}

/// The parts every network file has, read and checked for its direction's sizes.
pub(super) struct NetworkParts {
    pub activation: Activation,
    pub input_normalization: Normalization,
    pub output_normalization: Normalization,
    pub hidden: Dense,
    pub output: Dense,
    pub trained_on: TrainedOn,
    pub metrics: Metrics,
    pub training: Option<TrainingInfo>,
}

pub(super) fn network_json(net: &NetworkRef, extras: Extras) -> Result<String> {
    let trained_on = net.trained_on.ok_or_else(|| {
        Error::new("trained_on: not set (say which data the model was trained on)")
    })?;
    let metrics = net
        .metrics
        .ok_or_else(|| Error::new("metrics: not set (evaluate the model on its test rows)"))?;
    let (inputs, outputs) = net.direction.sizes();
    let file = FileOut {
        format: MODEL_FORMAT,
        direction: (net.direction != Direction::Direct).then(|| net.direction.name()),
        inputs,
        outputs,
        activation: net.activation.name(),
        input_normalization: NormOut::new(net.input_normalization),
        output_normalization: NormOut::new(net.output_normalization),
        layers: vec![LayerOut::new(net.hidden), LayerOut::new(net.output)],
        output_bound: extras.output_bound,
        trained_on: TrainedOnOut {
            data: &trained_on.data,
            checksum: &trained_on.checksum,
        },
        metrics: MetricsOut {
            test_mean_mm: metrics.test_mean_mm,
            test_max_mm: metrics.test_max_mm,
        },
        training: net.training.map(TrainingOut::new),
        rows: extras.rows,
        workspace: extras.workspace,
    };
    let mut text = serde_json::to_string(&file)
        .map_err(|e| Error::new(format!("cannot encode model: {e}")))?;
    text.push('\n');
    Ok(text)
}

pub(super) fn read_network(top: &Obj, want: Direction) -> Result<NetworkParts> {
    let format = top.str("format")?;
    if format != MODEL_FORMAT {
        return Err(Error::new(format!(
            "format: expected \"{MODEL_FORMAT}\", got \"{format}\""
        )));
    }
    let direction = match top.map.get("direction") {
        None => Direction::Direct,
        Some(_) => match top.str("direction")? {
            "direct" => Direction::Direct,
            "inverse" => Direction::Inverse,
            other => {
                return Err(Error::new(format!(
                    "direction: unknown \"{other}\" (expected direct or inverse)"
                )))
            }
        },
    };
    if direction != want {
        return Err(Error::new(format!(
            "direction: this file is {}, expected {}",
            direction.describe(),
            want.describe()
        )));
    }
    let (inputs, outputs) = want.sizes();
    for (field, want) in [("inputs", inputs), ("outputs", outputs)] {
        let got = top.usize(field)?;
        if got != want {
            return Err(Error::new(format!("{field}: expected {want}, got {got}")));
        }
    }
    let activation: Activation = top
        .str("activation")?
        .parse()
        .map_err(|e: Error| Error::new(format!("activation: {e}")))?;
    let input_normalization = read_norm(top, "input_normalization", inputs)?;
    let output_normalization = read_norm(top, "output_normalization", outputs)?;

    let layers = top.array("layers")?;
    if layers.len() != 2 {
        return Err(Error::new(format!(
            "layers: expected 2 (one hidden, one output), got {}",
            layers.len()
        )));
    }
    let hidden = read_dense(&layers[0], "layers[0]", inputs, None)?;
    let output = read_dense(&layers[1], "layers[1]", hidden.outputs, Some(outputs))?;

    let t = top.obj("trained_on")?;
    let trained_on = TrainedOn {
        data: t.str("data")?.to_string(),
        checksum: t.str("checksum")?.to_string(),
    };
    let m = top.obj("metrics")?;
    let metrics = Metrics {
        test_mean_mm: m.f64("test_mean_mm")?,
        test_max_mm: m.f64("test_max_mm")?,
    };
    let training = match top.map.get("training") {
        None => None,
        Some(v) => Some(read_training(&Obj::new(v, "training")?)?),
    };
    Ok(NetworkParts {
        activation,
        input_normalization,
        output_normalization,
        hidden,
        output,
        trained_on,
        metrics,
        training,
    })
}

// ---- writing: borrowed mirrors of the file's objects, in the file's field order ----

#[derive(Serialize)]
struct FileOut<'a> {
    format: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    direction: Option<&'a str>,
    inputs: usize,
    outputs: usize,
    activation: &'a str,
    input_normalization: NormOut<'a>,
    output_normalization: NormOut<'a>,
    layers: Vec<LayerOut<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    output_bound: Option<f64>,
    trained_on: TrainedOnOut<'a>,
    metrics: MetricsOut,
    #[serde(skip_serializing_if = "Option::is_none")]
    training: Option<TrainingOut<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rows: Option<Value>,
    #[serde(skip_serializing_if = "Option::is_none")]
    workspace: Option<&'a crate::dataset::workspace::ReachableRegion>,
}

#[derive(Serialize)]
struct NormOut<'a> {
    kind: &'a str,
    shift: &'a [f64],
    scale: &'a [f64],
}

impl<'a> NormOut<'a> {
    fn new(n: &'a Normalization) -> Self {
        NormOut {
            kind: n.kind.name(),
            shift: &n.shift,
            scale: &n.scale,
        }
    }
}

#[derive(Serialize)]
struct LayerOut<'a> {
    weights: Vec<&'a [f64]>,
    bias: &'a [f64],
}

impl<'a> LayerOut<'a> {
    fn new(d: &'a Dense) -> Self {
        LayerOut {
            weights: d.weights.chunks(d.inputs).collect(),
            bias: &d.bias,
        }
    }
}

#[derive(Serialize)]
struct TrainedOnOut<'a> {
    data: &'a str,
    checksum: &'a str,
}

#[derive(Serialize)]
struct MetricsOut {
    test_mean_mm: f64,
    test_max_mm: f64,
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

#[derive(Serialize)]
struct TrainingOut<'a> {
    units: usize,
    activation: &'a str,
    normalization: &'a str,
    seed: u64,
    learning_rate: f64,
    batch_size: usize,
    max_epochs: usize,
    patience: usize,
    validation_fraction: f64,
    weight_average_decay: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    final_learning_rate: Option<f64>,
    #[serde(skip_serializing_if = "is_one")]
    members: usize,
    train_rows: usize,
    validation_rows: usize,
    epochs: usize,
    best_epoch: usize,
    best_validation_loss: f64,
    stop_reason: &'a str,
    seconds: f64,
}

impl<'a> TrainingOut<'a> {
    fn new(t: &'a TrainingInfo) -> Self {
        let c = &t.config;
        TrainingOut {
            units: c.units,
            activation: c.activation.name(),
            normalization: c.normalization.name(),
            seed: c.seed,
            learning_rate: c.learning_rate,
            batch_size: c.batch_size,
            max_epochs: c.max_epochs,
            patience: c.patience,
            validation_fraction: c.validation_fraction,
            weight_average_decay: c.weight_average_decay,
            final_learning_rate: c.final_learning_rate,
            members: c.members,
            train_rows: t.train_rows,
            validation_rows: t.validation_rows,
            epochs: t.epochs,
            best_epoch: t.best_epoch,
            best_validation_loss: t.best_validation_loss,
            stop_reason: t.stop_reason.name(),
            seconds: t.seconds,
        }
    }
}

// ---- reading: a JSON object with its path, whose getters say what is wrong and where ----

pub(super) struct Obj<'a> {
    pub(super) map: &'a Map<String, Value>,
    path: String,
}

impl<'a> Obj<'a> {
    pub(super) fn new(v: &'a Value, path: &str) -> Result<Obj<'a>> {
        match v {
            Value::Object(map) => Ok(Obj {
                map,
                path: path.to_string(),
            }),
            other => Err(Error::new(format!(
                "{path}: expected an object, got {}",
                kind(other)
            ))),
        }
    }

    fn field(&self, name: &str) -> String {
        if self.path == "model" {
            name.to_string()
        } else {
            format!("{}.{name}", self.path)
        }
    }

    fn get(&self, name: &str) -> Result<&'a Value> {
        self.map
            .get(name)
            .ok_or_else(|| Error::new(format!("{}: missing", self.field(name))))
    }

    pub(super) fn obj(&self, name: &str) -> Result<Obj<'a>> {
        Obj::new(self.get(name)?, &self.field(name))
    }

    pub(super) fn str(&self, name: &str) -> Result<&'a str> {
        match self.get(name)? {
            Value::String(s) => Ok(s),
            other => Err(Error::new(format!(
                "{}: expected a string, got {}",
                self.field(name),
                kind(other)
            ))),
        }
    }

    pub(super) fn usize(&self, name: &str) -> Result<usize> {
        let v = self.get(name)?;
        v.as_u64()
            .and_then(|u| usize::try_from(u).ok())
            .ok_or_else(|| {
                Error::new(format!(
                    "{}: expected a whole number >= 0, got {}",
                    self.field(name),
                    short(v)
                ))
            })
    }

    fn u64(&self, name: &str) -> Result<u64> {
        let v = self.get(name)?;
        v.as_u64().ok_or_else(|| {
            Error::new(format!(
                "{}: expected a whole number >= 0, got {}",
                self.field(name),
                short(v)
            ))
        })
    }

    pub(super) fn f64(&self, name: &str) -> Result<f64> {
        number(self.get(name)?, &self.field(name))
    }

    fn array(&self, name: &str) -> Result<&'a Vec<Value>> {
        array(self.get(name)?, &self.field(name))
    }

    fn numbers(&self, name: &str, len: usize) -> Result<Vec<f64>> {
        numbers(self.get(name)?, &self.field(name), len)
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The value itself if it is short, else its kind.
fn short(v: &Value) -> String {
    match v {
        Value::Number(_) | Value::Bool(_) | Value::Null => v.to_string(),
        _ => kind(v).to_string(),
    }
}

fn number(v: &Value, path: &str) -> Result<f64> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(Error::new(format!(
            "{path}: expected a finite number, got {}",
            short(v)
        ))),
    }
}

fn array<'a>(v: &'a Value, path: &str) -> Result<&'a Vec<Value>> {
    v.as_array()
        .ok_or_else(|| Error::new(format!("{path}: expected an array, got {}", kind(v))))
}

fn numbers(v: &Value, path: &str, len: usize) -> Result<Vec<f64>> {
    let a = array(v, path)?;
    if a.len() != len {
        return Err(Error::new(format!(
            "{path}: expected {len} numbers, got {}",
            a.len()
        )));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{path}[{i}]")))
        .collect()
}

fn read_norm(top: &Obj, name: &str, len: usize) -> Result<Normalization> {
    let o = top.obj(name)?;
    let kind: NormalizationKind = o
        .str("kind")?
        .parse()
        .map_err(|e: Error| Error::new(format!("{}: {e}", o.field("kind"))))?;
    Ok(Normalization {
        kind,
        shift: o.numbers("shift", len)?,
        scale: o.numbers("scale", len)?,
    })
}

/// A layer with `inputs` columns and `outputs` rows (any number of rows when `None`).
fn read_dense(v: &Value, path: &str, inputs: usize, outputs: Option<usize>) -> Result<Dense> {
    let o = Obj::new(v, path)?;
    let rows = o.array("weights")?;
    if let Some(want) = outputs {
        if rows.len() != want {
            return Err(Error::new(format!(
                "{path}.weights: expected {want} rows, got {}",
                rows.len()
            )));
        }
    } else if rows.is_empty() {
        return Err(Error::new(format!(
            "{path}.weights: no rows (no hidden units)"
        )));
    }
    let mut weights = Vec::with_capacity(rows.len() * inputs);
    for (r, row) in rows.iter().enumerate() {
        weights.extend(numbers(row, &format!("{path}.weights[{r}]"), inputs)?);
    }
    Ok(Dense {
        inputs,
        outputs: rows.len(),
        weights,
        bias: o.numbers("bias", rows.len())?,
    })
}

fn read_training(o: &Obj) -> Result<TrainingInfo> {
    let parse_err = |field: String| move |e: Error| Error::new(format!("{field}: {e}"));
    let stop = o.str("stop_reason")?;
    let stop_reason = [
        StopReason::Patience,
        StopReason::MaxEpochs,
        StopReason::Interrupted,
    ]
    .into_iter()
    .find(|r| r.name() == stop)
    .ok_or_else(|| {
        Error::new(format!(
            "{}: unknown \"{stop}\" (expected patience, max_epochs or interrupted)",
            o.field("stop_reason")
        ))
    })?;
    Ok(TrainingInfo {
        config: TrainConfig {
            units: o.usize("units")?,
            activation: o
                .str("activation")?
                .parse()
                .map_err(parse_err(o.field("activation")))?,
            normalization: o
                .str("normalization")?
                .parse()
                .map_err(parse_err(o.field("normalization")))?,
            seed: o.u64("seed")?,
            learning_rate: o.f64("learning_rate")?,
            batch_size: o.usize("batch_size")?,
            max_epochs: o.usize("max_epochs")?,
            patience: o.usize("patience")?,
            validation_fraction: o.f64("validation_fraction")?,
            // Files from before weight averaging trained on the raw weights.
            weight_average_decay: match o.map.get("weight_average_decay") {
                None => 0.0,
                Some(_) => o.f64("weight_average_decay")?,
            },
            // Absent: a constant step.
            final_learning_rate: match o.map.get("final_learning_rate") {
                None => None,
                Some(_) => Some(o.f64("final_learning_rate")?),
            },
            members: match o.map.get("members") {
                None => 1,
                Some(_) => o.usize("members")?,
            },
        },
        train_rows: o.usize("train_rows")?,
        validation_rows: o.usize("validation_rows")?,
        epochs: o.usize("epochs")?,
        best_epoch: o.usize("best_epoch")?,
        best_validation_loss: o.f64("best_validation_loss")?,
        stop_reason,
        seconds: o.f64("seconds")?,
    })
}
