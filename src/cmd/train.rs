//! `elastoss train`: the direct model (tau -> landing), the paper's sweep, an ensemble, or the
//! amortised inverse (goal -> tau).

use super::args::{ForceArg, JsonArg, ModelArg, NetworkArgs, ScenarioArg};
use super::failure::{Failure, Fields, Outcome};
use super::{output, parse};
use elastoss::dataset::Dataset;
use elastoss::files::{check_output, Product};
use elastoss::model::{self, InverseRows, TrainConfig};
use std::path::PathBuf;

/// Which training rows the inverse learns from.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowsArg {
    /// Per ground cell (--cell-m), the training row of least effort (smallest ||tau||)
    Canonical,
    /// Every training row
    All,
}

/// Train a network on a dataset: the direct model (default), the paper's sweep, or with
/// --inverse the amortised inverse
///
/// The direct model maps the actuation to the landing point; --sweep runs the paper's 12
/// configurations and keeps the best (writing M.sweep.json and M.sweep.png); --members K
/// trains K networks from other starts and averages them into one. --inverse trains the
/// goal -> tau network on the same data and split, measured through the direct --model.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The dataset
    #[arg(long, value_name = "D.csv")]
    pub data: PathBuf,
    /// The model file to write
    #[arg(long, value_name = "M.json")]
    pub out: PathBuf,
    #[command(flatten)]
    pub network: NetworkArgs,
    #[arg(long, value_name = "K", default_value_t = TrainConfig::default().members,
          value_parser = parse::number::<usize>, conflicts_with = "inverse",
          help = format!("Networks trained from other starts and averaged into one (an ensemble; \
                          at most {})", model::MAX_MEMBERS))]
    pub members: usize,
    /// Run the paper's 12 configurations (64/128 units x 3 activations x 2 normalisations) and
    /// keep the best; the network flags other than these set the rest
    #[arg(long, conflicts_with = "inverse")]
    pub sweep: bool,
    /// Also write the train/test split (row indices) used, to compare other trainers on it
    #[arg(long, value_name = "SPLIT.json")]
    pub split_out: Option<PathBuf>,
    /// Train the amortised inverse (goal -> tau) instead of the direct model
    #[arg(long, conflicts_with = "release")]
    pub inverse: bool,
    /// Train the release model (actuation -> release position and velocity) instead of the
    /// direct model: with the exact flight from it, the solver reaches targets at any height,
    /// boxes, walls to clear and moving targets. Save it as release.json beside the model
    #[arg(long, conflicts_with = "sweep")]
    pub release: bool,
    /// With --inverse: the direct model its held-out miss is measured through [default: the
    /// shipped model]
    #[arg(long, value_name = "M.json", requires = "inverse")]
    pub model: Option<PathBuf>,
    /// With --inverse: the scenario (its tau bound clamps the outputs): a file, or `paper`
    /// [default: paper]
    #[arg(long, value_name = "F", requires = "inverse")]
    pub scenario: Option<String>,
    /// With --inverse: which training rows it learns from
    #[arg(long, value_enum, default_value_t = RowsArg::Canonical, requires = "inverse")]
    pub rows: RowsArg,
    /// With --inverse --rows canonical: the ground cell side, in metres
    #[arg(long, value_name = "M", requires = "inverse", value_parser = parse::positive)]
    pub cell_m: Option<f64>,
    #[command(flatten)]
    pub force: ForceArg,
    #[command(flatten)]
    pub output: JsonArg,
}

pub const FIELDS: Fields = NetworkArgs::FIELDS;

pub fn run(args: Args) -> Outcome {
    // The model never replaces what it is trained from, nor (without --force) another model.
    let sidecar = elastoss::dataset::sidecar_path(&args.data);
    let mut inputs = vec![args.data.as_path(), sidecar.as_path()];
    inputs.extend(args.model.as_deref());
    args.force.check(&args.out, &inputs, "--out")?;
    if let Some(split) = &args.split_out {
        args.force.check(split, &inputs, "--split-out")?;
    }
    let (sweep_table, sweep_figure) = (
        args.out.with_extension("sweep.json"),
        args.out.with_extension("sweep.png"),
    );
    if args.sweep {
        // The sweep's table and figure are quick to make again: replaced, never an input.
        for path in [&sweep_table, &sweep_figure] {
            check_output(path, &inputs, Product::Quick, false)
                .map_err(|e| Failure::usage("--out", e))?;
        }
    }
    let data = Dataset::load(&args.data)?;
    let config = TrainConfig {
        members: args.members,
        ..args.network.config()
    };
    if let Some(path) = &args.split_out {
        // The train/test rows `fit` uses, for comparing other trainers on the same split.
        model::Split::new(data.rows.len(), model::TEST_FRACTION, config.seed)?.save(path)?;
    }
    if args.inverse {
        return train_inverse(&args, &data, &config);
    }
    if args.release {
        return train_release(&args, &data, &config);
    }
    let configs = if args.sweep {
        model::sweep_configurations(&config)
    } else {
        vec![config]
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let sweep = model::run_sweep(
        &data,
        &configs,
        None,
        cores,
        elastoss::interrupt::stop_flag(),
    )?;
    // The model last: once it is there, so are the sweep's table and figure (a run stopped
    // before it is run again whole; one stopped after it is done). A failure on the way (a
    // full disk) removes the table and figure this run added, leaving the previous state.
    let created: Vec<&std::path::Path> = [&sweep_table, &sweep_figure]
        .into_iter()
        .filter(|p| args.sweep && !p.exists())
        .map(PathBuf::as_path)
        .collect();
    let written = (|| {
        if args.sweep {
            let table = serde_json::to_string_pretty(&sweep.results).expect("results serialise");
            elastoss::files::write_atomically(&sweep_table, table.as_bytes())?;
            model::sweep_figure(&sweep_figure, &sweep.results)?;
        }
        sweep.best_model.save(&args.out)
    })();
    if let Err(e) = written {
        for path in created {
            let _ = std::fs::remove_file(path);
        }
        return Err(e.into());
    }
    if args.output.json {
        let json = if args.sweep {
            serde_json::to_value(&sweep.results)
        } else {
            serde_json::to_value(&sweep.results[0])
        };
        return output::json(&json.expect("results serialise"));
    }
    for r in &sweep.results {
        outln!(
            "{:<24} test mean {:.3} mm, max {:.3} mm, {} epochs in {:.1} s",
            r.configuration,
            r.test_mean_mm,
            r.test_max_mm,
            r.epochs,
            r.seconds
        );
    }
    outln!("model written to {}", args.out.display());
    Ok(())
}

/// `train --release`: the actuation -> release state network on the same data and split.
fn train_release(args: &Args, data: &Dataset, config: &TrainConfig) -> Outcome {
    elastoss::interrupt::install_ctrl_c_handler();
    let mut bar = model::EpochBar::new(
        &format!("train release {}", model::label(config)),
        config.members * config.max_epochs,
    );
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let release = model::fit_release(
        data,
        config,
        cores,
        &mut |p| bar.update(p),
        elastoss::interrupt::stop_flag(),
    )?;
    bar.finish();
    let info = release.training.clone().expect("training info");
    release.save(&args.out)?;
    let metrics = release.metrics.expect("test metrics");
    if args.output.json {
        return output::json(&serde_json::json!({
            "configuration": model::label(config),
            "direction": "release",
            "test_mean_mm": metrics.test_mean_mm,
            "test_max_mm": metrics.test_max_mm,
            "epochs": info.epochs,
            "best_epoch": info.best_epoch,
            "seconds": info.seconds,
        }));
    }
    outln!(
        "release {}: test landing error of the flight from the predicted release mean {:.3} mm, max {:.3} mm, {} epochs in {:.1} s",
        model::label(config),
        metrics.test_mean_mm,
        metrics.test_max_mm,
        info.epochs,
        info.seconds
    );
    outln!("release model written to {}", args.out.display());
    Ok(())
}

/// `train --inverse`: the goal -> tau network on the same data and split.
fn train_inverse(args: &Args, data: &Dataset, config: &TrainConfig) -> Outcome {
    let scenario = ScenarioArg {
        scenario: args.scenario.clone().unwrap_or_else(|| "paper".to_string()),
    }
    .load()?;
    let direct = ModelArg {
        model: args.model.clone(),
    }
    .load(&scenario, Some(data))?;
    let rows = match (args.rows, args.cell_m) {
        (RowsArg::All, Some(_)) => {
            return Err(Failure::usage("--cell-m", "only with --rows canonical"));
        }
        (RowsArg::All, None) => InverseRows::All,
        (RowsArg::Canonical, cell_m) => match InverseRows::DEFAULT {
            InverseRows::Canonical { cell_m: default } => InverseRows::Canonical {
                cell_m: cell_m.unwrap_or(default),
            },
            InverseRows::All => InverseRows::All,
        },
    };
    elastoss::interrupt::install_ctrl_c_handler();
    let mut bar = model::EpochBar::new(
        &format!("train inverse {}", model::label(config)),
        config.max_epochs,
    );
    let inverse = model::fit_inverse(
        data,
        model::InverseCheck::Model(&direct),
        scenario.actuation.tau_bound,
        rows,
        config,
        &mut |p| bar.update(p),
        elastoss::interrupt::stop_flag(),
    )?;
    let info = inverse.training.clone().expect("training info");
    bar.finish();
    inverse.save(&args.out)?;
    let metrics = inverse.metrics.expect("test metrics");
    if args.output.json {
        return output::json(&serde_json::json!({
            "configuration": model::label(config),
            "direction": "inverse",
            "rows": info.train_rows + info.validation_rows,
            "test_mean_mm": metrics.test_mean_mm,
            "test_max_mm": metrics.test_max_mm,
            "epochs": info.epochs,
            "best_epoch": info.best_epoch,
            "seconds": info.seconds,
        }));
    }
    outln!(
        "inverse {} on {} rows: test miss through the direct model mean {:.3} mm, max {:.3} mm, {} epochs in {:.1} s",
        model::label(config),
        info.train_rows + info.validation_rows,
        metrics.test_mean_mm,
        metrics.test_max_mm,
        info.epochs,
        info.seconds
    );
    outln!("inverse model written to {}", args.out.display());
    Ok(())
}
