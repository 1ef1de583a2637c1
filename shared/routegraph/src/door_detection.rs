//! Open doors found in the laser scans (thesis A.1 §6.3, the laser part).
//!
//! Per scan, its points are split into straight *scan segments* (split and merge). A door is
//! a gap in a wall: two segment ends 0.7–1.3 m apart whose segments lie on the gap's line
//! (the wall continues on both sides), nothing seen inside the gap, and the gap parallel to
//! the scene's main alignment (an angle histogram over the segments, modulo 90°: buildings
//! have their walls at right angles). Last, the gap must cross a line of the route graph's
//! Voronoi layer — parts of walls do not. Detections over many scans are clustered
//! ([`DoorMap`]); a door seen [`DoorMap::SEEN_TO_COUNT`] times counts as found.

use crate::annotation::Door;
use rolland_world::ScanView;

/// Widths of a door, m (the building's 0.90–1.20 m, and a margin for jambs seen obliquely).
pub const DOOR_WIDTH_M: [f64; 2] = [0.7, 1.35];
/// A scan point this far from the line through its segment's ends splits it, m.
const SPLIT_M: f64 = 0.03;
/// Consecutive points this much further apart than the beam spacing explains start a new
/// run, m (a jamb's edge, or a wall behind a nearer one).
const JUMP_M: f64 = 0.12;
/// A segment has at least this many points and this length, m.
const MIN_POINTS: usize = 6;
const MIN_LENGTH_M: f64 = 0.25;
/// Both jambs' segments lie within this of the gap's line, m, and within this angle of it.
const COLLINEAR_M: f64 = 0.06;
const PARALLEL_RAD: f64 = 0.15;
/// Nothing seen within this of the gap's inner part, m.
const GAP_FREE_M: f64 = 0.08;

/// A straight piece of a scan, map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanSegment {
    pub a: [f64; 2],
    pub b: [f64; 2],
    pub points: usize,
}

impl ScanSegment {
    fn direction(&self) -> f64 {
        (self.b[1] - self.a[1]).atan2(self.b[0] - self.a[0])
    }
    fn length(&self) -> f64 {
        dist(self.a, self.b)
    }
}

/// A door seen in one pair of scans: its jambs (map frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoorSighting {
    pub jambs: [[f64; 2]; 2],
}

impl DoorSighting {
    pub fn centre(&self) -> [f64; 2] {
        mid(self.jambs[0], self.jambs[1])
    }
    pub fn width(&self) -> f64 {
        dist(self.jambs[0], self.jambs[1])
    }
}

/// The scan segments of one scan's points (map frame, in beam order; `None` for a beam
/// without echo), `spacing` the beam spacing in rad.
pub fn scan_segments(
    points: &[Option<[f64; 2]>],
    origin: [f64; 2],
    spacing: f64,
) -> Vec<ScanSegment> {
    let mut out = Vec::new();
    scan_segments_into(points, origin, spacing, &mut Vec::new(), &mut out);
    out
}

/// As [`scan_segments`], appending to `out`; `run` is scratch.
pub fn scan_segments_into(
    points: &[Option<[f64; 2]>],
    origin: [f64; 2],
    spacing: f64,
    run: &mut Vec<[f64; 2]>,
    out: &mut Vec<ScanSegment>,
) {
    run.clear();
    let mut last: Option<[f64; 2]> = None;
    for p in points {
        let joins = match (p, last) {
            (Some(p), Some(q)) => dist(*p, q) <= dist(origin, *p) * spacing * 3.0 + JUMP_M,
            _ => false,
        };
        if !joins {
            split_and_merge(run, out);
            run.clear();
        }
        if let Some(p) = p {
            run.push(*p);
        }
        last = *p;
    }
    split_and_merge(run, out);
}

/// Splits `run` at its farthest point from the chord until every piece is straight.
fn split_and_merge(run: &[[f64; 2]], out: &mut Vec<ScanSegment>) {
    if run.len() < MIN_POINTS {
        return;
    }
    let (a, b) = (run[0], run[run.len() - 1]);
    let far = (1..run.len() - 1)
        .map(|i| (i, line_distance(run[i], a, b)))
        .max_by(|x, y| x.1.total_cmp(&y.1));
    match far {
        Some((i, d)) if d > SPLIT_M => {
            split_and_merge(&run[..=i], out);
            split_and_merge(&run[i..], out);
        }
        _ => {
            let s = ScanSegment {
                a,
                b,
                points: run.len(),
            };
            if s.length() >= MIN_LENGTH_M {
                out.push(s);
            }
        }
    }
}

/// The scene's main alignment: the peak of the segments' directions modulo 90°, weighed by
/// length (2° bins), rad in [0, π/2).
pub fn main_alignment(segments: &[ScanSegment]) -> Option<f64> {
    const BINS: usize = 45;
    let quarter = std::f64::consts::FRAC_PI_2;
    let mut hist = [0.0; BINS];
    for s in segments {
        let k = (s.direction().rem_euclid(quarter) / quarter * BINS as f64) as usize;
        hist[k.min(BINS - 1)] += s.length();
    }
    let (k, w) = hist.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    (*w > 0.0).then(|| (k as f64 + 0.5) / BINS as f64 * quarter)
}

/// The doors in one set of scans: `segments` of both scanners, `points` every echo (for the
/// gap's emptiness), `voronoi_lines` the route graph's lines (a door's gap crosses one;
/// `None` leaves that test out).
pub fn find_doors(
    segments: &[ScanSegment],
    points: &[[f64; 2]],
    voronoi_lines: Option<&[Vec<[f64; 2]>]>,
) -> Vec<DoorSighting> {
    let mut found = Vec::new();
    find_doors_into(segments, points, voronoi_lines, &mut found);
    found
}

/// As [`find_doors`], into `found` (cleared first).
pub fn find_doors_into(
    segments: &[ScanSegment],
    points: &[[f64; 2]],
    voronoi_lines: Option<&[Vec<[f64; 2]>]>,
    found: &mut Vec<DoorSighting>,
) {
    found.clear();
    let Some(main) = main_alignment(segments) else {
        return;
    };
    // Segment ends: 2i is segment i's `a`, 2i + 1 its `b`.
    let end = |k: usize| {
        let s = &segments[k / 2];
        if k.is_multiple_of(2) {
            s.a
        } else {
            s.b
        }
    };
    for k in 0..segments.len() * 2 {
        for l in k + 1..segments.len() * 2 {
            let (i, j, p, q) = (k / 2, l / 2, end(k), end(l));
            let gap = DoorSighting { jambs: [p, q] };
            let w = gap.width();
            if i == j || !(DOOR_WIDTH_M[0]..=DOOR_WIDTH_M[1]).contains(&w) {
                continue;
            }
            let door = aligned(p, q, main)
                && in_a_wall(&segments[i], p, q)
                && in_a_wall(&segments[j], p, q)
                && gap_is_open(p, q, points)
                && voronoi_lines.is_none_or(|l| crosses_any(p, q, l));
            if door && !found.iter().any(|f| dist(f.centre(), gap.centre()) < 0.3) {
                found.push(gap);
            }
        }
    }
}

/// The gap runs along the main alignment (modulo 90°).
fn aligned(p: [f64; 2], q: [f64; 2], main: f64) -> bool {
    let quarter = std::f64::consts::FRAC_PI_2;
    let d = ((q[1] - p[1]).atan2(q[0] - p[0]) - main).rem_euclid(quarter);
    d.min(quarter - d) <= PARALLEL_RAD
}

/// Segment `s` lies on the line through the gap `p`–`q`, outside the gap: a wall that
/// goes on beyond the jamb.
fn in_a_wall(s: &ScanSegment, p: [f64; 2], q: [f64; 2]) -> bool {
    let on_line =
        line_distance(s.a, p, q) <= COLLINEAR_M && line_distance(s.b, p, q) <= COLLINEAR_M;
    let beyond = |x: [f64; 2]| {
        let t = along(x, p, q);
        !(0.05..=0.95).contains(&t)
    };
    on_line && beyond(s.a) && beyond(s.b)
}

/// No echo within [`GAP_FREE_M`] of the gap's inner part (its middle 80 %).
fn gap_is_open(p: [f64; 2], q: [f64; 2], points: &[[f64; 2]]) -> bool {
    !points.iter().any(|&x| {
        let t = along(x, p, q);
        (0.1..=0.9).contains(&t) && line_distance(x, p, q) < GAP_FREE_M
    })
}

/// The gap crosses one of the lines.
fn crosses_any(p: [f64; 2], q: [f64; 2], lines: &[Vec<[f64; 2]>]) -> bool {
    lines
        .iter()
        .any(|l| l.windows(2).any(|w| segments_cross(p, q, w[0], w[1])))
}

fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let side = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Where `x` falls along `p`→`q` (0 at `p`, 1 at `q`).
fn along(x: [f64; 2], p: [f64; 2], q: [f64; 2]) -> f64 {
    let (ux, uy) = (q[0] - p[0], q[1] - p[1]);
    ((x[0] - p[0]) * ux + (x[1] - p[1]) * uy) / (ux * ux + uy * uy).max(1e-12)
}

/// Distance of `x` from the line through `a` and `b`.
fn line_distance(x: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    let len = ux.hypot(uy);
    if len < 1e-12 {
        return dist(x, a);
    }
    ((x[0] - a[0]) * uy - (x[1] - a[1]) * ux).abs() / len
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn mid(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
}

/// Door sightings clustered over many scans.
#[derive(Debug, Clone, Default)]
pub struct DoorMap {
    /// Per door: the mean centre and width, and how often it was seen.
    pub doors: Vec<([f64; 2], f64, u32)>,
}

/// Found, missed and false doors against the annotated ones.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct DoorScore {
    pub found: Vec<String>,
    pub missed: Vec<String>,
    /// Found doors no annotated door is near (centre, width).
    pub false_doors: Vec<([f64; 2], f64)>,
}

impl DoorMap {
    /// Sightings of one door this near each other, m.
    pub const SAME_DOOR_M: f64 = 0.35;
    /// A door seen this often counts as found.
    pub const SEEN_TO_COUNT: u32 = 3;

    /// Sighting clusters kept at most (a new one beyond is dropped: nothing grows unbounded).
    pub const MAX_CLUSTERS: usize = 512;

    pub fn add(&mut self, s: &DoorSighting) {
        let (c, w) = (s.centre(), s.width());
        let full = self.doors.len() >= Self::MAX_CLUSTERS;
        match self
            .doors
            .iter_mut()
            .find(|d| dist(d.0, c) < Self::SAME_DOOR_M)
        {
            Some(d) => {
                let n = d.2 as f64;
                d.0 = [
                    (d.0[0] * n + c[0]) / (n + 1.0),
                    (d.0[1] * n + c[1]) / (n + 1.0),
                ];
                d.1 = (d.1 * n + w) / (n + 1.0);
                d.2 += 1;
            }
            None if !full => self.doors.push((c, w, 1)),
            None => {}
        }
    }

    /// The doors seen often enough.
    pub fn found(&self) -> impl Iterator<Item = ([f64; 2], f64)> + '_ {
        self.doors
            .iter()
            .filter(|d| d.2 >= Self::SEEN_TO_COUNT)
            .map(|d| (d.0, d.1))
    }

    /// Matched against `annotated` (within `near_m` of its centre); `passed` says which
    /// annotated doors the chair came near enough to see.
    pub fn score(
        &self,
        annotated: &[Door],
        passed: impl Fn(&Door) -> bool,
        near_m: f64,
    ) -> DoorScore {
        let mut score = DoorScore::default();
        let found: Vec<_> = self.found().collect();
        for d in annotated.iter().filter(|d| passed(d)) {
            match found.iter().any(|f| dist(f.0, d.at) <= near_m) {
                true => score.found.push(d.name.clone()),
                false => score.missed.push(d.name.clone()),
            }
        }
        score.false_doors = found
            .into_iter()
            .filter(|f| !annotated.iter().any(|d| dist(f.0, d.at) <= near_m))
            .collect();
        score
    }
}

/// Doors found while driving: at the chair's map pose, whenever it has moved
/// [`DoorFinder::LOOK_EVERY_M`] or turned [`DoorFinder::LOOK_EVERY_RAD`], both scans →
/// segments → sightings → the [`DoorMap`]. Allocates nothing once made (scratch sized for
/// `max_beams` per scan, the map's clusters reserved).
#[derive(Debug, Clone)]
pub struct DoorFinder {
    /// The route graph's Voronoi lines a door's gap must cross (`None`: that test left out).
    lines: Option<Vec<Vec<[f64; 2]>>>,
    pub doors: DoorMap,
    last: Option<[f64; 3]>,
    beams: Vec<Option<[f64; 2]>>,
    points: Vec<[f64; 2]>,
    run: Vec<[f64; 2]>,
    segments: Vec<ScanSegment>,
    sightings: Vec<DoorSighting>,
}

impl DoorFinder {
    pub const LOOK_EVERY_M: f64 = 0.25;
    pub const LOOK_EVERY_RAD: f64 = 0.26;

    pub fn new(lines: Option<Vec<Vec<[f64; 2]>>>, max_beams: usize) -> Self {
        Self {
            lines,
            doors: DoorMap {
                doors: Vec::with_capacity(DoorMap::MAX_CLUSTERS),
            },
            last: None,
            beams: Vec::with_capacity(max_beams),
            points: Vec::with_capacity(2 * max_beams),
            run: Vec::with_capacity(max_beams),
            // A segment has MIN_POINTS points; split points are shared: at most this many.
            segments: Vec::with_capacity(2 * (max_beams / (MIN_POINTS - 1) + 1)),
            sightings: Vec::with_capacity(4 * max_beams),
        }
    }

    /// Looks for doors in `scans` taken at `pose` (map frame) if the chair has moved enough
    /// since it last looked; whether it looked.
    pub fn look(&mut self, pose: [f64; 3], scans: &[ScanView]) -> bool {
        if let Some(l) = self.last {
            let moved = (pose[0] - l[0]).hypot(pose[1] - l[1]) >= Self::LOOK_EVERY_M;
            let turned = (pose[2] - l[2]).sin().abs() >= Self::LOOK_EVERY_RAD.sin()
                || (pose[2] - l[2]).cos() < 0.0;
            if !(moved || turned) {
                return false;
            }
        }
        self.last = Some(pose);
        self.segments.clear();
        self.points.clear();
        for scan in scans {
            self.add_scan(pose, scan);
        }
        let lines = self.lines.as_deref();
        find_doors_into(&self.segments, &self.points, lines, &mut self.sightings);
        for d in &self.sightings {
            self.doors.add(d);
        }
        true
    }

    /// The doors found so far into `out`, each matched against `annotated` (within
    /// `near_m`); the [`rolland_messages::MAX_DOORS`] seen most often if there are more.
    pub fn fill(&self, annotated: &[Door], near_m: f64, out: &mut rolland_messages::DoorList) {
        out.count = 0;
        let found = self.doors.doors.iter();
        for &(c, w, n) in found.filter(|d| d.2 >= DoorMap::SEEN_TO_COUNT) {
            let door = rolland_messages::FoundDoor {
                x: c[0],
                y: c[1],
                width_m: w,
                sightings: n,
                annotated: annotated
                    .iter()
                    .position(|d| dist(d.at, c) <= near_m)
                    .map_or(0, |i| i as u32 + 1),
            };
            let n = out.count as usize;
            if n < out.doors.len() {
                out.doors[n] = door;
                out.count += 1;
            } else if let Some(weakest) = out.doors.iter_mut().min_by_key(|d| d.sightings) {
                if weakest.sightings < door.sightings {
                    *weakest = door;
                }
            }
        }
    }

    /// One scan's echoes on the map and its segments.
    fn add_scan(&mut self, pose: [f64; 3], scan: &ScanView) {
        let m = scan.mount;
        let (s, c) = pose[2].sin_cos();
        let o = [pose[0] + c * m[0] - s * m[1], pose[1] + s * m[0] + c * m[1]];
        self.beams.clear();
        for (i, &r) in scan.ranges.iter().enumerate().take(self.beams.capacity()) {
            let (r, a) = (
                r as f64,
                pose[2] + m[2] + scan.angle_min + scan.angle_increment * i as f64,
            );
            let echo = r.is_finite() && r > 0.0 && r < scan.range_max;
            self.beams
                .push(echo.then(|| [o[0] + r * a.cos(), o[1] + r * a.sin()]));
        }
        let (beams, run) = (&self.beams, &mut self.run);
        scan_segments_into(beams, o, scan.angle_increment, run, &mut self.segments);
        self.points.extend(self.beams.iter().flatten());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scan from the origin of a wall along y = 2 from x = −4 to 4, with a gap between
    /// `gap` (none if empty); beams every 0.25°.
    fn wall_scan(gap: Option<[f64; 2]>) -> Vec<Option<[f64; 2]>> {
        let step = 0.25f64.to_radians();
        (0..720)
            .map(|i| {
                let a = i as f64 * step;
                let s = a.sin();
                let x = 2.0 * a.cos() / s.max(1e-9);
                let open = gap.is_some_and(|g| (g[0]..=g[1]).contains(&x));
                (s > 0.1 && x.abs() <= 4.0 && !open).then_some([x, 2.0])
            })
            .collect()
    }

    fn doors(gap: Option<[f64; 2]>, lines: Option<&[Vec<[f64; 2]>]>) -> Vec<DoorSighting> {
        let beams = wall_scan(gap);
        let segments = scan_segments(&beams, [0.0, 0.0], 0.25f64.to_radians());
        let points: Vec<_> = beams.into_iter().flatten().collect();
        find_doors(&segments, &points, lines)
    }

    #[test]
    fn a_gap_in_a_wall_is_a_door_and_a_plain_wall_is_not() {
        let across = vec![vec![[0.5, 0.0], [0.5, 4.0]]];
        let found = doors(Some([0.0, 1.0]), Some(&across));
        assert_eq!(found.len(), 1, "{found:?}");
        assert!((found[0].width() - 1.0).abs() < 0.05, "{found:?}");
        assert!(
            (found[0].centre()[0] - 0.5).abs() < 0.05,
            "{:?}",
            found[0].centre()
        );
        // Negative controls: no gap, a gap too narrow, and a gap no route-graph line crosses.
        assert!(doors(None, Some(&across)).is_empty());
        assert!(doors(Some([0.0, 0.4]), Some(&[vec![[0.2, 0.0], [0.2, 4.0]]])).is_empty());
        let elsewhere = vec![vec![[3.0, 0.0], [3.0, 1.5]]];
        assert!(doors(Some([0.0, 1.0]), Some(&elsewhere)).is_empty());
    }

    #[test]
    fn the_main_alignment_is_the_walls_direction_modulo_a_right_angle() {
        let seg = |a: [f64; 2], b: [f64; 2]| ScanSegment { a, b, points: 10 };
        let walls = [
            seg([0.0, 0.0], [4.0, 0.0]),
            seg([0.0, 0.0], [0.0, 3.0]),
            seg([1.0, 1.0], [1.3, 1.3]),
        ];
        let main = main_alignment(&walls).unwrap();
        assert!(
            !(0.04..=std::f64::consts::FRAC_PI_2 - 0.04).contains(&main),
            "{main}"
        );
    }

    #[test]
    fn sightings_of_one_door_count_once_and_after_three() {
        let mut map = DoorMap::default();
        let s = DoorSighting {
            jambs: [[0.0, 2.0], [1.0, 2.0]],
        };
        map.add(&s);
        map.add(&s);
        assert_eq!(map.found().count(), 0);
        map.add(&DoorSighting {
            jambs: [[0.05, 2.0], [1.05, 2.0]],
        });
        assert_eq!(map.found().count(), 1);
        assert_eq!(map.doors.len(), 1);
    }
}
