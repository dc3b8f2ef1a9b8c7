//! Joining shards into the whole grid, refusing a missing, repeated or mismatched shard.

use super::{publish, sidecar_path, Checksum, Dataset, Sidecar, HEADER, SIDECAR_FORMAT};
use crate::files::{self, AtomicFile};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Merges shard files (each with its sidecar) into `out`; returns the number of rows.
///
/// Refuses an `out` that is one of the shards or their sidecars, or not a regular file, and
/// a second writer of `out` ([`files::Lock`]); a failure leaves `out` and its sidecar as they
/// were.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<usize> {
    if shards.is_empty() {
        return Err(Error::new("merge: give the shard files to join"));
    }
    let sidecars: Vec<PathBuf> = shards.iter().map(|p| sidecar_path(p)).collect();
    let inputs: Vec<&Path> = shards
        .iter()
        .chain(&sidecars)
        .map(PathBuf::as_path)
        .collect();
    files::check_not_input(out, &inputs)?;
    files::check_not_input(&sidecar_path(out), &inputs)?;
    files::check_replaceable(out)?;
    let _lock = files::Lock::exclusive(out)?;
    let mut parts = Vec::new();
    for path in shards {
        let data = Dataset::load(path)?;
        let sidecar = data.sidecar.clone().ok_or_else(|| {
            Error::new(format!(
                "{}: has no sidecar {} (only shards of a dataset, which have one, merge)",
                path.display(),
                sidecar_path(path).display()
            ))
        })?;
        parts.push((path.clone(), sidecar, data));
    }
    let (first_path, first, _) = &parts[0];
    let count = first
        .shard
        .map(|s| s.count)
        .ok_or_else(|| Error::new(format!("{}: is not a shard", first_path.display())))?;
    // Shard index -> its place in `parts` (a map: the count comes from a file).
    let mut slots: BTreeMap<usize, usize> = BTreeMap::new();
    for (k, (path, sidecar, _)) in parts.iter().enumerate() {
        let mismatch = |what: &str| {
            Error::new(format!(
                "{}: not a shard of the same dataset as {} ({what})",
                path.display(),
                first_path.display()
            ))
        };
        if sidecar.scenario != first.scenario {
            return Err(mismatch("the scenario differs"));
        }
        if sidecar.levels != first.levels {
            return Err(mismatch("the levels differ"));
        }
        if sidecar.crate_version != first.crate_version {
            return Err(mismatch("the elastoss version differs"));
        }
        let shard = sidecar
            .shard
            .ok_or_else(|| Error::new(format!("{}: is not a shard", path.display())))?;
        if shard.count != count {
            return Err(mismatch("the shard count differs"));
        }
        if let Some(&other) = slots.get(&shard.index) {
            return Err(Error::new(format!(
                "shard {}/{count} is given twice: {} and {}",
                shard.index,
                parts[other].0.display(),
                path.display()
            )));
        }
        slots.insert(shard.index, k);
    }
    if slots.len() < count {
        let missing = (0..count)
            .zip(slots.keys())
            .find(|(k, index)| k != *index)
            .map_or(slots.len(), |(k, _)| k);
        return Err(Error::new(format!(
            "shard {missing}/{count} is missing (only {} of {count} given)",
            parts.len()
        )));
    }

    // Written under a temporary name, removed on any failure.
    let mut writer = AtomicFile::create(out)?;
    let mut checksum = Checksum::default();
    let mut rows = 0;
    let mut line = String::new();
    writeln!(writer, "{HEADER}").map_err(|e| Error::io("write", out, e))?;
    // A shard holds whole groups of mirror images, so the shards' rows interleave: each grid
    // row, in grid order, is the next row of the shard whose groups hold it (the shards'
    // groups follow one another in grid order).
    let grid = super::Grid::new(first.levels.clone(), first.scenario.actuation.tau_bound)?;
    let groups: Vec<std::ops::Range<usize>> = (0..count)
        .map(|k| super::Shard::new(k, count).map(|shard| shard.groups(&grid)))
        .collect::<Result<_>>()?;
    let mut next_of_part = vec![0; parts.len()];
    for index in 0..grid.len() {
        let group = grid.group_first(index);
        let slot = slots[&groups.partition_point(|g| g.end <= group)];
        let row = &parts[slot].2.rows[next_of_part[slot]];
        next_of_part[slot] += 1;
        line.clear();
        super::format_row(row, &mut line);
        checksum.update(line.as_bytes());
        writer.write_bytes(line.as_bytes())?;
        rows += 1;
    }
    writer.sync()?;
    let sidecar = Sidecar {
        format: SIDECAR_FORMAT.to_string(),
        crate_version: first.crate_version.clone(),
        scenario: first.scenario.clone(),
        levels: first.levels.clone(),
        grid_rows: first.grid_rows,
        first_row: 0,
        rows,
        shard: None,
        checksum: checksum.label(),
    };
    publish(out, &sidecar, || writer.commit())?;
    Ok(rows)
}
