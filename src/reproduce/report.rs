//! `report.md` and `report.json`: every number in them comes from the run's stage outputs; the
//! paper's numbers appear only in columns labelled as the paper's.

use crate::dataset::workspace::{
    WorkspaceStats, PAPER_D_M, PAPER_FARTHEST_LANDING_M, PAPER_GROWTH_PERCENT, PAPER_REACH_M,
};
use crate::model::SweepResult;
use crate::solve::evaluate::{CategoryStats, Evaluation, PAPER_TABLE_2};
use crate::stages::StageSummary;
use crate::Result;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// The configuration the paper found best (its Figure 4).
pub const PAPER_BEST_CONFIGURATION: &str = "64 relu zscore";

/// Everything the report shows (`report.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub mode: String,
    pub crate_version: String,
    pub scenario: String,
    pub scenario_digest: String,
    pub levels: Vec<f64>,
    pub seed: u64,
    pub threads: usize,
    pub stages: Vec<StageSummary>,
    /// This run's wall time (reused stages cost only their loading).
    pub total_seconds: f64,
    pub dataset_rows: usize,
    pub dataset_checksum: String,
    pub workspace: WorkspaceStats,
    pub sweep: Vec<SweepResult>,
    pub best_configuration: String,
    /// The model thrown with: the ensemble of the best configuration, or the best itself.
    pub final_model: FinalModel,
    /// Digest of the final model's file.
    pub model_digest: String,
    pub inverse_digest: String,
    /// The evaluation without its per-goal list (that is `evaluation.json`).
    #[serde(serialize_with = "without_goals")]
    pub evaluation: Evaluation,
}

/// The model the goals are thrown with.
#[derive(Debug, Clone, Serialize)]
pub struct FinalModel {
    pub configuration: String,
    /// Its file in the run's folder.
    pub file: String,
    pub test_mean_mm: f64,
    pub test_max_mm: f64,
}

fn without_goals<S: serde::Serializer>(
    ev: &Evaluation,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    let mut value = serde_json::to_value(ev).map_err(serde::ser::Error::custom)?;
    if let Some(object) = value.as_object_mut() {
        object.remove("goals");
        object.insert("goal_count".into(), ev.goals.len().into());
    }
    value.serialize(serializer)
}

impl Report {
    /// Writes `report.md` and `report.json` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let json = serde_json::to_vec_pretty(self).expect("a report serialises");
        crate::files::write_atomically(&dir.join("report.json"), &json)?;
        crate::files::write_atomically(&dir.join("report.md"), self.markdown().as_bytes())
    }

    /// The report as Markdown; figures are linked by their file names in the same folder.
    pub fn markdown(&self) -> String {
        let mut md = String::new();
        let w = &mut md;
        let _ = writeln!(
            w,
            "# Reproduction of \"Open-loop Control of a Soft Arm in Throwing Tasks\"\n"
        );
        let _ = writeln!(
            w,
            "Made by `elastoss reproduce` ({} run), elastoss {}, scenario `{}`, seed {}, threads: {}, {} {}.",
            self.mode,
            self.crate_version,
            self.scenario,
            self.seed,
            self.threads,
            std::env::consts::OS,
            std::env::consts::ARCH
        );
        if self.mode != "full" {
            let _ = writeln!(
                w,
                "\nThis is a reduced run (smaller grid, fewer epochs and goals): its numbers show \
                 the method working, not the paper's experiment."
            );
        }
        let _ = writeln!(
            w,
            "\nEvery number below was computed by this run; columns headed *paper* are the \
             paper's published values, for comparison.\n"
        );

        let _ = writeln!(w, "## Stages\n");
        let _ = writeln!(w, "| stage | what | wall time | this run |");
        let _ = writeln!(w, "|---|---|---:|---|");
        for s in &self.stages {
            let how = if s.reused {
                "reused (time of the run that computed it)"
            } else {
                "computed"
            };
            let _ = writeln!(
                w,
                "| {} | {} | {} | {how} |",
                s.name,
                s.what,
                seconds(s.seconds)
            );
        }
        let stage_total: f64 = self.stages.iter().map(|s| s.seconds).sum();
        let _ = writeln!(
            w,
            "| all | sum of the stages | {} | this run: {} |\n",
            seconds(stage_total),
            seconds(self.total_seconds)
        );

        let ws = &self.workspace;
        let _ = writeln!(w, "## Workspace (the paper's Figure 3c)\n");
        let _ = writeln!(
            w,
            "From {} throws over the grid of levels {:?}.\n",
            self.dataset_rows, self.levels
        );
        let _ = writeln!(w, "| figure | ours | paper |");
        let _ = writeln!(w, "|---|---:|---:|");
        let _ = writeln!(
            w,
            "| d (half side of the square of landings) | {:.4} m | {PAPER_D_M} m |",
            ws.d_m
        );
        let _ = writeln!(
            w,
            "| farthest landing (the square's diagonal) | {:.4} m | {PAPER_FARTHEST_LANDING_M} m |",
            ws.farthest_landing_m
        );
        let _ = writeln!(
            w,
            "| the arm's own reach (diagonal) | {:.4} m | {PAPER_REACH_M} m |",
            ws.reach_m
        );
        let _ = writeln!(
            w,
            "| growth of the workspace | {:.1} % | about {PAPER_GROWTH_PERCENT} % |",
            ws.growth_percent
        );
        let _ = writeln!(w, "\n![Workspace](workspace.png)\n");

        let _ = writeln!(
            w,
            "## Direct model: the configurations (the paper's Table 1 and Figure 4)\n"
        );
        let _ = writeln!(
            w,
            "One hidden layer, Adam (learning rate 1e-3), batch 64, MSE on z-scored outputs, early \
             stopping; errors on the held-out 10 % of the throws.\n"
        );
        let _ = writeln!(
            w,
            "| configuration | test mean [mm] | test max [mm] | epochs | best epoch | ms / epoch | |"
        );
        let _ = writeln!(w, "|---|---:|---:|---:|---:|---:|---|");
        for r in &self.sweep {
            let mut marks = Vec::new();
            if r.configuration == self.best_configuration {
                marks.push("best here");
            }
            if r.configuration == PAPER_BEST_CONFIGURATION {
                marks.push("the paper's choice");
            }
            let _ = writeln!(
                w,
                "| {} | {:.3} | {:.3} | {} | {} | {:.3} | {} |",
                r.configuration,
                r.test_mean_mm,
                r.test_max_mm,
                r.epochs,
                r.best_epoch,
                1e3 * r.seconds_per_epoch,
                marks.join(", ")
            );
        }
        let _ = writeln!(
            w,
            "\nThe best configuration, `{}`, is saved as `model.json`.",
            self.best_configuration
        );
        let f = &self.final_model;
        if f.file != "model.json" {
            let _ = writeln!(
                w,
                "Beyond the paper, the goals are thrown with `{}` (`{}`): that configuration \
                 trained from several starts (Adam step {}) and averaged into one network, test \
                 mean {:.3} mm, max {:.3} mm.",
                f.configuration,
                f.file,
                super::ENSEMBLE_LEARNING_RATE,
                f.test_mean_mm,
                f.test_max_mm
            );
        }
        let _ = writeln!(w, "Model thrown with: {}.\n", self.model_digest);
        let _ = writeln!(w, "![Configurations](sweep.png)\n");

        let ev = &self.evaluation;
        let _ = writeln!(w, "## Throwing at goals (the paper's Table 2)\n");
        let _ = writeln!(
            w,
            "{} goals drawn uniformly over the reachable workspace, categorised by distance from \
             the base (A < d/2 <= B < d <= C, d = {:.4} m); each solved with Basin-Hopping on the \
             model, thrown in the simulator and measured.\n",
            ev.goals.len(),
            ev.d_m
        );
        let _ = writeln!(w, "### Open loop\n");
        table_2(w, &ev.categories, true);
        if let Some(refined) = &ev.refined_categories {
            let _ = writeln!(
                w,
                "\n### Refined on the simulator (beyond the paper)\n\nAfter the open-loop throw, \
                 tau is corrected from the simulator's own miss with the model's Jacobian.\n"
            );
            table_2(w, refined, false);
        }
        if let Some(inverse) = &ev.inverse {
            let _ = writeln!(
                w,
                "\n### The amortised inverse alone (beyond the paper)\n\nA second network from goal \
                 to tau (`inverse.json`, {}), its answer thrown as it is.\n",
                self.inverse_digest
            );
            table_2(w, &inverse.categories, false);
            let _ = writeln!(
                w,
                "\n### Basin-Hopping warm-started from the inverse (beyond the paper)\n"
            );
            table_2(w, &inverse.warm_categories, false);
            let _ = writeln!(
                w,
                "\nThe inverse answers in {:.4} ms (median); warm-started, the search takes {:.4} ms \
                 median ({:.3} ms max) and {} objective evaluations median, against {} cold.",
                inverse.inverse_ms_median,
                inverse.warm_solve_ms_median,
                inverse.warm_solve_ms_max,
                inverse.warm_evaluations_median,
                inverse.cold_evaluations_median
            );
        }
        let _ = writeln!(
            w,
            "\nSolve time per goal (Basin-Hopping on the model, cold start): median {:.4} ms, max \
             {:.3} ms.\n",
            ev.solve_ms_median, ev.solve_ms_max
        );
        let _ = writeln!(w, "![Goals by category and error](goals.png)\n");
        let _ = writeln!(w, "![Open-loop errors](errors.png)\n");
        if ev.refined_categories.is_some() {
            let _ = writeln!(w, "![Refined errors](refined_errors.png)\n");
        }
        let _ = writeln!(w, "![Solve times](solve_times.png)\n");

        let _ = writeln!(w, "## Versions and checksums\n");
        let _ = writeln!(w, "| item | value |");
        let _ = writeln!(w, "|---|---|");
        let _ = writeln!(w, "| elastoss | {} |", self.crate_version);
        let _ = writeln!(
            w,
            "| scenario `{}` (its JSON) | {} |",
            self.scenario, self.scenario_digest
        );
        let _ = writeln!(
            w,
            "| dataset `data.csv` ({} rows) | {} |",
            self.dataset_rows, self.dataset_checksum
        );
        let _ = writeln!(
            w,
            "| model `{}` | {} |",
            self.final_model.file, self.model_digest
        );
        let _ = writeln!(w, "| inverse `inverse.json` | {} |", self.inverse_digest);
        let _ = writeln!(w, "| model file format | {} |", crate::model::MODEL_FORMAT);
        let _ = writeln!(
            w,
            "| dataset sidecar format | {} |",
            crate::dataset::SIDECAR_FORMAT
        );
        md
    }
}

fn seconds(s: f64) -> String {
    format!("{s:.1} s")
}

/// Table 2 in Markdown, with the paper's columns when `with_paper`.
fn table_2(w: &mut String, ours: &BTreeMap<String, CategoryStats>, with_paper: bool) {
    let paper_head = if with_paper {
        " paper throws | paper max [mm] | paper max [%] | paper mean [mm] | paper mean [%] |"
    } else {
        ""
    };
    let _ = writeln!(
        w,
        "| category | throws | max [mm] | max [% of d] | mean [mm] | mean [% of d] |{paper_head}"
    );
    let _ = writeln!(
        w,
        "|---|---:|---:|---:|---:|---:|{}",
        if with_paper {
            "---:|---:|---:|---:|---:|"
        } else {
            ""
        }
    );
    for (name, n, max_mm, max_pc, mean_mm, mean_pc) in PAPER_TABLE_2 {
        let Some(s) = ours.get(name) else { continue };
        let paper = if with_paper {
            format!(" {n} | {max_mm} | {max_pc} | {mean_mm} | {mean_pc} |")
        } else {
            String::new()
        };
        let _ = writeln!(
            w,
            "| {name} | {} | {:.3} | {:.4} | {:.3} | {:.4} |{paper}",
            s.throws, s.max_mm, s.max_percent, s.mean_mm, s.mean_percent
        );
    }
}
