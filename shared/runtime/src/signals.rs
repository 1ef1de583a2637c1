//! SIGTERM/SIGINT set a flag that the cycle loop checks: a process finishes its cycle, drops
//! its ports (so iceoryx2 releases them) and exits 0.

use std::sync::atomic::{AtomicBool, Ordering};

static TERMINATE: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    TERMINATE.store(true, Ordering::SeqCst);
}

/// Installs the handlers without SA_RESTART, so a blocking wait returns at once.
pub fn install_termination_handlers() {
    for sig in [libc::SIGTERM, libc::SIGINT] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut sa.sa_mask);
            sa.sa_flags = 0;
            libc::sigaction(sig, &sa, std::ptr::null_mut());
        }
    }
}

pub fn termination_requested() -> bool {
    TERMINATE.load(Ordering::SeqCst)
}

/// Lets tools ask their own loop to end (e.g. when a run's duration is over).
pub fn request_termination() {
    TERMINATE.store(true, Ordering::SeqCst);
}
