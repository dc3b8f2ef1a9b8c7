//! Value parsers of the flags: clap calls them, so a bad value is refused naming its flag
//! ("--tau: expected 6 comma-separated values ..."). Each returns the typed value the library
//! takes; checks that need more than the text (the scenario's tau bound) come later, in the
//! library, and are reworded with the flag by [`super::failure`].

use elastoss::actuation::Tau;
use elastoss::dataset::Shard;
use std::str::FromStr;

/// The largest width or height of a picture or video, in pixels (a 8192x8192 RGBA frame is
/// 256 MiB).
#[cfg(any(feature = "workbench", feature = "video"))]
pub const MAX_SIDE_PX: u32 = 8192;

/// A number of type `T`.
pub fn number<T: FromStr>(text: &str) -> Result<T, String> {
    let kind = match std::any::type_name::<T>() {
        "f64" | "f32" => "number",
        _ => "whole number",
    };
    text.trim()
        .parse()
        .map_err(|_| format!("'{text}' is not a {kind}"))
}

/// A whole number of at least 1 (threads, members).
pub fn at_least_one(text: &str) -> Result<usize, String> {
    match number::<usize>(text)? {
        0 => Err("must be at least 1".to_string()),
        n => Ok(n),
    }
}

/// A whole number from 1 to `max`: a count whose work or memory grows with it (goals drawn,
/// each solved, thrown and kept); `why` says so in the refusal.
pub fn count_up_to(
    max: usize,
    why: &'static str,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |text| match number::<usize>(text)? {
        0 => Err("must be at least 1".to_string()),
        n if n > max => Err(format!("{n} is more than the limit of {max} ({why})")),
        n => Ok(n),
    }
}

/// A count from 0 to `max`; `why` says what makes `max` the limit.
pub fn at_most(
    max: usize,
    why: &'static str,
) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync + 'static {
    move |text| match number::<usize>(text)? {
        n if n > max => Err(format!("{n} is more than the limit of {max} ({why})")),
        n => Ok(n),
    }
}

/// The most goals `--targets` takes: each is solved and thrown, and its throw kept for the
/// recording or the video.
#[cfg(feature = "video")]
pub const MAX_TARGETS: usize = 1000;

/// A finite number > 0.
pub fn positive(text: &str) -> Result<f64, String> {
    let v: f64 = number(text)?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a number > 0, got {v}"))
    }
}

/// A finite number (a height, in metres).
pub fn finite(text: &str) -> Result<f64, String> {
    let v: f64 = number(text)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("must be a finite number, got {v}"))
    }
}

/// A finite number >= 0 (a time into a throw, a speed, a margin).
pub fn non_negative(text: &str) -> Result<f64, String> {
    let v: f64 = number(text)?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a number >= 0, got {v}"))
    }
}

/// "x,y": a point on the ground, two finite numbers in metres (the workbench's clicks).
#[cfg(feature = "workbench")]
pub fn point(text: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(format!(
            "expected x,y (two comma-separated numbers in metres), got '{text}'"
        ));
    }
    let mut point = [0.0; 2];
    for (slot, part) in point.iter_mut().zip(parts) {
        *slot = part
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("'{part}' is not a finite number"))?;
    }
    Ok(point)
}

/// Several goals, "x,y;x,y" (at least one).
#[cfg(feature = "video")]
#[derive(Debug, Clone, PartialEq)]
pub struct Targets(pub Vec<[f64; 2]>);

/// "x,y;x,y;...": one to [`MAX_TARGETS`] points separated by ';'.
#[cfg(feature = "video")]
pub fn targets(text: &str) -> Result<Targets, String> {
    let entries: Vec<&str> = text
        .split(';')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect();
    if entries.len() > MAX_TARGETS {
        return Err(format!(
            "{} goals is more than the limit of {MAX_TARGETS} (each is solved and thrown, and \
             its throw kept for the recording or the video)",
            entries.len()
        ));
    }
    let targets = entries
        .into_iter()
        .map(point)
        .collect::<Result<Vec<_>, _>>()?;
    if targets.is_empty() {
        return Err("expected at least one x,y goal (several separated by ';')".to_string());
    }
    Ok(Targets(targets))
}

/// "a1,a2,a3,b1,b2,b3": six numbers (their bound is the scenario's, checked by the library).
pub fn tau(text: &str) -> Result<Tau, String> {
    let values: Vec<&str> = text.split(',').map(str::trim).collect();
    if values.len() != 6 {
        return Err(format!(
            "expected 6 comma-separated values a1,a2,a3,b1,b2,b3, got {}",
            values.len()
        ));
    }
    let mut tau = [0.0; 6];
    for (slot, value) in tau.iter_mut().zip(values) {
        *slot = value
            .parse::<f64>()
            .map_err(|_| format!("'{value}' is not a number"))?;
    }
    Ok(tau)
}

/// "WxH" in pixels, each side 1 to [`MAX_SIDE_PX`]: the one rule for every size (what an
/// encoder or the workbench further needs, e.g. even sides for H.264, is its own check).
#[cfg(any(feature = "workbench", feature = "video"))]
pub fn size(text: &str) -> Result<[u32; 2], String> {
    let bad = || {
        format!("expected WxH in pixels (each 1 to {MAX_SIDE_PX}, e.g. 1920x1080), got '{text}'")
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(1..=MAX_SIDE_PX).contains(&w) || !(1..=MAX_SIDE_PX).contains(&h) {
        return Err(bad());
    }
    Ok([w, h])
}

/// "K/N": one of N slices of the grid, counted from 0.
pub fn shard(text: &str) -> Result<Shard, String> {
    let bad = || format!("'{text}' is not K/N with 0 <= K < N (e.g. 0/8 ... 7/8)");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let index: usize = k.trim().parse().map_err(|_| bad())?;
    let count: usize = n.trim().parse().map_err(|_| bad())?;
    Shard::new(index, count).map_err(|_| bad())
}

/// Grid levels of every actuation value (their bound and repeats are checked by the library).
#[derive(Debug, Clone, PartialEq)]
pub struct Levels(pub Vec<f64>);

/// "0.5,0.3,...": comma-separated numbers.
pub fn levels(text: &str) -> Result<Levels, String> {
    text.split(',')
        .map(|part| {
            part.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{}' is not a number", part.trim()))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Levels)
}
