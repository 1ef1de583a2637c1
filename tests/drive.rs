//! `rolland drive` through a pseudo-terminal: a person at the keyboard is the head tracker.
//! The keys answer the display's calibration prompts, rest the head, pitch it forward — and
//! the chair drives; `c` asks for a new calibration; `q` ends the session and brings the set
//! down.

mod common;
use common::*;
use std::io::{Read, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A pseudo-terminal: (master, slave).
fn openpty() -> (std::fs::File, OwnedFd) {
    let (mut master, mut slave) = (0, 0);
    // SAFETY: openpty fills two descriptors it opened; no name, default attributes.
    let r = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(r, 0, "openpty");
    // SAFETY: both descriptors are open and owned by nobody else.
    unsafe {
        (
            std::fs::File::from_raw_fd(master),
            OwnedFd::from_raw_fd(slave),
        )
    }
}

/// The newest status line on the screen.
fn last_line(screen: &str) -> String {
    screen
        .rsplit("\x1b[2K")
        .next()
        .unwrap_or_default()
        .to_string()
}

struct Screen(Arc<Mutex<String>>);

impl Screen {
    /// Waits until the newest status line passes `f`; that line.
    fn wait(&self, what: &str, f: impl Fn(&str) -> bool) -> String {
        let until = Instant::now() + Duration::from_secs(30);
        loop {
            let line = last_line(&self.0.lock().unwrap());
            if f(&line) {
                return line;
            }
            assert!(
                Instant::now() < until,
                "waited for {what}; the screen: {line}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

fn cmd_safe_v(line: &str) -> f64 {
    line.split("cmd/safe ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0)
}

#[test]
fn a_person_at_the_keyboard_calibrates_and_drives_the_simulated_chair() {
    let _g = serial();
    warm_table_cache();
    let (mut master, slave) = openpty();
    let fd = |f: &OwnedFd| Stdio::from(f.try_clone().unwrap());
    let mut child = Command::new(bin("rolland"))
        .args(["drive", "--duration", "60", "--run-id"])
        .arg(run_id("d"))
        .stdin(fd(&slave))
        .stdout(fd(&slave))
        .stderr(fd(&slave))
        .spawn()
        .unwrap();
    drop(slave);
    let screen = Arc::new(Mutex::new(String::new()));
    let mut reader = master.try_clone().unwrap();
    let sink = screen.clone();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = reader.read(&mut buf) {
            if n == 0 {
                break;
            }
            sink.lock()
                .unwrap()
                .push_str(&String::from_utf8_lossy(&buf[..n]));
        }
    });
    let screen = Screen(screen);
    let mut keys = |k: &str| master.write_all(k.as_bytes()).unwrap();
    let up = "\x1b[A".repeat(8);
    let down = "\x1b[B".repeat(16);
    let (left, right) = ("\x1b[D".repeat(8), "\x1b[C".repeat(16));
    screen.wait("the first posture", |l| l.contains("calibrating 1/4"));
    keys(&up);
    screen.wait("the second posture", |l| l.contains("calibrating 2/4"));
    keys(&down);
    screen.wait("the third posture", |l| l.contains("calibrating 3/4"));
    keys(" ");
    keys(&left);
    screen.wait("the fourth posture", |l| l.contains("calibrating 4/4"));
    keys(&right);
    screen.wait("rest", |l| l.contains("rest your head"));
    keys(" ");
    screen.wait("driving", |l| l.contains("driving"));
    // Pitched forward 25°: the chair drives.
    keys(&"\x1b[A".repeat(5));
    let line = screen.wait("the chair moving", |l| cmd_safe_v(l) > 0.2);
    assert!(line.contains("head pitch +25°"), "{line}");
    // Back to rest: it stops.
    keys(" ");
    screen.wait("the chair stopping", |l| cmd_safe_v(l) < 0.05);
    // `c`: the carer's button asks for a new calibration.
    keys("c");
    screen.wait("a new calibration", |l| l.contains("calibrating 1/4"));
    keys("q");
    let until = Instant::now() + Duration::from_secs(15);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < until, "rolland drive did not end on q");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
}
