//! Line charts: one or more named series of (x, y) points.

use super::*;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};

/// One named line of a [`series_figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend text, e.g. "validation loss".
    pub label: String,
    /// The points in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// Series with at most this many points also get a dot on each point.
const MARKED_POINTS: usize = 60;

/// Draws `series` as lines on linear axes into the PNG at `path`, each in its own
/// colour, with a legend.
///
/// Refuses no points at all or a non-finite coordinate; an empty series only
/// appears in the legend. Equal values get a sensible range around them.
pub fn series_figure(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    write_figure(path, |root| {
        let (x, y) = ranges(series, false)?;
        let area = titled(root, title)?;
        let mut chart = builder(&area).build_cartesian_2d(x.0..x.1, y.0..y.1)?;
        draw(&mut chart, x_label, y_label, series, &|v| tick(*v))
    })
}

/// Like [`series_figure`] but with a logarithmic y axis (e.g. for losses).
///
/// Also refuses a y that is not above zero.
pub fn log_series_figure(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    write_figure(path, |root| {
        let (x, y) = ranges(series, true)?;
        // Drawn as log10(y) on a linear axis, with ticks at 1, 2, 5 x 10^k.
        let logged: Vec<Series> = series
            .iter()
            .map(|s| Series {
                label: s.label.clone(),
                points: s.points.iter().map(|&(x, y)| (x, y.log10())).collect(),
            })
            .collect();
        let (y0, y1) = y;
        let (bold, light) = log_ticks(y0, y1);
        let area = titled(root, title)?;
        let y_axis = LogTicks {
            inner: (y0..y1).into(),
            bold,
            light,
        };
        let mut chart = builder(&area).build_cartesian_2d(x.0..x.1, y_axis)?;
        draw(&mut chart, x_label, y_label, &logged, &|v| {
            tick(10f64.powf(*v))
        })
    })
}

/// A linear f64 axis (carrying log10 values) with fixed tick positions.
struct LogTicks {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for LogTicks {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Labelled and unlabelled grid positions, in log10 units, for a log axis over
/// `[y0, y1]` (log10 units): labels at 10^k (every few decades over many), also
/// at 2 and 5 x 10^k when the axis spans few decades, at every 1..9 x 10^k or at
/// the ends when it spans too little for two labels; grid lines at the others.
fn log_ticks(y0: f64, y1: f64) -> (Vec<f64>, Vec<f64>) {
    let mantissas: &[f64] = if y1 - y0 <= 3.0 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    // Over many decades, label every `step`-th one and draw no light lines.
    let step = ((y1 - y0) / 10.0).ceil().max(1.0) as i32;
    let (k0, k1) = (y0.floor() as i32, y1.ceil() as i32);
    let mut bold = Vec::new();
    let mut light = Vec::new();
    for k in k0..=k1 {
        for m in 1..10 {
            let v = (f64::from(m) * 10f64.powi(k)).log10();
            if v < y0 || v > y1 {
                continue;
            }
            if m == 1 && k.rem_euclid(step) != 0 {
                continue;
            }
            if mantissas.contains(&f64::from(m)) {
                bold.push(v);
            } else if step == 1 {
                light.push(v);
            }
        }
    }
    // A narrow axis: label every 1..9 x 10^k, and failing that both ends.
    if bold.len() < 2 {
        bold.append(&mut light);
        bold.sort_by(f64::total_cmp);
    }
    if bold.len() < 2 {
        bold = vec![y0, y1];
    }
    (bold, light)
}

fn builder<'a, 'b>(area: &'a Area<'b>) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(20)
        .margin_right(40)
        .x_label_area_size(70)
        .y_label_area_size(110);
    builder
}

/// The x and y ranges of all points, checked; for `log_y` the y range is in
/// log10 units.
fn ranges(series: &[Series], log_y: bool) -> DrawResult<((f64, f64), (f64, f64))> {
    for s in series {
        for (i, &(x, y)) in s.points.iter().enumerate() {
            check_finite(&format_args!("series \"{}\" point {i} x", s.label), x)?;
            check_finite(&format_args!("series \"{}\" point {i} y", s.label), y)?;
            if log_y && y <= 0.0 {
                let at = format!("series \"{}\" point {i} y", s.label);
                return Err(
                    format!("{at} is {y}: a logarithmic axis needs values above zero").into(),
                );
            }
        }
    }
    let all = series.iter().flat_map(|s| s.points.iter().copied());
    let Some([x0, x1, y0, y1]) = bounding_box(all) else {
        return Err("there are no points to draw".into());
    };
    let x = padded(x0, x1, 0.0);
    let y = if log_y {
        let (a, b) = (y0.log10(), y1.log10());
        let (a, b) = if b - a < 1e-9 {
            (a - 0.5, b + 0.5)
        } else {
            (a, b)
        };
        let pad = 0.05 * (b - a);
        (a - pad, b + pad)
    } else {
        padded(y0, y1, 0.05)
    };
    Ok((x, y))
}

fn draw<'a, Y>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, Y>>,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    y_tick: &dyn Fn(&f64) -> String,
) -> DrawResult<()>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(tick_style())
        .axis_desc_style(axis_style())
        .bold_line_style(grid_bold())
        .light_line_style(grid_light())
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(y_tick)
        .draw()?;
    for (k, s) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(3),
            ))?
            .label(s.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
        if s.points.len() <= MARKED_POINTS {
            chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(15)
        .legend_area_size(34)
        .label_font(legend_style())
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::log_ticks;

    #[test]
    fn log_ticks_label_decades_and_their_halves() {
        let (bold, light) = log_ticks(-2.0, 0.0);
        let values: Vec<f64> = bold.iter().map(|v| 10f64.powf(*v)).collect();
        let expected = [0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0];
        assert_eq!(values.len(), expected.len());
        for (v, e) in values.iter().zip(expected) {
            assert!((v - e).abs() < 1e-9 * e, "{values:?}");
        }
        assert_eq!(light.len(), 12);
    }

    #[test]
    fn log_ticks_thin_out_over_many_decades_and_fill_in_over_few() {
        let (bold, light) = log_ticks(-100.0, 100.0);
        assert!(bold.len() <= 11 && bold.len() >= 2, "{}", bold.len());
        assert!(light.is_empty());
        let (bold, _) = log_ticks(0.5f64.log10(), 0.9f64.log10());
        assert_eq!(bold.len(), 5, "0.5 .. 0.9: {bold:?}");
        let (bold, _) = log_ticks(0.52f64.log10(), 0.58f64.log10());
        assert_eq!(bold.len(), 2);
    }
}
