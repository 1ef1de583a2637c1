//! A SCIP scan as the set's `LaserScan` (`laser/front`, `laser/rear`). Readings below the
//! scanner's DMIN are its error codes (no reading: dazzled, too near, too dim) and become NaN —
//! an invalid beam, which mapping leaves out and counts, refusing a scan that has too many —
//! never a free beam; readings beyond DMAX are no echo and read `range_max`.

use crate::scip::Scan;
use crate::session::Geometry;
use rolland_messages::{Header, LaserScan, MAX_BEAMS};

/// Why a scan cannot be a `LaserScan`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BeamsError {
    /// More beams than the message holds: merge more steps per beam (`cluster`).
    #[error("{0} beams, more than the message's {MAX_BEAMS}: raise the cluster")]
    TooMany(usize),
    /// The scan's step count does not match its echo (the codec checks this; never expected).
    #[error("{found} readings where the scan's steps are {expected}")]
    Steps { expected: usize, found: usize },
}

/// `scan` into `out`, stamped `stamp_ns` (its `Stamped::stamp_ns`).
pub fn to_laser_scan(
    scan: &Scan,
    g: &Geometry,
    scanner: u32,
    stamp_ns: u64,
    seq: u64,
    out: &mut LaserScan,
) -> Result<(), BeamsError> {
    let n = scan.ranges_mm.len();
    if n > MAX_BEAMS {
        return Err(BeamsError::TooMany(n));
    }
    if n != scan.steps() {
        return Err(BeamsError::Steps {
            expected: scan.steps(),
            found: n,
        });
    }
    let cluster = scan.cluster.max(1) as f64;
    out.header = Header {
        seq,
        stamp_ns,
        origin_ns: stamp_ns,
    };
    out.scanner = scanner;
    out.beam_count = n as u32;
    // A merged beam points at the middle of its steps.
    out.angle_min = g.angle(scan.start as f64 + (cluster - 1.0) / 2.0) as f32;
    out.angle_increment = g.angle(cluster) as f32 - g.angle(0.0) as f32;
    out.range_max = g.dmax_mm as f32 / 1000.0;
    for (r, &mm) in out.ranges.iter_mut().zip(&scan.ranges_mm) {
        *r = match mm {
            mm if mm < g.dmin_mm => f32::NAN,
            mm if mm >= g.dmax_mm => out.range_max,
            mm => mm as f32 / 1000.0,
        };
    }
    out.ranges[n..].fill(0.0);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scip::STATUS_SCAN;
    use rolland_messages::Zeroable;

    fn utm() -> Geometry {
        Geometry {
            ares: 1440,
            afrt: 540,
            amin: 0,
            amax: 1080,
            dmin_mm: 23,
            dmax_mm: 60_000,
        }
    }

    fn scan(ranges_mm: Vec<u32>, cluster: u8) -> Scan {
        let end = (ranges_mm.len() as u16) * cluster as u16 - 1;
        Scan {
            command: *b"MD",
            status: STATUS_SCAN,
            start: 0,
            end,
            cluster,
            timestamp_ms: 0,
            ranges_mm,
        }
    }

    #[test]
    fn beams_keep_the_scanners_angles_and_its_error_codes_are_invalid() {
        let mut out = LaserScan::boxed();
        let s = scan(
            [1500, 7, 60_000, 22, 23]
                .repeat(72)
                .into_iter()
                .chain([900])
                .collect(),
            3,
        );
        to_laser_scan(&s, &utm(), 1, 42, 3, &mut out).unwrap();
        assert_eq!(
            (out.beam_count, out.scanner, out.header.stamp_ns),
            (361, 1, 42)
        );
        // Beam 0 is the middle of steps 0–2: step 1, −134.75°; 0.75° apart.
        assert!((f64::from(out.angle_min).to_degrees() + 134.75).abs() < 1e-4);
        assert!((f64::from(out.angle_increment).to_degrees() - 0.75).abs() < 1e-4);
        assert_eq!(out.ranges[0], 1.5);
        assert!(
            out.ranges[1].is_nan(),
            "an error code is no reading, not a free beam"
        );
        assert_eq!(out.ranges[2], 60.0, "beyond DMAX: no echo");
        assert!(out.ranges[3].is_nan());
        assert_eq!(out.ranges[4], 0.023, "DMIN itself is a reading");
    }

    #[test]
    fn a_scan_the_message_cannot_hold_is_refused() {
        let mut out = LaserScan::boxed();
        let s = scan(vec![1000; 1081], 1);
        assert_eq!(
            to_laser_scan(&s, &utm(), 0, 1, 1, &mut out),
            Err(BeamsError::TooMany(1081))
        );
    }
}
