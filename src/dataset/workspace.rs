//! The paper's workspace figures from a dataset.
//!
//! All measured on the ground plane from the base's projection (the origin):
//! - d: half the side of the smallest origin-centred square holding every landing,
//!   max(|x|, |y|) over the landings (the paper's characteristic dimension, 1.256 m);
//! - the farthest landing: that square's diagonal 2 sqrt(2) d (the paper's 3.55 m, "the
//!   square diagonal");
//! - the arm's own reach: the same diagonal for the tip at the end of each throw (1.37 m);
//! - the growth: the farthest landing over the reach, in percent (the paper's ~260 %).

use super::{Dataset, RowParts};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// The paper's workspace figures (for columns labelled as the paper's only): d, the farthest
/// landing (the square's diagonal), the arm's own reach, the growth in percent (about 260 %).
pub const PAPER_D_M: f64 = 1.256;
pub const PAPER_FARTHEST_LANDING_M: f64 = 3.55;
pub const PAPER_REACH_M: f64 = 1.37;
pub const PAPER_GROWTH_PERCENT: f64 = 260.0;

/// Workspace statistics of a dataset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WorkspaceStats {
    pub d_m: f64,
    pub farthest_landing_m: f64,
    pub reach_m: f64,
    pub growth_percent: f64,
    /// The largest distance of a landing from the base's projection.
    pub farthest_landing_from_base_m: f64,
    /// The largest distance of the arm's tip from the base's projection.
    pub reach_from_base_m: f64,
    pub rows: usize,
}

/// Computes the statistics; refuses an empty dataset.
pub fn workspace_stats(data: &Dataset) -> Result<WorkspaceStats> {
    if data.rows.is_empty() {
        return Err(Error::new(format!("{}: has no rows", data.path.display())));
    }
    let half_side = |points: &mut dyn Iterator<Item = [f64; 3]>| {
        points.fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()))
    };
    let farthest = |points: &mut dyn Iterator<Item = [f64; 3]>| {
        points.fold(0.0f64, |m, p| m.max(p[0].hypot(p[1])))
    };
    let d_m = half_side(&mut data.rows.iter().map(|r| r.landing()));
    let reach_half_side = half_side(&mut data.rows.iter().map(|r| r.tip_end()));
    let diagonal = 2.0 * std::f64::consts::SQRT_2;
    let farthest_landing_m = diagonal * d_m;
    let reach_m = diagonal * reach_half_side;
    Ok(WorkspaceStats {
        d_m,
        farthest_landing_m,
        reach_m,
        growth_percent: 100.0 * farthest_landing_m / reach_m,
        farthest_landing_from_base_m: farthest(&mut data.rows.iter().map(|r| r.landing())),
        reach_from_base_m: farthest(&mut data.rows.iter().map(|r| r.tip_end())),
        rows: data.rows.len(),
    })
}

/// The paper's Figure 3c: landings and the arm's own reach on the ground plane, as PNG.
pub fn workspace_figure(
    data: &Dataset,
    stats: &WorkspaceStats,
    path: &std::path::Path,
) -> Result<()> {
    let landings: Vec<[f64; 2]> = data.rows.iter().map(|r| [r[12], r[13]]).collect();
    let reach: Vec<[f64; 2]> = data.rows.iter().map(|r| [r[21], r[22]]).collect();
    crate::plot::workspace_figure(path, &landings, &reach, stats.d_m)
}

/// The region of the ground the dataset's throws cover, on a square grid of cells: the
/// morphological closing of the landings by a disk of radius R, taken strictly. A cell is in
/// the region when every cell within R of it has a landing within R of its centre: the
/// region fills the gaps between landings narrower than about 2R, and stops at the chain of
/// outermost landings instead of spilling past them. Goals are drawn from it, and a goal
/// outside it is unreachable.
///
/// Why not "cells that hold a landing": such a cell reaches up to its diagonal past the last
/// landing, and at the rim the arm does not throw there (the worst goals of a 1502-goal
/// evaluation, 5 to 23 mm from the nearest landing, were out of the arm's reach: the
/// simulator's own refinement could not hit them with three actuation values at their
/// bounds). The grid of actuation levels samples the rim's throws; between and beyond them
/// nothing is known.
///
/// R is 5 d / sqrt(n) for n landings (about five grid spacings: 2.9 cm on the paper grid,
/// filling the sparse patches inside), the cells R / 6 (4.9 mm). Model files carry the
/// region (field `workspace`), so a model knows its own reach.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RegionFile")]
pub struct ReachableRegion {
    /// Half side d of the landing square.
    pub d_m: f64,
    pub cell_m: f64,
    /// The closing's radius R (0 in files from before the closing: their cells are those
    /// holding a landing).
    pub closing_m: f64,
    /// Lower-left corner of the grid.
    pub corner: [f64; 2],
    /// Cells per row and per column.
    pub columns: usize,
    /// The covered cells as runs along rows, `[row, first column, last column]`, sorted.
    pub runs: Vec<[usize; 3]>,
    /// The boundary ([`Self::outline`]), derived from the runs once: the scene draws it every
    /// frame.
    #[serde(skip)]
    outline: Vec<[[f64; 2]; 2]>,
}

/// The most cells per row (and rows) a region read from a file may have: the paper grid's
/// has 535, and a region of the largest dataset ([`super::MAX_GRID_ROWS`] landings) about
/// 10000; the outline is derived row by row when the region is read.
pub const MAX_REGION_COLUMNS: usize = 100_000;

/// Closing radius in landing spacings d / sqrt(n).
const CLOSING_SPACINGS: f64 = 5.0;
/// Cells per closing radius.
const CELLS_PER_CLOSING: f64 = 6.0;

impl ReachableRegion {
    /// The region covered by `landings` (x, y); see the type's documentation. Refuses landings
    /// that cover no cell (a handful of points far apart).
    pub fn new(landings: &[[f64; 2]]) -> Result<ReachableRegion> {
        if landings.is_empty() {
            return Err(Error::new("the dataset has no landings"));
        }
        let d_m = landings
            .iter()
            .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
        let closing_m = (CLOSING_SPACINGS * d_m / (landings.len() as f64).sqrt()).max(1e-3);
        let cell_m = closing_m / CELLS_PER_CLOSING;
        let reach = (closing_m / cell_m).floor() as isize;
        let margin = reach as f64 + 2.0;
        let columns = ((2.0 * d_m) / cell_m).ceil() as usize + 2 * margin as usize;
        let corner = [-d_m - margin * cell_m; 2];
        // The disk: cell offsets within R.
        let disk: Vec<(isize, isize)> = (-reach..=reach)
            .flat_map(|j| (-reach..=reach).map(move |i| (i, j)))
            .filter(|&(i, j)| ((i * i + j * j) as f64) * cell_m * cell_m <= closing_m * closing_m)
            .collect();
        let n = columns as isize;
        let mut region = ReachableRegion {
            d_m,
            cell_m,
            closing_m,
            corner,
            columns,
            runs: Vec::new(),
            outline: Vec::new(),
        };
        let centre = |i: isize, j: isize| region.grid_point(i as f64 + 0.5, j as f64 + 0.5);
        // Dilation: cells whose centre is within R of a landing.
        let mut near = vec![false; columns * columns];
        for p in landings {
            let i0 = ((p[0] - corner[0]) / cell_m).floor() as isize;
            let j0 = ((p[1] - corner[1]) / cell_m).floor() as isize;
            for dj in -reach - 1..=reach + 1 {
                for di in -reach - 1..=reach + 1 {
                    let (i, j) = (i0 + di, j0 + dj);
                    if i < 0 || j < 0 || i >= n || j >= n {
                        continue;
                    }
                    let c = centre(i, j);
                    if (c[0] - p[0]).hypot(c[1] - p[1]) <= closing_m {
                        near[(j * n + i) as usize] = true;
                    }
                }
            }
        }
        // Erosion: cells whose whole disk is near a landing.
        let inside = |i: isize, j: isize| {
            disk.iter().all(|&(di, dj)| {
                let (a, b) = (i + di, j + dj);
                a >= 0 && b >= 0 && a < n && b < n && near[(b * n + a) as usize]
            })
        };
        let mut runs = Vec::new();
        for j in 0..n {
            let mut open: Option<usize> = None;
            for i in 0..=n {
                let covered = i < n && near[(j * n + i) as usize] && inside(i, j);
                match (covered, open) {
                    (true, None) => open = Some(i as usize),
                    (false, Some(first)) => {
                        runs.push([j as usize, first, i as usize - 1]);
                        open = None;
                    }
                    _ => {}
                }
            }
        }
        if runs.is_empty() {
            return Err(Error::new(format!(
                "the {} landings are too few or too spread out to cover a region",
                landings.len()
            )));
        }
        region.runs = runs;
        region.outline = region.boundary();
        Ok(region)
    }

    /// The region of a dataset's grid rows (aimed throws added to it do not count: the
    /// closing radius follows from the grid's spacing).
    pub fn of_dataset(data: &Dataset) -> Result<ReachableRegion> {
        let landings: Vec<[f64; 2]> = data.grid_rows().iter().map(|r| [r[12], r[13]]).collect();
        ReachableRegion::new(&landings)
    }

    /// The ground point at grid coordinates (`i`, `j`), in cells from the grid's corner: cell
    /// (i, j) spans from (i, j) to (i + 1, j + 1), its centre is at (i + 0.5, j + 0.5).
    pub fn grid_point(&self, i: f64, j: f64) -> [f64; 2] {
        [
            self.corner[0] + i * self.cell_m,
            self.corner[1] + j * self.cell_m,
        ]
    }

    /// The cell (column, row) holding `p`, if on the grid.
    fn cell(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let i = ((p[0] - self.corner[0]) / self.cell_m).floor();
        let j = ((p[1] - self.corner[1]) / self.cell_m).floor();
        let on_grid = |v: f64| v >= 0.0 && (v as usize) < self.columns;
        (on_grid(i) && on_grid(j)).then_some((i as usize, j as usize))
    }

    /// Whether the cell (column `i`, row `j`) is covered.
    pub fn covers_cell(&self, i: usize, j: usize) -> bool {
        let after = self.runs.partition_point(|r| (r[0], r[1]) <= (j, i));
        after > 0 && {
            let run = self.runs[after - 1];
            run[0] == j && i <= run[2]
        }
    }

    /// Covered cells.
    pub fn cell_count(&self) -> usize {
        self.runs.iter().map(|r| r[2] - r[1] + 1).sum()
    }

    /// The covered area in m^2.
    pub fn area_m2(&self) -> f64 {
        self.cell_count() as f64 * self.cell_m * self.cell_m
    }

    /// Whether `p` lies in a covered cell.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        self.cell(p).is_some_and(|(i, j)| self.covers_cell(i, j))
    }

    /// The reachable point nearest to `p` (the centre of the nearest covered cell; `p` itself
    /// when it is reachable), and its distance.
    pub fn nearest_reachable(&self, p: [f64; 2]) -> ([f64; 2], f64) {
        if self.contains(p) {
            return (p, 0.0);
        }
        let column = ((p[0] - self.corner[0]) / self.cell_m - 0.5).round();
        self.runs
            .iter()
            .map(|r| {
                let i = column.clamp(r[1] as f64, r[2] as f64);
                let q = self.grid_point(i + 0.5, r[0] as f64 + 0.5);
                (q, (q[0] - p[0]).hypot(q[1] - p[1]))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("the region has cells")
    }

    /// The region's boundary on the ground as segments `[from, to]` along the cell edges,
    /// collinear unit edges merged (holes are outlined too).
    pub fn outline(&self) -> &[[[f64; 2]; 2]] {
        &self.outline
    }

    /// Computes [`Self::outline`] from the runs.
    fn boundary(&self) -> Vec<[[f64; 2]; 2]> {
        let at = |i: usize, j: usize| self.grid_point(i as f64, j as f64);
        let rows = self.rows();
        let mut segments = Vec::new();
        // Horizontal edges at the line between rows j - 1 and j: where exactly one is covered.
        let empty: Vec<[usize; 2]> = Vec::new();
        for j in 0..=self.columns {
            let below = if j > 0 { &rows[j - 1] } else { &empty };
            let above = rows.get(j).unwrap_or(&empty);
            for [a, b] in symmetric_difference(below, above) {
                segments.push([at(a, j), at(b, j)]);
            }
        }
        // Vertical edges: each run's two ends, merged over consecutive rows.
        let mut ends: Vec<(usize, usize)> = self
            .runs
            .iter()
            .flat_map(|r| [(r[1], r[0]), (r[2] + 1, r[0])])
            .collect();
        ends.sort_unstable();
        let mut k = 0;
        while k < ends.len() {
            let (x, first_row) = ends[k];
            let mut last_row = first_row;
            while k + 1 < ends.len() && ends[k + 1] == (x, last_row + 1) {
                k += 1;
                last_row += 1;
            }
            segments.push([at(x, first_row), at(x, last_row + 1)]);
            k += 1;
        }
        segments
    }

    /// The covered column ranges `[first, end)` of every row.
    fn rows(&self) -> Vec<Vec<[usize; 2]>> {
        let mut rows = vec![Vec::new(); self.columns];
        for r in &self.runs {
            rows[r[0]].push([r[1], r[2] + 1]);
        }
        rows
    }

    /// `count` goals drawn uniformly over the region (rejection sampling in the grid's square).
    pub fn sample(&self, count: usize, rng: &mut impl rand::Rng) -> Vec<[f64; 2]> {
        let side = self.columns as f64 * self.cell_m;
        let mut goals = Vec::with_capacity(count);
        while goals.len() < count {
            let p = [
                self.corner[0] + rng.random_range(0.0..side),
                self.corner[1] + rng.random_range(0.0..side),
            ];
            if self.contains(p) {
                goals.push(p);
            }
        }
        goals
    }

    /// `count` goals shared over the region's parts in the paper's categories ([`category`]:
    /// A r < d/2, B d/2 <= r < d, C r >= d) in proportion to `weights` (in [`CATEGORIES`]'
    /// order), each share drawn uniformly over its part, category by category. A category the
    /// region has no area in gets no share (the others share its weight's goals); the
    /// remainder of the division goes to the first ones.
    pub fn sample_by_category(
        &self,
        count: usize,
        weights: [usize; 3],
        rng: &mut impl rand::Rng,
    ) -> Vec<[f64; 2]> {
        let present: Vec<(char, usize)> = CATEGORIES
            .into_iter()
            .zip(weights)
            .filter(|&(c, w)| w > 0 && self.has_area_in(c))
            .collect();
        let total: usize = present.iter().map(|&(_, w)| w).sum();
        let mut shares: Vec<usize> = present
            .iter()
            .map(|&(_, w)| count * w / total.max(1))
            .collect();
        let remainder = count - shares.iter().sum::<usize>();
        for share in shares.iter_mut().take(remainder) {
            *share += 1;
        }
        let mut goals = Vec::with_capacity(count);
        for (&(c, _), &share) in present.iter().zip(&shares) {
            goals.extend(self.sample_in_category(c, share, rng));
        }
        goals
    }

    /// `count` goals drawn uniformly over the region's part in category `c` (rejection
    /// sampling in the square around it); the part must have area ([`Self::has_area_in`]).
    pub fn sample_in_category(
        &self,
        c: char,
        count: usize,
        rng: &mut impl rand::Rng,
    ) -> Vec<[f64; 2]> {
        let half = match c {
            'A' => 0.5 * self.d_m,
            'B' => self.d_m,
            _ => f64::INFINITY,
        };
        let side = self.columns as f64 * self.cell_m;
        let low = self.corner.map(|v| v.max(-half));
        let high = self.corner.map(|v| (v + side).min(half));
        let mut goals = Vec::with_capacity(count);
        while goals.len() < count {
            let p = [
                rng.random_range(low[0]..high[0]),
                rng.random_range(low[1]..high[1]),
            ];
            if self.contains(p) && category(p, self.d_m) == c {
                goals.push(p);
            }
        }
        goals
    }

    /// Whether the region has area in category `c` (some covered cell reaches into it).
    pub fn has_area_in(&self, c: char) -> bool {
        let half_d = 0.5 * self.d_m;
        self.runs.iter().any(|&[j, first, last]| {
            let [x0, y0] = self.grid_point(first as f64, j as f64);
            let [x1, y1] = self.grid_point(last as f64 + 1.0, j as f64 + 1.0);
            // The run's nearest and farthest points from the base.
            let near = (0.0f64.clamp(x0, x1)).hypot(0.0f64.clamp(y0, y1));
            let far = x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs()));
            match c {
                'A' => near < half_d,
                'B' => near < self.d_m && far > half_d,
                _ => far > self.d_m,
            }
        })
    }
}

/// The paper's goal categories ([`category`]), nearest the base first.
pub const CATEGORIES: [char; 3] = ['A', 'B', 'C'];

/// The column ranges `[first, end)` covered by exactly one of two sorted, disjoint range lists.
fn symmetric_difference(a: &[[usize; 2]], b: &[[usize; 2]]) -> Vec<[usize; 2]> {
    let mut cuts: Vec<usize> = a.iter().chain(b).flat_map(|r| [r[0], r[1]]).collect();
    cuts.sort_unstable();
    cuts.dedup();
    let covers = |list: &[[usize; 2]], x: usize| list.iter().any(|r| r[0] <= x && x < r[1]);
    let mut out: Vec<[usize; 2]> = Vec::new();
    for w in cuts.windows(2) {
        if covers(a, w[0]) != covers(b, w[0]) {
            match out.last_mut() {
                Some(last) if last[1] == w[0] => last[1] = w[1],
                _ => out.push([w[0], w[1]]),
            }
        }
    }
    out
}

/// The region as model files hold it: runs, or (files from before the closing) the indices
/// `row * columns + column` of the covered cells.
#[derive(Deserialize)]
struct RegionFile {
    d_m: f64,
    cell_m: f64,
    #[serde(default)]
    closing_m: f64,
    corner: [f64; 2],
    columns: usize,
    #[serde(default)]
    runs: Option<Vec<[usize; 3]>>,
    #[serde(default)]
    covered: Option<Vec<usize>>,
}

impl TryFrom<RegionFile> for ReachableRegion {
    type Error = String;

    fn try_from(file: RegionFile) -> std::result::Result<Self, String> {
        let columns = file.columns;
        if columns > MAX_REGION_COLUMNS {
            return Err(format!(
                "columns: {columns} is more than the limit of {MAX_REGION_COLUMNS} (the paper \
                 grid's region has 535)"
            ));
        }
        for (field, value) in [
            ("d_m", file.d_m),
            ("closing_m", file.closing_m),
            ("corner[0]", file.corner[0]),
            ("corner[1]", file.corner[1]),
        ] {
            if !value.is_finite() {
                return Err(format!("{field}: {value} is not a finite number"));
            }
        }
        if file.d_m < 0.0 || file.closing_m < 0.0 {
            return Err(format!(
                "d_m, closing_m: {} and {} must not be negative",
                file.d_m, file.closing_m
            ));
        }
        let runs = match (file.runs, file.covered) {
            (Some(runs), _) => runs,
            (None, Some(mut cells)) => {
                cells.sort_unstable();
                cells.dedup();
                let mut runs: Vec<[usize; 3]> = Vec::new();
                for c in cells {
                    let (j, i) = (c / columns.max(1), c % columns.max(1));
                    match runs.last_mut() {
                        Some(r) if r[0] == j && r[2] + 1 == i => r[2] = i,
                        _ => runs.push([j, i, i]),
                    }
                }
                runs
            }
            (None, None) => return Err("missing field `runs`".into()),
        };
        if !(file.cell_m.is_finite() && file.cell_m > 0.0) {
            return Err(format!(
                "cell_m: must be a finite number > 0, got {}",
                file.cell_m
            ));
        }
        if runs.is_empty() {
            return Err("runs: the region has no cells".into());
        }
        for (k, r) in runs.iter().enumerate() {
            if r[1] > r[2] || r[0] >= columns || r[2] >= columns {
                return Err(format!(
                    "runs[{k}]: {r:?} is not [row, first, last] within {columns} columns"
                ));
            }
            if k > 0 && (runs[k - 1][0], runs[k - 1][2]) >= (r[0], r[1]) {
                return Err(format!("runs[{k}]: not sorted after runs[{}]", k - 1));
            }
        }
        let mut region = ReachableRegion {
            d_m: file.d_m,
            cell_m: file.cell_m,
            closing_m: file.closing_m,
            corner: file.corner,
            columns,
            runs,
            outline: Vec::new(),
        };
        region.outline = region.boundary();
        Ok(region)
    }
}

/// The paper's goal categories by distance r from the base's projection: A r < d/2,
/// B d/2 <= r < d, C r >= d.
pub fn category(goal: [f64; 2], d_m: f64) -> char {
    let r = goal[0].hypot(goal[1]);
    if r < 0.5 * d_m {
        'A'
    } else if r < d_m {
        'B'
    } else {
        'C'
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Landings on a square lattice of spacing `step` filling the disk of radius `radius`,
    /// less those for which `skip` holds.
    fn lattice_disk(radius: f64, step: f64, skip: impl Fn([f64; 2]) -> bool) -> Vec<[f64; 2]> {
        let n = (radius / step).ceil() as i64;
        (-n..=n)
            .flat_map(|j| (-n..=n).map(move |i| [i as f64 * step, j as f64 * step]))
            .filter(|p| p[0].hypot(p[1]) <= radius && !skip(*p))
            .collect()
    }

    #[test]
    fn the_region_of_a_dense_disk_is_the_disk() {
        let landings = lattice_disk(1.0, 0.01, |_| false);
        let region = ReachableRegion::new(&landings).unwrap();
        // R = 5 d / sqrt(n) with n ~ pi 100^2: about 2.8 cm, cells 4.7 mm.
        assert!((region.closing_m - 5.0 / (landings.len() as f64).sqrt()).abs() < 1e-12);
        let area = std::f64::consts::PI;
        assert!(
            (region.area_m2() - area).abs() < 0.01 * area,
            "area {} vs pi",
            region.area_m2()
        );
        assert!(region.contains([0.0, 0.0]) && region.contains([0.0, 0.99]));
        // Past the outermost landings by a cell: outside (the old cells reached 4 spacings out).
        assert!(!region.contains([1.0 + region.cell_m, 0.0]));
        assert!(!region.contains([0.0, -1.0 - region.cell_m]));
        // Every covered cell's centre is within R of a landing.
        for &[j, first, last] in &region.runs {
            for i in [first, last] {
                let c = region.grid_point(i as f64 + 0.5, j as f64 + 0.5);
                let nearest = landings
                    .iter()
                    .map(|p| (p[0] - c[0]).hypot(p[1] - c[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    nearest <= region.closing_m,
                    "cell centre {c:?}: {nearest} m"
                );
            }
        }
    }

    #[test]
    fn gaps_narrower_than_the_closing_are_filled_and_wider_ones_are_not() {
        // A 3 cm hole (narrower than 2R) at (0.5, 0) and a 20 cm one at (-0.5, 0).
        let landings = lattice_disk(1.0, 0.01, |p| {
            (p[0] - 0.5).hypot(p[1]) < 0.015 || (p[0] + 0.5).hypot(p[1]) < 0.1
        });
        let region = ReachableRegion::new(&landings).unwrap();
        assert!(region.contains([0.5, 0.0]));
        assert!(!region.contains([-0.5, 0.0]));
        assert!(region.contains([-0.5, 0.15]));
    }

    #[test]
    fn nearest_reachable_and_samples_stay_inside() {
        let landings = lattice_disk(1.0, 0.02, |_| false);
        let region = ReachableRegion::new(&landings).unwrap();
        let (p, distance) = region.nearest_reachable([3.0, 0.0]);
        assert!(region.contains(p));
        assert!((distance - (3.0 - p[0]).hypot(p[1])).abs() < 1e-12);
        assert!(p[0] > 0.95 && p[1].abs() < region.cell_m, "{p:?}");
        assert_eq!(region.nearest_reachable([0.1, 0.2]), ([0.1, 0.2], 0.0));
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(7);
        let goals = region.sample(500, &mut rng);
        assert!(goals.iter().all(|&g| region.contains(g)));
        // Uniform: about a quarter of the disk's goals within half its radius.
        let inner = goals.iter().filter(|g| g[0].hypot(g[1]) < 0.5).count();
        assert!((90..160).contains(&inner), "{inner} of 500 within r < 0.5");
    }

    #[test]
    fn samples_by_category_share_the_goals_by_weight_among_the_categories_the_region_reaches() {
        let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(7);
        let in_square = |p: [f64; 2]| p[0].abs() <= 1.0 && p[1].abs() <= 1.0;
        // The square [-1, 1]^2 (d = 1): all three categories, the remainder to A.
        let square = lattice_disk(1.5, 0.02, |p| !in_square(p));
        // Less a disk of radius 0.6 around the base: no area in A.
        let holed = lattice_disk(1.5, 0.02, |p| !in_square(p) || p[0].hypot(p[1]) < 0.6);
        let cases = [
            (&square, [1, 1, 1], [101, 100, 100]),
            (&square, [2, 1, 1], [151, 75, 75]),
            (&holed, [1, 1, 1], [0, 151, 150]),
            (&holed, [2, 1, 1], [0, 151, 150]),
        ];
        for (landings, weights, expected) in cases {
            let region = ReachableRegion::new(landings).unwrap();
            assert_eq!(region.d_m, 1.0);
            let present = CATEGORIES.map(|c| region.has_area_in(c));
            assert_eq!(present, expected.map(|n| n > 0));
            let goals = region.sample_by_category(301, weights, &mut rng);
            assert_eq!(goals.len(), 301);
            assert!(goals.iter().all(|&g| region.contains(g)));
            let counts = CATEGORIES.map(|c| {
                let of_c = |g: &&[f64; 2]| category(**g, region.d_m) == c;
                goals.iter().filter(of_c).count()
            });
            assert_eq!(counts, expected);
            // Category by category, in order.
            let order: Vec<char> = goals.iter().map(|&g| category(g, region.d_m)).collect();
            assert!(order.is_sorted(), "{order:?}");
        }
        // Uniform over B's part of the holed square (0.6 <= r < 1): 44 % of it within r < 0.8.
        let holed = lattice_disk(1.5, 0.02, |p| !in_square(p) || p[0].hypot(p[1]) < 0.6);
        let region = ReachableRegion::new(&holed).unwrap();
        let goals = region.sample_in_category('B', 500, &mut rng);
        let inner = goals.iter().filter(|g| g[0].hypot(g[1]) < 0.8).count();
        assert!((180..260).contains(&inner), "{inner} of 500 within r < 0.8");
    }

    #[test]
    fn the_outline_of_a_disk_is_about_its_circumference() {
        let landings = lattice_disk(1.0, 0.01, |_| false);
        let region = ReachableRegion::new(&landings).unwrap();
        let segments = region.outline();
        let length: f64 = segments
            .iter()
            .map(|[a, b]| (b[0] - a[0]).hypot(b[1] - a[1]))
            .sum();
        // A staircase around a circle is 4/pi times as long as the circle: 8 m.
        assert!((length - 8.0).abs() < 0.1, "outline {length} m");
        // Every segment is axis-parallel and on the grid lines.
        for [a, b] in segments {
            assert!(a[0] == b[0] || a[1] == b[1]);
        }
    }

    #[test]
    fn a_lone_landing_covers_no_region_and_says_so() {
        let e = ReachableRegion::new(&[[1.0, 0.3]]).unwrap_err();
        assert!(e.to_string().contains("too few or too spread out"), "{e}");
        assert!(ReachableRegion::new(&[]).is_err());
    }

    #[test]
    fn region_files_round_trip_and_old_cell_lists_load() {
        let region = ReachableRegion::new(&lattice_disk(1.0, 0.05, |_| false)).unwrap();
        let text = serde_json::to_string(&region).unwrap();
        let back: ReachableRegion = serde_json::from_str(&text).unwrap();
        assert_eq!(back, region);
        // Before the closing, files listed the covered cell indices.
        let old =
            r#"{"d_m":1.0,"cell_m":0.5,"corner":[-1.5,-1.5],"columns":6,"covered":[14,15,16,21]}"#;
        let old: ReachableRegion = serde_json::from_str(old).unwrap();
        assert_eq!(old.runs, vec![[2, 2, 4], [3, 3, 3]]);
        assert_eq!(old.closing_m, 0.0);
        assert!(old.contains([0.25, 0.25]) && !old.contains([0.75, 0.25]));
        let bad = r#"{"d_m":1.0,"cell_m":0.5,"corner":[0,0],"columns":6,"runs":[[2,4,3]]}"#;
        let e = serde_json::from_str::<ReachableRegion>(bad).unwrap_err();
        assert!(e.to_string().contains("runs[0]"), "{e}");
    }
}
