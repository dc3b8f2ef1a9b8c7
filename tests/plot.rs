//! The figures: each writes a whole PNG at its path (and nothing else), refuses
//! what it cannot draw with a message naming the path, and copes with degenerate
//! data.

use elastoss::plot::*;
use std::path::{Path, PathBuf};

/// A fresh, empty directory for one test, removed on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("elastoss-plot-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }

    /// The names of the files in the directory, sorted.
    fn files(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Asserts that `path` is a PNG of the figure size with real content, and that
/// it is the only file in `scratch` (no temporary file left behind).
fn assert_png(scratch: &Scratch, path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "PNG signature of {}",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), FIGURE_SIZE);
    assert!(
        bytes.len() > 20_000,
        "{} is only {} bytes",
        path.display(),
        bytes.len()
    );
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert_eq!(scratch.files(), vec![name], "files beside the figure");
}

/// Asserts that `result` failed with a one-line message naming `path` and
/// containing `cause`, and that nothing was left in `scratch`.
fn assert_refused(scratch: &Scratch, path: &Path, result: elastoss::Result<()>, cause: &str) {
    let err = result.expect_err("should be refused");
    let message = err.message();
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(message.contains(cause), "{message} lacks {cause:?}");
    assert!(!message.contains('\n'), "{message}");
    assert!(
        scratch.files().is_empty(),
        "left behind: {:?}",
        scratch.files()
    );
}

/// A deterministic pseudo-random number in [0, 1).
fn rng(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

const D: f64 = 1.256;

fn full_workspace() -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let levels = [0.5, 0.3, 0.1, -0.1, -0.3, -0.5];
    let mut landings = Vec::new();
    let mut reach = Vec::new();
    for i in 0..6usize.pow(6) {
        let t: Vec<f64> = (0..6).map(|k| levels[(i / 6usize.pow(k)) % 6]).collect();
        let tx = t[0] + 0.5 * t[1] + 0.25 * t[2];
        let ty = t[3] + 0.5 * t[4] + 0.25 * t[5];
        landings.push([1.45 * tx, 1.45 * ty]);
        reach.push([0.75 * (1.3 * tx).tanh(), 0.75 * (1.3 * ty).tanh()]);
    }
    (landings, reach)
}

fn goals(n: usize) -> Vec<GoalPoint> {
    let mut seed = 7;
    (0..n)
        .map(|_| {
            let x = (2.0 * rng(&mut seed) - 1.0) * D;
            let y = (2.0 * rng(&mut seed) - 1.0) * D;
            let r = x.hypot(y);
            let category = if r < D / 2.0 {
                'A'
            } else if r < D {
                'B'
            } else {
                'C'
            };
            GoalPoint {
                x,
                y,
                category,
                error_mm: 10.0 * rng(&mut seed) * r,
            }
        })
        .collect()
}

fn configurations() -> Vec<ConfigurationError> {
    let mut rows = Vec::new();
    for units in [64, 128] {
        for act in ["relu", "tanh", "sigmoid"] {
            for norm in ["zscore", "rescaling"] {
                let mean = 1.0 + rows.len() as f64 * 0.7;
                rows.push(ConfigurationError {
                    label: format!("{units} {act} {norm}"),
                    mean_mm: mean,
                    max_mm: 8.0 * mean,
                });
            }
        }
    }
    rows
}

fn losses() -> Vec<Series> {
    let curve = |scale: f64| -> Vec<(f64, f64)> {
        (0..300)
            .map(|e| (f64::from(e), 0.02 + scale * (-f64::from(e) / 40.0).exp()))
            .collect()
    };
    vec![
        Series {
            label: "training loss".into(),
            points: curve(1.0),
        },
        Series {
            label: "validation loss".into(),
            points: curve(1.2),
        },
    ]
}

#[test]
fn workspace_figure_draws_all_throws_of_the_grid() {
    let scratch = Scratch::new("workspace");
    let path = scratch.path("workspace.png");
    let (landings, reach) = full_workspace();
    let start = std::time::Instant::now();
    workspace_figure(&path, &landings, &reach, D).unwrap();
    assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    assert_png(&scratch, &path);
}

#[test]
fn workspace_figure_copes_with_one_point_or_one_kind() {
    let scratch = Scratch::new("workspace-small");
    let path = scratch.path("w.png");
    workspace_figure(&path, &[[0.0, 0.0]], &[], D).unwrap();
    assert_png(&scratch, &path);
    workspace_figure(&path, &[], &[[0.3, 0.3], [0.3, 0.3]], D).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn workspace_figure_refuses_what_it_cannot_draw() {
    let scratch = Scratch::new("workspace-refused");
    let path = scratch.path("w.png");
    assert_refused(
        &scratch,
        &path,
        workspace_figure(&path, &[], &[], D),
        "no landing points",
    );
    let r = workspace_figure(&path, &[[0.0, 0.0]], &[], 0.0);
    assert_refused(&scratch, &path, r, "half-side");
    let r = workspace_figure(&path, &[[0.0, f64::NAN]], &[], D);
    assert_refused(&scratch, &path, r, "landing point 0 y");
    let r = workspace_figure(&path, &[[0.0, 0.0]], &[[f64::INFINITY, 0.0]], D);
    assert_refused(&scratch, &path, r, "arm reach point 0 x");
}

#[test]
fn configuration_errors_figure_draws_twelve_configurations() {
    let scratch = Scratch::new("configurations");
    let path = scratch.path("configurations.png");
    configuration_errors_figure(&path, &configurations()).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn configuration_errors_figure_copes_with_zero_errors_and_long_labels() {
    let scratch = Scratch::new("configurations-degenerate");
    let path = scratch.path("c.png");
    let rows = vec![
        ConfigurationError {
            label: "a label far longer than any configuration name would be".into(),
            mean_mm: 0.0,
            max_mm: 0.0,
        },
        ConfigurationError {
            label: "same".into(),
            mean_mm: 0.0,
            max_mm: 0.0,
        },
    ];
    configuration_errors_figure(&path, &rows).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn configuration_errors_figure_refuses_what_it_cannot_draw() {
    let scratch = Scratch::new("configurations-refused");
    let path = scratch.path("c.png");
    let r = configuration_errors_figure(&path, &[]);
    assert_refused(&scratch, &path, r, "no configurations");
    let mut rows = configurations();
    rows[3].max_mm = f64::NAN;
    let r = configuration_errors_figure(&path, &rows);
    assert_refused(&scratch, &path, r, "configuration 3 max error");
    rows[3].max_mm = -1.0;
    let r = configuration_errors_figure(&path, &rows);
    assert_refused(&scratch, &path, r, "below zero");
}

#[test]
fn goals_figure_draws_a_batch_of_throws() {
    let scratch = Scratch::new("goals");
    let path = scratch.path("goals.png");
    goals_figure(&path, &goals(1502), D).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn goals_figure_copes_with_one_goal_zero_error_and_odd_categories() {
    let scratch = Scratch::new("goals-degenerate");
    let path = scratch.path("g.png");
    let one = GoalPoint {
        x: 0.2,
        y: 0.1,
        category: 'A',
        error_mm: 0.0,
    };
    goals_figure(&path, std::slice::from_ref(&one), D).unwrap();
    assert_png(&scratch, &path);
    let odd = GoalPoint {
        category: 'Z',
        error_mm: 2.0,
        ..one.clone()
    };
    goals_figure(&path, &[one, odd], D).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn goals_figure_refuses_what_it_cannot_draw() {
    let scratch = Scratch::new("goals-refused");
    let path = scratch.path("g.png");
    assert_refused(&scratch, &path, goals_figure(&path, &[], D), "no goals");
    let mut g = goals(10);
    let r = goals_figure(&path, &g, f64::NAN);
    assert_refused(&scratch, &path, r, "characteristic dimension");
    g[4].error_mm = -0.5;
    assert_refused(&scratch, &path, goals_figure(&path, &g, D), "goal 4 error");
}

#[test]
fn histogram_figure_draws_errors_and_times() {
    let scratch = Scratch::new("histogram");
    let mut seed = 3;
    let errors: Vec<f64> = (0..1502).map(|_| -rng(&mut seed).max(1e-9).ln()).collect();
    let path = scratch.path("errors.png");
    histogram_figure(&path, "Landing error", "landing error [mm]", &errors, 40).unwrap();
    assert_png(&scratch, &path);
    std::fs::remove_file(&path).unwrap();
    let times: Vec<f64> = (0..1502).map(|_| 50.0 + 100.0 * rng(&mut seed)).collect();
    let path = scratch.path("times.png");
    histogram_figure(&path, "Solve time", "solve time [ms]", &times, 30).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn histogram_figure_copes_with_equal_values_and_odd_bins() {
    let scratch = Scratch::new("histogram-degenerate");
    let path = scratch.path("h.png");
    for values in [vec![3.0; 10], vec![0.0; 4], vec![-2.0], vec![-1.0, 1.0]] {
        histogram_figure(&path, "equal", "value", &values, 20).unwrap();
        assert_png(&scratch, &path);
    }
    histogram_figure(&path, "one bin", "value", &[1.0, 2.0, 3.0], 1).unwrap();
    histogram_figure(&path, "many bins", "value", &[1.0, 2.0, 3.0], 5000).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn histogram_figure_refuses_what_it_cannot_draw() {
    let scratch = Scratch::new("histogram-refused");
    let path = scratch.path("h.png");
    let r = histogram_figure(&path, "t", "x", &[], 10);
    assert_refused(&scratch, &path, r, "no values");
    let r = histogram_figure(&path, "t", "x", &[1.0], 0);
    assert_refused(&scratch, &path, r, "bins");
    let r = histogram_figure(&path, "t", "x", &[1.0, f64::NAN], 10);
    assert_refused(&scratch, &path, r, "value 1");
}

#[test]
fn series_figures_draw_losses_on_linear_and_log_axes() {
    let scratch = Scratch::new("series");
    let path = scratch.path("loss.png");
    series_figure(&path, "Training", "epoch", "MSE loss", &losses()).unwrap();
    assert_png(&scratch, &path);
    log_series_figure(&path, "Training", "epoch", "MSE loss", &losses()).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn series_figure_copes_with_flat_single_point_and_empty_series() {
    let scratch = Scratch::new("series-degenerate");
    let path = scratch.path("s.png");
    let flat = Series {
        label: "flat".into(),
        points: vec![(1.0, 2.0), (1.0, 2.0)],
    };
    let empty = Series {
        label: "empty".into(),
        points: vec![],
    };
    series_figure(&path, "flat", "x", "y", &[flat.clone(), empty.clone()]).unwrap();
    assert_png(&scratch, &path);
    log_series_figure(&path, "flat", "x", "y", &[flat, empty]).unwrap();
    assert_png(&scratch, &path);
    let zero = Series {
        label: "zero".into(),
        points: vec![(0.0, 0.0)],
    };
    series_figure(&path, "zero", "x", "y", &[zero]).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn series_figures_refuse_what_they_cannot_draw() {
    let scratch = Scratch::new("series-refused");
    let path = scratch.path("s.png");
    let r = series_figure(&path, "t", "x", "y", &[]);
    assert_refused(&scratch, &path, r, "no points");
    let bad = Series {
        label: "loss".into(),
        points: vec![(0.0, 1.0), (1.0, f64::NAN)],
    };
    let r = series_figure(&path, "t", "x", "y", &[bad]);
    assert_refused(&scratch, &path, r, "series \"loss\" point 1 y");
    let zero = Series {
        label: "loss".into(),
        points: vec![(0.0, 1.0), (1.0, 0.0)],
    };
    let r = log_series_figure(&path, "t", "x", "y", &[zero]);
    assert_refused(&scratch, &path, r, "logarithmic");
}

#[test]
fn a_figure_in_a_missing_directory_fails_naming_the_path() {
    let scratch = Scratch::new("missing-dir");
    let path = scratch.path("no/such/dir/fig.png");
    let r = histogram_figure(&path, "t", "x", &[1.0, 2.0], 4);
    assert_refused(&scratch, &path, r, "cannot write");
    let r = workspace_figure(&path, &[[0.0, 0.0]], &[], D);
    assert_refused(&scratch, &path, r, "No such file or directory");
}

#[test]
fn a_figure_path_must_end_in_png() {
    let scratch = Scratch::new("extension");
    let path = scratch.path("fig.jpg");
    let r = histogram_figure(&path, "t", "x", &[1.0, 2.0], 4);
    assert_refused(&scratch, &path, r, ".png");
    let path = scratch.path("FIG.PNG");
    histogram_figure(&path, "t", "x", &[1.0, 2.0], 4).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn a_figure_replaces_an_existing_file() {
    let scratch = Scratch::new("replace");
    let path = scratch.path("fig.png");
    std::fs::write(&path, b"old").unwrap();
    histogram_figure(&path, "t", "x", &[1.0, 2.0, 2.5], 4).unwrap();
    assert_png(&scratch, &path);
}

#[test]
fn figures_can_be_drawn_from_several_threads() {
    let scratch = Scratch::new("threads");
    std::thread::scope(|s| {
        for k in 0..2 {
            let path = scratch.path(&format!("t{k}.png"));
            s.spawn(move || series_figure(&path, "t", "x", "y", &losses()).unwrap());
        }
    });
    assert_eq!(scratch.files(), vec!["t0.png", "t1.png"]);
}

#[test]
fn huge_numbers_are_refused_rather_than_hanging_the_axis_code() {
    let scratch = Scratch::new("huge");
    let path = scratch.path("h.png");
    let r = histogram_figure(&path, "t", "x", &[-1e308, 1e308], 3);
    assert_refused(&scratch, &path, r, "too large to draw");
    let wide = Series {
        label: "w".into(),
        points: vec![(0.0, -1e300), (1.0, 1e300)],
    };
    let r = series_figure(&path, "t", "x", "y", &[wide]);
    assert_refused(&scratch, &path, r, "too large to draw");
    let r = workspace_figure(&path, &[[0.0, 0.0]], &[], 1e300);
    assert_refused(&scratch, &path, r, "half-side d");
    let r = histogram_figure(&path, "t", "x", &[1.0], 1_000_000_000);
    assert_refused(&scratch, &path, r, "number of bins");
}

#[test]
fn tiny_spans_and_many_decades_still_draw() {
    let scratch = Scratch::new("tiny");
    let path = scratch.path("t.png");
    histogram_figure(&path, "t", "x", &[1.0, 1.0 + 1e-15], 7).unwrap();
    assert_png(&scratch, &path);
    let tiny = Series {
        label: "tiny".into(),
        points: vec![(0.0, 1e-300), (1.0, 1.1e-300)],
    };
    series_figure(&path, "t", "x", "y", std::slice::from_ref(&tiny)).unwrap();
    assert_png(&scratch, &path);
    let decades = Series {
        label: "decades".into(),
        points: vec![(0.0, 1e-300), (1.0, 1e14)],
    };
    log_series_figure(&path, "t", "x", "y", &[tiny, decades]).unwrap();
    assert_png(&scratch, &path);
}
