//! The workbench's side panels: the current throw, solver settings, scenario, model and
//! recording on the left; history and plots on the right; playback and camera at the bottom.

use super::{Tool, Workbench, SLOWEST_SPEED};
use crate::render::camera::Camera;
use egui::{Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints, Points, VLine};

/// Width of each side panel, in points (fixed: the layout, and so a snapshot, is stable).
pub const SIDE_PANEL_WIDTH: f32 = 300.0;

pub(super) fn side_panels(wb: &mut Workbench, ui: &mut egui::Ui) {
    egui::Panel::bottom("playback")
        .resizable(false)
        .show(ui, |ui| playback_bar(wb, ui));
    egui::Panel::left("throw")
        .resizable(false)
        .exact_size(SIDE_PANEL_WIDTH)
        .show(ui, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("left")
                .show(ui, |ui| left_panel(wb, ui));
        });
    egui::Panel::right("history")
        .resizable(false)
        .exact_size(SIDE_PANEL_WIDTH)
        .show(ui, |ui| {
            egui::ScrollArea::vertical()
                .id_salt("right")
                .show(ui, |ui| right_panel(wb, ui));
        });
}

fn fmt_point(p: [f64; 2]) -> String {
    format!("({:.3}, {:.3}) m", p[0], p[1])
}

fn grid_row(ui: &mut egui::Ui, name: &str, value: impl Into<egui::WidgetText>) {
    ui.label(name);
    ui.label(value);
    ui.end_row();
}

fn left_panel(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.heading("elastoss workbench");
    ui.label(RichText::new(wb.status.clone()).small());
    ui.separator();
    current_throw(wb, ui);
    ui.separator();
    target_section(wb, ui);
    ui.separator();
    ui.strong("Solver");
    ui.checkbox(&mut wb.settings.refine, "Refine on the simulator");
    ui.checkbox(
        &mut wb.settings.warm_start,
        "Warm start from the amortised inverse",
    )
    .on_hover_text("start Basin-Hopping at the goal -> tau network's answer, not the box's centre");
    ui.horizontal(|ui| {
        let label = ui.label("Basin-Hopping iterations");
        ui.add(egui::DragValue::new(&mut wb.settings.iterations).range(1..=1000))
            .labelled_by(label.id);
    });
    ui.separator();
    scenario_section(wb, ui);
    ui.separator();
    model_section(wb, ui);
    ui.separator();
    if wb.real_arm.is_some() {
        real_arm_section(wb, ui);
        ui.separator();
    }
    recording_section(wb, ui);
}

fn current_throw(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.strong("Current throw");
    let pending = wb.pending_targets();
    if !pending.is_empty() {
        ui.label(format!("solving {} target(s)...", pending.len()));
    }
    let d_m = wb.region.as_ref().map(|r| r.d_m);
    let Some(entry) = wb.selected() else {
        ui.label("none yet: click on the ground plane");
        return;
    };
    egui::Grid::new("current")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            grid_row(ui, "throw", format!("#{}", entry.id));
            grid_row(ui, "goal", fmt_point(entry.goal));
            let ground_z = entry.scenario.ground_z_m;
            if !matches!(entry.placed, crate::target::Target::Ground(_)) {
                grid_row(
                    ui,
                    "target",
                    format!(
                        "{} at z = {:.3} m",
                        entry.placed.kind(),
                        entry.placed.height_m(ground_z)
                    ),
                );
            }
            if let Some(m) = entry.animation.meeting() {
                if let Some([rim, floor]) = m.box_clearance_mm {
                    grid_row(
                        ui,
                        "inside the walls",
                        format!("rim {rim:.1} mm, floor {floor:.1} mm"),
                    );
                }
                for (k, c) in m.wall_clearance_mm.iter().enumerate() {
                    let text =
                        c.map_or("not passed over".to_string(), |c| format!("{c:.1} mm over"));
                    grid_row(ui, &format!("wall {}", k + 1), text);
                }
                let verdict = if m.clear { "yes" } else { "no" };
                grid_row(ui, "constraints met", verdict);
            }
            if entry.target != entry.goal {
                grid_row(ui, "clicked", fmt_point(entry.target));
            }
            grid_row(ui, "category", entry.category.to_string());
            let tau = entry.tau();
            grid_row(
                ui,
                "tau a1 a2 a3",
                format!("{:+.3} {:+.3} {:+.3}", tau[0], tau[1], tau[2]),
            );
            grid_row(
                ui,
                "tau b1 b2 b3",
                format!("{:+.3} {:+.3} {:+.3}", tau[3], tau[4], tau[5]),
            );
            let p = entry.solution.predicted;
            grid_row(ui, "predicted landing", fmt_point([p[0], p[1]]));
            let l = entry.landing_m();
            grid_row(ui, "simulated landing", fmt_point([l[0], l[1]]));
            let error = entry.error_mm();
            let of_d = d_m.map_or(String::new(), |d| {
                format!(" ({:.3} % of d)", 0.1 * error / d)
            });
            grid_row(ui, "error", format!("{error:.2} mm{of_d}"));
            if let Some(r) = &entry.refinement {
                let open = 1e3 * crate::solve::goal::miss_m(&entry.open_loop, entry.goal);
                grid_row(
                    ui,
                    "refined",
                    format!("{} throws (open loop {open:.2} mm)", r.throws),
                );
            }
            grid_row(ui, "solve", format!("{:.2} ms", entry.solution.solve_ms));
            grid_row(ui, "simulate", format!("{:.1} ms", entry.simulate_ms));
            if let Some(ms) = entry.click_to_first_frame_ms {
                grid_row(ui, "click to first frame", format!("{ms:.1} ms"));
            }
        });
}

/// The target tool: what a click or a drag in the viewport places, and its sizes.
fn target_section(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.strong("Target");
    let placing = &mut wb.placing;
    ui.horizontal_wrapped(|ui| {
        for (tool, name) in [
            (Tool::Ground, "Ground point"),
            (Tool::Point, "Point"),
            (Tool::Box, "Box"),
            (Tool::Wall, "Wall"),
            (Tool::Moving, "Moving"),
        ] {
            ui.selectable_value(&mut placing.tool, tool, name);
        }
    });
    let metres = |ui: &mut egui::Ui, label: &str, value: &mut f64, max: f64| {
        ui.horizontal(|ui| {
            let label = ui.label(label);
            ui.add(
                egui::DragValue::new(value)
                    .range(0.0..=max)
                    .speed(0.005)
                    .fixed_decimals(3)
                    .suffix(" m"),
            )
            .labelled_by(label.id);
        });
    };
    match placing.tool {
        Tool::Ground => {
            ui.label("click on the ground to throw; drag to orbit");
        }
        Tool::Point | Tool::Box => {
            let what = if placing.tool == Tool::Box {
                "floor"
            } else {
                "point"
            };
            metres(
                ui,
                &format!("{what} above the ground"),
                &mut placing.height_m,
                10.0,
            );
            if placing.tool == Tool::Box {
                metres(ui, "box width (x)", &mut placing.box_width_m, 2.0);
                metres(ui, "box depth (y)", &mut placing.box_depth_m, 2.0);
                metres(ui, "box wall height", &mut placing.box_wall_m, 2.0);
            }
            ui.label("click on the ground to place it, or press there and drag up to raise it; right drag orbits");
        }
        Tool::Wall => {
            metres(ui, "wall height", &mut placing.wall_height_m, 10.0);
            ui.label("drag along the ground from one end to the other; right drag orbits");
        }
        Tool::Moving => {
            ui.horizontal(|ui| {
                ui.label("velocity");
                for v in &mut placing.velocity_m_s {
                    ui.add(
                        egui::DragValue::new(v)
                            .range(-5.0..=5.0)
                            .speed(0.01)
                            .fixed_decimals(2),
                    );
                }
                ui.label("m/s");
            });
            ui.label("click where it is when the run-up begins");
        }
    }
    if !wb.walls.is_empty() {
        ui.horizontal(|ui| {
            ui.label(format!("{} wall(s) standing", wb.walls.len()));
            if ui.small_button("Remove walls").clicked() {
                wb.clear_walls();
            }
        });
    }
}

fn scenario_section(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.strong("Scenario");
    ui.label(format!(
        "in use: {} ({})",
        wb.scenario.name, wb.scenario_source
    ));
    ui.horizontal(|ui| {
        let field = ui.add(
            egui::TextEdit::singleline(&mut wb.scenario_path_text)
                .hint_text("scenario file path")
                .desired_width(170.0),
        );
        let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if ui.button("Load").clicked() || entered {
            let text = wb.scenario_path_text.trim();
            if text.is_empty() {
                wb.status = "type the path of a scenario file first".to_string();
            } else {
                let path = std::path::PathBuf::from(text);
                if let Err(err) = wb.load_scenario(&path) {
                    wb.status = err.to_string();
                }
            }
        }
        if ui.button("Paper").clicked() {
            wb.use_paper_scenario();
        }
    });
    let s = wb.scenario.clone();
    egui::CollapsingHeader::new("values")
        .id_salt("scenario values")
        .show(ui, |ui| {
            egui::Grid::new("scenario").num_columns(2).show(ui, |ui| {
                grid_row(ui, "rod length", quantity(s.rod.length_m, "m"));
                grid_row(ui, "elements", s.rod.elements.to_string());
                grid_row(ui, "radius", quantity(s.rod.radius_m, "m"));
                grid_row(ui, "density", quantity(s.rod.density_kg_m3, "kg/m^3"));
                grid_row(
                    ui,
                    "Young's modulus",
                    quantity(s.rod.youngs_modulus_pa, "Pa"),
                );
                grid_row(ui, "shear modulus", quantity(s.rod.shear_modulus_pa, "Pa"));
                grid_row(ui, "damping", quantity(s.rod.damping_per_s, "1/s"));
                grid_row(ui, "gravity", quantity(s.gravity_m_s2, "m/s^2"));
                grid_row(ui, "ground z", quantity(s.ground_z_m, "m"));
                let a = &s.actuation;
                grid_row(
                    ui,
                    "torque density k",
                    quantity(a.torque_density_scale_nm_per_m, "N m/m"),
                );
                grid_row(ui, "tau bound", significant(a.tau_bound));
                grid_row(ui, "run-up", quantity(a.run_up_s, "s"));
                grid_row(ui, "forward", quantity(a.forward_s, "s"));
                grid_row(ui, "ramp", quantity(a.ramp_s, "s"));
                grid_row(ui, "release", quantity(s.release_s, "s"));
                grid_row(ui, "time step", quantity(s.time_step_s, "s"));
            });
        });
}

fn model_section(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.strong("Model");
    let m = wb.model.clone();
    ui.label(format!("in use: {}", wb.model_source));
    let mismatch = wb.arm_mismatch().is_err();
    egui::Grid::new("model").num_columns(2).show(ui, |ui| {
        // The arm the model belongs to, always: a model throws only for its own arm.
        let arm = match m.arm() {
            Some(arm) => format!("{} ({})", arm.name, short_digest(&arm.digest())),
            None => "not recorded (taken as the paper arm)".to_string(),
        };
        if mismatch {
            grid_row(
                ui,
                "arm",
                RichText::new(format!("{arm}: not the scenario in use"))
                    .color(Color32::from_rgb(240, 120, 90)),
            );
        } else {
            grid_row(ui, "arm", arm);
        }
        grid_row(
            ui,
            "network",
            match m.training.as_ref().map_or(1, |t| t.config.members) {
                1 => format!("{} units, {}", m.units(), m.activation.name()),
                k => format!("{k} x {} {}, averaged", m.units() / k, m.activation.name()),
            },
        );
        if let Some(t) = &m.trained_on {
            // The file name and the rows' checksum: the path was the trainer's, elsewhere.
            let name = std::path::Path::new(&t.data)
                .file_name()
                .map_or_else(|| t.data.clone(), |n| n.to_string_lossy().into_owned());
            grid_row(
                ui,
                "trained on",
                format!("{name} (rows {})", short_digest(&t.checksum)),
            );
        }
        if let Some(metrics) = &m.metrics {
            grid_row(
                ui,
                "test error",
                format!(
                    "mean {:.2} mm, max {:.2} mm",
                    metrics.test_mean_mm, metrics.test_max_mm
                ),
            );
        }
        match &wb.region {
            Some(r) => grid_row(
                ui,
                "workspace",
                format!("d = {:.4} m, {:.2} m^2 covered", r.d_m, r.area_m2()),
            ),
            None => grid_row(ui, "workspace", "not recorded in the model file"),
        }
    });
    learn_section(wb, ui, mismatch);
}

/// What is missing for the arm in use and the way to it: "Learn to throw with this arm", or
/// the learn run's stage, progress bar, time left and Cancel. Nothing when the model is the
/// arm's and nothing is being learnt.
fn learn_section(wb: &mut Workbench, ui: &mut egui::Ui, mismatch: bool) {
    let warning = Color32::from_rgb(240, 120, 90);
    if let Some(run) = &wb.learning {
        ui.label(format!(
            "learning a thrower for '{}' into {}",
            run.scenario.name,
            run.dir.display()
        ));
        let stage = match (run.progress.as_ref(), run.stage_index()) {
            (Some(p), Some((k, n))) if p.label == p.stage => {
                format!("stage {k} of {n}: {}", p.stage)
            }
            (Some(p), Some((k, n))) => format!("stage {k} of {n}: {} ({})", p.stage, p.label),
            (Some(p), None) => p.label.clone(),
            (None, _) => "starting".to_string(),
        };
        ui.label(stage);
        let (fraction, text, left) = match &run.progress {
            Some(p) if p.total > 0 => (
                p.fraction() as f32,
                format!("{}/{} {}", p.done, p.total, p.unit),
                p.eta_s
                    .map_or("?".to_string(), crate::progress::format_duration),
            ),
            _ => (0.0, String::new(), "?".to_string()),
        };
        ui.add(
            egui::ProgressBar::new(fraction)
                .desired_width(SIDE_PANEL_WIDTH - 30.0)
                .text(text),
        );
        ui.label(format!(
            "this stage: {left} left; {} so far",
            crate::progress::format_duration(run.started.elapsed().as_secs_f64())
        ));
        if run.cancelling() {
            ui.label("cancelling at the next safe point...");
        } else if ui.button("Cancel").clicked() {
            wb.cancel_learning();
        }
    } else if mismatch {
        ui.label(
            RichText::new(format!(
                "missing: a thrower for the arm '{}' (no model of this arm, none finished in {})",
                wb.scenario.name,
                wb.thrower_dir().display()
            ))
            .color(warning),
        );
        if ui.button("Learn to throw with this arm").clicked() {
            wb.learn(ui.ctx());
        }
    }
    if !wb.learn_status.is_empty() {
        ui.label(RichText::new(wb.learn_status.clone()).small());
    }
}

/// The real arm: how many throws were observed on it, and the arm identified from them (the
/// error history on the right is its learning curve).
fn real_arm_section(wb: &mut Workbench, ui: &mut egui::Ui) {
    let Some(real) = &wb.real_arm else {
        return;
    };
    ui.strong("Real arm");
    match &real.name {
        Some(name) => ui.label(format!(
            "throwing on '{name}' (hidden: only its landings are seen); {} throws observed",
            real.observations
        )),
        None => ui.label(format!(
            "real hardware: the throw shown is what the model expects; type where it landed. {} landings observed",
            real.observations
        )),
    };
    if real.name.is_none() {
        typed_landing(wb, ui);
    }
    let Some(real) = &wb.real_arm else {
        return;
    };
    match &real.identified {
        Some(fit) => {
            ui.label(format!(
                "identified from {} throws (their landings {:.3} mm rms from it; the model's arm: {:.1} mm); each solution is corrected on it before the throw",
                fit.observations, fit.residual_mm, fit.nominal_residual_mm
            ));
            egui::Grid::new("identified").num_columns(2).show(ui, |ui| {
                for (field, value) in &fit.parameters {
                    let sd = fit.uncertainties.get(field).copied().unwrap_or(f64::NAN);
                    grid_row(
                        ui,
                        field,
                        format!("{} +- {}", significant(*value), significant(sd)),
                    );
                }
            });
        }
        None => {
            ui.label("not identified yet: throw at a few targets");
        }
    }
    if !real.status.is_empty() {
        ui.label(RichText::new(real.status.clone()).small());
    }
}

/// The field where the landing of the throw shown is typed in.
fn typed_landing(wb: &mut Workbench, ui: &mut egui::Ui) {
    let Some(index) = wb.selected else {
        ui.label("throw first, then type where it landed");
        return;
    };
    let entry = &wb.history[index];
    if let Some([x, y]) = entry.observed_landing {
        ui.label(format!("throw #{} landed at ({x:.4}, {y:.4}) m", entry.id));
        return;
    }
    let id = entry.id;
    let mut submitted = None;
    if let Some(real) = &mut wb.real_arm {
        ui.horizontal(|ui| {
            let label = ui.label(format!("throw #{id} landed at"));
            let field = ui
                .add(
                    egui::TextEdit::singleline(&mut real.landing_text)
                        .hint_text("x,y (m)")
                        .desired_width(110.0),
                )
                .labelled_by(label.id);
            let entered = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if ui.button("Observe").clicked() || entered {
                submitted = Some(real.landing_text.clone());
            }
        });
    }
    if let Some(text) = submitted {
        let values: Vec<Option<f64>> = text.split(',').map(|v| v.trim().parse().ok()).collect();
        match values[..] {
            [Some(x), Some(y)] => {
                wb.observe_landing(ui.ctx(), index, [x, y]);
                if let Some(real) = &mut wb.real_arm {
                    real.landing_text.clear();
                }
            }
            _ => wb.status = format!("'{text}' is not a landing: type x,y in metres"),
        }
    }
}

fn recording_section(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.strong("Recording");
    match &wb.recording_path {
        Some(path) => {
            ui.label(format!("session: {}", path.display()));
            ui.horizontal(|ui| {
                if ui.button("Save recording").clicked() {
                    wb.save_recording(ui.ctx(), false);
                }
                if ui.button("Open in Rerun").clicked() {
                    wb.save_recording(ui.ctx(), true);
                }
            });
        }
        None => {
            ui.label("off (no recordings folder)");
        }
    }
    if !wb.recording_status.is_empty() {
        ui.label(RichText::new(wb.recording_status.clone()).small());
    }
}

fn right_panel(wb: &mut Workbench, ui: &mut egui::Ui) {
    ui.strong("History");
    let mut select = None;
    let mut delete = None;
    if wb.history.is_empty() {
        ui.label("no throws yet");
    }
    for (k, entry) in wb.history.iter().enumerate() {
        ui.horizontal(|ui| {
            let text = format!(
                "#{} {} {} {:.2} mm",
                entry.id,
                fmt_point(entry.goal),
                entry.category,
                entry.error_mm()
            );
            if ui.selectable_label(wb.selected == Some(k), text).clicked() {
                select = Some(k);
            }
            if ui.small_button("Delete").clicked() {
                delete = Some(k);
            }
        });
    }
    if let Some(k) = select {
        wb.select(k);
    }
    if let Some(k) = delete {
        wb.delete(k);
    }
    if !wb.history.is_empty() && ui.button("Clear history").clicked() {
        wb.clear();
    }
    ui.separator();
    ui.strong("Tip speed");
    let time = wb.playback.time_s;
    let series = wb.selected().map(|e| {
        let speeds = e.animation.tip_speed_m_s();
        let span_s = speeds.last().map_or(0.0, |p| p[0]);
        (speeds, e.animation.release_s(), span_s)
    });
    // The x axis spans the arm's motion; the playback's marker stays on it during the flight.
    let span_s = series.as_ref().map_or(0.0, |(_, _, span)| *span);
    Plot::new("tip speed")
        .height(170.0)
        .x_axis_label("t (s)")
        .y_axis_label("m/s")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(0.0)
        .include_x(span_s)
        .include_y(0.0)
        .show(ui, |plot| {
            if let Some((speeds, release_s, span_s)) = series {
                plot.line(
                    Line::new("tip speed", PlotPoints::from(speeds))
                        .color(Color32::from_rgb(230, 140, 60)),
                );
                plot.vline(VLine::new("release", release_s).color(Color32::from_rgb(250, 220, 80)));
                plot.vline(VLine::new("now", time.clamp(0.0, span_s)).color(Color32::GRAY));
            }
        });
    ui.strong("Error history");
    let errors: Vec<[f64; 2]> = wb
        .history
        .iter()
        .map(|e| [e.id as f64, e.error_mm()])
        .collect();
    Plot::new("error history")
        .height(150.0)
        .x_axis_label("throw")
        .y_axis_label("mm")
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_y(0.0)
        .show(ui, |plot| {
            if !errors.is_empty() {
                plot.line(Line::new("error", PlotPoints::from(errors.clone())));
                plot.points(Points::new("error", PlotPoints::from(errors)).radius(3.0));
            }
        });
}

fn playback_bar(wb: &mut Workbench, ui: &mut egui::Ui) {
    let duration = wb.shown_duration_s();
    ui.horizontal(|ui| {
        let playback = &mut wb.playback;
        let label = if playback.playing { "Pause" } else { "Play" };
        if ui
            .add_enabled(duration.is_some(), egui::Button::new(label))
            .clicked()
        {
            if !playback.playing && duration.is_some_and(|d| playback.time_s >= d) {
                playback.time_s = 0.0;
            }
            playback.playing = !playback.playing;
        }
        ui.checkbox(&mut playback.looping, "Loop");
        ui.add(
            egui::Slider::new(&mut playback.speed, SLOWEST_SPEED..=1.0)
                .logarithmic(true)
                .text("speed (x real time)"),
        );
        ui.separator();
        ui.spacing_mut().slider_width = 360.0;
        let mut time = playback.time_s;
        let end = duration.unwrap_or(0.0);
        let slider = ui.add_enabled(
            duration.is_some(),
            egui::Slider::new(&mut time, 0.0..=end.max(1e-3))
                .text("time (s)")
                // Shown to the millisecond, but not rounded: `fixed_decimals` would round
                // the playback's time every frame.
                .custom_formatter(|v, _| format!("{v:.3}")),
        );
        if slider.changed() {
            playback.time_s = time;
        }
        ui.separator();
        ui.label("camera");
        for (name, preset) in [
            ("Orbit", Camera::orbit()),
            ("Side", Camera::side()),
            ("Top", Camera::top()),
        ] {
            if ui.button(name).clicked() {
                wb.camera = preset;
            }
        }
    });
}

/// The first 8 hex digits of a `fnv1a64:...` digest, enough to tell files apart.
fn short_digest(digest: &str) -> String {
    let hex = digest.rsplit(':').next().unwrap_or(digest);
    hex.chars().take(8).collect()
}

/// `value` with 4 significant digits and an SI prefix for large or small magnitudes, e.g.
/// 6.667e6 Pa as "6.667 MPa" and 5e-5 s as "50 us"; units with a slash or a power keep the
/// plain number.
pub fn quantity(value: f64, unit: &str) -> String {
    let compound = unit.contains('/') || unit.contains('^') || unit.contains(' ');
    let magnitude = value.abs();
    if compound || value == 0.0 || (1e-3..1e3).contains(&magnitude) {
        return format!("{} {unit}", significant(value));
    }
    let prefixes = [
        (1e9, "G"),
        (1e6, "M"),
        (1e3, "k"),
        (1e-3, "m"),
        (1e-6, "u"),
        (1e-9, "n"),
    ];
    match prefixes.iter().find(|(scale, _)| magnitude >= *scale) {
        Some((scale, prefix)) => format!("{} {prefix}{unit}", significant(value / scale)),
        None => format!("{value:.3e} {unit}"),
    }
}

/// `value` with 4 significant digits, without trailing zeros (0.05, 1.2, 6.667, 1500).
pub fn significant(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let digits = 4 - 1 - value.abs().log10().floor() as i32;
    if !(-3..=12).contains(&digits) {
        return format!("{value:.3e}");
    }
    let text = format!("{value:.*}", digits.max(0) as usize);
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::{quantity, significant};

    #[test]
    fn numbers_are_rounded_for_reading_with_their_units() {
        assert_eq!(quantity(6.666666666666667e6, "Pa"), "6.667 MPa");
        assert_eq!(quantity(2e7, "Pa"), "20 MPa");
        assert_eq!(quantity(5e-5, "s"), "50 us");
        assert_eq!(quantity(0.105, "s"), "0.105 s");
        assert_eq!(quantity(1.0, "m"), "1 m");
        assert_eq!(quantity(-1.5, "m"), "-1.5 m");
        assert_eq!(quantity(1000.0, "kg/m^3"), "1000 kg/m^3");
        assert_eq!(quantity(9.81, "m/s^2"), "9.81 m/s^2");
        assert_eq!(significant(0.5), "0.5");
        assert_eq!(significant(0.0125), "0.0125");
        assert_eq!(significant(1234.6), "1235");
    }
}
