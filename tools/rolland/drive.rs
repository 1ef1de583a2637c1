//! `rolland drive`: a person at a laptop is the head tracker. The arrow keys tilt the head
//! (up/down: pitch forward/back, left/right: roll), `,` and `.` turn it (yaw), space brings it
//! to rest, `c` asks for a new calibration, `q` ends; the tool publishes `imu/head` at 100 Hz into the running simulation (the
//! simulator's own head tracker is switched off) and shows what the display says and what the
//! chair does on one terminal line. `--input gaze` drives with the qualitative head joystick.

use crate::{prepare, realtime, write_file, RunArgs};
use rolland_messages::*;
use rolland_runtime::{monotonic_ns, signals, Ipc};
use std::io::{IsTerminal, Read, Write};
use std::path::PathBuf;
use std::time::Duration;

#[derive(clap::Args, Clone)]
pub struct DriveArgs {
    #[arg(default_value_os_t = crate::project_file("rt_config/sim.toml"))]
    pub deployment: PathBuf,
    #[arg(long, default_value_os_t = crate::project_file("scenarios/head_joystick.toml"))]
    pub scenario: PathBuf,
    /// `head` (the quantitative head joystick) or `gaze` (look at a spot, hold the gaze).
    #[arg(long, default_value = "head")]
    pub input: String,
    /// End after this long, s (default: the scenario's duration, or `q`).
    #[arg(long)]
    pub duration: Option<f64>,
    #[arg(long)]
    pub run_id: Option<String>,
}

/// One key step of the head, degrees.
const STEP_DEG: f64 = 5.0;
const YAW_STEP_DEG: f64 = 10.0;

pub fn command(args: &DriveArgs) -> Result<(), String> {
    if !["head", "gaze"].contains(&args.input.as_str()) {
        return Err(format!("--input {}: expected head or gaze", args.input));
    }
    let dir = std::env::temp_dir().join(format!("rolland-drive-{}", std::process::id()));
    let mut table = crate::experiment::deployment_table(&args.deployment)?;
    if let Some(p) = crate::experiment::params_of(&mut table, "sim") {
        p.insert("head_tracker".into(), false.into());
    }
    if let Some(p) = crate::experiment::params_of(&mut table, "hmi") {
        p.insert("input".into(), args.input.clone().into());
    }
    let deployment = dir.join("drive.toml");
    write_file(
        &deployment,
        &toml::to_string(&table).map_err(|e| e.to_string())?,
    )?;
    let mut run = RunArgs::quiet_run(deployment, args.scenario.clone(), args.duration);
    run.run_id = args.run_id.clone();
    let prepared = prepare(&run)?;
    let end_after = (prepared.scenario.duration_s * 1e9) as u64;
    let result = realtime::with_running_set(&run, &prepared, |ipc, _, epoch| {
        let _raw = RawTerminal::enter();
        drive(ipc, epoch, end_after)
    });
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!();
    result
}

/// The head the keys hold, degrees, and whether `c` asked for a calibration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct KeyHead {
    pub pitch: f64,
    pub roll: f64,
    pub yaw: f64,
    pub calibrate: bool,
}

impl KeyHead {
    /// Applies the keys in `bytes`; `false` once `q` (or Ctrl-C) was pressed.
    pub fn keys(&mut self, bytes: &[u8]) -> bool {
        let mut i = 0;
        while i < bytes.len() {
            match &bytes[i..] {
                [0x1b, b'[', k, ..] => {
                    match k {
                        b'A' => self.pitch += STEP_DEG,
                        b'B' => self.pitch -= STEP_DEG,
                        b'D' => self.roll += STEP_DEG,
                        b'C' => self.roll -= STEP_DEG,
                        _ => {}
                    }
                    i += 3;
                    continue;
                }
                [b'q' | 3, ..] => return false,
                [b' ', ..] => *self = Self::default(),
                [b'c', ..] => self.calibrate = true,
                [b',', ..] => self.yaw += YAW_STEP_DEG,
                [b'.', ..] => self.yaw -= YAW_STEP_DEG,
                _ => {}
            }
            i += 1;
        }
        self.pitch = self.pitch.clamp(-60.0, 60.0);
        self.roll = self.roll.clamp(-60.0, 60.0);
        self.yaw = self.yaw.clamp(-170.0, 170.0);
        true
    }
}

fn drive(ipc: &Ipc, epoch: u64, end_after: u64) -> Result<(), String> {
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut head_pub = ipc.publisher(topics::IMU_HEAD).map_err(e)?;
    let mut status = ipc.subscriber(topics::HMI_STATUS).map_err(e)?;
    let mut safe = ipc.subscriber(topics::CMD_SAFE).map_err(e)?;
    let mut truth = ipc.subscriber(topics::SIM_TRUTH).map_err(e)?;
    let mut request = ipc.publisher(topics::HMI_REQUEST).map_err(e)?;
    let mut head = KeyHead::default();
    let mut stdin = NonBlockingStdin::new();
    let (mut seq, mut next_line) = (0u64, 0u64);
    let mut out = std::io::stderr();
    while monotonic_ns().saturating_sub(epoch) < end_after && !signals::termination_requested() {
        if !head.keys(&stdin.read()) {
            break;
        }
        let now = monotonic_ns();
        if std::mem::take(&mut head.calibrate) {
            request
                .publish_with(now, now, |r| r.request = HMI_REQUEST_CALIBRATE)
                .map_err(e)?;
        }
        seq += 1;
        // A real tracker's reading always moves a little (a frozen one is a fault).
        let jitter = 1e-4 * (seq % 3) as f64;
        let reading = HeadOrientation {
            header: Header {
                seq,
                stamp_ns: now,
                origin_ns: now,
            },
            pitch: head.pitch.to_radians() + jitter,
            roll: head.roll.to_radians() + jitter,
            yaw: head.yaw.to_radians() + jitter,
        };
        head_pub.publish_copy(&reading).map_err(e)?;
        status.drain(|_| {}).map_err(e)?;
        safe.drain(|_| {}).map_err(e)?;
        truth.drain(|_| {}).map_err(e)?;
        if now >= next_line {
            next_line = now + 100_000_000;
            let line = status_line(&head, status.get(), safe.get(), truth.get());
            let _ = write!(out, "\r\x1b[2K{line}");
            let _ = out.flush();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Ok(())
}

/// `rolland calibrate`: asks the running set's hmi for a new calibration of the head
/// joystick (the carer's button).
pub fn calibrate(run_id: &str) -> Result<(), String> {
    let ipc = crate::attach::attach(run_id, "calibrate")?;
    let e = |e: rolland_runtime::IpcError| e.to_string();
    let mut status = ipc.subscriber(topics::HMI_STATUS).map_err(e)?;
    let mut request = ipc.publisher(topics::HMI_REQUEST).map_err(e)?;
    let now = monotonic_ns();
    let deadline = now + 2_000_000_000;
    while monotonic_ns() < deadline {
        // Published until heard: a subscriber may connect after the first sample.
        request
            .publish_with(now, now, |r| r.request = HMI_REQUEST_CALIBRATE)
            .map_err(e)?;
        std::thread::sleep(Duration::from_millis(50));
        status.drain(|_| {}).map_err(e)?;
        if let Some(s) = status.get().filter(|s| s.header.stamp_ns > now) {
            if s.state == HMI_CALIBRATING {
                println!(
                    "calibrating: {}",
                    status_line(&KeyHead::default(), Some(s), None, None)
                );
                return Ok(());
            }
            if s.input != INPUT_HEAD_JOYSTICK && s.input != INPUT_GAZE {
                return Err("the hmi drives no head joystick: nothing to calibrate".into());
            }
        }
    }
    Err(format!(
        "run `{run_id}`: the hmi did not start a calibration"
    ))
}

/// What the display says and what the chair does, on one line.
pub fn status_line(
    head: &KeyHead,
    s: Option<&HmiStatus>,
    safe: Option<&VelocityCommand>,
    truth: Option<&SimTruth>,
) -> String {
    let display = match s {
        None => "waiting for hmi".to_string(),
        Some(s) => match s.state {
            HMI_CALIBRATING => {
                let phase = rolland_head::CalibrationPhase::from_code(s.calibration_phase);
                let refused = match s.calibration_refused {
                    1 => " (pitch range too small: again)",
                    2 => " (roll range too small: again)",
                    _ => "",
                };
                format!(
                    "calibrating {}/4: {} {:.0}%{refused}",
                    s.calibration_phase,
                    phase.map_or("", |p| p.prompt()),
                    100.0 * s.calibration_progress
                )
            }
            HMI_REARMING => "rest your head".into(),
            HMI_INPUT_FAULT => format!(
                "head tracker fault: {}",
                rolland_head::TrackerFault::from_code(s.tracker_fault).map_or("?", |f| f.name())
            ),
            _ if s.input == INPUT_GAZE && s.dwell > 0.0 => {
                format!("looking at a spot: {:.0}% held", 100.0 * s.dwell)
            }
            _ if s.input == INPUT_GAZE => format!(
                "driving (goal {}, {} directional commands)",
                s.goal_id, s.directions
            ),
            _ => format!("driving: asks v {:+.2} ω {:+.2}", s.v, s.omega),
        },
    };
    let wheels = safe.map_or(String::from("-"), |c| {
        format!("{:+.2} {:+.2}", c.v, c.omega)
    });
    let chair = truth.map_or(String::from("-"), |t| {
        format!("({:.1}, {:.1})", t.pose.x, t.pose.y)
    });
    format!(
        "{display} | head pitch {:+.0}° roll {:+.0}° yaw {:+.0}° | cmd/safe {wheels} | chair {chair}",
        head.pitch, head.roll, head.yaw
    )
}

/// The terminal in raw mode (keys arrive one by one, unechoed) while it lives.
struct RawTerminal(Option<libc::termios>);

impl RawTerminal {
    fn enter() -> Self {
        if !std::io::stdin().is_terminal() {
            return Self(None);
        }
        // SAFETY: termios is plain data; tcgetattr fills it for fd 0, which is a terminal.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(0, &mut t) != 0 {
                return Self(None);
            }
            let saved = t;
            libc::cfmakeraw(&mut t);
            t.c_oflag |= libc::OPOST; // keep "\n" as a new line on screen
            libc::tcsetattr(0, libc::TCSANOW, &t);
            Self(Some(saved))
        }
    }
}

impl Drop for RawTerminal {
    fn drop(&mut self) {
        if let Some(t) = self.0 {
            // SAFETY: restores the attributes read in `enter`.
            unsafe {
                libc::tcsetattr(0, libc::TCSANOW, &t);
            }
        }
    }
}

/// Standard input without blocking: whatever bytes have arrived.
struct NonBlockingStdin;

impl NonBlockingStdin {
    fn new() -> Self {
        Self
    }

    fn read(&mut self) -> Vec<u8> {
        let mut fds = libc::pollfd {
            fd: 0,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd, no wait.
        let ready = unsafe { libc::poll(&mut fds, 1, 0) };
        if ready <= 0 || fds.revents & libc::POLLIN == 0 {
            return Vec::new();
        }
        let mut buf = [0u8; 64];
        match std::io::stdin().read(&mut buf) {
            Ok(n) => buf[..n].to_vec(),
            Err(_) => Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_keys_tilt_and_turn_the_head_and_q_ends() {
        let mut h = KeyHead::default();
        assert!(h.keys(b"\x1b[A\x1b[A\x1b[D,"));
        assert_eq!((h.pitch, h.roll, h.yaw), (10.0, 5.0, 10.0));
        assert!(h.keys(b"\x1b[B\x1b[C\x1b[C."));
        assert_eq!((h.pitch, h.roll, h.yaw), (5.0, -5.0, 0.0));
        assert!(h.keys(b" "));
        assert_eq!(h, KeyHead::default());
        assert!(h.keys(b"c") && h.calibrate);
        h.calibrate = false;
        for _ in 0..20 {
            h.keys(b"\x1b[A");
        }
        assert_eq!(h.pitch, 60.0, "held within the tracker's range");
        assert!(!h.keys(b"\x1b[Aq"));
        assert!(!h.keys(&[3]), "Ctrl-C ends too");
    }

    #[test]
    fn the_status_line_says_what_the_display_asks() {
        let s = HmiStatus {
            state: HMI_CALIBRATING,
            calibration_phase: 2,
            calibration_progress: 0.5,
            ..Default::default()
        };
        let line = status_line(&KeyHead::default(), Some(&s), None, None);
        assert!(line.contains("calibrating 2/4") && line.contains("back") && line.contains("50%"));
        let s = HmiStatus {
            state: HMI_INPUT_FAULT,
            tracker_fault: TRACKER_FROZEN,
            ..Default::default()
        };
        assert!(status_line(&KeyHead::default(), Some(&s), None, None).contains("frozen"));
    }
}
