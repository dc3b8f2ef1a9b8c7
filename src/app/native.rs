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
    /// `None` once dropped.
    workbench: Option<Workbench>,
    /// Where the session's recording was completed, for the caller once the window is closed.
    recorded: std::sync::Arc<std::sync::Mutex<Option<std::path::PathBuf>>>,
}

impl Drop for WorkbenchApp {
    /// Completes the session's recording (the workbench's worker finishes the file) and says
    /// where it is, when anything was thrown.
    fn drop(&mut self) {
        let Some(workbench) = self.workbench.take() else {
            return;
        };
        let path = workbench.recording_path().map(std::path::PathBuf::from);
        drop(workbench);
        if let Some(path) = path.filter(|p| p.is_file()) {
            *self.recorded.lock().unwrap_or_else(|e| e.into_inner()) = Some(path);
        }
    }
}

impl eframe::App for WorkbenchApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        if let Some(workbench) = &mut self.workbench {
            workbench.ui(ui);
        }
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
/// closed, with the path of the session's recording when one was written. Without a display,
/// or when the window cannot be created, the error is [`no_window`]'s line.
pub fn run_window(
    config: WorkbenchConfig,
    settings: SolverSettings,
) -> Result<Option<std::path::PathBuf>> {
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
    let recorded = std::sync::Arc::new(std::sync::Mutex::new(None));
    let app_recorded = recorded.clone();
    eframe::run_native(
        "elastoss",
        options,
        Box::new(move |cc| {
            close_on_ctrl_c(cc.egui_ctx.clone());
            let mut workbench = Workbench::new(config);
            *workbench.settings_mut() = settings;
            Ok(Box::new(WorkbenchApp {
                workbench: Some(workbench),
                recorded: app_recorded,
            }))
        }),
    )
    .map_err(|e| {
        let reason = e
            .to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        no_window(&format!("no usable display: {reason}"))
    })?;
    let path = recorded.lock().unwrap_or_else(|e| e.into_inner()).take();
    Ok(path)
}
