//! Resumable runs of stages in a folder: the bookkeeping that `reproduce` and `learn` share.
//!
//! Each stage writes its outputs into the run's folder and is entered in `manifest.json` with a
//! key (a checksum of everything it depends on), its wall time and a digest of its main output.
//! A later run reuses a stage whose key is unchanged and whose outputs are still there and match
//! the digest; anything downstream of a changed stage is computed again (its key contains the
//! digests of what it read).
//!
//! The stages both runs make the same way live here too: the grid of throws, a direct model,
//! the amortised inverse.
//!
//! Each stage's start and its work's progress go to stderr, or to the sink of
//! [`crate::progress::reporting_to`] (the workbench's panel).

use crate::dataset::{self, Checksum, Dataset, GenerateOptions};
use crate::model::{self, InverseModel, InverseRows, Model, ReleaseModel, TrainConfig};
use crate::scenario::Scenario;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// One stage's entry in `manifest.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StageRecord {
    pub key: String,
    /// Wall time of the run that computed it.
    pub seconds: f64,
    /// Checksum of the stage's main output.
    pub digest: String,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Manifest {
    format: String,
    stages: BTreeMap<String, StageRecord>,
}

/// What a stage did in this run, for the report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageSummary {
    pub name: String,
    pub what: String,
    /// Wall time of the run that computed it (reused stages keep their original time).
    pub seconds: f64,
    pub reused: bool,
}

/// `fnv1a64:...` of some bytes.
pub fn digest(bytes: &[u8]) -> String {
    let mut checksum = Checksum::default();
    checksum.update(bytes);
    checksum.label()
}

/// The stages' bookkeeping during one run in `dir`.
pub struct Run<'a> {
    dir: &'a Path,
    /// The log lines' prefix ("reproduce", "learn").
    name: &'static str,
    format: &'static str,
    manifest: Manifest,
    /// The stages run so far, in order.
    pub summaries: Vec<StageSummary>,
}

impl<'a> Run<'a> {
    /// A run in `dir` (created if needed), resuming the manifest found there; `format` is the
    /// manifest's format tag, refused when the folder holds another kind of run.
    pub fn open(dir: &'a Path, name: &'static str, format: &'static str) -> Result<Run<'a>> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
        let path = dir.join("manifest.json");
        let manifest = if path.exists() {
            crate::files::read_tagged_json(
                &path,
                &format!("{name} manifest"),
                format,
                |m: &Manifest| &m.format,
            )?
        } else {
            Manifest {
                format: format.to_string(),
                ..Manifest::default()
            }
        };
        Ok(Run {
            dir,
            name,
            format,
            manifest,
            summaries: Vec::new(),
        })
    }

    /// The run's folder.
    pub fn dir(&self) -> &Path {
        self.dir
    }

    /// Reuses the stage when the manifest has it with this key and `reuse` finds its outputs
    /// matching; otherwise computes it (`compute` returns the value and its output's digest)
    /// and enters it in the manifest. Returns the value and its output's digest.
    pub fn stage<T>(
        &mut self,
        name: &str,
        what: &str,
        key: &str,
        reuse: impl FnOnce(&StageRecord) -> Option<T>,
        compute: impl FnOnce() -> Result<(T, String)>,
    ) -> Result<(T, String)> {
        let known = self.manifest.stages.get(name).filter(|r| r.key == key);
        let reused = known.and_then(|record| Some((reuse(record)?, record.clone())));
        let (value, record, reused) = match reused {
            Some((value, record)) => {
                crate::progress::start_stage(
                    name,
                    what,
                    &format!("{}: {name}: reused ({what})", self.name),
                );
                (value, record, true)
            }
            None => {
                crate::progress::start_stage(
                    name,
                    what,
                    &format!("{}: {name}: computing ({what})", self.name),
                );
                let start = Instant::now();
                let (value, digest) = compute()?;
                let record = StageRecord {
                    key: key.to_string(),
                    seconds: start.elapsed().as_secs_f64(),
                    digest,
                };
                self.manifest
                    .stages
                    .insert(name.to_string(), record.clone());
                debug_assert_eq!(self.manifest.format, self.format);
                let text =
                    serde_json::to_vec_pretty(&self.manifest).expect("a manifest serialises");
                crate::files::write_atomically(&self.dir.join("manifest.json"), &text)?;
                (value, record, false)
            }
        };
        self.summaries.push(StageSummary {
            name: name.to_string(),
            what: what.to_string(),
            seconds: record.seconds,
            reused,
        });
        Ok((value, record.digest))
    }
}

impl Run<'_> {
    /// The error of a run stopped by the user during `during`; the same command resumes it.
    pub fn interrupted(&self, during: &str) -> Error {
        Error::interrupted(format!(
            "{}: interrupted during {during}; run the same command again to resume",
            self.name
        ))
    }

    /// The stage "dataset": the grid of `levels` thrown on `scenario` into `dir/data.csv`,
    /// resumed from its partial file. The folder is the run's own, so a changed grid replaces
    /// its dataset. The digest is the rows' checksum.
    pub fn dataset(
        &mut self,
        scenario: &Scenario,
        levels: &[f64],
        threads: usize,
        stop: &AtomicBool,
    ) -> Result<(Dataset, String)> {
        let scenario_json = serde_json::to_string(scenario).expect("a scenario serialises");
        let path = self.dir.join("data.csv");
        let key =
            digest(format!("{scenario_json}|{levels:?}|{}", dataset::CRATE_VERSION).as_bytes());
        let interrupted = self.interrupted("the dataset");
        let rows = levels.len().pow(model::TAU as u32);
        self.stage(
            "dataset",
            &format!("{rows} throws"),
            &key,
            |record| {
                let data = Dataset::load(&path).ok()?;
                (data.checksum == record.digest).then_some(data)
            },
            || {
                let options = GenerateOptions {
                    replace: true,
                    out: path.clone(),
                    levels: levels.to_vec(),
                    shard: None,
                    resume: true,
                    threads,
                };
                dataset::generate(scenario, &options, stop)?;
                if stop.load(Ordering::Relaxed) {
                    return Err(interrupted);
                }
                let data = Dataset::load(&path)?;
                let checksum = data.checksum.clone();
                Ok((data, checksum))
            },
        )
    }

    /// A stage `name` that trains one network into `dir/file`, reused while `key` holds and
    /// the file's digest is the record's; else `train` runs with an epoch bar (`label`,
    /// `epochs`), `training` names it in the message of an interruption, and `to_json`'s text
    /// is written. The digest is the file's.
    #[allow(clippy::too_many_arguments)]
    fn network_stage<T>(
        &mut self,
        name: &str,
        what: &str,
        key: &str,
        file: &str,
        training: &str,
        (label, epochs): (&str, usize),
        from_json: fn(&str) -> Result<T>,
        to_json: fn(&T) -> Result<String>,
        train: impl FnOnce(&mut dyn FnMut(&model::EpochProgress)) -> Result<T>,
        stop: &AtomicBool,
    ) -> Result<(T, String)> {
        let path = self.dir.join(file);
        let interrupted = self.interrupted(training);
        self.stage(
            name,
            what,
            key,
            |record| {
                let text = std::fs::read_to_string(&path).ok()?;
                (digest(text.as_bytes()) == record.digest).then(|| from_json(&text).ok())?
            },
            || {
                let mut bar = model::EpochBar::new(label, epochs);
                let network = train(&mut |p| bar.update(p))?;
                bar.finish();
                if stop.load(Ordering::Relaxed) {
                    return Err(interrupted);
                }
                let text = to_json(&network)?;
                crate::files::write_atomically(&path, text.as_bytes())?;
                Ok((network, digest(text.as_bytes())))
            },
        )
    }

    /// A stage `name` that trains the direct model `config` on `data` (on at most `threads`)
    /// into `dir/file`; reused while `key` holds. The digest is the file's.
    #[allow(clippy::too_many_arguments)]
    pub fn direct_model(
        &mut self,
        name: &str,
        what: &str,
        key: &str,
        file: &str,
        data: &Dataset,
        config: &TrainConfig,
        threads: usize,
        stop: &AtomicBool,
    ) -> Result<(Model, String)> {
        self.network_stage(
            name,
            what,
            key,
            file,
            &format!("the {name}'s training"),
            (
                &format!("train {}", model::label(config)),
                config.members * config.max_epochs,
            ),
            Model::from_json,
            Model::to_json,
            |progress| model::fit_with_threads(data, config, threads, progress, stop),
            stop,
        )
    }

    /// The stage "release": the release model of `config` on `data`, into `dir/release.json`.
    /// The digest is the file's.
    pub fn release_model(
        &mut self,
        data: &Dataset,
        config: &TrainConfig,
        threads: usize,
        stop: &AtomicBool,
    ) -> Result<(ReleaseModel, String)> {
        self.network_stage(
            "release",
            "actuation -> release state network",
            &digest(format!("{}|release|{config:?}", data.checksum).as_bytes()),
            "release.json",
            "the release model's training",
            (
                &format!("train release {}", model::label(config)),
                config.members * config.max_epochs,
            ),
            ReleaseModel::from_json,
            ReleaseModel::to_json,
            |progress| model::fit_release(data, config, threads, progress, stop),
            stop,
        )
    }

    /// The stage "inverse": the amortised inverse of `config` on `data`'s canonical rows,
    /// measured by `check` (with a key that names it: the direct model's file digest, or what
    /// was thrown), into `dir/inverse.json`. The digest is the file's.
    pub fn inverse(
        &mut self,
        data: &Dataset,
        check: (model::InverseCheck<'_>, &str),
        tau_bound: f64,
        config: &TrainConfig,
        stop: &AtomicBool,
    ) -> Result<(InverseModel, String)> {
        let (check, check_key) = check;
        self.network_stage(
            "inverse",
            "goal -> tau network",
            &digest(format!("{}|{check_key}|{config:?}", data.checksum).as_bytes()),
            "inverse.json",
            "the inverse's training",
            ("train inverse", config.max_epochs),
            InverseModel::from_json,
            InverseModel::to_json,
            |progress| {
                model::fit_inverse(
                    data,
                    check,
                    tau_bound,
                    InverseRows::DEFAULT,
                    config,
                    progress,
                    stop,
                )
            },
            stop,
        )
    }
}
