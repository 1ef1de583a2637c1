//! The driver's side of an slcan adapter: its opening (bit rate, open), CANopen messages out
//! as frame lines, frame lines in as CANopen messages. No I/O: bytes in, bytes out. Lines that
//! are not frames of CANopen messages are counted, never turned into messages.

use crate::canopen::Message;
use crate::slcan::{encode, Command, Event, LineReader};

/// CAN bit rate of the drives' bus: slcan's `S6`, 500 kbit/s.
pub const BITRATE_500K: u8 = 6;

#[derive(Debug, Clone, Default)]
pub struct SlcanTransport {
    reader: LineReader,
    /// Lines that did not parse, frames that are not CANopen messages of the kinds used.
    pub broken: u32,
    pub foreign: u32,
    /// The adapter refused a command or frame (BEL): a bus off, or the channel not open.
    pub refused: u32,
}

impl SlcanTransport {
    /// The lines that open the adapter's channel.
    pub fn open(out: &mut Vec<u8>) {
        encode(&Command::Close, out);
        encode(&Command::Bitrate(BITRATE_500K), out);
        encode(&Command::Open, out);
    }

    pub fn send(m: &Message, out: &mut Vec<u8>) {
        encode(&Command::Send(m.encode()), out);
    }

    /// Bytes from the adapter: every CANopen message among them, in order, into `messages`.
    pub fn receive(&mut self, bytes: &[u8], messages: &mut Vec<Message>) {
        self.reader.push(bytes);
        while let Some(e) = self.reader.next_event() {
            match e {
                Ok(Event::Frame(f)) => match Message::decode(&f) {
                    Ok(m) => messages.push(m),
                    Err(_) => self.foreign += 1,
                },
                Ok(Event::Refused) => self.refused += 1,
                Ok(_) => {}
                Err(_) => self.broken += 1,
            }
        }
    }
}
