//! Joining shards into the whole grid, refusing a missing, repeated or mismatched shard.

use super::{sidecar_path, Checksum, Dataset, Sidecar, HEADER, SIDECAR_FORMAT};
use crate::files::{with_suffix, write_atomically};
use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Merges shard files (each with its sidecar) into `out`; returns the number of rows.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<usize> {
    if shards.is_empty() {
        return Err(Error::new("merge: give the shard files to join"));
    }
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
    let mut slots: Vec<Option<usize>> = vec![None; count];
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
        let range = shard.range(sidecar.grid_rows);
        if sidecar.first_row != range.start || sidecar.rows != range.len() {
            return Err(Error::new(format!(
                "{}: holds rows {}..{} but shard {}/{} is rows {}..{}",
                path.display(),
                sidecar.first_row,
                sidecar.first_row + sidecar.rows,
                shard.index,
                count,
                range.start,
                range.end
            )));
        }
        if let Some(other) = slots[shard.index] {
            return Err(Error::new(format!(
                "shard {}/{count} is given twice: {} and {}",
                shard.index,
                parts[other].0.display(),
                path.display()
            )));
        }
        slots[shard.index] = Some(k);
    }
    if let Some(missing) = slots.iter().position(Option::is_none) {
        return Err(Error::new(format!(
            "shard {missing}/{count} is missing (only {} of {count} given)",
            parts.len()
        )));
    }

    let partial = with_suffix(out, ".partial");
    let file = std::fs::File::create(&partial).map_err(|e| Error::io("write", &partial, e))?;
    let mut writer = std::io::BufWriter::new(file);
    let mut checksum = Checksum::default();
    let mut rows = 0;
    let mut line = String::new();
    writeln!(writer, "{HEADER}").map_err(|e| Error::io("write", &partial, e))?;
    for slot in slots.iter().flatten() {
        for row in &parts[*slot].2.rows {
            line.clear();
            super::format_row(row, &mut line);
            checksum.update(line.as_bytes());
            writer
                .write_all(line.as_bytes())
                .map_err(|e| Error::io("write", &partial, e))?;
            rows += 1;
        }
    }
    writer
        .flush()
        .map_err(|e| Error::io("write", &partial, e))?;
    drop(writer);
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
    let text = serde_json::to_string_pretty(&sidecar).expect("a sidecar serialises");
    write_atomically(&sidecar_path(out), text.as_bytes())?;
    std::fs::rename(&partial, out).map_err(|e| Error::io("rename into", out, e))?;
    Ok(rows)
}
