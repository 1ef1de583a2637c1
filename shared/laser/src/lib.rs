//! The laser scanners' driver (issue 16 item 1). A scanner's protocol is a byte codec without
//! I/O: [`scip`] is SCIP 2.0, the protocol of Hokuyo's URG/UTM scanners, the default.
//! [`clock`] maps the scanner's counter onto the PC's clock.

pub mod beams;
pub mod clock;
pub mod emulator;
pub mod scip;
pub mod session;
