//! The base's driver (issue 16 item 3): two CANopen CiA 402 drives in profile-velocity mode.
//! [`can`] is a CAN frame, [`slcan`] the serial-line CAN of USB–CAN adapters, [`canopen`]
//! the CANopen messages, [`cia402`] the drive profile's state machine, [`drive`] an emulated
//! drive, [`session`] the driver's conversation with the two drives, [`transport`] the
//! driver's side of an slcan adapter and [`adapter`] an emulated one — no I/O; [`bus`] is the
//! driver's bus by either transport, an slcan adapter on a serial device or a SocketCAN
//! interface ([`socketcan`]); [`process`] is the base process.

pub mod adapter;
pub mod bus;
pub mod can;
pub mod canopen;
pub mod cia402;
pub mod drive;
pub mod process;
pub mod session;
pub mod slcan;
pub mod socketcan;
pub mod transport;

pub use process::{BaseDriver, BaseParams};
