//! Fault injection at the publisher: what `rolland fault` orders a process to do to one of its
//! topics (drop, duplicate, delay, corrupt a fraction of the messages, freeze the data or the
//! clock). Only a deployment with `fault_injection = true` creates these hooks; without them a
//! publisher sends exactly what its step wrote.
//!
//! The decision is a pure function of the active orders, the topic, the time and a seeded
//! draw ([`FaultBook::decide`]); [`crate::ipc::Pub`] carries it out on the loaned sample.

use rolland_messages::*;

/// What a publisher does with one message.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Decision {
    pub drop: bool,
    pub duplicate: bool,
    /// Hold the message back this long.
    pub delay_ns: Option<u64>,
    pub non_finite: bool,
    /// Odometry jump, m.
    pub jump_m: Option<f64>,
    /// Keep sending the payload of the first affected message.
    pub frozen_data: bool,
    /// Keep the stamps of the first affected message.
    pub stalled_clock: bool,
}

impl Decision {
    pub fn is_clean(&self) -> bool {
        *self == Self::default()
    }
}

#[derive(Debug, Clone)]
struct Active {
    order: FaultOrder,
    topic: String,
    draws: u64,
}

/// The orders this process has received and not yet seen end.
#[derive(Debug, Default)]
pub struct FaultBook {
    process: String,
    active: Vec<Active>,
}

impl FaultBook {
    pub fn new(process: &str) -> Self {
        Self {
            process: process.to_string(),
            active: Vec::new(),
        }
    }

    /// Takes an order: kept if it is for this process; `FAULT_NONE` cancels the orders on its
    /// topic (every topic if the topic is empty).
    pub fn on_order(&mut self, o: &FaultOrder) {
        if o.process.as_str() != self.process {
            return;
        }
        let topic = o.topic.as_str().to_string();
        if o.kind == FAULT_NONE {
            self.active
                .retain(|a| !(topic.is_empty() || a.topic == topic));
            return;
        }
        self.active.push(Active {
            order: *o,
            topic,
            draws: 0,
        });
    }

    /// Forgets the orders that have ended.
    pub fn expire(&mut self, now_ns: u64) {
        self.active.retain(|a| now_ns < a.order.until_ns);
    }

    pub fn is_empty(&self) -> bool {
        self.active.is_empty()
    }

    /// What to do with the next message on `topic` at `now_ns`.
    pub fn decide(&mut self, topic: &str, now_ns: u64) -> Decision {
        let mut d = Decision::default();
        for a in self.active.iter_mut() {
            if a.topic != topic || now_ns >= a.order.until_ns || now_ns < a.order.header.stamp_ns {
                continue;
            }
            a.draws += 1;
            let o = &a.order;
            // Freezing and jumping affect every message while they last: a fraction of them
            // would be a different fault (flicker), not a frozen device.
            let hit = unit(splitmix(o.seed ^ a.draws.wrapping_mul(0x9E37_79B9))) < o.fraction;
            match o.kind {
                FAULT_DROP if hit => d.drop = true,
                FAULT_DUPLICATE if hit => d.duplicate = true,
                FAULT_DELAY if hit => d.delay_ns = Some(o.delay_ns),
                FAULT_NON_FINITE if hit => d.non_finite = true,
                FAULT_ODOM_JUMP => d.jump_m = Some(o.magnitude),
                FAULT_FROZEN_DATA => d.frozen_data = true,
                FAULT_STALLED_CLOCK => d.stalled_clock = true,
                _ => {}
            }
        }
        d
    }
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn unit(x: u64) -> f64 {
    (x >> 11) as f64 / (1u64 << 53) as f64
}

pub use rolland_messages::copy_payload;

#[cfg(test)]
mod tests {
    use super::*;

    fn order(kind: u32, topic: &str, fraction: f64, until_ns: u64) -> FaultOrder {
        FaultOrder {
            kind,
            process: Name::new("sim"),
            topic: Name::new(topic),
            fraction,
            until_ns,
            seed: 7,
            ..Default::default()
        }
    }

    #[test]
    fn orders_for_other_processes_or_topics_change_nothing() {
        let mut b = FaultBook::new("sim");
        let mut other = order(FAULT_DROP, "odom", 1.0, 1000);
        other.process = Name::new("mapping");
        b.on_order(&other);
        assert!(b.is_empty());
        b.on_order(&order(FAULT_DROP, "odom", 1.0, 1000));
        assert!(b.decide("laser/front", 10).is_clean());
        assert!(b.decide("odom", 10).drop);
    }

    #[test]
    fn the_fraction_is_the_share_of_messages_hit() {
        let mut b = FaultBook::new("sim");
        b.on_order(&order(FAULT_DROP, "odom", 0.3, u64::MAX));
        let hits = (0..10_000).filter(|_| b.decide("odom", 5).drop).count();
        assert!((2_700..3_300).contains(&hits), "{hits}");
        let mut none = FaultBook::new("sim");
        none.on_order(&order(FAULT_DROP, "odom", 0.0, u64::MAX));
        assert!((0..1000).all(|_| !none.decide("odom", 5).drop));
    }

    #[test]
    fn orders_end_on_time_and_can_be_cancelled() {
        let mut b = FaultBook::new("sim");
        b.on_order(&order(FAULT_STALLED_CLOCK, "odom", 1.0, 100));
        assert!(b.decide("odom", 99).stalled_clock);
        assert!(b.decide("odom", 100).is_clean());
        b.expire(100);
        assert!(b.is_empty());
        b.on_order(&order(FAULT_FROZEN_DATA, "laser/front", 1.0, u64::MAX));
        b.on_order(&order(FAULT_NONE, "", 0.0, 0));
        assert!(b.is_empty());
    }
}
