//! The laser scanners' driver (issue 16 item 1). A scanner's protocol is a byte codec without
//! I/O: [`scip`] is SCIP 2.0, the protocol of Hokuyo's URG/UTM scanners, the default
//! (`rolland_devices::clock` maps the scanner's counter onto the PC's clock); [`protocol`] is what the laser
//! process ([`process`], the only part with I/O: the serial device) asks of a protocol.

pub mod beams;
pub mod emulator;
pub mod process;
pub mod protocol;
pub mod scip;
pub mod session;

pub use process::{LaserDriver, LaserParams};

/// The front scanner's driver (`laser/front`).
pub type FrontLaser = LaserDriver<false>;
/// The rear scanner's driver (`laser/rear`).
pub type RearLaser = LaserDriver<true>;
