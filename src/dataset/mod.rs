//! The dataset: a grid of throws as CSV, with a sidecar saying where it came from.
//!
//! Format (the README's "The dataset"): a header row, then one throw per row with the
//! columns of [`HEADER`]; numbers in shortest round-trip form, so they read back to the
//! same f64. Rows follow the grid in lexicographic order over (a1, a2, a3, b1, b2, b3) in
//! the order the levels are given, with tau_ru = -tau. The sidecar `D.csv.json`
//! ([`Sidecar`]) records the scenario, the levels, the crate version, the slice of the grid
//! and a checksum of the rows.

mod generate;
mod merge;
pub mod workspace;

pub use generate::{generate, GenerateOptions, GenerateReport};
pub use merge::merge;

use crate::actuation::{Actuation, Tau};
use crate::scenario::Scenario;
use crate::throw::{throw, Extent};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The header row.
pub const HEADER: &str = "tau_ru_a1,tau_ru_a2,tau_ru_a3,tau_ru_b1,tau_ru_b2,tau_ru_b3,\
tau_a1,tau_a2,tau_a3,tau_b1,tau_b2,tau_b3,landing_x,landing_y,landing_z,\
release_x,release_y,release_z,release_vx,release_vy,release_vz,tip_end_x,tip_end_y,tip_end_z";

/// Columns per row.
pub const COLUMNS: usize = 24;

/// One throw: tau_ru (0..6), tau (6..12), landing (12..15), release position (15..18),
/// release velocity (18..21), tip at the end of the forward phase (21..24).
pub type Row = [f64; COLUMNS];

/// The paper's levels.
pub const PAPER_LEVELS: [f64; 6] = [0.5, 0.3, 0.1, -0.1, -0.3, -0.5];

/// The version written into sidecars and model files.
pub const CRATE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The sidecar's format tag.
pub const SIDECAR_FORMAT: &str = "elastoss-dataset/1";

/// Accessors for the parts of a row.
pub trait RowParts {
    /// The twelve network inputs (tau_ru, tau).
    fn inputs(&self) -> [f64; 12];
    /// The forward set tau.
    fn tau(&self) -> Tau;
    /// The landing point.
    fn landing(&self) -> [f64; 3];
    /// The tip at the end of the forward phase.
    fn tip_end(&self) -> [f64; 3];
}

impl RowParts for Row {
    fn inputs(&self) -> [f64; 12] {
        std::array::from_fn(|k| self[k])
    }
    fn tau(&self) -> Tau {
        std::array::from_fn(|k| self[6 + k])
    }
    fn landing(&self) -> [f64; 3] {
        [self[12], self[13], self[14]]
    }
    fn tip_end(&self) -> [f64; 3] {
        [self[21], self[22], self[23]]
    }
}

/// The grid of actuation sets: every combination of the levels in the six places.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    levels: Vec<f64>,
}

impl Grid {
    /// A grid over `levels`, which must be finite, distinct and within `tau_bound`.
    pub fn new(levels: Vec<f64>, tau_bound: f64) -> Result<Grid> {
        if levels.is_empty() {
            return Err(Error::invalid("levels", "needs at least one value"));
        }
        for (i, &value) in levels.iter().enumerate() {
            if !value.is_finite() || value.abs() > tau_bound {
                return Err(Error::invalid(
                    "levels",
                    format!("{value} is outside the bound [-{tau_bound}, {tau_bound}]"),
                ));
            }
            if levels[..i].contains(&value) {
                return Err(Error::invalid("levels", format!("{value} is given twice")));
            }
        }
        Ok(Grid { levels })
    }

    /// The levels, in order.
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// Number of actuation sets: levels^6.
    pub fn len(&self) -> usize {
        self.levels.len().pow(6)
    }

    /// Never empty (there is at least one level).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The forward set of grid row `index`: a1 varies slowest, b3 fastest.
    pub fn tau(&self, index: usize) -> Tau {
        let base = self.levels.len();
        let mut rest = index;
        let mut tau = [0.0; 6];
        for slot in tau.iter_mut().rev() {
            *slot = self.levels[rest % base];
            rest /= base;
        }
        tau
    }
}

/// One of N contiguous slices of the grid, K in 0..N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Slice `index` of `count` (0 <= index < count).
    pub fn new(index: usize, count: usize) -> Result<Shard> {
        if index >= count {
            return Err(Error::invalid(
                "shard",
                format!("index {index} is not below the count {count}"),
            ));
        }
        Ok(Shard { index, count })
    }

    /// The grid rows of this shard: [K total / N, (K + 1) total / N).
    pub fn range(&self, total: usize) -> Range<usize> {
        (self.index * total / self.count)..((self.index + 1) * total / self.count)
    }
}

/// Where a dataset file came from; stored beside it as `D.csv.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    pub format: String,
    pub crate_version: String,
    pub scenario: Scenario,
    pub levels: Vec<f64>,
    /// Rows in the whole grid.
    pub grid_rows: usize,
    /// Grid index of the file's first row.
    pub first_row: usize,
    /// Rows in the file.
    pub rows: usize,
    /// The shard this file is, if it is one.
    pub shard: Option<Shard>,
    /// `fnv1a64:` and 16 hex digits, over the bytes of the data rows (each with its newline).
    pub checksum: String,
}

/// The sidecar path of a dataset: `D.csv` -> `D.csv.json`.
pub fn sidecar_path(data: &Path) -> PathBuf {
    crate::files::with_suffix(data, ".json")
}

impl Sidecar {
    /// Reads the sidecar of `data`.
    pub fn load(data: &Path) -> Result<Sidecar> {
        let path = sidecar_path(data);
        let sidecar: Sidecar = crate::files::read_tagged_json(
            &path,
            "dataset sidecar",
            SIDECAR_FORMAT,
            |s: &Sidecar| &s.format,
        )?;
        Ok(sidecar)
    }
}

/// FNV-1a, 64 bit: a fast identity check of the rows (not a cryptographic hash).
#[derive(Debug, Clone, Copy)]
pub struct Checksum(u64);

impl Default for Checksum {
    fn default() -> Self {
        Checksum(0xcbf2_9ce4_8422_2325)
    }
}

impl Checksum {
    /// Adds bytes.
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// `fnv1a64:` and the hash in hex.
    pub fn label(&self) -> String {
        format!("fnv1a64:{:016x}", self.0)
    }
}

/// Simulates grid row `tau` of a dataset (tau_ru = -tau), to the end of the forward phase.
pub fn simulate_row(scenario: &Scenario, tau: Tau) -> Result<Row> {
    let actuation = Actuation::mirrored(tau);
    let outcome = throw(scenario, &actuation, Extent::ToEnd)?;
    let mut row = [0.0; COLUMNS];
    row[..12].copy_from_slice(&actuation.inputs());
    row[12..15].copy_from_slice(&outcome.landing_point_m);
    row[15..18].copy_from_slice(&outcome.release.position_m);
    row[18..21].copy_from_slice(&outcome.release.velocity_m_s);
    row[21..24].copy_from_slice(&outcome.tip_end_m.expect("simulated to the end"));
    Ok(row)
}

/// Appends a row as CSV text with its newline (shortest round-trip numbers).
pub fn format_row(row: &Row, out: &mut String) {
    use std::fmt::Write;
    for (k, value) in row.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        write!(out, "{value}").expect("writing to a String");
    }
    out.push('\n');
}

/// Parses one data line; `line_no` (1-based) names it in errors.
pub fn parse_row(line: &str, line_no: usize, path: &Path) -> Result<Row> {
    let mut row = [0.0; COLUMNS];
    let mut count = 0;
    for (k, field) in line.split(',').enumerate() {
        if k >= COLUMNS {
            count = k + 1;
            break;
        }
        row[k] = field.trim().parse().map_err(|_| {
            Error::new(format!(
                "{}:{line_no}: column {} '{}' is not a number",
                path.display(),
                k + 1,
                field
            ))
        })?;
        count = k + 1;
    }
    if count != COLUMNS {
        return Err(Error::new(format!(
            "{}:{line_no}: expected {COLUMNS} columns, found {count}",
            path.display()
        )));
    }
    Ok(row)
}

/// A dataset in memory.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub path: PathBuf,
    pub rows: Vec<Row>,
    /// The sidecar, when there is one beside the file.
    pub sidecar: Option<Sidecar>,
    /// The checksum of the rows as read.
    pub checksum: String,
}

impl Dataset {
    /// Reads a dataset CSV and its sidecar; refuses a wrong header, a malformed row, or rows
    /// that do not match the sidecar's checksum.
    pub fn load(path: &Path) -> Result<Dataset> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io("read", path, e))?;
        let mut lines = text.split_inclusive('\n');
        let header = lines.next().unwrap_or("").trim_end();
        if header != HEADER {
            return Err(Error::new(format!(
                "{}: the header is not the elastoss dataset header (tau_ru_a1,...,tip_end_z)",
                path.display()
            )));
        }
        let mut checksum = Checksum::default();
        let mut rows = Vec::new();
        for (k, line) in lines.enumerate() {
            if !line.ends_with('\n') {
                return Err(Error::new(format!(
                    "{}:{}: the last row is cut short (an interrupted write?)",
                    path.display(),
                    k + 2
                )));
            }
            checksum.update(line.as_bytes());
            rows.push(parse_row(line.trim_end(), k + 2, path)?);
        }
        let checksum = checksum.label();
        let sidecar = match Sidecar::load(path) {
            Ok(sidecar) => Some(sidecar),
            Err(_) if !sidecar_path(path).exists() => None,
            Err(e) => return Err(e),
        };
        if let Some(sidecar) = &sidecar {
            if sidecar.checksum != checksum || sidecar.rows != rows.len() {
                return Err(Error::new(format!(
                    "{}: its rows do not match its sidecar ({} rows, {} expected; checksum {} vs {})",
                    path.display(),
                    rows.len(),
                    sidecar.rows,
                    checksum,
                    sidecar.checksum
                )));
            }
        }
        Ok(Dataset {
            path: path.to_path_buf(),
            rows,
            sidecar,
            checksum,
        })
    }
}
