//! The model file (`elastoss-mlp/1` JSON, see the interfaces spec): its layout as serde
//! types, shared by both directions, written and read back.
//!
//! Reading: serde through `serde_path_to_error`, so that a wrong value names its JSON path
//! (`layers[1].bias[3]: invalid type: string "x", expected f64`); the format tag and the
//! direction, which take precedence over any other error but text that is not JSON, so that
//! a file of another format or the other direction is refused by name rather than by the
//! first field that differs; then the shapes (here) and the values ([`Network::validate`]).
//!
//! Numbers are written by serde_json in shortest round-trip form and read back with its
//! `float_roundtrip` parser, so save -> load gives the same f64 bit for bit; and fields are
//! written in a fixed order, so a loaded file is saved byte for byte as it was.
//!
//! The shared network is not a `#[serde(flatten)]` field: serde buffers a flattened struct's
//! fields and deserialises them afterwards, which loses the path of any error inside them
//! (dtolnay/path-to-error#9), and the inverse's `output_bound` sits between the network's
//! `layers` and `trained_on` in the file.

use super::activation::Activation;
use super::config::{StopReason, TrainConfig, TrainingInfo};
use super::network::{Dense, Metrics, Network, TrainedOn};
use super::normalization::{Normalization, NormalizationKind};
use super::{INPUTS, OUTPUTS};
use crate::dataset::workspace::ReachableRegion;
use crate::error::{Error, ErrorKind, Result};
use serde::de::{self, DeserializeOwned, Deserializer};
use serde::{Deserialize, Serialize, Serializer};
use std::borrow::Cow;
use std::str::FromStr;

/// The format string of model files.
pub const MODEL_FORMAT: &str = "elastoss-mlp/1";

/// Which way a network file maps: its `direction` field. Files without one are direct models
/// (the interfaces spec's `elastoss-mlp/1`), which is also how direct models are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Actuation (tau_ru, tau) -> landing (x, y, z): 12 inputs, 3 outputs.
    Direct,
    /// Goal (landing x, y) -> forward actuation tau: 2 inputs, 6 outputs.
    Inverse,
    /// Actuation (tau_ru, tau) -> release state (position, velocity): 12 inputs, 6 outputs.
    Release,
}

impl Direction {
    /// The name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Direct => "direct",
            Direction::Inverse => "inverse",
            Direction::Release => "release",
        }
    }

    /// (inputs, outputs) of the network.
    pub fn sizes(self) -> (usize, usize) {
        match self {
            Direction::Direct => (INPUTS, OUTPUTS),
            Direction::Inverse => (super::GOAL, super::TAU),
            Direction::Release => (INPUTS, super::RELEASE),
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Direction::Direct => "a direct model (actuation -> landing)",
            Direction::Inverse => "an inverse model (goal -> tau)",
            Direction::Release => "a release model (actuation -> release state)",
        }
    }
}

impl FromStr for Direction {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        [Direction::Direct, Direction::Inverse, Direction::Release]
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| {
                Error::new(format!(
                    "unknown \"{s}\" (expected direct, inverse or release)"
                ))
            })
    }
}

/// Serde as the name in the file (`name()`) and back through `FromStr`, whose message says
/// what the names are.
macro_rules! serde_by_name {
    ($($t:ty),*) => {$(
        impl Serialize for $t {
            fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
                let name = String::deserialize(d)?;
                name.parse().map_err(|e: Error| de::Error::custom(e.message()))
            }
        }
    )*};
}

serde_by_name!(Activation, NormalizationKind, StopReason, Direction);

/// The fields only one direction has: borrowed when written, owned when read.
#[derive(Default)]
pub(super) struct Extras<'a> {
    /// The inverse's clamp.
    pub output_bound: Option<f64>,
    /// The inverse's training rows.
    pub rows: Option<RowsFile>,
    /// The direct model's reachable region.
    pub workspace: Option<Cow<'a, ReachableRegion>>,
    /// The release model's grid levels (of the dataset it learnt from).
    pub levels: Option<Vec<f64>>,
}

/// The file's text (one line of JSON and a newline) of a valid `network` of `direction`
/// with `extras`; refuses one without `trained_on` or `metrics`.
pub(super) fn write_network(
    network: &Network,
    direction: Direction,
    extras: &Extras<'_>,
) -> Result<String> {
    let trained_on = network.trained_on.as_ref().ok_or_else(|| {
        Error::invalid(
            "trained_on",
            "not set (say which data the model was trained on)",
        )
    })?;
    let metrics = network.metrics.ok_or_else(|| {
        Error::invalid("metrics", "not set (evaluate the model on its test rows)")
    })?;
    let (inputs, outputs) = direction.sizes();
    let file = NetworkFile {
        format: Cow::Borrowed(MODEL_FORMAT),
        direction: (direction != Direction::Direct).then_some(direction),
        inputs,
        outputs,
        activation: network.activation,
        input_normalization: Cow::Borrowed(&network.input_normalization),
        output_normalization: Cow::Borrowed(&network.output_normalization),
        layers: vec![
            LayerFile::of(&network.hidden),
            LayerFile::of(&network.output),
        ],
        output_bound: extras.output_bound,
        trained_on: Cow::Borrowed(trained_on),
        metrics,
        training: network.training.as_ref().map(TrainingFile::of),
        rows: extras.rows.clone(),
        workspace: extras.workspace.as_deref().map(Cow::Borrowed),
        levels: extras.levels.clone(),
    };
    let mut text = serde_json::to_string(&file)
        .map_err(|e| Error::new(format!("cannot encode model: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// Reads the file's text as a network of direction `want` (the shapes checked, the values
/// not yet: see [`Network::validate`]) and the fields of either direction it has.
pub(super) fn read_network(text: &str, want: Direction) -> Result<(Network, Extras<'static>)> {
    let file: NetworkFile = match parse(text) {
        Ok(file) => file,
        Err(e) if e.not_json() => return Err(describe(e)),
        Err(e) => {
            // A file of another format or direction: say so rather than what fails first.
            let header: Header = parse(text).map_err(describe)?;
            check_kind(&header.format, header.direction, want)?;
            return Err(describe(e));
        }
    };
    check_kind(&file.format, file.direction, want)?;
    let (inputs, outputs) = want.sizes();
    for (field, want, got) in [
        ("inputs", inputs, file.inputs),
        ("outputs", outputs, file.outputs),
    ] {
        if got != want {
            return Err(Error::invalid(field, format!("expected {want}, got {got}")));
        }
    }
    let [hidden, output]: [LayerFile; 2] = file.layers.try_into().map_err(|l: Vec<_>| {
        Error::invalid(
            "layers",
            format!("expected 2 (one hidden, one output), got {}", l.len()),
        )
    })?;
    let hidden = hidden.into_dense("layers[0]", inputs, None)?;
    let output = output.into_dense("layers[1]", hidden.outputs, Some(outputs))?;
    let network = Network {
        activation: file.activation,
        input_normalization: file.input_normalization.into_owned(),
        output_normalization: file.output_normalization.into_owned(),
        hidden,
        output,
        trained_on: Some(file.trained_on.into_owned()),
        metrics: Some(file.metrics),
        training: file.training.map(TrainingFile::into_info),
    };
    let extras = Extras {
        output_bound: file.output_bound,
        rows: file.rows,
        workspace: file.workspace.map(|w| Cow::Owned(w.into_owned())),
        levels: file.levels,
    };
    Ok((network, extras))
}

fn check_kind(format: &str, direction: Option<Direction>, want: Direction) -> Result<()> {
    if format != MODEL_FORMAT {
        return Err(Error::invalid(
            "format",
            format!("expected \"{MODEL_FORMAT}\", got \"{format}\""),
        ));
    }
    let direction = direction.unwrap_or(Direction::Direct);
    if direction != want {
        return Err(Error::invalid(
            "direction",
            format!(
                "this file is {}, expected {}",
                direction.describe(),
                want.describe()
            ),
        ));
    }
    Ok(())
}

/// A serde error and where in the file (`.` for the whole file).
struct ParseError {
    path: String,
    error: serde_json::Error,
}

impl ParseError {
    /// The text is not JSON (as opposed to JSON with a wrong value).
    fn not_json(&self) -> bool {
        self.error.is_syntax() || self.error.is_eof()
    }
}

/// `T` from JSON text, with the path in the file of a wrong value.
fn parse<T: DeserializeOwned>(text: &str) -> std::result::Result<T, ParseError> {
    let mut json = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut json).map_err(|e| ParseError {
        path: e.path().to_string(),
        error: e.into_inner(),
    })?;
    json.end().map_err(|error| ParseError {
        path: ".".into(),
        error,
    })?;
    Ok(value)
}

/// One line: a wrong value is named by its path in the file ("layers[0].bias[7]: invalid
/// type: null, expected f64"), text that is not JSON by its line and column.
fn describe(e: ParseError) -> Error {
    let ParseError { path, error: e } = e;
    if e.is_syntax() || e.is_eof() {
        return Error::invalid("not JSON", e);
    }
    // The path says where; the line and column of a one-line file add nothing.
    let message = e.to_string();
    let place = format!(" at line {} column {}", e.line(), e.column());
    let message = message.strip_suffix(&place).unwrap_or(&message);
    if path == "." {
        Error::of_kind(ErrorKind::Invalid, message)
    } else {
        Error::invalid(path, message)
    }
}

/// What is checked before the rest of a file that does not parse: its format and direction.
/// An object only (serde's derive would also take an array of the fields in order).
struct Header {
    format: String,
    direction: Option<Direction>,
}

impl<'de> Deserialize<'de> for Header {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Fields;

        impl<'de> de::Visitor<'de> for Fields {
            type Value = Header;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a model object")
            }

            fn visit_map<A: de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Header, A::Error> {
                let (mut format, mut direction) = (None, None);
                while let Some(key) = map.next_key::<Cow<str>>()? {
                    match key.as_ref() {
                        "format" => format = Some(map.next_value::<String>()?),
                        "direction" => direction = map.next_value::<Option<Direction>>()?,
                        _ => {
                            map.next_value::<de::IgnoredAny>()?;
                        }
                    }
                }
                Ok(Header {
                    format: format.ok_or_else(|| de::Error::missing_field("format"))?,
                    direction,
                })
            }
        }

        d.deserialize_map(Fields)
    }
}

/// The file, both directions, in the file's field order. Borrowed when written, owned when
/// read.
#[derive(Serialize, Deserialize)]
#[serde(expecting = "a model object")]
struct NetworkFile<'a> {
    format: Cow<'a, str>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    direction: Option<Direction>,
    inputs: usize,
    outputs: usize,
    activation: Activation,
    input_normalization: Cow<'a, Normalization>,
    output_normalization: Cow<'a, Normalization>,
    layers: Vec<LayerFile<'a>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    output_bound: Option<f64>,
    trained_on: Cow<'a, TrainedOn>,
    metrics: Metrics,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    training: Option<TrainingFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rows: Option<RowsFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    workspace: Option<Cow<'a, ReachableRegion>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    levels: Option<Vec<f64>>,
}

/// A layer as the file has it: one array of weights per output.
#[derive(Serialize, Deserialize)]
#[serde(expecting = "a layer object")]
struct LayerFile<'a> {
    weights: Vec<Cow<'a, [f64]>>,
    bias: Cow<'a, [f64]>,
}

impl<'a> LayerFile<'a> {
    fn of(d: &'a Dense) -> Self {
        LayerFile {
            weights: d.weights.chunks(d.inputs).map(Cow::Borrowed).collect(),
            bias: Cow::Borrowed(&d.bias),
        }
    }

    /// The layer at `path` with `inputs` columns and `outputs` rows (any number of rows, at
    /// least one, when `None`).
    fn into_dense(self, path: &str, inputs: usize, outputs: Option<usize>) -> Result<Dense> {
        let rows = self.weights.len();
        match outputs {
            Some(want) if rows != want => {
                return Err(Error::invalid(
                    format!("{path}.weights"),
                    format!("expected {want} rows, got {rows}"),
                ))
            }
            None if rows == 0 => {
                return Err(Error::invalid(
                    format!("{path}.weights"),
                    "no rows (no hidden units)",
                ))
            }
            _ => {}
        }
        let mut weights = Vec::with_capacity(rows * inputs);
        for (r, row) in self.weights.iter().enumerate() {
            if row.len() != inputs {
                return Err(Error::invalid(
                    format!("{path}.weights[{r}]"),
                    format!("expected {inputs} numbers, got {}", row.len()),
                ));
            }
            weights.extend_from_slice(row);
        }
        if self.bias.len() != rows {
            return Err(Error::invalid(
                format!("{path}.bias"),
                format!("expected {rows} numbers, got {}", self.bias.len()),
            ));
        }
        Ok(Dense {
            inputs,
            outputs: rows,
            weights,
            bias: self.bias.into_owned(),
        })
    }
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

/// The file's `training` object: the configuration and the outcome side by side.
#[derive(Serialize, Deserialize)]
#[serde(expecting = "a training object")]
struct TrainingFile {
    units: usize,
    activation: Activation,
    normalization: NormalizationKind,
    seed: u64,
    learning_rate: f64,
    batch_size: usize,
    max_epochs: usize,
    patience: usize,
    validation_fraction: f64,
    /// Files from before weight averaging trained on the raw weights.
    #[serde(default)]
    weight_average_decay: f64,
    /// Absent: a constant step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    final_learning_rate: Option<f64>,
    #[serde(default = "one", skip_serializing_if = "is_one")]
    members: usize,
    train_rows: usize,
    validation_rows: usize,
    epochs: usize,
    best_epoch: usize,
    best_validation_loss: f64,
    stop_reason: StopReason,
    seconds: f64,
}

impl TrainingFile {
    fn of(t: &TrainingInfo) -> Self {
        let c = &t.config;
        TrainingFile {
            units: c.units,
            activation: c.activation,
            normalization: c.normalization,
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
            stop_reason: t.stop_reason,
            seconds: t.seconds,
        }
    }

    fn into_info(self) -> TrainingInfo {
        TrainingInfo {
            config: TrainConfig {
                units: self.units,
                activation: self.activation,
                normalization: self.normalization,
                seed: self.seed,
                learning_rate: self.learning_rate,
                batch_size: self.batch_size,
                max_epochs: self.max_epochs,
                patience: self.patience,
                validation_fraction: self.validation_fraction,
                weight_average_decay: self.weight_average_decay,
                final_learning_rate: self.final_learning_rate,
                members: self.members,
            },
            train_rows: self.train_rows,
            validation_rows: self.validation_rows,
            epochs: self.epochs,
            best_epoch: self.best_epoch,
            best_validation_loss: self.best_validation_loss,
            stop_reason: self.stop_reason,
            seconds: self.seconds,
        }
    }
}

/// The inverse's `rows` object (fields in the order files have always had); its meaning is
/// the inverse's ([`super::InverseRows`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(expecting = "a rows object")]
pub(super) struct RowsFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_m: Option<f64>,
    pub kind: String,
}
