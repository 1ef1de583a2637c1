//! Child processes of the supervisor: spawned with their real-time settings applied before
//! `exec`, always reaped (iceoryx2 sees a dead process as dead only once it is reaped), killed
//! with the parent (PR_SET_PDEATHSIG) so no process outlives its supervisor.

use crate::deployment::RtSettings;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};

pub struct ChildProcess {
    pub child: Child,
}

/// How a child ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExitInfo {
    pub pid: u32,
    pub description: String,
}

/// Where process binaries are: `ROLLAND_BIN_DIR`, else beside the running executable.
pub fn binary_dir() -> PathBuf {
    if let Ok(d) = std::env::var("ROLLAND_BIN_DIR") {
        return PathBuf::from(d);
    }
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Starts `binary` with `args`, the extra environment, and `rt` applied in the child.
pub fn spawn(
    binary: &Path,
    args: &[String],
    env: &[(String, String)],
    rt: &RtSettings,
) -> std::io::Result<ChildProcess> {
    let mut cmd = Command::new(binary);
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let rt = rt.clone();
    // SAFETY: the closure only makes raw syscalls (prctl, sched_*), which are async-signal-safe.
    unsafe {
        cmd.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            crate::rt::apply_in_child_before_exec(&rt);
            Ok(())
        });
    }
    Ok(ChildProcess {
        child: cmd.spawn()?,
    })
}

impl ChildProcess {
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Non-blocking: `Some` once the child has ended (and is reaped).
    pub fn try_reap(&mut self) -> Option<ExitInfo> {
        match self.child.try_wait() {
            Ok(Some(status)) => Some(ExitInfo {
                pid: self.pid(),
                description: describe(status),
            }),
            Ok(None) => None,
            Err(e) => Some(ExitInfo {
                pid: self.pid(),
                description: format!("wait failed: {e}"),
            }),
        }
    }

    pub fn signal(&self, sig: libc::c_int) {
        // SAFETY: plain kill(2) on our own child's pid.
        unsafe { libc::kill(self.pid() as libc::pid_t, sig) };
    }
}

fn describe(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (_, Some(s)) => format!("signal {s}"),
        _ => "unknown".into(),
    }
}

/// SIGTERM to all, then SIGKILL to whoever is left after `grace`; reaps everyone.
pub fn terminate_all(children: &mut [Option<ChildProcess>], grace: std::time::Duration) {
    for c in children.iter().flatten() {
        c.signal(libc::SIGCONT); // a stopped process cannot act on SIGTERM
        c.signal(libc::SIGTERM);
    }
    let deadline = std::time::Instant::now() + grace;
    loop {
        let mut running = false;
        for slot in children.iter_mut() {
            if let Some(c) = slot {
                if c.try_reap().is_some() {
                    *slot = None;
                } else {
                    running = true;
                }
            }
        }
        if !running {
            return;
        }
        if std::time::Instant::now() >= deadline {
            for c in children.iter_mut().flatten() {
                c.signal(libc::SIGKILL);
                let _ = c.child.wait();
            }
            for slot in children.iter_mut() {
                *slot = None;
            }
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}
