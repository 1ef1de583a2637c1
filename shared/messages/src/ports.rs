//! Ports: how a process reads and writes topics, whatever carries them.
//!
//! A process declares its ports once against a [`Bus`]; the real-time shell opens them on
//! iceoryx2 shared memory, the lockstep runner on an in-memory bus on simulated time, and a
//! census bus only notes which topics a process reads and writes. The topic's type fixes the
//! payload type at compile time on every bus.

use crate::{Message, Topic};

/// What a port operation failed at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortFailure {
    /// The topic's service or port could not be opened.
    Open,
    /// No sample could be loaned to write into (the publisher's samples are all in flight).
    Loan,
    /// A written sample could not be delivered.
    Send,
    /// Receiving failed (a corrupted or vanished service).
    Receive,
    /// The topic's listeners could not be woken.
    Notify,
}

impl PortFailure {
    pub fn name(self) -> &'static str {
        match self {
            PortFailure::Open => "open",
            PortFailure::Loan => "loan",
            PortFailure::Send => "send",
            PortFailure::Receive => "receive",
            PortFailure::Notify => "notify",
        }
    }
}

/// A failed port operation: which topic, what failed, and the carrier's own words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PortError {
    pub topic: String,
    pub failure: PortFailure,
    pub detail: String,
}

impl core::fmt::Display for PortError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let (what, topic) = (self.failure.name(), &self.topic);
        write!(f, "{what} on `{topic}`: {}", self.detail)
    }
}

impl std::error::Error for PortError {}

/// The newest message of a topic, as the process last took it.
pub trait Reader<M> {
    /// Takes what arrived since the last call and keeps the newest; true if anything did.
    fn refresh(&mut self) -> Result<bool, PortError>;
    /// The newest message taken, if any has ever arrived.
    fn latest(&self) -> Option<&M>;
}

/// Writes messages of a topic in place.
pub trait Writer<M: Message> {
    /// Writes one message: `fill` gets a zero-filled payload, then the sequence number and,
    /// given `stamps` = `(stamp_ns, origin_ns)`, the stamps are set; with `None` the stamps
    /// are those `fill` wrote (steps that know them only once they have run).
    fn write(
        &mut self,
        stamps: Option<(u64, u64)>,
        fill: impl FnOnce(&mut M),
    ) -> Result<(), PortError>;

    /// Whether anyone may read what is written (a runner that knows there is no reader says
    /// so, and a costly output can be skipped).
    fn wanted(&self) -> bool {
        true
    }

    /// Writes a copy of `msg`, stamps as in its header.
    fn write_copy(&mut self, msg: &M) -> Result<(), PortError>
    where
        M: Copy,
    {
        self.write(None, |p| *p = *msg)
    }
}

/// What carries topics: opens readers and writers of typed topics.
pub trait Bus {
    type Reader<M: Message>: Reader<M>;
    type Writer<M: Message>: Writer<M>;
    fn reader<M: Message>(&mut self, topic: Topic<M>) -> Result<Self::Reader<M>, PortError>;
    fn writer<M: Message>(&mut self, topic: Topic<M>) -> Result<Self::Writer<M>, PortError>;
}

/// A bus that carries nothing and notes which topics were opened: what a process reads and
/// writes, from the same declaration that opens its real ports.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Census {
    pub reads: Vec<&'static str>,
    pub writes: Vec<&'static str>,
}

/// A port of the [`Census`]: never holds a message, writes go nowhere.
pub struct Noted;

impl<M> Reader<M> for Noted {
    fn refresh(&mut self) -> Result<bool, PortError> {
        Ok(false)
    }
    fn latest(&self) -> Option<&M> {
        None
    }
}

impl<M: Message> Writer<M> for Noted {
    fn write(&mut self, _: Option<(u64, u64)>, _: impl FnOnce(&mut M)) -> Result<(), PortError> {
        Ok(())
    }
}

impl Bus for Census {
    type Reader<M: Message> = Noted;
    type Writer<M: Message> = Noted;
    fn reader<M: Message>(&mut self, topic: Topic<M>) -> Result<Noted, PortError> {
        self.reads.push(topic.name);
        Ok(Noted)
    }
    fn writer<M: Message>(&mut self, topic: Topic<M>) -> Result<Noted, PortError> {
        self.writes.push(topic.name);
        Ok(Noted)
    }
}

/// Copies a whole payload. Messages are plain `#[repr(C)]` data without `Drop` (iceoryx2
/// requires it of every payload), so a byte copy is a valid value; no stack temporary of a
/// large grid.
pub fn copy_payload<T: Message>(dst: &mut T, src: &T) {
    // SAFETY: T is plain data (see above); dst and src are distinct references.
    unsafe { core::ptr::copy_nonoverlapping(src as *const T, dst as *mut T, 1) }
}

/// Zero-fills a payload in place (all-zero is a valid value of every [`Message`]).
pub fn zero_payload<T: Message>(dst: &mut T) {
    // SAFETY: T is Zeroable: all-zero bytes are a valid value; no Drop to skip.
    unsafe { core::ptr::write_bytes(dst as *mut T, 0, 1) }
}
