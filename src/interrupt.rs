//! Ctrl-C: stop the engine's programs we started, let errors unwind so that temporary files
//! are removed, and exit with 130 as shells expect.
//!
//! Children are registered while they run; on SIGINT/SIGTERM the handler kills them, which
//! makes the blocked read or wait in our code fail and unwind normally.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, Once};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static CHILDREN: Mutex<Vec<u32>> = Mutex::new(Vec::new());

/// Installs the handler (once per process; later calls do nothing).
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            INTERRUPTED.store(true, Ordering::SeqCst);
            kill_children();
        });
    });
}

/// Whether Ctrl-C (or SIGTERM) arrived.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// What the handler does, for hosts with their own signal handling (the Python module: Python
/// owns SIGINT there and tells us): stop the running children, make long loops return.
pub fn request() {
    INTERRUPTED.store(true, Ordering::SeqCst);
    kill_children();
}

/// Forgets an earlier interrupt, for hosts that go on after one (a Python session).
pub fn clear() {
    INTERRUPTED.store(false, Ordering::SeqCst);
}

/// An error to return from long loops once interrupted.
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// `Err(Interrupted)` once Ctrl-C arrived: call it in long loops.
pub fn check() -> Result<(), Interrupted> {
    if interrupted() { Err(Interrupted) } else { Ok(()) }
}

fn kill_children() {
    let pids = CHILDREN.lock().map(|v| v.clone()).unwrap_or_default();
    for pid in pids {
        #[cfg(unix)]
        unsafe {
            libc::kill(pid as libc::pid_t, libc::SIGTERM);
        }
    }
}

/// Registers a running child for the duration of its life.
pub struct ChildGuard(u32);

impl ChildGuard {
    pub fn new(pid: u32) -> ChildGuard {
        if let Ok(mut v) = CHILDREN.lock() {
            v.push(pid);
        }
        if interrupted() {
            kill_children();
        }
        ChildGuard(pid)
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Ok(mut v) = CHILDREN.lock() {
            v.retain(|p| *p != self.0);
        }
    }
}
