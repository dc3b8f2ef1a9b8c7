//! The goals of a batch of throws on the ground, by distance category and landing
//! error (paper, Figure 7 and Table 2).

use super::*;

/// One goal of a throw and how far from it the object landed.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalPoint {
    /// Goal x on the ground, in m.
    pub x: f64,
    /// Goal y on the ground, in m.
    pub y: f64,
    /// Distance category: `'A'` (closer than d/2), `'B'` (d/2 to d), `'C'` (farther).
    pub category: char,
    /// Distance between goal and landing point, in mm.
    pub error_mm: f64,
}

const RING: RGBColor = RGBColor(60, 60, 60);
/// The dot radius in pixels of the smallest and the largest error.
const MIN_RADIUS: f64 = 3.0;
const MAX_RADIUS: f64 = 12.0;

/// The colour and legend description of a category.
fn category_style(category: char) -> (RGBColor, &'static str) {
    match category {
        'A' => (PALETTE[2], "dist < d/2"),
        'B' => (PALETTE[0], "d/2 < dist < d"),
        'C' => (PALETTE[1], "dist > d"),
        _ => (PALETTE[6], "other"),
    }
}

/// Draws the goals into the PNG at `path`.
///
/// Each goal is a dot coloured by category whose area grows with its landing
/// error; the circles of radius `d_m / 2` and `d_m` around the base (origin) that
/// separate the categories are drawn. Axes are in metres with equal scale. The
/// legend gives per category the number of goals and the mean and max error.
///
/// Refuses no goals, a non-finite coordinate, a negative or non-finite error, or
/// a `d_m` that is not positive and finite.
pub fn goals_figure(path: &Path, goals: &[GoalPoint], d_m: f64) -> Result<()> {
    write_figure(path, |root| draw(root, goals, d_m))
}

fn draw(root: &Area<'_>, goals: &[GoalPoint], d: f64) -> DrawResult<()> {
    check_finite(&"the characteristic dimension d", d)?;
    if !(d.is_finite() && d > 0.0) {
        return Err(
            format!("the characteristic dimension d = {d} m is not a positive number").into(),
        );
    }
    if goals.is_empty() {
        return Err("there are no goals".into());
    }
    for (i, g) in goals.iter().enumerate() {
        check_finite(&format_args!("goal {i} x"), g.x)?;
        check_finite(&format_args!("goal {i} y"), g.y)?;
        check_finite(&format_args!("goal {i} error"), g.error_mm)?;
        if g.error_mm < 0.0 {
            return Err(format!("goal {i} error is {} mm, below zero", g.error_mm).into());
        }
    }

    let area = titled(
        root,
        "Goals by distance category and open-loop landing error",
    )?;
    let (width, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(width - 330);

    let circle = [(-d, -d), (d, d)];
    let all = goals.iter().map(|g| (g.x, g.y)).chain(circle);
    let [x0, x1, y0, y1] = bounding_box(all).expect("non-empty");
    let (x0, x1) = padded(x0, x1, 0.05);
    let (y0, y1) = padded(y0, y1, 0.05);
    let mut chart = ground_plane_chart(&plot_area, [x0, x1, y0, y1])?;

    for radius in [d / 2.0, d] {
        let ring = (0..=240).map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 240.0;
            (radius * a.cos(), radius * a.sin())
        });
        chart.draw_series(std::iter::once(DashedPathElement::new(
            ring,
            8,
            6,
            RING.stroke_width(2),
        )))?;
    }

    let max_error = goals.iter().map(|g| g.error_mm).fold(0.0, f64::max);
    let radius = |e: f64| -> u32 {
        let t = if max_error > 0.0 {
            (e / max_error).sqrt()
        } else {
            0.0
        };
        (MIN_RADIUS + (MAX_RADIUS - MIN_RADIUS) * t).round() as u32
    };
    // Largest errors first, so that small dots stay visible on top.
    let mut order: Vec<&GoalPoint> = goals.iter().collect();
    order.sort_by(|a, b| b.error_mm.total_cmp(&a.error_mm));
    chart.draw_series(order.iter().map(|g| {
        let (color, _) = category_style(g.category);
        let r = radius(g.error_mm);
        EmptyElement::at((g.x, g.y))
            + Circle::new((0, 0), r, color.mix(0.55).filled())
            + Circle::new((0, 0), r, color.stroke_width(1))
    }))?;
    chart.draw_series(std::iter::once(
        EmptyElement::at((0.0, 0.0))
            + PathElement::new(vec![(-10, 0), (10, 0)], BLACK.stroke_width(3))
            + PathElement::new(vec![(0, -10), (0, 10)], BLACK.stroke_width(3)),
    ))?;

    // Per category (in the order A, B, C, then any other): count, mean and max error.
    let mut categories: Vec<char> = goals.iter().map(|g| g.category).collect();
    categories.sort_unstable();
    categories.dedup();
    let mut entries = Vec::new();
    for c in categories {
        let errors: Vec<f64> = goals
            .iter()
            .filter(|g| g.category == c)
            .map(|g| g.error_mm)
            .collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let max = errors.iter().copied().fold(0.0, f64::max);
        let (color, description) = category_style(c);
        let name = if description == "other" {
            format!("category {c}")
        } else {
            format!("{c}: {description}")
        };
        entries.push(Some(
            Entry::new(Mark::Disc(color, 8), name)
                .detail(count(errors.len(), "goal"))
                .detail(format!("mean {} mm, max {} mm", short(mean), short(max))),
        ));
    }
    entries.push(None);
    entries.push(Some(
        Entry::new(
            Mark::Ring(RING),
            format!("d/2 = {:.3} m, d = {d:.3} m", d / 2.0),
        )
        .detail("distance from base"),
    ));
    entries.push(Some(Entry::new(Mark::Plus(BLACK), "arm base (origin)")));
    entries.push(None);
    let mut sorted: Vec<f64> = goals.iter().map(|g| g.error_mm).collect();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    entries.push(Some(
        Entry::new(
            Mark::Disc(PALETTE[6], radius(max_error)),
            format!("max error {} mm", short(max_error)),
        )
        .detail("dot area grows with error"),
    ));
    if max_error > median {
        entries.push(Some(Entry::new(
            Mark::Disc(PALETTE[6], radius(median)),
            format!("median error {} mm", short(median)),
        )));
    }
    draw_side_legend(&legend_area, (10, 60), &entries)?;
    Ok(())
}
