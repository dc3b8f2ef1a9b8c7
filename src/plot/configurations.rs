//! Test error of each hyper-parameter configuration of the direct model (paper,
//! Figure 4).

use super::*;

/// The test-set landing error of one trained configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigurationError {
    /// What the configuration is, e.g. "64 relu zscore".
    pub label: String,
    /// Mean distance between predicted and true landing point, in mm.
    pub mean_mm: f64,
    /// Largest such distance, in mm.
    pub max_mm: f64,
}

const MEAN: RGBColor = PALETTE[0];
const BEST: RGBColor = PALETTE[1];
/// Labels longer than this many characters are cut with an ellipsis.
const LABEL_CHARS: usize = 28;

/// Draws one horizontal bar pair per configuration into the PNG at `path`, in the
/// order given from the top: a dark bar for the mean error over a light one for
/// the max, both values written at the bar's end. The configuration with the
/// lowest mean is drawn in another colour and marked "best".
///
/// Refuses no rows, or an error that is negative or not finite.
pub fn configuration_errors_figure(path: &Path, rows: &[ConfigurationError]) -> Result<()> {
    write_figure(path, |root| draw(root, rows))
}

fn draw(root: &Area<'_>, rows: &[ConfigurationError]) -> DrawResult<()> {
    if rows.is_empty() {
        return Err("there are no configurations".into());
    }
    for (i, r) in rows.iter().enumerate() {
        check_finite(&format_args!("configuration {i} mean error"), r.mean_mm)?;
        check_finite(&format_args!("configuration {i} max error"), r.max_mm)?;
        if r.mean_mm < 0.0 || r.max_mm < 0.0 {
            return Err(format!("configuration {i} has an error below zero").into());
        }
    }
    let best = (0..rows.len())
        .min_by(|&a, &b| rows[a].mean_mm.total_cmp(&rows[b].mean_mm))
        .expect("non-empty");
    let labels: Vec<String> = rows.iter().map(|r| abbreviate(&r.label)).collect();

    let area = titled(root, "Direct model: test error per configuration")?;
    let label_px = labels
        .iter()
        .map(|l| area.estimate_text_size(l, &tick_style()).map(|(w, _)| w))
        .try_fold(0u32, |m, w| w.map(|w| m.max(w)))?;
    let top = rows
        .iter()
        .map(|r| r.mean_mm.max(r.max_mm))
        .fold(0.0, f64::max);
    // Room on the right of the longest bar for its value text.
    let x1 = if top > 0.0 { top * 1.45 } else { 1.0 };
    let n = rows.len() as f64;
    // One empty row's height below the bars holds the legend.
    let y0 = -1.0;
    let mut chart = ChartBuilder::on(&area)
        .margin(20)
        .margin_right(40)
        .x_label_area_size(70)
        .y_label_area_size(label_px + 30)
        .build_cartesian_2d(0.0..x1, y0..n)?;
    chart
        .configure_mesh()
        .x_desc("landing-point error on the test set [mm]")
        .label_style(tick_style())
        .axis_desc_style(axis_style())
        .bold_line_style(grid_bold())
        .light_line_style(grid_light())
        .disable_y_mesh()
        .y_labels(0)
        .x_label_formatter(&|v| tick(*v))
        .draw()?;

    // Row i (from the top) is centred at y = n - i - 0.5.
    let centre = |i: usize| n - i as f64 - 0.5;
    let color = |i: usize| if i == best { BEST } else { MEAN };
    chart.draw_series(rows.iter().enumerate().map(|(i, r)| {
        let c = centre(i);
        Rectangle::new(
            [(0.0, c - 0.36), (r.max_mm, c + 0.36)],
            color(i).mix(0.25).filled(),
        )
    }))?;
    chart.draw_series(rows.iter().enumerate().map(|(i, r)| {
        let c = centre(i);
        Rectangle::new([(0.0, c - 0.36), (r.mean_mm, c + 0.36)], color(i).filled())
    }))?;

    let value_style = (FONT, TICK_PX - 2)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let label_style = tick_style().pos(Pos::new(HPos::Right, VPos::Center));
    for (i, r) in rows.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(r.mean_mm.max(r.max_mm), centre(i)));
        let mut text = format!("mean {} / max {} mm", short(r.mean_mm), short(r.max_mm));
        if i == best {
            text.push_str("  (best)");
        }
        let style = if i == best {
            value_style.color(&BEST)
        } else {
            value_style.clone()
        };
        root.draw(&Text::new(text, (x + 8, y), style))?;
        let (x0, _) = chart.backend_coord(&(0.0, centre(i)));
        let style = if i == best {
            label_style.color(&BEST)
        } else {
            label_style.clone()
        };
        root.draw(&Text::new(labels[i].clone(), (x0 - 12, y), style))?;
    }

    let (lx, ly) = chart.backend_coord(&(0.0, y0 / 2.0));
    let legend = |x: i32, mark: Mark, text: &str| {
        draw_side_legend(root, (x, ly - 17), &[Some(Entry::new(mark, text))])
    };
    legend(lx + 10, Mark::Bar(MEAN, 1.0), "mean error")?;
    legend(lx + 200, Mark::Bar(MEAN, 0.25), "max error")?;
    legend(lx + 390, Mark::Bar(BEST, 1.0), "best (lowest mean)")?;
    Ok(())
}

/// `label` cut to [`LABEL_CHARS`] characters with an ellipsis.
fn abbreviate(label: &str) -> String {
    if label.chars().count() <= LABEL_CHARS {
        label.to_string()
    } else {
        let cut: String = label.chars().take(LABEL_CHARS - 1).collect();
        format!("{cut}…")
    }
}
