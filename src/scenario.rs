//! The scenario file: every physical number of a throw, validated before any step.
//!
//! The format is the README's "The scenario file" (the fields of [`Scenario`]): every field
//! required, SI units in the names. [`Scenario::paper`] is the embedded `paper` preset
//! (`assets/scenarios/paper.json`).

use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The embedded `paper` preset, byte for byte `assets/scenarios/paper.json`.
pub const PAPER_JSON: &str = include_str!("../assets/scenarios/paper.json");

/// The most elements a rod may have: every element is simulated at every step, and the time
/// step shrinks with the element (the paper's arm has 50; convergence is checked at 100).
pub const MAX_ELEMENTS: usize = 10_000;

/// The most time steps a throw may take (to the end of the forward phase): each is a full
/// step of the rod (the paper's throw takes 8000).
pub const MAX_STEPS: usize = 10_000_000;

/// The largest scenario file read (1 MiB): a scenario is a few hundred bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Everything that defines a throw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A short name, e.g. `paper`.
    pub name: String,
    /// The arm.
    pub rod: RodParams,
    /// Gravitational acceleration, along -z.
    pub gravity_m_s2: f64,
    /// Height of the ground plane.
    pub ground_z_m: f64,
    /// The actuation's scales and timing.
    pub actuation: ActuationParams,
    /// When the object leaves the tip, from the start of the run-up.
    pub release_s: f64,
    /// The fixed integration step.
    pub time_step_s: f64,
}

/// The arm: a uniform straight rod hanging from the origin along -z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodParams {
    pub length_m: f64,
    pub elements: usize,
    pub radius_m: f64,
    pub density_kg_m3: f64,
    pub youngs_modulus_pa: f64,
    pub shear_modulus_pa: f64,
    /// Rate of the uniform analytical linear damper (0 for none).
    pub damping_per_s: f64,
}

/// Scales and timing of the distributed actuation couple.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuationParams {
    /// k: the couple density per unit of actuation value.
    pub torque_density_scale_nm_per_m: f64,
    /// Every actuation value lies in [-tau_bound, tau_bound].
    pub tau_bound: f64,
    pub run_up_s: f64,
    pub forward_s: f64,
    /// Duration of each smooth step between phases.
    pub ramp_s: f64,
}

impl Scenario {
    /// `fnv1a64:` of the scenario's JSON: one word naming an arm.
    pub fn digest(&self) -> String {
        let json = serde_json::to_string(self).expect("a scenario serialises");
        let mut checksum = crate::dataset::Checksum::default();
        checksum.update(json.as_bytes());
        checksum.label()
    }

    /// The fields in which `other` differs from this scenario, as "path: ours vs theirs"
    /// (e.g. "rod.youngs_modulus_pa: 6666666.666666667 vs 7200000"), in the file's order; the
    /// name is not compared. Empty: the same arm.
    pub fn differences(&self, other: &Scenario) -> Vec<String> {
        fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
            match (a, b) {
                (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                    for (key, va) in x {
                        let sub = if path.is_empty() {
                            key.clone()
                        } else {
                            format!("{path}.{key}")
                        };
                        // The name labels an arm; it is not part of its physics.
                        if path.is_empty() && key == "name" {
                            continue;
                        }
                        match y.get(key) {
                            Some(vb) => walk(&sub, va, vb, out),
                            None => out.push(format!("{sub}: {va} vs none")),
                        }
                    }
                    for key in y.keys().filter(|k| !x.contains_key(*k) && *k != "name") {
                        out.push(format!("{path}.{key}: none vs {}", y[key]));
                    }
                }
                _ if a != b => out.push(format!("{path}: {a} vs {b}")),
                _ => {}
            }
        }
        let value = |s: &Scenario| serde_json::to_value(s).expect("a scenario serialises");
        let mut out = Vec::new();
        walk("", &value(self), &value(other), &mut out);
        out
    }

    /// The embedded `paper` preset.
    pub fn paper() -> Scenario {
        Scenario::from_json(PAPER_JSON, "paper preset").expect("the embedded paper preset is valid")
    }

    /// Parses and validates a scenario; `origin` names the source in messages.
    pub fn from_json(text: &str, origin: &str) -> Result<Scenario> {
        let mut json = serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(&mut json).map_err(|e| {
            let path = e.path().to_string();
            let place = if path == "." {
                String::new()
            } else {
                format!("{path}: ")
            };
            Error::invalid(
                format!("scenario {origin}"),
                crate::files::one_line(&format!("{place}{}", e.inner())),
            )
        })?;
        scenario
            .validate()
            .map_err(|e| e.context(format!("scenario {origin}")))?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario> {
        let text =
            crate::files::read_text(path, MAX_FILE_BYTES, "a scenario is a few hundred bytes")?;
        Scenario::from_json(&text, &path.display().to_string())
    }

    /// Rest length of one element.
    pub fn element_length_m(&self) -> f64 {
        self.rod.length_m / self.rod.elements as f64
    }

    /// The explicit stability bound on the time step: l_hat * sqrt(rho / max(E, G)),
    /// the time an axial or shear wave takes to cross one element.
    pub fn stability_bound_s(&self) -> f64 {
        let stiffest = self.rod.youngs_modulus_pa.max(self.rod.shear_modulus_pa);
        self.element_length_m() * (self.rod.density_kg_m3 / stiffest).sqrt()
    }

    /// End of the forward phase, from the start of the run-up.
    pub fn end_s(&self) -> f64 {
        self.actuation.run_up_s + self.actuation.forward_s
    }

    /// Steps from the start to the release: round(release_s / time_step_s).
    pub fn release_step(&self) -> usize {
        (self.release_s / self.time_step_s).round() as usize
    }

    /// Steps from the start to the end of the forward phase.
    pub fn end_step(&self) -> usize {
        (self.end_s() / self.time_step_s).round() as usize
    }

    /// Checks that the scenario can be simulated; the error names the field and the reason.
    pub fn validate(&self) -> Result<()> {
        let rod = &self.rod;
        let act = &self.actuation;
        if self.name.trim().is_empty() {
            return Err(invalid("name: must not be empty"));
        }
        positive("rod.length_m", rod.length_m)?;
        if rod.elements < 3 {
            return Err(Error::invalid(
                "rod.elements",
                format!("{} is fewer than 3 elements", rod.elements),
            ));
        }
        if rod.elements > MAX_ELEMENTS {
            return Err(Error::invalid(
                "rod.elements",
                format!(
                    "{} is more than the limit of {MAX_ELEMENTS} (every element is simulated \
                     at every step; the paper's arm has 50)",
                    rod.elements
                ),
            ));
        }
        positive("rod.radius_m", rod.radius_m)?;
        positive("rod.density_kg_m3", rod.density_kg_m3)?;
        positive("rod.youngs_modulus_pa", rod.youngs_modulus_pa)?;
        positive("rod.shear_modulus_pa", rod.shear_modulus_pa)?;
        non_negative("rod.damping_per_s", rod.damping_per_s)?;
        positive("gravity_m_s2", self.gravity_m_s2)?;
        finite("ground_z_m", self.ground_z_m)?;
        positive(
            "actuation.torque_density_scale_nm_per_m",
            act.torque_density_scale_nm_per_m,
        )?;
        positive("actuation.tau_bound", act.tau_bound)?;
        positive("actuation.run_up_s", act.run_up_s)?;
        positive("actuation.forward_s", act.forward_s)?;
        positive("actuation.ramp_s", act.ramp_s)?;
        if act.ramp_s > act.run_up_s.min(act.forward_s) {
            return Err(invalid(format!(
                "actuation.ramp_s: {} s is longer than the shorter phase ({} s)",
                act.ramp_s,
                act.run_up_s.min(act.forward_s)
            )));
        }
        positive("release_s", self.release_s)?;
        positive("time_step_s", self.time_step_s)?;
        let bound = self.stability_bound_s();
        if self.time_step_s > bound {
            return Err(invalid(format!(
                "time_step_s: {} s is above the explicit stability bound {:.3e} s \
                 (element length * sqrt(density / max(E, G)))",
                self.time_step_s, bound
            )));
        }
        // In f64: a tiny step would overflow the count.
        let steps = (self.end_s() / self.time_step_s).round();
        if steps > MAX_STEPS as f64 {
            return Err(Error::invalid(
                "time_step_s",
                format!(
                    "{} s makes {steps:e} steps to the end of the forward phase ({} s), more than \
                     the limit of {MAX_STEPS} (each is a full step of the rod; the paper's \
                     throw takes 8000)",
                    self.time_step_s,
                    self.end_s()
                ),
            ));
        }
        if self.release_s > self.end_s() {
            return Err(invalid(format!(
                "release_s: {} s is after the end of the forward phase ({} s)",
                self.release_s,
                self.end_s()
            )));
        }
        if self.ground_z_m >= -rod.length_m {
            return Err(invalid(format!(
                "ground_z_m: {} m is not below the tip of the hanging arm (z = {} m)",
                self.ground_z_m, -rod.length_m
            )));
        }
        Ok(())
    }
}

fn finite(field: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(format!("{field}: {value} is not a finite number")))
    }
}

fn positive(field: &str, value: f64) -> Result<()> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(invalid(format!("{field}: {value} must be positive")))
    }
}

fn non_negative(field: &str, value: f64) -> Result<()> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(format!("{field}: {value} must not be negative")))
    }
}

/// A refusal of the scenario's content (kind [`crate::ErrorKind::Invalid`]).
fn invalid(message: impl Into<String>) -> Error {
    Error::of_kind(crate::ErrorKind::Invalid, message)
}
