//! The lockstep runner's bus: the newest message of every topic in memory, written in place
//! and copied to each reader when it refreshes, as iceoryx2 would hand it over. Sequence
//! numbers count per topic over the whole run (a restarted writer goes on counting), which the
//! triggers of the runner follow. No allocation once every topic has carried a message.

use rolland_messages::{
    copy_payload, zero_payload, Bus, Message, PortError, Reader, Topic, Writer,
};
use std::any::Any;
use std::cell::{Cell, Ref, RefCell};
use std::collections::BTreeMap;
use std::rc::Rc;

struct TopicState<M> {
    newest: RefCell<Option<Box<M>>>,
    seq: Cell<u64>,
    readers: Cell<usize>,
}

/// How often a topic was written, without its type (what triggers compare).
trait Counters {
    fn written(&self) -> u64;
}

impl<M> Counters for TopicState<M> {
    fn written(&self) -> u64 {
        self.seq.get()
    }
}

/// The topics of one lockstep run.
#[derive(Default)]
pub struct MemoryBus {
    typed: BTreeMap<&'static str, Rc<dyn Any>>,
    counters: BTreeMap<&'static str, Rc<dyn Counters>>,
    /// Topics written since [`MemoryBus::drain_written`], in order.
    written: Rc<RefCell<Vec<&'static str>>>,
}

impl MemoryBus {
    fn topic<M: Message>(&mut self, topic: Topic<M>) -> Rc<TopicState<M>> {
        if let Some(t) = self
            .typed
            .get(topic.name)
            .and_then(|t| t.clone().downcast().ok())
        {
            return t;
        }
        // A name always has one type: `Topic` constants bind them.
        let state = Rc::new(TopicState::<M> {
            newest: RefCell::new(None),
            seq: Cell::new(0),
            readers: Cell::new(0),
        });
        self.typed.insert(topic.name, state.clone());
        self.counters.insert(topic.name, state.clone());
        state
    }

    /// Messages written on the topic named `name` so far.
    pub fn written(&self, name: &str) -> u64 {
        self.counters.get(name).map_or(0, |c| c.written())
    }

    /// The newest message of `topic`, if one was written.
    pub fn latest<M: Message>(&self, topic: Topic<M>) -> Option<Ref<'_, M>> {
        let t = self
            .typed
            .get(topic.name)?
            .downcast_ref::<TopicState<M>>()?;
        Ref::filter_map(t.newest.borrow(), |m| m.as_deref()).ok()
    }

    /// Calls `f` with every topic written since the last call, in the order written.
    pub fn drain_written(&self, mut f: impl FnMut(&'static str)) {
        let mut written = self.written.borrow_mut();
        for name in written.iter() {
            f(name);
        }
        written.clear();
    }
}

/// A reader of the [`MemoryBus`]: its own copy of the newest message.
pub struct MemoryReader<M: Message> {
    topic: Rc<TopicState<M>>,
    seen: u64,
    copy: Option<Box<M>>,
}

impl<M: Message> Reader<M> for MemoryReader<M> {
    fn refresh(&mut self) -> Result<bool, PortError> {
        let seq = self.topic.seq.get();
        if seq == self.seen {
            return Ok(false);
        }
        self.seen = seq;
        if let Some(newest) = self.topic.newest.borrow().as_deref() {
            copy_payload(&mut **self.copy.get_or_insert_with(M::boxed), newest);
        }
        Ok(true)
    }
    fn latest(&self) -> Option<&M> {
        self.copy.as_deref()
    }
}

impl<M: Message> Drop for MemoryReader<M> {
    fn drop(&mut self) {
        self.topic
            .readers
            .set(self.topic.readers.get().saturating_sub(1));
    }
}

/// A writer of the [`MemoryBus`].
pub struct MemoryWriter<M: Message> {
    topic: Rc<TopicState<M>>,
    name: &'static str,
    written: Rc<RefCell<Vec<&'static str>>>,
}

impl<M: Message> Writer<M> for MemoryWriter<M> {
    fn write(
        &mut self,
        stamps: Option<(u64, u64)>,
        fill: impl FnOnce(&mut M),
    ) -> Result<(), PortError> {
        let mut newest = self.topic.newest.borrow_mut();
        let msg = newest.get_or_insert_with(M::boxed);
        zero_payload(&mut **msg);
        fill(msg);
        let seq = self.topic.seq.get() + 1;
        self.topic.seq.set(seq);
        let h = msg.header_mut();
        h.seq = seq;
        if let Some((stamp_ns, origin_ns)) = stamps {
            (h.stamp_ns, h.origin_ns) = (stamp_ns, origin_ns);
        }
        self.written.borrow_mut().push(self.name);
        Ok(())
    }
    fn wanted(&self) -> bool {
        self.topic.readers.get() > 0
    }
}

impl Bus for MemoryBus {
    type Reader<M: Message> = MemoryReader<M>;
    type Writer<M: Message> = MemoryWriter<M>;
    fn reader<M: Message>(&mut self, topic: Topic<M>) -> Result<MemoryReader<M>, PortError> {
        let topic = self.topic(topic);
        topic.readers.set(topic.readers.get() + 1);
        Ok(MemoryReader {
            topic,
            seen: 0,
            copy: None,
        })
    }
    fn writer<M: Message>(&mut self, topic: Topic<M>) -> Result<MemoryWriter<M>, PortError> {
        Ok(MemoryWriter {
            name: topic.name,
            topic: self.topic(topic),
            written: self.written.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_messages::{topics, VelocityCommand};

    #[test]
    fn a_reader_sees_the_newest_message_once_and_counts_as_wanting_it() {
        let mut bus = MemoryBus::default();
        let mut w = bus.writer(topics::CMD_USER).unwrap();
        assert!(!w.wanted(), "nobody reads yet");
        let mut r = bus.reader(topics::CMD_USER).unwrap();
        assert!(w.wanted());
        assert!(!r.refresh().unwrap() && r.latest().is_none());
        for v in [0.1, 0.2] {
            w.write(Some((5, 4)), |c| c.v = v).unwrap();
        }
        assert!(r.refresh().unwrap());
        let got = r.latest().unwrap();
        assert_eq!((got.v, got.header.seq, got.header.stamp_ns), (0.2, 2, 5));
        assert!(!r.refresh().unwrap(), "nothing new");
        assert_eq!(bus.written("cmd/user"), 2);
        let mut order = Vec::new();
        bus.drain_written(|t| order.push(t));
        assert_eq!(order, ["cmd/user", "cmd/user"]);
        drop(r);
        assert!(!w.wanted(), "the reader is gone");
        let _: Option<Ref<'_, VelocityCommand>> = bus.latest(topics::CMD_USER);
    }
}
