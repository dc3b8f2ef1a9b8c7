//! `elastoss merge`: shards of one dataset joined in grid order.

use super::args::JsonArg;
use super::failure::Outcome;
use super::output;
use elastoss::dataset;
use std::path::PathBuf;

/// Join the shards of a dataset (from `dataset --shard K/N`) into one, in grid order
///
/// Refuses a missing, repeated or mismatched shard, or one whose rows do not match its
/// sidecar.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The joined dataset to write
    #[arg(long, value_name = "D.csv")]
    pub out: PathBuf,
    /// The shards, in any order
    #[arg(value_name = "SHARD.csv", required = true)]
    pub shards: Vec<PathBuf>,
    #[command(flatten)]
    pub output: JsonArg,
}

pub fn run(args: Args) -> Outcome {
    let rows = dataset::merge(&args.out, &args.shards)?;
    if args.output.json {
        return output::json(&serde_json::json!({ "rows": rows, "path": args.out }));
    }
    outln!("{rows} rows in {}", args.out.display());
    Ok(())
}
