//! The Voronoi layer of a whole floor plan (thesis §2.3, Fig. 2.1 (d)): the local graph's steps
//! on the global distance grid of a map, every cell known — built once at start.

use crate::voronoi::{GridView, Place, Segment, VoronoiBuilder, VoronoiParams};
use rolland_grids::DistanceTransform;
use rolland_world::OccupancyMap;

/// The Voronoi layer of a map: places and route segments in the map's frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GlobalVoronoi {
    pub places: Vec<Place>,
    pub segments: Vec<Segment>,
    /// More places or segments than the builder holds: the layer is incomplete.
    pub truncated: bool,
    /// Per route segment, its line along the diagram from `from` to `to`, a point every
    /// [`PATH_STEP_CELLS`] cells (m; empty where the diagram no longer joins them).
    #[serde(default)]
    pub paths: Vec<Vec<[f64; 2]>>,
}

/// A segment's line keeps every this many cells of the diagram.
pub const PATH_STEP_CELLS: usize = 4;
/// A break in the diagram is bridged by a clear line this long at most, m, keeping this
/// clearance (the chair's half width and a little).
pub const BRIDGE_M: f64 = 1.5;
pub const BRIDGE_CLEARANCE_M: f64 = 0.35;

/// Length of a polyline, m.
fn arc(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[0][0] - w[1][0]).hypot(w[0][1] - w[1][1]))
        .sum()
}

/// Every point of the straight line from `a` to `b` keeps `clearance` on `map`.
pub(crate) fn clear_line(map: &OccupancyMap, a: [f64; 2], b: [f64; 2], clearance: f64) -> bool {
    let d = (a[0] - b[0]).hypot(a[1] - b[1]);
    let n = (d / (map.resolution / 2.0)).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let t = k as f64 / n as f64;
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        map.distance_at(p[0], p[1]) >= clearance
    })
}

impl GlobalVoronoi {
    /// The layer of `map` with `params` (c_d and spurs as for the local graph).
    pub fn of_map(map: &OccupancyMap, params: &VoronoiParams) -> Self {
        let (w, h) = (map.width, map.height);
        let occupied: Vec<bool> = (0..w * h)
            .map(|i| map.is_occupied_cell((i % w) as i64, (i / w) as i64))
            .collect();
        let mut t = DistanceTransform::new(w, h);
        t.compute(|i| occupied[i]);
        let mm_per_cell = map.resolution * 1000.0;
        let dist_mm: Vec<u16> = t
            .dist2()
            .iter()
            .map(|&d2| ((d2 as f64).sqrt() * mm_per_cell).min(u16::MAX as f64) as u16)
            .collect();
        let evidence: Vec<u8> = occupied.iter().map(|&o| if o { 255 } else { 0 }).collect();
        let view = GridView {
            width: w,
            height: h,
            resolution: map.resolution,
            origin: [map.origin_x, map.origin_y],
            dist_mm: &dist_mm,
            nearest: t.nearest(),
            evidence: &evidence,
        };
        let mut builder = VoronoiBuilder::new();
        let (places, segments) = builder.build(&view, params);
        let (places, segments) = (places.to_vec(), segments.to_vec());
        let (mut parent, mut cells) = (Vec::new(), Vec::new());
        let at = |c: u32| {
            let (col, row) = ((c as usize % w) as f64, (c as usize / w) as f64);
            let r = map.resolution;
            [
                map.origin_x + (col + 0.5) * r,
                map.origin_y + (row + 0.5) * r,
            ]
        };
        let paths = segments
            .iter()
            .map(|s| {
                let (a, b) = (places[s.from].cell, places[s.to].cell);
                if !builder.diagram_path(a, b, &mut parent, &mut cells) {
                    return Vec::new();
                }
                let last = cells.len() - 1;
                let keep = |(k, _): &(usize, &u32)| k % PATH_STEP_CELLS == 0 || *k == last;
                cells
                    .iter()
                    .enumerate()
                    .filter(keep)
                    .map(|(_, &c)| at(c))
                    .collect()
            })
            .collect();
        let mut g = GlobalVoronoi {
            places,
            segments,
            truncated: builder.truncated(),
            paths,
        };
        g.bridge_breaks(map);
        g
    }

    /// Splits segment `k` at point `i` of its line (neither end) with a new place of degree
    /// 2; the new place's index. At an end, that end's place.
    pub fn split(&mut self, map: &OccupancyMap, k: usize, i: usize) -> usize {
        let line = self.paths[k].clone();
        let seg = self.segments[k];
        if i == 0 || i + 1 >= line.len() {
            return if i == 0 { seg.from } else { seg.to };
        }
        let q = line[i];
        let n = self.places.len();
        let (col, row) = map.cell_of(q[0], q[1]);
        self.places.push(Place {
            cell: (row.max(0) as usize * map.width + col.max(0) as usize) as u32,
            x: q[0],
            y: q[1],
            clearance: map.distance_at(q[0], q[1]),
            degree: 2,
            frontier: false,
        });
        let (head, tail) = (line[..=i].to_vec(), line[i..].to_vec());
        let share = arc(&head) / arc(&line).max(1e-9);
        self.segments[k] = Segment {
            to: n,
            length: seg.length * share,
            ..seg
        };
        self.segments.push(Segment {
            from: n,
            length: seg.length * (1.0 - share),
            ..seg
        });
        self.paths[k] = head;
        self.paths.push(tail);
        n
    }

    /// Joins the parts of the layer that a clear straight line within [`BRIDGE_M`] joins, at
    /// their nearest points: thinning can break the diagram where two doors face each other
    /// across a corridor, and the parts on either side would not be joined.
    fn bridge_breaks(&mut self, map: &OccupancyMap) {
        for _ in 0..self.places.len() {
            let Some((k, i, l, j, d)) = self.nearest_break(map) else {
                return;
            };
            let a = self.split(map, k, i);
            let b = self.split(map, l, j);
            let (pa, pb) = (
                [self.places[a].x, self.places[a].y],
                [self.places[b].x, self.places[b].y],
            );
            let min_clearance = self.places[a].clearance.min(self.places[b].clearance);
            self.segments.push(Segment {
                from: a,
                to: b,
                length: d,
                min_clearance,
            });
            self.paths.push(vec![pa, pb]);
            self.places[a].degree += 1;
            self.places[b].degree += 1;
        }
    }

    /// The nearest pair of line points (segment, index) of two parts not joined, within
    /// [`BRIDGE_M`] and joined by a clear line, and their distance.
    fn nearest_break(&self, map: &OccupancyMap) -> Option<(usize, usize, usize, usize, f64)> {
        let part = self.parts();
        let mut best: Option<(usize, usize, usize, usize, f64)> = None;
        for (k, a) in self.paths.iter().enumerate() {
            for (l, b) in self.paths.iter().enumerate().skip(k + 1) {
                if part[self.segments[k].from] == part[self.segments[l].from] {
                    continue;
                }
                for (i, &p) in a.iter().enumerate() {
                    for (j, &q) in b.iter().enumerate() {
                        let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                        let nearer = best.is_none_or(|b| d < b.4);
                        if d <= BRIDGE_M && nearer && clear_line(map, p, q, BRIDGE_CLEARANCE_M) {
                            best = Some((k, i, l, j, d));
                        }
                    }
                }
            }
        }
        best
    }

    /// Per place, the number of the part of the layer it belongs to.
    fn parts(&self) -> Vec<usize> {
        let mut part = vec![usize::MAX; self.places.len()];
        let mut next = 0;
        for p in 0..self.places.len() {
            if part[p] != usize::MAX {
                continue;
            }
            for (q, r) in self.reachable_from(p).into_iter().enumerate() {
                if r {
                    part[q] = next;
                }
            }
            next += 1;
        }
        part
    }

    /// The line of the shortest segment between places `a` and `b`, from `a`; `None` if no
    /// segment joins them or its line is unknown.
    pub fn path_between(&self, a: usize, b: usize) -> Option<Vec<[f64; 2]>> {
        let k = (0..self.segments.len())
            .filter(|&k| {
                let s = &self.segments[k];
                (s.from, s.to) == (a, b) || (s.from, s.to) == (b, a)
            })
            .min_by(|&i, &j| self.segments[i].length.total_cmp(&self.segments[j].length))?;
        let mut line = self.paths.get(k).filter(|p| !p.is_empty())?.clone();
        if self.segments[k].from != a {
            line.reverse();
        }
        Some(line)
    }

    /// The place nearest `at`, m, if any.
    pub fn nearest_place(&self, at: [f64; 2]) -> Option<usize> {
        let d = |p: &Place| (p.x - at[0]).hypot(p.y - at[1]);
        (0..self.places.len()).min_by(|&a, &b| d(&self.places[a]).total_cmp(&d(&self.places[b])))
    }

    /// The places reachable from `from` along route segments (breadth first), `from` included.
    pub fn reachable_from(&self, from: usize) -> Vec<bool> {
        let mut seen = vec![false; self.places.len()];
        let mut queue = std::collections::VecDeque::from([from]);
        seen[from] = true;
        while let Some(p) = queue.pop_front() {
            for s in self.segments.iter().filter(|s| s.from == p || s.to == p) {
                let q = if s.from == p { s.to } else { s.from };
                if !seen[q] {
                    seen[q] = true;
                    queue.push_back(q);
                }
            }
        }
        seen
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offices_layer_joins_the_corridors_ends_through_a_junction_at_every_door() {
        let map = rolland_world::builtin_world("office").unwrap();
        let g = GlobalVoronoi::of_map(&map, &VoronoiParams::default());
        assert!(!g.truncated);
        for door in rolland_world::office_door_centres() {
            let near = g
                .places
                .iter()
                .filter(|p| p.degree >= 3)
                .any(|p| (p.x - door[0]).hypot(p.y - door[1]) < 0.5);
            assert!(near, "no junction at the door {door:?}: {:?}", g.places);
        }
        let west = g.nearest_place([0.5, 6.0]).unwrap();
        let east = g.nearest_place([23.5, 6.0]).unwrap();
        assert!(g.places[west].x < 1.5 && g.places[east].x > 22.5, "{g:?}");
        assert!(g.reachable_from(west)[east]);
        // Every room is reached from the corridor: a place in each.
        let reach = g.reachable_from(west);
        for room in [
            [3.0, 9.5],
            [9.0, 9.5],
            [15.0, 9.5],
            [21.0, 9.5],
            [4.0, 3.5],
            [12.0, 3.5],
            [20.0, 3.5],
        ] {
            let inside = g.places.iter().enumerate().any(|(i, p)| {
                reach[i] && (p.x - room[0]).abs() < 3.0 && (p.y - room[1]).abs() < 2.0
            });
            assert!(inside, "room at {room:?} not reached");
        }
    }

    #[test]
    fn negative_control_a_closed_door_cuts_its_room_off() {
        let mut map = rolland_world::builtin_world("office").unwrap();
        // The north-west room's door (x ∈ [2.5, 3.3], y ∈ [7.0, 7.1]) walled up.
        map.fill_rect(2.4, 6.95, 3.4, 7.15);
        let map = map.finish();
        let g = GlobalVoronoi::of_map(&map, &VoronoiParams::default());
        let west = g.nearest_place([0.5, 6.0]).unwrap();
        let reach = g.reachable_from(west);
        let inside = g
            .places
            .iter()
            .enumerate()
            .any(|(i, p)| reach[i] && p.x > 0.2 && p.x < 5.9 && p.y > 7.2);
        assert!(!inside, "the walled-up room is still reached");
    }
}
