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

/// The most levels a grid may have: the grid is levels^6 simulated throws, and 16 levels
/// are 16.8 million of them (the paper's 6 are 46656), about 3 GB once read into memory.
pub const MAX_LEVELS: usize = 16;

/// The most rows a dataset may have: the grid of [`MAX_LEVELS`] levels.
pub const MAX_GRID_ROWS: usize = MAX_LEVELS.pow(6);

/// The longest line a dataset file may have: 24 numbers of at most 24 characters, commas
/// and a newline take at most 600 bytes.
pub const MAX_LINE_BYTES: usize = 1024;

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
    /// The release state: position x, y, z, then velocity vx, vy, vz.
    fn release(&self) -> [f64; 6];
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
    fn release(&self) -> [f64; 6] {
        std::array::from_fn(|k| self[15 + k])
    }
}

/// The grid of actuation sets: every combination of the levels in the six places.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    levels: Vec<f64>,
}

impl Grid {
    /// A grid over `levels`, which must be finite, distinct, within `tau_bound` and at most
    /// [`MAX_LEVELS`].
    pub fn new(levels: Vec<f64>, tau_bound: f64) -> Result<Grid> {
        if levels.is_empty() {
            return Err(Error::invalid("levels", "needs at least one value"));
        }
        if levels.len() > MAX_LEVELS {
            return Err(Error::invalid(
                "levels",
                format!(
                    "{} values is more than the limit of {MAX_LEVELS} (the grid is levels^6 \
                     simulated throws: {MAX_LEVELS} levels are {MAX_GRID_ROWS})",
                    levels.len()
                ),
            ));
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

    /// The grid row whose forward set is row `index`'s with the a torques negated (`flip_a`)
    /// and with the b torques negated (`flip_b`): its mirror image (see [`mirror_row`]). None
    /// when a negated level is not one of the levels, bit for bit (so a level 0, whose
    /// negation is -0, has no mirror).
    pub fn mirror(&self, index: usize, flip_a: bool, flip_b: bool) -> Option<usize> {
        let base = self.levels.len();
        let negated = |digit: usize| {
            let bits = (-self.levels[digit]).to_bits();
            self.levels.iter().position(|level| level.to_bits() == bits)
        };
        let mut rest = index;
        let (mut mirror, mut place) = (0, 1);
        // From b3 (the last place, varying fastest) to a1.
        for slot in (0..6).rev() {
            let digit = rest % base;
            rest /= base;
            let flip = if slot < 3 { flip_a } else { flip_b };
            mirror += place * if flip { negated(digit)? } else { digit };
            place *= base;
        }
        Some(mirror)
    }

    /// The first row of `index`'s group of mirror images (the row and its images
    /// [`Grid::mirror`] by [`MIRROR_IMAGES`]): the one row of the group that is thrown, the
    /// others being its images ([`mirror_row`]).
    pub fn group_first(&self, index: usize) -> usize {
        MIRROR_IMAGES
            .iter()
            .filter_map(|&(flip_a, flip_b)| self.mirror(index, flip_a, flip_b))
            .fold(index, usize::min)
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

/// One of N parts of the grid, K in 0..N: whole groups of mirror images ([`Shard::groups`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Part `index` of `count` (0 <= index < count).
    pub fn new(index: usize, count: usize) -> Result<Shard> {
        if index >= count {
            return Err(Error::invalid(
                "shard",
                format!("index {index} is not below the count {count}"),
            ));
        }
        Ok(Shard { index, count })
    }

    /// This shard's groups of mirror images ([`Grid::group_first`]), as the range of their
    /// first rows: of the grid's G groups in grid order, groups [K G / N, (K + 1) G / N)
    /// (none for a shard that is not one, K >= N). A shard holds whole groups, so it throws
    /// only their first rows, as one machine does, and the shards' throws differ by at most
    /// one. On a grid without mirror images every row is its own group: contiguous slices.
    pub fn groups(&self, grid: &Grid) -> Range<usize> {
        if self.count == 0 || self.index >= self.count {
            return 0..0;
        }
        let firsts = || (0..grid.len()).filter(|&i| grid.group_first(i) == i);
        let groups = firsts().count();
        // In 128 bits: K * G may not fit in 64.
        let at = |k: usize| (k as u128 * groups as u128 / self.count as u128) as usize;
        let (from, to) = (at(self.index), at(self.index + 1));
        let mut firsts = firsts().skip(from);
        let start = firsts.next().unwrap_or(grid.len());
        let end = if to > from {
            firsts.nth(to - from - 1).unwrap_or(grid.len())
        } else {
            start
        };
        start..end
    }

    /// The grid rows of this shard ([`Shard::groups`]), ascending.
    pub fn rows<'g>(&self, grid: &'g Grid) -> impl Iterator<Item = usize> + 'g {
        let groups = self.groups(grid);
        (0..grid.len()).filter(move |&i| groups.contains(&grid.group_first(i)))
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
    /// Grid index of the file's first row (0 when it has none).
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
    /// Reads and checks the sidecar of `data` ([`Sidecar::validate`]).
    pub fn load(data: &Path) -> Result<Sidecar> {
        let path = sidecar_path(data);
        let sidecar: Sidecar = crate::files::read_tagged_json(
            &path,
            "dataset sidecar",
            SIDECAR_FORMAT,
            |s: &Sidecar| &s.format,
        )?;
        sidecar.validate().map_err(|e| e.context(path.display()))?;
        Ok(sidecar)
    }

    /// Checks that the sidecar describes a grid and a slice of it that this crate makes: a
    /// valid scenario, valid levels, `grid_rows` = levels^6, and rows that are the shard's
    /// (or the whole grid). Errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.scenario
            .validate()
            .map_err(|e| e.context("scenario"))?;
        let grid = Grid::new(self.levels.clone(), self.scenario.actuation.tau_bound)?;
        if self.grid_rows != grid.len() {
            return Err(Error::invalid(
                "grid_rows",
                format!(
                    "{} is not the {} rows of {} levels",
                    self.grid_rows,
                    grid.len(),
                    self.levels.len()
                ),
            ));
        }
        let (first_row, rows) = match self.shard {
            None => (0, self.grid_rows),
            Some(shard) => {
                if shard.count == 0 || shard.index >= shard.count || shard.count > MAX_GRID_ROWS {
                    return Err(Error::invalid(
                        "shard",
                        format!(
                            "{}/{} is not one of N shards, 0 <= K < N <= {MAX_GRID_ROWS}",
                            shard.index, shard.count
                        ),
                    ));
                }
                let mut rows = shard.rows(&grid);
                let first = rows.next();
                (first.unwrap_or(0), first.map_or(0, |_| 1 + rows.count()))
            }
        };
        if self.first_row != first_row || self.rows != rows {
            return Err(Error::invalid(
                "first_row, rows",
                format!(
                    "{} rows from row {} are not the grid's {rows} rows from row {first_row}{}",
                    self.rows,
                    self.first_row,
                    self.shard
                        .map(|s| format!(" of shard {}/{}", s.index, s.count))
                        .unwrap_or_default()
                ),
            ));
        }
        Ok(())
    }
}

/// Puts a finished dataset in place: its sidecar first (atomically), then its rows
/// (`put_rows` renames them onto `out`). A failure leaves the previous state: when the rows
/// cannot be put in place, the previous sidecar (or none) is restored. The sidecar goes first
/// so that a crash in between leaves a sidecar the old rows do not match (refused on reading)
/// and the rows still in their partial file (a resume finishes the job).
fn publish(out: &Path, sidecar: &Sidecar, put_rows: impl FnOnce() -> Result<()>) -> Result<()> {
    crate::files::check_replaceable(out)?;
    let sidecar_file = sidecar_path(out);
    let previous = match std::fs::read(&sidecar_file) {
        Ok(bytes) => Some(bytes),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(Error::io("read", &sidecar_file, e)),
    };
    let text = serde_json::to_string_pretty(sidecar).expect("a sidecar serialises");
    crate::files::write_atomically(&sidecar_file, text.as_bytes())?;
    if let Err(e) = put_rows() {
        let _ = match previous {
            Some(bytes) => crate::files::write_atomically(&sidecar_file, &bytes),
            None => std::fs::remove_file(&sidecar_file)
                .map_err(|e| Error::io("remove", &sidecar_file, e)),
        };
        return Err(e);
    }
    Ok(())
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
    Ok(row_of(&actuation, &outcome))
}

/// Simulates grid rows `taus` (tau_ru = -tau) in batches ([`crate::throw::throw_many`]): each
/// equals [`simulate_row`]'s bit for bit.
pub fn simulate_rows(scenario: &Scenario, taus: &[Tau]) -> Vec<Result<Row>> {
    let actuations: Vec<Actuation> = taus.iter().map(|&tau| Actuation::mirrored(tau)).collect();
    crate::throw::throw_many(scenario, &actuations, Extent::ToEnd)
        .into_iter()
        .zip(&actuations)
        .map(|(outcome, actuation)| Ok(row_of(actuation, &outcome?)))
        .collect()
}

/// Throws `taus` (tau_ru = -tau) on at most `threads` workers, a batched rod's worth at a
/// time, with a progress bar `label` on stderr: [`simulate_rows`]'s rows in `taus`' order.
/// When `stop` is raised the rows thrown so far (a prefix) are returned.
pub fn simulate_rows_on_threads(
    scenario: &Scenario,
    taus: &[Tau],
    threads: usize,
    label: &str,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Vec<Row>> {
    let batch = crate::rod::RodBatch::throws();
    let batches = taus.chunks(batch).collect::<Vec<_>>();
    let mut progress = crate::progress::Progress::new(label, "throws", taus.len() as u64, 0);
    let thrown = crate::parallel::map_with(
        batches.len(),
        threads,
        stop,
        || (),
        |_, b| simulate_rows(scenario, batches[b]),
        |done| progress.update((done * batch).min(taus.len()) as u64),
    );
    let rows = thrown.into_iter().flatten().collect::<Result<Vec<Row>>>()?;
    progress.finish(rows.len() as u64);
    Ok(rows)
}

/// A throw's three mirror images, as `(flip_a, flip_b)` of [`mirror_row`]: in y, in x, in both.
pub const MIRROR_IMAGES: [(bool, bool); 3] = [(true, false), (false, true), (true, true)];

/// The row of the mirrored throw, from `row`: with the a torques negated (`flip_a`) a throw is
/// its mirror image in y, with the b torques negated (`flip_b`) in x.
///
/// Why it holds exactly: the arm hangs along -z from rest frames on the axes, its constants are
/// diagonal in the element frame and the actuation couples are about d1 (a) and d2 (b), so
/// reflecting y (or x) maps a state to a state, negating some components and keeping the
/// others. Every operation of a step maps a reflected input to the reflected output bit for
/// bit (IEEE rounding is symmetric in sign; sums and products only ever combine components of
/// matching parity), so the whole throw is mirrored bit for bit, landing included.
/// tests/dataset.rs throws random actuations and their mirrors and checks every column.
/// The inputs (tau_ru, tau) are negated with them; the z columns stay.
pub fn mirror_row(row: &Row, flip_a: bool, flip_b: bool) -> Row {
    let mut mirrored = *row;
    for (k, value) in mirrored.iter_mut().enumerate() {
        let negate = if k < 12 {
            // tau_ru (0..6) and tau (6..12): a1..a3 then b1..b3.
            if k % 6 < 3 {
                flip_a
            } else {
                flip_b
            }
        } else {
            // Landing, release position, release velocity, tip: x, y, z each.
            match (k - 12) % 3 {
                0 => flip_b,
                1 => flip_a,
                _ => false,
            }
        };
        if negate {
            *value = -*value;
        }
    }
    mirrored
}

/// A dataset row from a throw simulated to the end.
fn row_of(actuation: &Actuation, outcome: &crate::throw::ThrowOutcome) -> Row {
    let mut row = [0.0; COLUMNS];
    row[..12].copy_from_slice(&actuation.inputs());
    row[12..15].copy_from_slice(&outcome.landing_point_m);
    row[15..18].copy_from_slice(&outcome.release.position_m);
    row[18..21].copy_from_slice(&outcome.release.velocity_m_s);
    row[21..24].copy_from_slice(&outcome.tip_end_m.expect("simulated to the end"));
    row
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

/// Parses one data line; `line_no` (1-based) names it in errors. Every value must be a
/// finite number (a simulated throw has no NaN or infinity).
pub fn parse_row(line: &str, line_no: usize, path: &Path) -> Result<Row> {
    let at = || format!("{}:{line_no}", path.display());
    let mut row = [0.0; COLUMNS];
    let count = line.split(',').count();
    if count != COLUMNS {
        return Err(Error::invalid(
            at(),
            format!("expected {COLUMNS} columns, found {count}"),
        ));
    }
    for (k, field) in line.split(',').enumerate() {
        let value: f64 = field.trim().parse().map_err(|_| {
            Error::invalid(
                at(),
                format!(
                    "column {} '{}' is not a number",
                    k + 1,
                    crate::files::excerpt(field)
                ),
            )
        })?;
        if !value.is_finite() {
            return Err(Error::invalid(
                at(),
                format!("column {} '{}' is not a finite number", k + 1, field.trim()),
            ));
        }
        row[k] = value;
    }
    Ok(row)
}

/// A dataset in memory.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub path: PathBuf,
    /// The rows of the file, then the aimed throws added to them, if any.
    pub rows: Vec<Row>,
    /// The sidecar, when there is one beside the file.
    pub sidecar: Option<Sidecar>,
    /// The checksum of the file's rows as read (the aimed throws have their own).
    pub checksum: String,
    /// Throws beyond the file's grid added after its rows ([`Dataset::with_aimed`]).
    pub aimed: Option<AimedThrows>,
}

/// Throws aimed at goals across the workspace, added to a grid to train on ([`Dataset::with_aimed`]):
/// where they came from, how many, and their rows' checksum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AimedThrows {
    /// Their file, as given.
    pub data: String,
    pub rows: usize,
    pub checksum: String,
}

impl Dataset {
    /// The grid's rows: the file's, without aimed throws. The workspace and the grid's
    /// bookkeeping are the grid's.
    pub fn grid_rows(&self) -> &[Row] {
        let aimed = self.aimed.as_ref().map_or(0, |a| a.rows);
        &self.rows[..self.rows.len() - aimed]
    }

    /// This dataset with the rows of `aimed` (a file of throws at chosen actuations, such as
    /// [`write_rows`] makes) added after its own, to train on both.
    pub fn with_aimed(&self, aimed: &Dataset) -> Dataset {
        let mut joined = self.clone();
        joined.rows.extend_from_slice(&aimed.rows);
        joined.aimed = Some(AimedThrows {
            data: aimed.path.display().to_string(),
            rows: aimed.rows.len(),
            checksum: aimed.checksum.clone(),
        });
        joined
    }
}

/// Writes `rows` as a dataset file without a sidecar (the header, one line per row), atomically,
/// and returns it as [`Dataset::load`] would read it back (the numbers round-trip exactly).
pub fn write_rows(path: &Path, rows: Vec<Row>) -> Result<Dataset> {
    let mut text = String::with_capacity(HEADER.len() + 1 + rows.len() * 400);
    text.push_str(HEADER);
    text.push('\n');
    let body = text.len();
    for row in &rows {
        format_row(row, &mut text);
    }
    let mut checksum = Checksum::default();
    checksum.update(&text.as_bytes()[body..]);
    crate::files::write_atomically(path, text.as_bytes())?;
    Ok(Dataset {
        path: path.to_path_buf(),
        rows,
        sidecar: None,
        checksum: checksum.label(),
        aimed: None,
    })
}

impl Dataset {
    /// Reads a dataset CSV and its sidecar; refuses a wrong header, a malformed row (or one
    /// longer than [`MAX_LINE_BYTES`]), more than [`MAX_GRID_ROWS`] rows, an invalid sidecar,
    /// or rows that do not match the sidecar's checksum. The file is read line by line.
    pub fn load(path: &Path) -> Result<Dataset> {
        use std::io::{BufRead, Read};
        let sidecar = match Sidecar::load(path) {
            Ok(sidecar) => Some(sidecar),
            Err(_) if std::fs::symlink_metadata(sidecar_path(path)).is_err() => None,
            Err(e) => return Err(e),
        };
        let file = std::fs::File::open(path).map_err(|e| Error::io("read", path, e))?;
        let mut reader = std::io::BufReader::with_capacity(1 << 16, file);
        let mut line = Vec::with_capacity(MAX_LINE_BYTES + 1);
        // Reads the next line (with its newline) into `line`; false at the end of the file.
        let mut next_line = |line: &mut Vec<u8>, line_no: usize| -> Result<bool> {
            line.clear();
            let n = (&mut reader)
                .take(MAX_LINE_BYTES as u64 + 1)
                .read_until(b'\n', line)
                .map_err(|e| Error::io("read", path, e))?;
            if n > MAX_LINE_BYTES {
                return Err(Error::invalid(
                    format!("{}:{line_no}", path.display()),
                    format!("the line is longer than {MAX_LINE_BYTES} bytes (no dataset row is)"),
                ));
            }
            Ok(n > 0)
        };
        next_line(&mut line, 1)?;
        let header = std::str::from_utf8(&line).unwrap_or("").trim_end();
        if header != HEADER {
            return Err(Error::invalid(
                format!("{}:1", path.display()),
                "the header is not the elastoss dataset header (tau_ru_a1,...,tip_end_z)",
            ));
        }
        let mut checksum = Checksum::default();
        let mut rows = Vec::new();
        let mut line_no = 1;
        loop {
            line_no += 1;
            if !next_line(&mut line, line_no)? {
                break;
            }
            let at = || format!("{}:{line_no}", path.display());
            if line.last() != Some(&b'\n') {
                return Err(Error::invalid(
                    at(),
                    "the last row is cut short (an interrupted write?)",
                ));
            }
            if rows.len() == MAX_GRID_ROWS {
                return Err(Error::invalid(
                    at(),
                    format!("more than {MAX_GRID_ROWS} rows, the largest grid's"),
                ));
            }
            let text = std::str::from_utf8(&line).map_err(|e| {
                Error::invalid(at(), format!("not UTF-8 text (byte {})", e.valid_up_to()))
            })?;
            checksum.update(&line);
            rows.push(parse_row(text.trim_end(), line_no, path)?);
        }
        let checksum = checksum.label();
        if let Some(sidecar) = &sidecar {
            if sidecar.checksum != checksum || sidecar.rows != rows.len() {
                return Err(Error::of_kind(
                    crate::ErrorKind::Invalid,
                    format!(
                        "{}: its rows do not match its sidecar ({} rows, {} expected; checksum {} vs {})",
                        path.display(),
                        rows.len(),
                        sidecar.rows,
                        checksum,
                        crate::files::excerpt(&sidecar.checksum)
                    ),
                ));
            }
        }
        Ok(Dataset {
            path: path.to_path_buf(),
            rows,
            sidecar,
            checksum,
            aimed: None,
        })
    }
}
