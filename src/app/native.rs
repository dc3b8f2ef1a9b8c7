//! The workbench in a native window (eframe on OpenGL), or one line saying why not.

use super::{SolverSettings, Workbench, WorkbenchConfig};
use crate::{Error, Result};

/// The window's size when it opens, in points.
pub const WINDOW_SIZE: [f32; 2] = [1440.0, 900.0];

/// Why there is no window, in one line (the command line adds the ways in without one).
pub fn no_window(reason: &str) -> Error {
    Error::new(format!("the workbench window cannot open ({reason})"))
}

/// Whether a display server is named in the environment.
pub fn display_available() -> bool {
    ["DISPLAY", "WAYLAND_DISPLAY"]
        .iter()
        .any(|name| std::env::var_os(name).is_some_and(|v| !v.is_empty()))
}

struct WorkbenchApp {
    workbench: Workbench,
}

impl eframe::App for WorkbenchApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.workbench.ui(ui);
    }
}

/// Ctrl-C in the terminal closes the window as its close button does, so the session's
/// recording is completed rather than left as a temporary file.
fn close_on_ctrl_c(ctx: egui::Context) {
    crate::interrupt::install_ctrl_c_handler();
    std::thread::spawn(move || {
        let stop = crate::interrupt::stop_flag();
        while !stop.load(std::sync::atomic::Ordering::Relaxed) {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        ctx.request_repaint();
    });
}

/// Opens the workbench window, its solver settings set to `settings`, and returns when it is
/// closed. Without a display, or when the window cannot be created, the error is
/// [`no_window`]'s line.
pub fn run_window(config: WorkbenchConfig, settings: SolverSettings) -> Result<()> {
    if !display_available() {
        return Err(no_window(
            "no display: neither DISPLAY nor WAYLAND_DISPLAY is set",
        ));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("elastoss workbench")
            .with_inner_size(WINDOW_SIZE),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(
        "elastoss",
        options,
        Box::new(move |cc| {
            close_on_ctrl_c(cc.egui_ctx.clone());
            let mut workbench = Workbench::new(config);
            *workbench.settings_mut() = settings;
            Ok(Box::new(WorkbenchApp { workbench }))
        }),
    )
    .map_err(|e| {
        let reason = e
            .to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        no_window(&format!("no usable display: {reason}"))
    })
}
