//! The laser scanners' driver (issue 16 item 1). A scanner's protocol is a byte codec without
//! I/O: [`scip`] is SCIP 2.0, the protocol of Hokuyo's URG/UTM scanners, the default.

pub mod scip;
