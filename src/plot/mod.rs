//! Figures: PNG charts written next to the commands' outputs.
//!
//! Each figure function takes plain data, draws a 1200x900 PNG with the embedded
//! DejaVu Sans font, and writes it to a temporary file beside `path` that is then
//! renamed onto `path`, so a reader never sees a half-written figure. Failures come
//! back as one-line [`Error`]s naming `path`.
//!
//! - [`workspace_figure`]: landing points and arm reach on the ground (paper, Fig. 3c).
//! - [`configuration_errors_figure`]: test error per hyper-parameter set (Fig. 4).
//! - [`goals_figure`]: goals by category, sized by landing error (Fig. 7).
//! - [`histogram_figure`]: distribution of values with median and max marked.
//! - [`series_figure`] / [`log_series_figure`]: line charts (losses, tip speed).

mod configurations;
mod goals;
mod histogram;
mod series;
mod workspace;

pub use configurations::{configuration_errors_figure, ConfigurationError};
pub use goals::{goals_figure, GoalPoint};
pub use histogram::histogram_figure;
pub use series::{log_series_figure, series_figure, Series};
pub use workspace::workspace_figure;

use crate::error::{Error, Result};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::OnceLock;

/// Width and height in pixels of every figure.
pub const FIGURE_SIZE: (u32, u32) = (1200, 900);

/// The font family name the figures use (registered from the embedded font).
const FONT: &str = "sans-serif";
/// Font sizes in pixels.
const TITLE_PX: u32 = 30;
const AXIS_DESC_PX: u32 = 24;
const TICK_PX: u32 = 20;
const LEGEND_PX: u32 = 20;

/// DejaVu Sans, embedded so that figures need no system fonts.
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// A colour-blind-safe palette (Okabe–Ito), used in order for series.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 120, 120), // grey
];

type DrawResult<T> = std::result::Result<T, Box<dyn std::error::Error>>;
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Registers the embedded font once per process.
fn register_font() -> DrawResult<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded font DejaVuSans.ttf cannot be read".into())
    }
}

/// Draws a figure into `path`: checks the path, renders with `draw` into a
/// temporary PNG beside it, then renames that onto `path`.
///
/// `draw` gets the white root area; anything it refuses or fails with
/// becomes "cannot draw figure PATH: CAUSE".
fn write_figure(path: &Path, draw: impl FnOnce(&Area<'_>) -> DrawResult<()>) -> Result<()> {
    let fail = |cause: &dyn std::fmt::Display| {
        Error::new(format!("cannot draw figure {}: {cause}", path.display()))
    };
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(fail(&"the file name must end in .png"));
    }
    // The encoder picks the format from the extension: the temporary file ends in .png.
    crate::files::write_by_path(path, ".png", |tmp| {
        render(tmp, draw).map_err(|cause| fail(&cause))
    })
}

/// Renders into `tmp`; the backend is dropped (and so done with the file) on return.
fn render(tmp: &Path, draw: impl FnOnce(&Area<'_>) -> DrawResult<()>) -> DrawResult<()> {
    register_font()?;
    let root = BitMapBackend::new(tmp, FIGURE_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    draw(&root)?;
    root.present()?;
    Ok(())
}

/// Draws `title` centred in a band at the top of `root` and returns the area below.
fn titled<'a>(root: &Area<'a>, title: &str) -> DrawResult<Area<'a>> {
    let (band, rest) = root.split_vertically(TITLE_PX + 34);
    let (w, h) = band.dim_in_pixel();
    let style = (FONT, TITLE_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    band.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, h as i32 / 2 + 4),
        style,
    ))?;
    Ok(rest)
}

/// The largest magnitude of a coordinate: beyond it axis spans stop being
/// representable and the axis code would not finish.
const MAX_MAGNITUDE: f64 = 1e15;

/// Refuses a non-finite number or one beyond [`MAX_MAGNITUDE`]; `what` names
/// it, e.g. "landing point 3 x".
fn check_finite(what: &dyn std::fmt::Display, value: f64) -> DrawResult<()> {
    if !value.is_finite() {
        Err(format!("{what} is {value}, not a finite number").into())
    } else if value.abs() > MAX_MAGNITUDE {
        Err(format!("{what} is {value:e}, too large to draw (limit {MAX_MAGNITUDE:e})").into())
    } else {
        Ok(())
    }
}

/// A closed interval grown by `pad` of its width on each side, and widened to a
/// sensible span when it is empty (all values equal).
fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let (lo, hi) = if hi - lo > 1e-12 * (lo.abs().max(hi.abs()).max(1e-300)) {
        (lo, hi)
    } else {
        let half = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - half, hi + half)
    };
    let span = hi - lo;
    (lo - pad * span, hi + pad * span)
}

/// Bounds `[xmin, xmax, ymin, ymax]` grown so that one metre spans as many pixels
/// on x as on y in a plotting area of `width` x `height` pixels.
fn equal_aspect(bounds: [f64; 4], width: u32, height: u32) -> [f64; 4] {
    let [x0, x1, y0, y1] = bounds;
    let (w, h) = (f64::from(width.max(1)), f64::from(height.max(1)));
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    // Metres per pixel: the larger of the two wins, the other axis is widened.
    let scale = ((x1 - x0) / w).max((y1 - y0) / h);
    let (hx, hy) = (scale * w / 2.0, scale * h / 2.0);
    [cx - hx, cx + hx, cy - hy, cy + hy]
}

/// A chart of the ground plane in metres over `bounds` `[xmin, xmax, ymin, ymax]`, widened to
/// equal aspect, with its grid and x/y axes drawn (the workspace and goals figures).
fn ground_plane_chart<'a, 'b>(
    area: &'a Area<'b>,
    bounds: [f64; 4],
) -> DrawResult<ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
    let builder = |range: [f64; 4]| {
        ChartBuilder::on(area)
            .margin(20)
            .margin_right(10)
            .x_label_area_size(70)
            .y_label_area_size(90)
            .build_cartesian_2d(range[0]..range[1], range[2]..range[3])
    };
    let (pw, ph) = builder(bounds)?.plotting_area().dim_in_pixel();
    let mut chart = builder(equal_aspect(bounds, pw, ph))?;
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style(tick_style())
        .axis_desc_style(axis_style())
        .bold_line_style(grid_bold())
        .light_line_style(grid_light())
        .x_label_formatter(&|v| format!("{v:.1}"))
        .y_label_formatter(&|v| format!("{v:.1}"))
        .draw()?;
    Ok(chart)
}

/// The bounding box `[xmin, xmax, ymin, ymax]` of the points.
fn bounding_box(points: impl Iterator<Item = (f64, f64)>) -> Option<[f64; 4]> {
    points.fold(None, |acc, (x, y)| {
        Some(match acc {
            None => [x, x, y, y],
            Some([x0, x1, y0, y1]) => [x0.min(x), x1.max(x), y0.min(y), y1.max(y)],
        })
    })
}

/// A number with three significant digits and no trailing zeros, for labels.
fn short(value: f64) -> String {
    let a = value.abs();
    if a == 0.0 {
        "0".to_string()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{value:.2e}")
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        trim_zeros(format!("{value:.decimals$}"))
    }
}

/// "1 goal", "2 goals".
fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// "1.500" -> "1.5", "2.000" -> "2", "300" stays.
fn trim_zeros(text: String) -> String {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// A tick label: at most four significant digits, no trailing zeros.
fn tick(value: f64) -> String {
    let a = value.abs();
    if a < 1e-12 {
        return "0".to_string();
    }
    if !(1e-4..1e6).contains(&a) {
        let text = format!("{value:.2e}");
        // "1.50e-5" -> "1.5e-5", "2.00e7" -> "2e7".
        return match text.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => text,
        };
    }
    let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
    trim_zeros(format!("{value:.decimals$}"))
}

/// The text style of tick labels.
fn tick_style() -> TextStyle<'static> {
    (FONT, TICK_PX).into_font().color(&BLACK)
}

/// The text style of axis descriptions.
fn axis_style() -> TextStyle<'static> {
    (FONT, AXIS_DESC_PX).into_font().color(&BLACK)
}

/// The text style of legend entries.
fn legend_style() -> TextStyle<'static> {
    (FONT, LEGEND_PX).into_font().color(&BLACK)
}

/// Grid line colours: bold (at labels) and light (between).
fn grid_bold() -> ShapeStyle {
    BLACK.mix(0.15).into()
}
fn grid_light() -> ShapeStyle {
    BLACK.mix(0.035).into()
}

/// The symbol in front of a legend entry.
#[derive(Clone, Copy)]
enum Mark {
    /// A filled dot of the given radius.
    Dot(RGBColor, u32),
    /// A filled dot of the given radius with a darker outline.
    Disc(RGBColor, u32),
    /// A circle outline.
    Ring(RGBColor),
    /// A square outline.
    Frame(RGBColor),
    /// A thick cross.
    Plus(RGBColor),
    /// A filled bar with the given opacity.
    Bar(RGBColor, f64),
}

/// One legend entry: a mark, a line of text, and grey detail lines below it.
struct Entry {
    mark: Mark,
    text: String,
    details: Vec<String>,
}

impl Entry {
    fn new(mark: Mark, text: impl Into<String>) -> Self {
        Entry {
            mark,
            text: text.into(),
            details: Vec::new(),
        }
    }

    fn detail(mut self, detail: impl Into<String>) -> Self {
        self.details.push(detail.into());
        self
    }
}

/// Draws `entries` top-down from `(x, y)` in `area`'s pixel coordinates; a
/// `None` entry leaves a gap.
fn draw_side_legend(
    area: &Area<'_>,
    (x, y): (i32, i32),
    entries: &[Option<Entry>],
) -> DrawResult<()> {
    let line = LEGEND_PX as i32 + 8;
    let detail_style = (FONT, LEGEND_PX - 2)
        .into_font()
        .color(&RGBColor(90, 90, 90));
    let mut y = y;
    for entry in entries {
        let Some(entry) = entry else {
            y += line / 2;
            continue;
        };
        let c = (x + 12, y + line / 2);
        match entry.mark {
            Mark::Dot(color, r) => area.draw(&Circle::new(c, r, color.filled()))?,
            Mark::Disc(color, r) => {
                area.draw(&Circle::new(c, r, color.mix(0.6).filled()))?;
                area.draw(&Circle::new(c, r, color.stroke_width(1)))?;
            }
            Mark::Ring(color) => area.draw(&Circle::new(c, 9, color.stroke_width(2)))?,
            Mark::Frame(color) => area.draw(&Rectangle::new(
                [(c.0 - 9, c.1 - 9), (c.0 + 9, c.1 + 9)],
                color.stroke_width(2),
            ))?,
            Mark::Plus(color) => {
                let s = color.stroke_width(3);
                area.draw(&PathElement::new(vec![(c.0 - 9, c.1), (c.0 + 9, c.1)], s))?;
                area.draw(&PathElement::new(vec![(c.0, c.1 - 9), (c.0, c.1 + 9)], s))?;
            }
            Mark::Bar(color, alpha) => area.draw(&Rectangle::new(
                [(c.0 - 11, c.1 - 9), (c.0 + 11, c.1 + 9)],
                color.mix(alpha).filled(),
            ))?,
        }
        let text_pos = Pos::new(HPos::Left, VPos::Center);
        area.draw(&Text::new(
            entry.text.clone(),
            (x + 34, y + line / 2),
            legend_style().pos(text_pos),
        ))?;
        y += line;
        for detail in &entry.details {
            area.draw(&Text::new(
                detail.clone(),
                (x + 34, y + line / 2 - 4),
                detail_style.clone().pos(text_pos),
            ))?;
            y += line;
        }
        y += 6;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_widens_an_empty_interval() {
        let (lo, hi) = padded(2.0, 2.0, 0.0);
        assert!(lo < 2.0 && hi > 2.0);
        let (lo, hi) = padded(0.0, 0.0, 0.05);
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = padded(0.0, 10.0, 0.1);
        assert_eq!((lo, hi), (-1.0, 11.0));
    }

    #[test]
    fn equal_aspect_gives_equal_metres_per_pixel() {
        let [x0, x1, y0, y1] = equal_aspect([-1.0, 1.0, -3.0, 3.0], 1000, 500);
        assert!(((x1 - x0) / 1000.0 - (y1 - y0) / 500.0).abs() < 1e-12);
        assert!(x0 <= -1.0 && x1 >= 1.0 && y0 <= -3.0 && y1 >= 3.0);
    }

    #[test]
    fn a_figure_is_drawn_beside_itself_and_only_the_figure_remains() {
        // The encoder picks the format from the temporary file's extension: a wrong one fails.
        let dir = std::env::temp_dir().join(format!("elastoss-plot-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let figure = dir.join("fig.png");
        write_figure(&figure, |_| Ok(())).unwrap();
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["fig.png"]);
        assert!(std::fs::read(&figure).unwrap().starts_with(b"\x89PNG"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short(0.0), "0");
        assert_eq!(short(1.256), "1.26");
        assert_eq!(short(10.47), "10.5");
        assert_eq!(short(0.4912), "0.491");
        assert_eq!(short(3.0), "3");
        assert_eq!(short(1.8), "1.8");
        assert_eq!(short(331.27), "331");
        assert_eq!(short(0.999_9), "1");
        assert_eq!(short(123456.0), "1.23e5");
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(0.5), "0.5");
        assert_eq!(tick(0.30000000000000004), "0.3");
        assert_eq!(tick(-1.25), "-1.25");
        assert_eq!(tick(0.02), "0.02");
        assert_eq!(tick(1500.0), "1500");
        assert_eq!(tick(1.5e-5), "1.5e-5");
        assert_eq!(tick(2e7), "2e7");
    }
}
