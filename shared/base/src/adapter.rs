//! An emulated USB–CAN adapter speaking slcan (the device side, no I/O): it takes the PC's
//! command lines (bit rate, open, close, frames to send), answers CR or BEL, puts the frames on
//! its bus while open, and hands every frame from the bus to the PC as a line. With
//! `bus_off`, it refuses to send and passes nothing on (a bus that has gone off).

use crate::can::CanFrame;
use crate::slcan::{encode_received, Command, Event, LineReader, BEL, CR};

#[derive(Debug, Clone, Default)]
pub struct SlcanAdapter {
    reader: LineReader,
    bitrate: Option<u8>,
    open: bool,
    /// The bus is off (a fault to inject): nothing is sent or received.
    pub bus_off: bool,
}

impl SlcanAdapter {
    /// Bytes from the PC: answers into `to_pc`, frames for the bus into `to_bus`.
    pub fn receive(&mut self, bytes: &[u8], to_pc: &mut Vec<u8>, to_bus: &mut Vec<CanFrame>) {
        self.reader.push(bytes);
        while let Some(e) = self.reader.next_event() {
            let ok = match e {
                Ok(Event::Command(Command::Bitrate(n))) if !self.open => {
                    self.bitrate = Some(n);
                    true
                }
                Ok(Event::Command(Command::Open)) if self.bitrate.is_some() => {
                    self.open = true;
                    true
                }
                Ok(Event::Command(Command::Close)) => {
                    self.open = false;
                    true
                }
                Ok(Event::Frame(f)) if self.open && !self.bus_off => {
                    to_bus.push(f);
                    true
                }
                _ => false,
            };
            // A frame sent is answered `z` by Lawicel adapters; CR by most: CR here.
            to_pc.push(if ok { CR } else { BEL });
        }
    }

    /// A frame from the bus, to the PC while open.
    pub fn from_bus(&mut self, f: &CanFrame, to_pc: &mut Vec<u8>) {
        if self.open && !self.bus_off {
            encode_received(f, to_pc);
        }
    }

    pub fn is_open(&self) -> bool {
        self.open
    }
}
