//! The byte links of the drivers and the emulators (issue 16): a driver's [`SerialLink`] to a
//! device named by its path, read without blocking inside a cycle; an emulator's
//! [`EmulatedPort`], a pseudo-terminal whose driver side is linked at a path, so a driver opens
//! an emulated device exactly as it opens a real one; [`clock`], a device's counter onto the
//! PC's clock. The protocols live with their drivers; this crate moves bytes and times them.

pub mod clock;
pub mod status;

use serialport::{SerialPort, TTYPort};
use std::io::{ErrorKind, Read, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The prefix of a device path that names an emulated device of the run: `emulated:NAME` is
/// `<the run's folder>/devices/NAME`, where the simulator's emulate mode links it.
pub const EMULATED: &str = "emulated:";

/// Why a link could not be opened or was lost.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    /// Nothing is at the path (unplugged, or never there).
    #[error("{path}: no such device")]
    Missing { path: String },
    /// The path is there but could not be opened as a serial device.
    #[error("{path}: cannot open: {why}")]
    Open { path: String, why: String },
    /// The open device failed (unplugged, or the emulator gone).
    #[error("{path}: lost: {why}")]
    Lost { path: String, why: String },
    /// An `emulated:` path outside a live run (no run folder to find it in).
    #[error("{device}: an emulated device exists only in a live run (rolland run)")]
    NoRun { device: String },
}

/// The path a driver's `device` parameter names: `emulated:NAME` inside the run's folder,
/// anything else as it is.
pub fn resolve(device: &str, run_dir: Option<&Path>) -> Result<PathBuf, LinkError> {
    match device.strip_prefix(EMULATED) {
        None => Ok(PathBuf::from(device)),
        Some(name) => match run_dir {
            Some(dir) => Ok(emulated_path(dir, name)),
            None => Err(LinkError::NoRun {
                device: device.to_string(),
            }),
        },
    }
}

/// Checks a driver's `device` parameter (`field` names it): not empty, and before a run starts
/// (`live` false) a real device must be there — a running driver whose device goes away waits
/// for it instead.
pub fn check_device(field: &str, device: &str, live: bool, what: &str) -> Result<(), String> {
    if device.trim().is_empty() {
        return Err(format!("{field}: must name the {what}'s serial device"));
    }
    let real = !device.starts_with(EMULATED);
    if !live && real && !Path::new(device).exists() {
        return Err(format!(
            "{field}: {device}: no such device (is the {what} plugged in and powered?)"
        ));
    }
    Ok(())
}

/// The path a driver's set-up opens: refused outside a live set (a lockstep run, a replay, a
/// tool's check touch no device), else `device` resolved as [`resolve`] does.
pub fn driver_path(device: &str, live: bool, run_dir: Option<&Path>) -> Result<PathBuf, String> {
    if !live {
        return Err("a device driver runs only in a live set (rolland run)".into());
    }
    resolve(device, run_dir).map_err(|e| e.to_string())
}

/// Where emulated device `name` of the run in `run_dir` is linked.
pub fn emulated_path(run_dir: &Path, name: &str) -> PathBuf {
    run_dir.join("devices").join(name)
}

/// A driver's open serial device.
pub struct SerialLink {
    port: TTYPort,
    path: String,
}

impl SerialLink {
    /// Opens `path` raw, 8N1, at `baud` (a USB device's ACM port ignores it), exclusively.
    pub fn open(path: &Path, baud: u32) -> Result<Self, LinkError> {
        let name = path.display().to_string();
        if !path.exists() {
            return Err(LinkError::Missing { path: name });
        }
        let port = serialport::new(name.clone(), baud)
            .timeout(Duration::ZERO)
            .open_native()
            .map_err(|e| LinkError::Open {
                path: name.clone(),
                why: e.to_string(),
            })?;
        Ok(Self { port, path: name })
    }

    /// Appends what has come to `out` without waiting; the count, or why the device is gone.
    pub fn read_available(&mut self, out: &mut Vec<u8>) -> Result<usize, LinkError> {
        read_available(&mut self.port, out).map_err(|why| LinkError::Lost {
            path: self.path.clone(),
            why,
        })
    }

    /// Writes all of `bytes` (a command line: short, the device's buffer takes it).
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        let lost = |e: std::io::Error| LinkError::Lost {
            path: self.path.clone(),
            why: e.to_string(),
        };
        let _ = self.port.set_timeout(Duration::from_millis(20));
        let written = self.port.write_all(bytes).map_err(lost);
        let _ = self.port.set_timeout(Duration::ZERO);
        written
    }

    pub fn path(&self) -> &str {
        &self.path
    }
}

/// What a driver's status says of its device's link: open now, how often opened and lost.
pub trait LinkState {
    fn is_open(&self) -> bool;
    fn opens(&self) -> u32;
    fn lost(&self) -> u32;
}

impl LinkState for DriverLink {
    fn is_open(&self) -> bool {
        self.link.is_some()
    }
    fn opens(&self) -> u32 {
        self.opens
    }
    fn lost(&self) -> u32 {
        self.lost
    }
}

/// A driver's device as its cycle sees it: opened when due (every `reopen_ns` while missing or
/// lost), read and written without waiting; a failure closes it and is counted. It says why it
/// cannot open once per change of reason, on stderr under `label`.
pub struct DriverLink {
    label: &'static str,
    path: PathBuf,
    baud: u32,
    reopen_ns: u64,
    link: Option<SerialLink>,
    next_open_ns: u64,
    said: Option<LinkError>,
    /// Times the device was opened, and lost.
    pub opens: u32,
    pub lost: u32,
}

impl DriverLink {
    pub fn new(label: &'static str, path: PathBuf, baud: u32, reopen_ns: u64) -> Self {
        Self {
            label,
            path,
            baud,
            reopen_ns,
            link: None,
            next_open_ns: 0,
            said: None,
            opens: 0,
            lost: 0,
        }
    }

    pub fn is_open(&self) -> bool {
        self.link.is_some()
    }

    /// Opens the device when it is due; true when it has just opened (the protocol starts over).
    pub fn open_when_due(&mut self, now_ns: u64) -> bool {
        if self.link.is_some() || now_ns < self.next_open_ns {
            return false;
        }
        self.next_open_ns = now_ns + self.reopen_ns;
        match SerialLink::open(&self.path, self.baud) {
            Ok(link) => {
                eprintln!("{}: {} opened", self.label, link.path());
                self.link = Some(link);
                self.opens += 1;
                self.said = None;
                true
            }
            Err(e) => {
                if self.said.as_ref() != Some(&e) {
                    let ms = self.reopen_ns / 1_000_000;
                    eprintln!("{}: {e}; trying again every {ms} ms", self.label);
                    self.said = Some(e);
                }
                false
            }
        }
    }

    /// Appends what has come to `into`; false if the device is not open (or has just failed).
    pub fn read(&mut self, into: &mut Vec<u8>) -> bool {
        let Some(link) = self.link.as_mut() else {
            return false;
        };
        let read = link.read_available(into);
        self.keep(read)
    }

    /// Writes `bytes` (nothing to write: nothing done); a failure closes the device.
    pub fn write(&mut self, bytes: &[u8]) {
        if let (Some(link), false) = (self.link.as_mut(), bytes.is_empty()) {
            let written = link.write_all(bytes);
            self.keep(written);
        }
    }

    fn keep<T>(&mut self, r: Result<T, LinkError>) -> bool {
        match r {
            Ok(_) => true,
            Err(e) => {
                eprintln!("{}: {e}", self.label);
                self.link = None;
                self.lost += 1;
                false
            }
        }
    }
}

/// Reads until nothing more is waiting; `Err` once the other side has hung up or failed.
fn read_available(port: &mut TTYPort, out: &mut Vec<u8>) -> Result<usize, String> {
    let mut buf = [0u8; 4096];
    let mut total = 0;
    loop {
        match port.read(&mut buf) {
            Ok(0) => return Err("end of file".into()),
            Ok(n) => {
                out.extend_from_slice(&buf[..n]);
                total += n;
            }
            Err(e) if e.kind() == ErrorKind::TimedOut || e.kind() == ErrorKind::WouldBlock => {
                return Ok(total)
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(e) => return Err(e.to_string()),
        }
    }
}

/// An emulated device: a pseudo-terminal whose driver side is linked at `link`. The emulator
/// keeps the driver side open too, so a driver that closes and reopens it (a restart) finds
/// the device as it left it.
pub struct EmulatedPort {
    device: TTYPort,
    _driver_side: TTYPort,
    link: PathBuf,
    /// Bytes the driver did not take in time (its side's buffer full), dropped as a real
    /// device's transmit buffer overflows.
    pub dropped: u64,
}

impl EmulatedPort {
    /// A new pseudo-terminal linked at `link` (its folder made; a stale link replaced).
    pub fn create(link: &Path) -> Result<Self, LinkError> {
        let fail = |why: String| LinkError::Open {
            path: link.display().to_string(),
            why,
        };
        let (device, driver_side) = TTYPort::pair().map_err(|e| fail(e.to_string()))?;
        let target = driver_side
            .name()
            .ok_or_else(|| fail("the pseudo-terminal has no name".into()))?;
        if let Some(dir) = link.parent() {
            std::fs::create_dir_all(dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
        }
        let _ = std::fs::remove_file(link);
        std::os::unix::fs::symlink(&target, link).map_err(|e| fail(e.to_string()))?;
        set_nonblocking(&device).map_err(|e| fail(e.to_string()))?;
        let mut device = device;
        let _ = device.set_timeout(Duration::ZERO);
        Ok(Self {
            device,
            _driver_side: driver_side,
            link: link.to_path_buf(),
            dropped: 0,
        })
    }

    /// Appends what the driver has written to `out` (nothing, if it failed).
    pub fn read_available(&mut self, out: &mut Vec<u8>) -> usize {
        read_available(&mut self.device, out).unwrap_or(0)
    }

    /// Sends `bytes` as far as the driver side takes them; the rest is dropped and counted.
    pub fn send(&mut self, mut bytes: &[u8]) {
        while !bytes.is_empty() {
            match self.device.write(bytes) {
                Ok(0) => break,
                Ok(n) => bytes = &bytes[n..],
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(_) => break,
            }
        }
        self.dropped += bytes.len() as u64;
    }

    pub fn link(&self) -> &Path {
        &self.link
    }
}

impl Drop for EmulatedPort {
    /// The device unplugged: its link goes with it.
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.link);
    }
}

fn set_nonblocking(port: &TTYPort) -> std::io::Result<()> {
    let fd = port.as_raw_fd();
    // SAFETY: fcntl on a descriptor this port owns; only the status flags change.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wait_for(mut f: impl FnMut() -> bool) -> bool {
        (0..2000).any(|_| {
            std::thread::sleep(Duration::from_millis(2));
            f()
        })
    }

    #[test]
    fn a_driver_opens_an_emulated_device_by_its_path_and_bytes_flow_both_ways() {
        let dir = std::env::temp_dir().join(format!("rolland-devices-{}", std::process::id()));
        let path = resolve("emulated:scanner", Some(&dir)).unwrap();
        let mut device = EmulatedPort::create(&path).unwrap();
        let mut link = SerialLink::open(&path, 115_200).unwrap();
        link.write_all(b"VV\n").unwrap();
        let mut got = Vec::new();
        assert!(wait_for(|| {
            device.read_available(&mut got);
            got == b"VV\n"
        }));
        device.send(b"VV\n00P\n\n");
        let mut back = Vec::new();
        assert!(wait_for(|| {
            link.read_available(&mut back).unwrap();
            back == b"VV\n00P\n\n"
        }));
        // Unplugged: the link is gone and the driver's reads fail.
        drop(device);
        assert!(!path.exists());
        assert!(wait_for(|| link.read_available(&mut back).is_err()));
        assert!(matches!(
            SerialLink::open(&path, 115_200),
            Err(LinkError::Missing { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_real_device_that_is_not_there_is_named_before_a_run_and_waited_for_in_one() {
        let missing = check_device(
            "processes.base.params.device",
            "/dev/rolland/none",
            false,
            "adapter",
        );
        assert!(missing
            .unwrap_err()
            .contains("/dev/rolland/none: no such device"));
        // Negative control: a path that exists passes; a live driver waits for its device.
        assert!(check_device("f", "/dev/null", false, "adapter").is_ok());
        assert!(check_device("f", "/dev/rolland/none", true, "adapter").is_ok());
        assert!(check_device("f", "emulated:base", false, "adapter").is_ok());
    }

    #[test]
    fn an_emulated_path_needs_a_run_and_a_real_one_is_taken_as_it_is() {
        assert!(matches!(
            resolve("emulated:x", None),
            Err(LinkError::NoRun { .. })
        ));
        assert_eq!(
            resolve("/dev/ttyACM0", None).unwrap(),
            PathBuf::from("/dev/ttyACM0")
        );
    }
}
