//! The table as bytes, so that the safety process starts in milliseconds instead of building
//! it (about a second on two cores, several on a busy machine or in a debug build). Where the
//! bytes are kept is the caller's business (`rolland_runtime::cache`); this module is pure.
//!
//! **Invalidated:** [`key`] is a BLAKE3 hash of everything the table depends on — the chair's
//! footprint and limits, the sensor parameters, the grid resolution, the format and the source
//! of the code that builds it — so a change of any of them names another file and the table
//! is built anew. Bytes are used only if their checksum (BLAKE3 over the whole content) holds,
//! their structure is consistent, and two of their buckets, rebuilt at load, are identical to
//! the stored ones; anything else is reported and the table is rebuilt. They are decoded into
//! private memory (not mapped): nothing that happens to the file later can change the table
//! under the check.

use crate::sweep::StopFigures;
use crate::table::{Layout, SensorRef, Span, VirtualSensorTable};
use rolland_chair::ChairConfig;

const MAGIC: &[u8; 8] = b"RLVST\0\x02\0";
/// The code the table's content follows: any change of it names a new cache file.
const SOURCES: [&[u8]; 4] = [
    include_bytes!("table.rs"),
    include_bytes!("sweep.rs"),
    include_bytes!("exact.rs"),
    include_bytes!("../../chair/src/stop.rs"),
];

/// The hash that names the table of these inputs.
pub fn key(chair: &ChairConfig, cfg: &crate::SensorConfig, res: f64) -> String {
    let mut h = blake3::Hasher::new();
    h.update(MAGIC);
    for s in SOURCES {
        h.update(&(s.len() as u64).to_le_bytes());
        h.update(s);
    }
    let l = &chair.limits;
    let nums = [
        res,
        cfg.reaction_time_s,
        cfg.margin_m,
        cfg.theta_buckets as f64,
        cfg.v_step,
        cfg.omega_step,
        l.v_max,
        l.v_reverse_max,
        l.omega_max,
        l.accel_max,
        l.decel_max,
        l.alpha_max,
    ];
    for x in nums {
        h.update(&x.to_bits().to_le_bytes());
    }
    for [x, y] in &chair.geometry.footprint {
        h.update(&x.to_bits().to_le_bytes());
        h.update(&y.to_bits().to_le_bytes());
    }
    h.finalize().to_hex()[..32].to_string()
}

/// A table, the bytes to store (it was built) and why cached bytes were rejected.
pub type Built = (VirtualSensorTable, Option<Vec<u8>>, Option<String>);

/// The table from `cached` bytes if they are sound, else built; with the bytes to store (if
/// built) and why cached bytes were rejected.
pub fn from_cached_or_build(
    chair: &ChairConfig,
    cfg: &crate::SensorConfig,
    res: f64,
    cached: Option<&[u8]>,
) -> Result<Built, String> {
    let rejected = match cached.map(|b| decode(chair, cfg, res, b)) {
        Some(Ok(table)) => return Ok((table, None, None)),
        Some(Err(why)) => Some(why),
        None => None,
    };
    let table = VirtualSensorTable::build(chair, cfg, res)?;
    let bytes = encode(&table);
    Ok((table, Some(bytes), rejected))
}

/// The file name of the table of these inputs.
pub fn file_name(chair: &ChairConfig, cfg: &crate::SensorConfig, res: f64) -> String {
    format!("virtual-sensors-{}.bin", key(chair, cfg, res))
}

/// The file's bytes: magic, counts, sensors, spans, stops, then the BLAKE3 of all of it.
pub(crate) fn encode(t: &VirtualSensorTable) -> Vec<u8> {
    let mut b = Vec::with_capacity(64 + t.spans.len() * 4 + t.sensors.len() * 8);
    b.extend_from_slice(MAGIC);
    for n in [t.nv, t.nw, t.sensors.len(), t.spans.len(), t.stops.len()] {
        b.extend_from_slice(&(n as u64).to_le_bytes());
    }
    for s in &t.sensors {
        b.extend_from_slice(&s.first.to_le_bytes());
        b.extend_from_slice(&s.count.to_le_bytes());
    }
    for s in &t.spans {
        b.extend_from_slice(&[s.dr as u8, s.dc0 as u8, s.len, 0]);
    }
    for s in &t.stops {
        b.extend_from_slice(&s.time_s.to_le_bytes());
        b.extend_from_slice(&s.distance_m.to_le_bytes());
    }
    let sum = blake3::hash(&b);
    b.extend_from_slice(sum.as_bytes());
    b
}

/// Reads `n` little-endian fixed-size records from `bytes` at `*at`.
fn take<'a>(bytes: &'a [u8], at: &mut usize, n: usize, size: usize) -> Result<&'a [u8], String> {
    let len = n.checked_mul(size).ok_or("count overflows")?;
    let end = at
        .checked_add(len)
        .filter(|&e| e <= bytes.len())
        .ok_or("truncated")?;
    let s = &bytes[*at..end];
    *at = end;
    Ok(s)
}

pub(crate) fn decode(
    chair: &ChairConfig,
    cfg: &crate::SensorConfig,
    res: f64,
    bytes: &[u8],
) -> Result<VirtualSensorTable, String> {
    if bytes.len() < MAGIC.len() + 40 + 32 || &bytes[..8] != MAGIC {
        return Err("not a virtual-sensor table of this format".into());
    }
    let (body, sum) = bytes.split_at(bytes.len() - 32);
    if blake3::hash(body).as_bytes() != sum {
        return Err("checksum mismatch (damaged file)".into());
    }
    let layout = Layout::new(chair, cfg, res)?;
    let mut at = 8;
    let mut counts = [0usize; 5];
    for c in counts.iter_mut() {
        let raw = take(body, &mut at, 1, 8)?;
        *c = u64::from_le_bytes(raw.try_into().map_err(|_| "count")?) as usize;
    }
    let [nv, nw, n_sensors, n_spans, n_stops] = counts;
    if (nv, nw) != (layout.nv, layout.nw)
        || n_sensors != cfg.theta_buckets * nv * nw
        || n_stops != nv * nw
    {
        return Err("its buckets do not match the parameters".into());
    }
    let sensors: Vec<SensorRef> = take(body, &mut at, n_sensors, 8)?
        .chunks_exact(8)
        .map(|c| SensorRef {
            first: u32::from_le_bytes([c[0], c[1], c[2], c[3]]),
            count: u32::from_le_bytes([c[4], c[5], c[6], c[7]]),
        })
        .collect();
    let spans: Vec<Span> = take(body, &mut at, n_spans, 4)?
        .chunks_exact(4)
        .map(|c| Span {
            dr: c[0] as i8,
            dc0: c[1] as i8,
            len: c[2],
            _pad: 0,
        })
        .collect();
    let stops: Vec<StopFigures> = take(body, &mut at, n_stops, 16)?
        .chunks_exact(16)
        .map(|c| {
            let f = |k: usize| f64::from_le_bytes(c[k..k + 8].try_into().unwrap_or([0; 8]));
            StopFigures {
                time_s: f(0),
                distance_m: f(8),
            }
        })
        .collect();
    if at != body.len() {
        return Err("trailing bytes".into());
    }
    if sensors
        .iter()
        .any(|s| s.first as usize + s.count as usize > n_spans)
        || stops
            .iter()
            .any(|s| !(s.time_s.is_finite() && s.distance_m.is_finite()))
    {
        return Err("inconsistent content".into());
    }
    let table = VirtualSensorTable::from_parts(layout, sensors, spans, stops);
    spot_check(chair, cfg, res, &table, sum)?;
    Ok(table)
}

/// Rebuilds two buckets (chosen by the checksum, so different files test different ones) and
/// compares them with the loaded table: a file built by other code is caught even if its key
/// did not change.
fn spot_check(
    chair: &ChairConfig,
    cfg: &crate::SensorConfig,
    res: f64,
    table: &VirtualSensorTable,
    sum: &[u8],
) -> Result<(), String> {
    let layout = Layout::new(chair, cfg, res)?;
    let built = layout.nw - layout.w_first;
    for k in 0..2 {
        let pick = u16::from_le_bytes([sum[2 * k], sum[2 * k + 1]]) as usize % (layout.nv * built);
        let (iv, iw) = (pick / built, layout.w_first + pick % built);
        let b = layout.bucket(iv, iw)?;
        if b.stop != table.stops[iv * layout.nw + iw] {
            return Err(format!("bucket ({iv}, {iw}): braking figures differ"));
        }
        let mut at = 0usize;
        for (ith, &count) in b.counts.iter().enumerate() {
            let s = table.sensors[(ith * layout.nv + iv) * layout.nw + iw];
            let stored = &table.spans[s.first as usize..(s.first + s.count) as usize];
            if stored != &b.spans[at..at + count as usize] {
                return Err(format!("bucket ({iv}, {iw}) heading {ith}: sensor differs"));
            }
            at += count as usize;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SensorConfig;

    fn small() -> SensorConfig {
        SensorConfig {
            theta_buckets: 16,
            v_step: 0.5,
            omega_step: 0.6,
            ..Default::default()
        }
    }

    #[test]
    fn a_table_comes_back_from_its_bytes_and_damaged_or_foreign_bytes_are_rebuilt() {
        let chair = ChairConfig::rolland3();
        let cfg = small();
        let (built, store, rejected) = from_cached_or_build(&chair, &cfg, 0.025, None).unwrap();
        let (bytes, None) = (store.unwrap(), rejected) else {
            panic!()
        };
        let (loaded, store, _) = from_cached_or_build(&chair, &cfg, 0.025, Some(&bytes)).unwrap();
        assert!(store.is_none(), "used as it was");
        assert_eq!(encode(&loaded), encode(&built));
        // One flipped byte: the checksum catches it, the table is rebuilt.
        let mut damaged = bytes.clone();
        damaged[100] ^= 1;
        let (again, store, why) =
            from_cached_or_build(&chair, &cfg, 0.025, Some(&damaged)).unwrap();
        assert!(why.unwrap().contains("checksum"));
        assert_eq!(store.unwrap(), bytes);
        assert_eq!(encode(&again), encode(&built));
        // A valid checksum over other content (as other code would have written): the
        // rebuilt buckets differ.
        let mut other = built_with_shifted_spans(&built);
        let n = other.len();
        let sum = blake3::hash(&other[..n - 32]);
        other[n - 32..].copy_from_slice(sum.as_bytes());
        let (_, _, why) = from_cached_or_build(&chair, &cfg, 0.025, Some(&other)).unwrap();
        assert!(why.unwrap().contains("differ"));
        // Truncated: refused, not a panic.
        let (_, _, why) = from_cached_or_build(&chair, &cfg, 0.025, Some(&bytes[..40])).unwrap();
        assert!(why.is_some());
        // Other parameters: another file.
        let cfg2 = SensorConfig {
            margin_m: 0.02,
            ..cfg
        };
        assert_ne!(
            file_name(&chair, &cfg2, 0.025),
            file_name(&chair, &small(), 0.025)
        );
    }

    /// The encoded table with every span moved one column (the checksum left stale).
    fn built_with_shifted_spans(t: &VirtualSensorTable) -> Vec<u8> {
        let mut b = encode(t);
        let spans_at = 8 + 40 + t.sensors.len() * 8;
        for k in 0..t.spans.len() {
            b[spans_at + 4 * k + 1] = b[spans_at + 4 * k + 1].wrapping_add(1);
        }
        b
    }
}
