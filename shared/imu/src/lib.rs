//! The head tracker's driver (issue 16 item 2): an XSens MT speaking the MT low-level
//! communication protocol. [`xbus`] is the message codec and reader, no I/O.

pub mod xbus;
