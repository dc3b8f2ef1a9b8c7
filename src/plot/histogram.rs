//! A histogram with the median and the maximum marked.

use super::*;

const BAR: RGBColor = PALETTE[0];
const MEDIAN: RGBColor = PALETTE[1];
const MAX: RGBColor = RGBColor(40, 40, 40);
/// More bins than this would be thinner than a pixel.
const MAX_BINS: usize = 10_000;

/// Draws a histogram of `values` in `bins` equal bins into the PNG at `path`,
/// with vertical lines at the median and the maximum (their values are in the
/// legend, with the count). Values that are all non-negative and start near zero
/// are binned from zero.
///
/// Refuses no values, a non-finite value, or bins not in 1..=10000. Equal values make one bar.
pub fn histogram_figure(
    path: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<()> {
    write_figure(path, |root| draw(root, title, x_label, values, bins))
}

fn draw(
    root: &Area<'_>,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> DrawResult<()> {
    if bins == 0 || bins > MAX_BINS {
        return Err(format!("the number of bins is {bins}, not between 1 and {MAX_BINS}").into());
    }
    if values.is_empty() {
        return Err("there are no values".into());
    }
    for (i, &v) in values.iter().enumerate() {
        check_finite(&format_args!("value {i}"), v)?;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (min, max) = (sorted[0], sorted[sorted.len() - 1]);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    };

    // Bin edges: [lo, hi] split in `bins`; equal values get one bin around them.
    let lo = if min >= 0.0 && min <= 0.1 * max {
        0.0
    } else {
        min
    };
    let (lo, hi, bins, axis) = if max > lo {
        let (x0, x1) = padded(lo, max, 0.03);
        (lo, max, bins, (if lo == 0.0 { 0.0 } else { x0 }, x1))
    } else {
        let axis = padded(min, max, 0.0);
        let half = (axis.1 - axis.0) / 40.0;
        (min - half, max + half, 1, axis)
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for &v in &sorted {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0) as f64;

    // Headroom above the tallest bar for the legend.
    let y_top = (top * 1.25).max(1.0);
    let area = titled(root, title)?;
    let (x0, x1) = axis;
    let mut chart = ChartBuilder::on(&area)
        .margin(20)
        .margin_right(40)
        .x_label_area_size(70)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, 0.0..y_top)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("count")
        .label_style(tick_style())
        .axis_desc_style(axis_style())
        .bold_line_style(grid_bold())
        .light_line_style(grid_light())
        .disable_x_mesh()
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;

    chart
        .draw_series(
            counts
                .iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .map(|(k, &c)| {
                    let a = lo + width * k as f64;
                    Rectangle::new([(a, 0.0), (a + width, c as f64)], BAR.mix(0.75).filled())
                }),
        )?
        .label(count(n, "value"))
        .legend(|(x, y)| Rectangle::new([(x, y - 8), (x + 16, y + 8)], BAR.mix(0.75).filled()));
    // Thin white gaps between bars, when the bars are wide enough to show them.
    if bins <= 200 {
        chart.draw_series(
            counts
                .iter()
                .enumerate()
                .filter(|(_, &c)| c > 0)
                .map(|(k, &c)| {
                    let a = lo + width * k as f64;
                    Rectangle::new([(a, 0.0), (a + width, c as f64)], WHITE.stroke_width(1))
                }),
        )?;
    }

    let vline = |x: f64| vec![(x, 0.0), (x, y_top)];
    chart
        .draw_series(std::iter::once(DashedPathElement::new(
            vline(median),
            10,
            6,
            MEDIAN.stroke_width(3),
        )))?
        .label(format!("median {}", short(median)))
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (8, 0)], MEDIAN.stroke_width(3))
                + PathElement::new(vec![(13, 0), (21, 0)], MEDIAN.stroke_width(3))
        });
    chart
        .draw_series(std::iter::once(PathElement::new(
            vline(max),
            MAX.stroke_width(3),
        )))?
        .label(format!("max {}", short(max)))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MAX.stroke_width(3)));

    // The median again on top of the max line, should they coincide.
    chart.draw_series(std::iter::once(DashedPathElement::new(
        vline(median),
        10,
        6,
        MEDIAN.stroke_width(3),
    )))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(15)
        .legend_area_size(30)
        .label_font(legend_style())
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}
