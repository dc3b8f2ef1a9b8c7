//! Ctrl-C: the first one asks long jobs to stop at a safe point (they keep what is done and
//! say how to resume); a second one ends the process at once.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// The flag long jobs poll between units of work.
pub fn stop_flag() -> &'static AtomicBool {
    &STOP
}

/// Installs the Ctrl-C handler (once; later calls do nothing).
pub fn install_ctrl_c_handler() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("\nelastoss: interrupted again, stopping now");
            std::process::exit(130);
        }
        eprintln!("\nelastoss: interrupted, finishing the work in hand (Ctrl-C again to stop now)");
    });
}
