//! The head tracker's driver (issue 16 item 2): an XSens MT speaking the MT low-level
//! communication protocol. [`xbus`] is the message codec and reader, [`session`] the
//! configuration and measurement as a step function, [`emulator`] a tracker as bytes — no
//! I/O; [`process`] is the imu process, whose only I/O is its serial device.

pub mod emulator;
pub mod process;
pub mod session;
pub mod xbus;

pub use process::{ImuDriver, ImuParams};
