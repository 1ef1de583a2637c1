//! A driver's `DeviceStatus`, kept across its device's openings (its protocol counts from 0
//! each time the device is opened again), published once a second and on every change of state.

use crate::LinkState;
use rolland_messages::{DeviceStatus, Zeroable, DEVICE_ABSENT};

pub struct StatusKeeper {
    status: DeviceStatus,
    /// The protocol's counts of the earlier openings.
    earlier: DeviceStatus,
    next_ns: u64,
}

impl Default for StatusKeeper {
    fn default() -> Self {
        let mut status = DeviceStatus::zeroed();
        status.drift_ppm = f64::NAN;
        Self {
            status,
            earlier: DeviceStatus::zeroed(),
            next_ns: 0,
        }
    }
}

impl StatusKeeper {
    /// The device opened again: `last` holds the protocol's counts of the opening before.
    pub fn reopened(&mut self, last: &DeviceStatus) {
        add_counts(&mut self.earlier, last);
    }

    /// The protocol's state and counts now (`current`) and the link's; true when the status is
    /// due to be published.
    pub fn update(&mut self, now_ns: u64, current: &DeviceStatus, link: &dyn LinkState) -> bool {
        let was = self.status.state;
        let mut s = self.earlier;
        add_counts(&mut s, current);
        s.header = self.status.header;
        s.published = self.status.published;
        s.state = if link.is_open() {
            current.state
        } else {
            DEVICE_ABSENT
        };
        (s.opens, s.lost) = (link.opens(), link.lost());
        (s.drift_ppm, s.latency_ns) = (current.drift_ppm, current.latency_ns);
        self.status = s;
        let due = now_ns >= self.next_ns || s.state != was;
        if due {
            self.next_ns = now_ns + 1_000_000_000;
        }
        due
    }

    /// A message was published from the device's data.
    pub fn published(&mut self) {
        self.status.published += 1;
    }

    pub fn status(&self) -> &DeviceStatus {
        &self.status
    }
}

fn add_counts(into: &mut DeviceStatus, from: &DeviceStatus) {
    into.frames += from.frames;
    into.broken += from.broken;
    into.refused += from.refused;
    into.timeouts += from.timeouts;
    into.restarts += from.restarts;
}
