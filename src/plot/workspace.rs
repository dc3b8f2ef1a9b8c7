//! The workspace on the ground: where thrown objects land and where the arm
//! itself reaches (paper, Figure 3c).

use super::*;

const LANDING: RGBColor = PALETTE[0];
const REACH: RGBColor = PALETTE[1];
const SQUARE: RGBColor = RGBColor(40, 40, 40);

/// Draws the ground-plane workspace into the PNG at `path`.
///
/// `landings` are the objects' landing points `[x, y]` in metres (one per throw,
/// tens of thousands are fine), `arm_reach` the arm tip's ground projection at the
/// end of each throw. The square of half-side `d_m` centred on the base (at the
/// origin) is outlined. Axes are in metres with equal scale on x and y.
///
/// Refuses a non-finite coordinate, a `d_m` that is not positive and finite, or
/// no points at all.
pub fn workspace_figure(
    path: &Path,
    landings: &[[f64; 2]],
    arm_reach: &[[f64; 2]],
    d_m: f64,
) -> Result<()> {
    write_figure(path, |root| draw(root, landings, arm_reach, d_m))
}

fn draw(root: &Area<'_>, landings: &[[f64; 2]], reach: &[[f64; 2]], d: f64) -> DrawResult<()> {
    check_finite(&"the half-side d", d)?;
    if !(d.is_finite() && d > 0.0) {
        return Err(format!("the half-side d = {d} m is not a positive number").into());
    }
    if landings.is_empty() && reach.is_empty() {
        return Err("there are no landing points and no arm reach points".into());
    }
    for (i, p) in landings.iter().enumerate() {
        check_finite(&format_args!("landing point {i} x"), p[0])?;
        check_finite(&format_args!("landing point {i} y"), p[1])?;
    }
    for (i, p) in reach.iter().enumerate() {
        check_finite(&format_args!("arm reach point {i} x"), p[0])?;
        check_finite(&format_args!("arm reach point {i} y"), p[1])?;
    }

    let area = titled(root, "Workspace on the ground: throwing vs. arm reach")?;
    let (width, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(width - 330);

    let corners = [(-d, -d), (d, d), (0.0, 0.0)];
    let all = landings.iter().chain(reach).map(|p| (p[0], p[1]));
    let [x0, x1, y0, y1] = bounding_box(all.chain(corners)).expect("non-empty");
    let (x0, x1) = padded(x0, x1, 0.04);
    let (y0, y1) = padded(y0, y1, 0.04);

    let mut chart = ground_plane_chart(&plot_area, [x0, x1, y0, y1])?;

    // Small dots, drawn as 2x2-pixel squares: cheap for tens of thousands.
    let dot = |color: RGBColor, alpha: f64| {
        move |p: &[f64; 2]| {
            EmptyElement::at((p[0], p[1]))
                + Rectangle::new([(-1, -1), (1, 1)], color.mix(alpha).filled())
        }
    };
    let alpha = if landings.len() > 5000 { 0.45 } else { 0.8 };
    chart.draw_series(landings.iter().map(dot(LANDING, alpha)))?;
    chart.draw_series(reach.iter().map(dot(REACH, alpha)))?;

    chart.draw_series(std::iter::once(PathElement::new(
        vec![(-d, -d), (d, -d), (d, d), (-d, d), (-d, -d)],
        SQUARE.stroke_width(2),
    )))?;
    chart.draw_series(std::iter::once(
        EmptyElement::at((0.0, 0.0))
            + PathElement::new(vec![(-10, 0), (10, 0)], BLACK.stroke_width(3))
            + PathElement::new(vec![(0, -10), (0, 10)], BLACK.stroke_width(3)),
    ))?;

    let farthest = |points: &[[f64; 2]]| {
        points
            .iter()
            .map(|p| p[0].hypot(p[1]))
            .fold(0.0f64, f64::max)
    };
    let entries = [
        Some(
            Entry::new(Mark::Dot(LANDING, 6), "object landing points")
                .detail(count(landings.len(), "throw"))
                .detail(format!(
                    "farthest {} m from base",
                    short(farthest(landings))
                )),
        ),
        None,
        Some(
            Entry::new(Mark::Dot(REACH, 6), "arm tip at end of throw")
                .detail(count(reach.len(), "throw"))
                .detail(format!("farthest {} m from base", short(farthest(reach)))),
        ),
        None,
        Some(
            Entry::new(Mark::Frame(SQUARE), "workspace square")
                .detail(format!("half-side d = {d:.3} m")),
        ),
        None,
        Some(Entry::new(Mark::Plus(BLACK), "arm base (origin)")),
    ];
    draw_side_legend(&legend_area, (10, 60), &entries)?;
    Ok(())
}
