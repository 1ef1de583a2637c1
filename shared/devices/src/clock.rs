//! A device's clock onto the PC's: each frame carries the device's counter in milliseconds
//! (SCIP: 24 bits, wrapping every 4.66 h; an XSens tracker's sample counter × its period), and
//! arrives some latency after it was taken. The offset
//! host − device of a scan is the true offset plus that latency, so the smallest offset over
//! the last few seconds is the true one (plus the least latency); taking it over a sliding
//! window follows the two clocks' drift. A scan's stamp is its device time plus that offset —
//! when it was taken, not when the bytes arrived — and never later than its arrival.

/// Offsets remembered: a window of this many scans (at 40 Hz, 3.2 s).
pub const WINDOW: usize = 128;
/// A SCIP scanner's counter range: 24 bits of milliseconds.
pub const COUNTER_MS: u64 = 1 << 24;

/// A scan's stamp on the PC's clock and how long its bytes took to arrive after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamped {
    pub stamp_ns: u64,
    pub latency_ns: u64,
}

#[derive(Debug, Clone)]
pub struct DeviceClock {
    last_raw: Option<u32>,
    wraps: u64,
    offsets: [i64; WINDOW],
    count: usize,
    next: usize,
    /// The first window's offset and when it was seen: the drift is measured from it.
    first: Option<(u64, i64)>,
    /// Times the counter went back by more than a wrap explains (the device was reset).
    pub resets: u32,
    /// Where the counter wraps, ms.
    wrap_ms: u64,
}

impl Default for DeviceClock {
    fn default() -> Self {
        Self {
            last_raw: None,
            wraps: 0,
            offsets: [0; WINDOW],
            count: 0,
            next: 0,
            first: None,
            resets: 0,
            wrap_ms: COUNTER_MS,
        }
    }
}

impl DeviceClock {
    /// A clock whose counter wraps at `wrap_ms` (the default: SCIP's 24 bits).
    pub fn wrapping_at(wrap_ms: u64) -> Self {
        Self {
            wrap_ms: wrap_ms.max(2_000),
            ..Self::default()
        }
    }

    /// The scan whose device counter read `device_ms` arrived at `host_ns`.
    pub fn stamp(&mut self, host_ns: u64, device_ms: u32) -> Stamped {
        let device_ns = self.unwrap(device_ms) * 1_000_000;
        let offset = host_ns as i64 - device_ns as i64;
        self.offsets[self.next] = offset;
        self.next = (self.next + 1) % WINDOW;
        self.count = (self.count + 1).min(WINDOW);
        let least = self.offsets[..self.count]
            .iter()
            .copied()
            .min()
            .unwrap_or(offset);
        if self.count == WINDOW && self.first.is_none() {
            self.first = Some((host_ns, least));
        }
        let stamp_ns = (device_ns as i64 + least).clamp(0, host_ns as i64) as u64;
        Stamped {
            stamp_ns,
            latency_ns: host_ns - stamp_ns,
        }
    }

    /// How much faster the PC's clock runs than the device's, parts per million (`None`
    /// until a full window has been seen and `at_ns` is 10 s after it).
    pub fn drift_ppm(&self, at_ns: u64) -> Option<f64> {
        let (t0, o0) = self.first?;
        let elapsed = at_ns.checked_sub(t0).filter(|&e| e >= 10_000_000_000)?;
        let least = self.offsets[..self.count].iter().copied().min()?;
        Some((least - o0) as f64 / elapsed as f64 * 1e6)
    }

    /// The counter's reading in ms since it was first read, across its wraps.
    fn unwrap(&mut self, raw: u32) -> u64 {
        let wrap = self.wrap_ms;
        let raw = raw as u64 % wrap;
        if let Some(last) = self.last_raw.map(u64::from) {
            if raw < last && last - raw > wrap / 2 {
                self.wraps += 1;
            } else if raw + 1000 < last {
                // Back by more than a second, and not a wrap: the device restarted its counter.
                self.resets += 1;
                *self = Self {
                    resets: self.resets,
                    ..Self::wrapping_at(wrap)
                };
            }
        }
        self.last_raw = Some(raw as u32);
        self.wraps * wrap + raw
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A device taking a scan every 25 ms from `start_ms` on its counter, its clock `ppm`
    /// slow against the PC's; each scan arrives 1–9 ms after it was taken.
    fn drive(
        clock: &mut DeviceClock,
        start_ms: u64,
        ppm: f64,
        scans: usize,
    ) -> Vec<(u64, u64, Stamped)> {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        (0..scans)
            .map(|k| {
                let taken_ns = 5_000_000_000 + k as u64 * 25_000_000;
                let device_ms = start_ms + ((taken_ns as f64 * (1.0 - ppm * 1e-6)) / 1e6) as u64;
                let arrived = taken_ns + rng.gen_range(1_000_000..9_000_000);
                let s = clock.stamp(arrived, (device_ms % COUNTER_MS) as u32);
                (taken_ns, arrived, s)
            })
            .collect()
    }

    #[test]
    fn a_scan_is_stamped_when_it_was_taken_not_when_it_arrived() {
        let mut clock = DeviceClock::default();
        let runs = drive(&mut clock, 1_000, 50.0, 4_000);
        let late = |f: &dyn Fn(&(u64, u64, Stamped)) -> u64| {
            runs[WINDOW..]
                .iter()
                .map(|r| f(r).abs_diff(r.0))
                .max()
                .unwrap_or(0)
        };
        // Within the least latency (1 ms) and a counter tick, drifting 50 ppm all along.
        let ours = late(&|r| r.2.stamp_ns);
        assert!(ours <= 2_100_000, "{ours} ns");
        // Negative control: stamped on arrival, up to 9 ms late.
        assert!(late(&|r| r.1) > 8_000_000);
        assert!(
            runs.iter().all(|r| r.2.stamp_ns <= r.1),
            "never after arrival"
        );
        let drift = clock.drift_ppm(runs[runs.len() - 1].1).unwrap();
        assert!((drift - 50.0).abs() < 10.0, "{drift} ppm");
    }

    #[test]
    fn the_counter_wrapping_keeps_the_stamps_going_and_a_reset_is_counted() {
        let mut clock = DeviceClock::default();
        let runs = drive(&mut clock, COUNTER_MS - 8_000, 0.0, 400);
        assert!(runs.windows(2).all(|w| w[1].2.stamp_ns > w[0].2.stamp_ns));
        assert_eq!(clock.resets, 0);
        let before = runs[runs.len() - 1].1;
        clock.stamp(before + 25_000_000, 5);
        assert_eq!(clock.resets, 1, "the counter back from 7 s to 5 ms");
    }
}
