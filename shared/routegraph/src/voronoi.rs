//! The local Voronoi graph (thesis §2.3.1, eq. 2.11; A.7 eq. 3) from the distance grid and its
//! nearest cells.
//!
//! 1. *Voronoi diagram* (eq. 2.11): a known-free cell is on it where it and a 4-neighbour have
//!    generating points (nearest occupied cells) more than `c_d` apart; of the two, the one
//!    nearer the bisector of the two generating points is marked, so the diagram is about one
//!    cell wide. Unknown cells (never seen, or faded) carry no diagram: the graph describes the
//!    space the scanners know.
//! 2. *Thinning* (Guo & Hall 1989) to an 8-connected line one cell wide, keeping its topology.
//! 3. *Places*: cells with one branch (the crossing number around the cell is 1) end a line;
//!    cells with three or more branches are junctions, and touching junction cells are one place.
//! 4. *Route segments*: each line between two places, with its length and narrowest clearance.
//! 5. *Spurs*: a line from a junction to an end whose end's free disc barely reaches beyond the
//!    junction's (`length + clearance_end ≤ clearance_junction + spur_margin`) is the mark of a
//!    bump in a wall, not a way to go: it is removed, and a junction left with two segments
//!    joins them. Ends at the edge of what is known (the grid's edge, unknown cells) are never
//!    spurs: they lead on.
//!
//! Every buffer is kept between grids: no allocation once the first grids have been seen.

/// Parameters of the local Voronoi graph.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VoronoiParams {
    /// c_d: generating points at least this far apart make a diagram cell, m (thesis: 0.7).
    pub min_gap_m: f64,
    /// A spur whose end's free disc reaches less than this beyond its junction's is removed, m.
    pub spur_margin_m: f64,
}

impl Default for VoronoiParams {
    fn default() -> Self {
        Self {
            min_gap_m: 0.7,
            spur_margin_m: 0.25,
        }
    }
}

impl VoronoiParams {
    pub fn validate(&self, section: &str) -> Result<(), String> {
        if !(self.min_gap_m.is_finite() && self.min_gap_m > 0.0) {
            return Err(format!(
                "{section}.min_gap_m: must be a positive distance in m"
            ));
        }
        if !self.spur_margin_m.is_finite() {
            return Err(format!(
                "{section}.spur_margin_m: must be a finite distance in m"
            ));
        }
        Ok(())
    }
}

/// One distance grid as the graph reads it: `width × height` cells of `resolution` from
/// `origin`, row by row.
#[derive(Debug, Clone, Copy)]
pub struct GridView<'a> {
    pub width: usize,
    pub height: usize,
    pub resolution: f64,
    pub origin: [f64; 2],
    /// Distance to the nearest occupied cell, mm.
    pub dist_mm: &'a [u16],
    /// The nearest occupied cell's index (`NO_CELL` without one): the generating point.
    pub nearest: &'a [u32],
    /// Evidence (occupied from 128, unknown 126–127); the diagram lies on known-free cells only.
    pub evidence: &'a [u8],
}

/// A place of the Voronoi layer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Place {
    pub cell: u32,
    pub x: f64,
    pub y: f64,
    /// Distance to the nearest obstacle, m.
    pub clearance: f64,
    pub degree: u32,
    /// The place ends a line at the edge of the known: the grid's edge or unknown cells.
    pub frontier: bool,
}

/// A route segment of the Voronoi layer, between places `from` and `to` (indices).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Segment {
    pub from: usize,
    pub to: usize,
    /// Along the diagram, m.
    pub length: f64,
    /// The narrowest clearance along it, m.
    pub min_clearance: f64,
}

const NONE: u32 = u32::MAX;
const ON: u8 = 1;
const VISITED: u8 = 2;
/// Thinning passes at most (the marked diagram is one or two cells wide: two or three do).
const THINNING_PASSES: usize = 8;
/// Rounds of spur removal at most (each can uncover the next spur of a tree).
const PRUNE_ROUNDS: usize = 8;
/// Evidence below this is known free; from it up to occupied, nothing is known (never seen,
/// or faded since).
const UNKNOWN: u8 = rolland_messages::EVIDENCE_FADED;
/// Places and route segments a graph holds at most (the message carries 256 and 512): their
/// buffers are reserved once, so that no build allocates.
pub const MAX_PLACES: usize = 2048;
pub const MAX_SEGMENTS: usize = 4096;

/// Builds the Voronoi graph of grid after grid, keeping its buffers.
#[derive(Debug, Default)]
pub struct VoronoiBuilder {
    width: usize,
    height: usize,
    /// Per cell: ON (diagram), VISITED (traced).
    marks: Vec<u8>,
    /// Per cell: the place it belongs to, or NONE.
    place_of: Vec<u32>,
    /// The diagram's cells.
    cells: Vec<u32>,
    scratch: Vec<u32>,
    stack: Vec<u32>,
    places: Vec<Place>,
    segments: Vec<Segment>,
    alive: Vec<bool>,
    /// The grid's resolution, m.
    res: f64,
    /// The last build had more places or segments than [`MAX_PLACES`], [`MAX_SEGMENTS`].
    truncated: bool,
}

impl VoronoiBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether the last build left places or segments out (beyond [`MAX_PLACES`],
    /// [`MAX_SEGMENTS`]).
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// The graph of `grid`: its places and route segments (valid until the next build).
    pub fn build(&mut self, grid: &GridView, params: &VoronoiParams) -> (&[Place], &[Segment]) {
        self.reset(grid.width, grid.height);
        self.res = grid.resolution;
        self.mark(grid, params);
        self.thin();
        self.find_places(grid);
        self.trace(grid);
        self.prune(params);
        self.compact();
        (&self.places, &self.segments)
    }

    /// The shortest line of the last build's diagram from cell `a` to cell `b` (cell indices,
    /// `a` first) into `out`; false if none joins them. `parent` is the caller's scratch, as
    /// long as the grid (a floor plan's graph asks for every segment once).
    pub fn diagram_path(&self, a: u32, b: u32, parent: &mut Vec<u32>, out: &mut Vec<u32>) -> bool {
        out.clear();
        if parent.len() != self.marks.len() {
            *parent = vec![NONE; self.marks.len()];
        }
        let mut queue = std::collections::VecDeque::from([a]);
        let mut touched = vec![a];
        parent[a as usize] = a;
        while let Some(c) = queue.pop_front() {
            if c == b {
                break;
            }
            for &n in self.neighbours(c).cells() {
                if parent[n as usize] == NONE {
                    parent[n as usize] = c;
                    touched.push(n);
                    queue.push_back(n);
                }
            }
        }
        let found = parent[b as usize] != NONE;
        if found {
            let mut c = b;
            while c != a {
                out.push(c);
                c = parent[c as usize];
            }
            out.push(a);
            out.reverse();
        }
        for t in touched {
            parent[t as usize] = NONE;
        }
        found
    }

    fn reset(&mut self, width: usize, height: usize) {
        let n = width * height;
        if (self.width, self.height) != (width, height) || self.marks.len() != n {
            // Every buffer at its largest, once: a build never allocates.
            (self.width, self.height) = (width, height);
            self.marks = vec![0; n];
            self.place_of = vec![NONE; n];
            self.cells = Vec::with_capacity(n);
            self.scratch = Vec::with_capacity(n.max(MAX_PLACES));
            self.stack = Vec::with_capacity(n);
            self.places = Vec::with_capacity(MAX_PLACES);
            self.alive = Vec::with_capacity(MAX_PLACES);
            self.segments = Vec::with_capacity(MAX_SEGMENTS);
        }
        self.truncated = false;
        // Only what the last build touched.
        for &c in &self.cells {
            self.marks[c as usize] = 0;
            self.place_of[c as usize] = NONE;
        }
        self.cells.clear();
        self.places.clear();
        self.segments.clear();
    }

    /// Step 1, eq. 2.11 on pairs of 4-neighbours.
    fn mark(&mut self, g: &GridView, params: &VoronoiParams) {
        let (w, h) = (self.width, self.height);
        let gap = params.min_gap_m / g.resolution;
        let gap2 = (gap * gap) as i64;
        let free = |i: usize| g.evidence[i] < UNKNOWN && g.dist_mm[i] > 0 && g.nearest[i] != NONE;
        for row in 0..h {
            for col in 0..w {
                let s = row * w + col;
                if !free(s) {
                    continue;
                }
                for (ok, n) in [(col + 1 < w, s + 1), (row + 1 < h, s + w)] {
                    if !ok || !free(n) {
                        continue;
                    }
                    let (gs, gn) = (g.nearest[s], g.nearest[n]);
                    if gs == gn || dist2(w, gs, gn) <= gap2 {
                        continue;
                    }
                    // The cell nearer the bisector of the two generating points.
                    let off_s = len(w, s as u32, gn) - len(w, s as u32, gs);
                    let off_n = len(w, n as u32, gs) - len(w, n as u32, gn);
                    let c = if off_s <= off_n { s } else { n };
                    if self.marks[c] == 0 {
                        self.marks[c] = ON;
                        self.cells.push(c as u32);
                    }
                }
            }
        }
    }

    /// The 8 neighbours' marks, clockwise from north (P2..P9 of Guo & Hall), as booleans.
    fn ring(&self, c: u32) -> [bool; 8] {
        let (w, h) = (self.width as i64, self.height as i64);
        let (col, row) = ((c as i64) % w, (c as i64) / w);
        let mut out = [false; 8];
        for (k, (dc, dr)) in RING.iter().enumerate() {
            let (x, y) = (col + dc, row + dr);
            if x >= 0 && y >= 0 && x < w && y < h {
                out[k] = self.marks[(y * w + x) as usize] & ON != 0;
            }
        }
        out
    }

    /// Step 2: Guo–Hall thinning of the marked cells.
    fn thin(&mut self) {
        for _ in 0..THINNING_PASSES {
            let mut changed = false;
            for pass in 0..2 {
                self.scratch.clear();
                for &c in &self.cells {
                    if self.marks[c as usize] & ON != 0 && guo_hall_deletes(self.ring(c), pass) {
                        self.scratch.push(c);
                    }
                }
                changed |= !self.scratch.is_empty();
                for &c in &self.scratch {
                    self.marks[c as usize] &= !ON;
                }
            }
            if !changed {
                break;
            }
        }
        let marks = &self.marks;
        // Deleted cells stay in the list (for the reset) but are no longer ON.
        self.scratch.clear();
        self.scratch
            .extend(self.cells.iter().filter(|&&c| marks[c as usize] & ON != 0));
    }

    /// Step 3: ends and junctions (touching junction cells are one place).
    fn find_places(&mut self, g: &GridView) {
        let on: Vec<u32> = std::mem::take(&mut self.scratch);
        for &c in &on {
            if self.place_of[c as usize] != NONE {
                continue;
            }
            if self.places.len() == MAX_PLACES {
                self.truncated = true;
                break;
            }
            let crossings = crossings(self.ring(c));
            if crossings == 1 {
                let id = self.places.len() as u32;
                self.place_of[c as usize] = id;
                let mut p = self.place_at(g, c);
                p.frontier = self.at_frontier(g, c);
                self.places.push(p);
            } else if crossings >= 3 {
                self.junction_from(g, c);
            }
        }
        self.scratch = on;
    }

    /// The place of the junction cells touching `seed`, at its cell of largest clearance.
    fn junction_from(&mut self, g: &GridView, seed: u32) {
        let id = self.places.len() as u32;
        self.stack.clear();
        self.stack.push(seed);
        self.place_of[seed as usize] = id;
        let mut best = seed;
        while let Some(c) = self.stack.pop() {
            if g.dist_mm[c as usize] > g.dist_mm[best as usize] {
                best = c;
            }
            for &q in self.neighbours(c).cells() {
                if self.place_of[q as usize] == NONE && crossings(self.ring(q)) >= 3 {
                    self.place_of[q as usize] = id;
                    self.stack.push(q);
                }
            }
        }
        self.places.push(self.place_at(g, best));
    }

    fn place_at(&self, g: &GridView, c: u32) -> Place {
        let (col, row) = (c as usize % self.width, c as usize / self.width);
        Place {
            cell: c,
            x: g.origin[0] + (col as f64 + 0.5) * g.resolution,
            y: g.origin[1] + (row as f64 + 0.5) * g.resolution,
            clearance: g.dist_mm[c as usize] as f64 / 1000.0,
            degree: 0,
            frontier: false,
        }
    }

    /// Within two cells of the grid's edge or of an unknown cell.
    fn at_frontier(&self, g: &GridView, c: u32) -> bool {
        let (w, h) = (self.width as i64, self.height as i64);
        let (col, row) = ((c as i64) % w, (c as i64) / w);
        for dr in -2..=2 {
            for dc in -2..=2 {
                let (x, y) = (col + dc, row + dr);
                if x < 0 || y < 0 || x >= w || y >= h {
                    return true;
                }
                if (UNKNOWN..rolland_messages::EVIDENCE_OCCUPIED)
                    .contains(&g.evidence[(y * w + x) as usize])
                {
                    return true;
                }
            }
        }
        false
    }

    /// The diagram's 8-neighbours of `c`, 4-neighbours first.
    fn neighbours(&self, c: u32) -> Neighbours {
        let (w, h) = (self.width as i64, self.height as i64);
        let (col, row) = ((c as i64) % w, (c as i64) / w);
        let mut out = Neighbours([0; 8], 0);
        for &(dc, dr) in &ORDER {
            let (x, y) = (col + dc, row + dr);
            if x >= 0 && y >= 0 && x < w && y < h {
                let q = (y * w + x) as usize;
                if self.marks[q] & ON != 0 {
                    out.0[out.1] = q as u32;
                    out.1 += 1;
                }
            }
        }
        out
    }

    /// Step 4: the lines between places.
    fn trace(&mut self, g: &GridView) {
        let on = std::mem::take(&mut self.scratch);
        for &c in &on {
            let from = self.place_of[c as usize];
            if from == NONE {
                continue;
            }
            let starts = self.neighbours(c);
            for &q in starts.cells() {
                let to = self.place_of[q as usize];
                if to != NONE {
                    if to > from {
                        let length = step(self.width, c, q) * g.resolution;
                        let min_clearance =
                            (g.dist_mm[c as usize].min(g.dist_mm[q as usize])) as f64 / 1000.0;
                        self.push_segment(from as usize, to as usize, length, min_clearance);
                    }
                    continue;
                }
                if self.marks[q as usize] & VISITED == 0 {
                    self.walk(g, from, c, q);
                }
            }
        }
        self.scratch = on;
    }

    /// Follows the line from place `from` (its cell `c`) through `q` to the next place.
    fn walk(&mut self, g: &GridView, from: u32, c: u32, q: u32) {
        let mut length = step(self.width, c, q);
        let mut min_mm = g.dist_mm[q as usize];
        let (mut prev, mut cur) = (c, q);
        self.marks[q as usize] |= VISITED;
        for steps in 1.. {
            // A place next to the line ends it (its own only once the line has left it).
            let around = self.neighbours(cur);
            let near = around.cells().iter().copied().find(|&n| {
                let p = self.place_of[n as usize];
                n != prev && p != NONE && (p != from || steps > 2)
            });
            if let Some(n) = near {
                let to = self.place_of[n as usize];
                if to != from {
                    length += step(self.width, cur, n);
                    let min_clearance = min_mm.min(g.dist_mm[n as usize]) as f64 / 1000.0;
                    self.push_segment(
                        from as usize,
                        to as usize,
                        length * g.resolution,
                        min_clearance,
                    );
                }
                return; // a loop back to its own place is no route segment
            }
            let next = around.cells().iter().copied().find(|&n| {
                self.marks[n as usize] & VISITED == 0 && self.place_of[n as usize] == NONE
            });
            let Some(next) = next else {
                return; // a line that ends nowhere (cut by thinning): no segment
            };
            self.marks[next as usize] |= VISITED;
            length += step(self.width, cur, next);
            min_mm = min_mm.min(g.dist_mm[next as usize]);
            (prev, cur) = (cur, next);
        }
    }

    fn push_segment(&mut self, from: usize, to: usize, length: f64, min_clearance: f64) {
        if self.segments.len() == MAX_SEGMENTS {
            self.truncated = true;
            return;
        }
        self.segments.push(Segment {
            from,
            to,
            length,
            min_clearance,
        });
    }

    /// Step 5: spurs removed, junctions left with two segments joined.
    fn prune(&mut self, params: &VoronoiParams) {
        self.alive.clear();
        self.alive.resize(self.places.len(), true);
        for _ in 0..PRUNE_ROUNDS {
            self.count_degrees();
            let mut changed = false;
            for k in 0..self.segments.len() {
                let s = self.segments[k];
                if s.length.is_nan() {
                    continue;
                }
                let (a, b) = (self.places[s.from], self.places[s.to]);
                let spur = |end: &Place, junction: &Place| {
                    end.degree == 1
                        && !end.frontier
                        && junction.degree >= 3
                        && s.length + end.clearance <= junction.clearance + params.spur_margin_m
                };
                let end = if spur(&a, &b) {
                    s.from
                } else if spur(&b, &a) {
                    s.to
                } else {
                    continue;
                };
                self.segments[k].length = f64::NAN; // removed
                self.alive[end] = false;
                let other = if end == s.from { s.to } else { s.from };
                self.places[other].degree -= 1;
                self.places[end].degree = 0;
                changed = true;
            }
            changed |= self.join_through_places();
            if !changed {
                break;
            }
        }
        self.count_degrees();
    }

    /// Joins the two segments of every junction left with two.
    fn join_through_places(&mut self) -> bool {
        let mut joined = false;
        self.count_degrees();
        for p in 0..self.places.len() {
            if !self.alive[p] || self.places[p].degree != 2 || self.places[p].frontier {
                continue;
            }
            let mut it = (0..self.segments.len())
                .filter(|&k| !self.segments[k].length.is_nan())
                .filter(|&k| self.segments[k].from == p || self.segments[k].to == p);
            let (Some(i), Some(j)) = (it.next(), it.next()) else {
                continue;
            };
            let (si, sj) = (self.segments[i], self.segments[j]);
            let far = |s: Segment| if s.from == p { s.to } else { s.from };
            let (a, b) = (far(si), far(sj));
            if a == b {
                continue; // a loop through this place: leave it
            }
            self.segments[i] = Segment {
                from: a,
                to: b,
                length: si.length + sj.length,
                min_clearance: si.min_clearance.min(sj.min_clearance),
            };
            self.segments[j].length = f64::NAN;
            self.alive[p] = false;
            joined = true;
            self.count_degrees();
        }
        joined
    }

    fn count_degrees(&mut self) {
        for p in self.places.iter_mut() {
            p.degree = 0;
        }
        for s in self.segments.iter().filter(|s| !s.length.is_nan()) {
            self.places[s.from].degree += 1;
            self.places[s.to].degree += 1;
        }
    }

    /// Removed places and segments dropped, indices renumbered; lone cells without segments
    /// dropped too.
    fn compact(&mut self) {
        self.scratch.clear();
        let mut next = 0u32;
        for (p, place) in self.places.iter().enumerate() {
            let keep = self.alive.get(p).copied().unwrap_or(true) && place.degree > 0;
            self.scratch.push(if keep { next } else { NONE });
            next += keep as u32;
        }
        let map = &self.scratch;
        self.segments.retain(|s| !s.length.is_nan());
        for s in self.segments.iter_mut() {
            s.from = map[s.from] as usize;
            s.to = map[s.to] as usize;
        }
        let mut k = 0;
        self.places.retain(|_| {
            k += 1;
            map[k - 1] != NONE
        });
    }
}

/// Up to 8 neighbouring cells.
struct Neighbours([u32; 8], usize);

impl Neighbours {
    fn cells(&self) -> &[u32] {
        &self.0[..self.1]
    }
}

/// Clockwise from north: P2 (N), P3 (NE), P4 (E), P5 (SE), P6 (S), P7 (SW), P8 (W), P9 (NW);
/// north is +row.
const RING: [(i64, i64); 8] = [
    (0, 1),
    (1, 1),
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
];
/// 4-neighbours first: a line is followed along its sides before its corners.
const ORDER: [(i64, i64); 8] = [
    (0, 1),
    (1, 0),
    (0, -1),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, -1),
    (-1, 1),
];

/// Guo & Hall (1989), algorithm A1: whether the cell is deleted in sub-pass `pass`.
fn guo_hall_deletes(r: [bool; 8], pass: usize) -> bool {
    let [p2, p3, p4, p5, p6, p7, p8, p9] = r.map(u8::from);
    let c = ((p2 == 0) as u8 & (p3 | p4))
        + ((p4 == 0) as u8 & (p5 | p6))
        + ((p6 == 0) as u8 & (p7 | p8))
        + ((p8 == 0) as u8 & (p9 | p2));
    let n1 = (p9 | p2) + (p3 | p4) + (p5 | p6) + (p7 | p8);
    let n2 = (p2 | p3) + (p4 | p5) + (p6 | p7) + (p8 | p9);
    let n = n1.min(n2);
    let m = if pass == 0 {
        (p6 | p7 | (p9 == 0) as u8) & p8
    } else {
        (p2 | p3 | (p5 == 0) as u8) & p4
    };
    c == 1 && (2..=3).contains(&n) && m == 0
}

/// Branches leaving a cell: the 0 → 1 changes around its ring.
fn crossings(r: [bool; 8]) -> usize {
    (0..8).filter(|&k| !r[k] && r[(k + 1) % 8]).count()
}

fn dist2(width: usize, a: u32, b: u32) -> i64 {
    let (ax, ay) = ((a as usize % width) as i64, (a as usize / width) as i64);
    let (bx, by) = ((b as usize % width) as i64, (b as usize / width) as i64);
    (ax - bx).pow(2) + (ay - by).pow(2)
}

fn len(width: usize, a: u32, b: u32) -> f64 {
    (dist2(width, a, b) as f64).sqrt()
}

/// 1 between 4-neighbours, √2 between diagonal ones, in cells.
fn step(width: usize, a: u32, b: u32) -> f64 {
    len(width, a, b)
}

#[cfg(test)]
mod tests;
