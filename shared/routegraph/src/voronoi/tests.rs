use super::*;
use rand::{Rng, SeedableRng};
use rolland_grids::DistanceTransform;

const SIDE: usize = 300;
const RES: f64 = 0.025;

/// A 7.5 m grid (origin 0, 0) whose cells are occupied where `wall(x, y)` (cell centres, m),
/// free where the chair at the centre could see them (reachable from it without crossing a
/// wall) unless `unknown(x, y)`, unknown elsewhere.
struct World {
    dist_mm: Vec<u16>,
    nearest: Vec<u32>,
    evidence: Vec<u8>,
}

impl World {
    fn new(wall: impl Fn(f64, f64) -> bool, unknown: impl Fn(f64, f64) -> bool) -> Self {
        let centre = |i: usize| {
            (
                (i % SIDE) as f64 * RES + RES / 2.0,
                (i / SIDE) as f64 * RES + RES / 2.0,
            )
        };
        let occupied: Vec<bool> = (0..SIDE * SIDE)
            .map(|i| {
                let (x, y) = centre(i);
                wall(x, y)
            })
            .collect();
        let mut t = DistanceTransform::new(SIDE, SIDE);
        t.compute(|i| occupied[i]);
        let dist_mm = t
            .dist2()
            .iter()
            .map(|d| (d.sqrt() * 25.0).min(65535.0) as u16)
            .collect();
        let seen = reachable(&occupied, SIDE / 2 * SIDE + SIDE / 2);
        let evidence = (0..SIDE * SIDE)
            .map(|i| {
                let (x, y) = centre(i);
                match (occupied[i], seen[i] && !unknown(x, y)) {
                    (true, _) => 255,
                    (false, false) => UNKNOWN,
                    (false, true) => 0,
                }
            })
            .collect();
        World {
            dist_mm,
            nearest: t.nearest().to_vec(),
            evidence,
        }
    }

    fn view(&self) -> GridView<'_> {
        GridView {
            width: SIDE,
            height: SIDE,
            resolution: RES,
            origin: [0.0, 0.0],
            dist_mm: &self.dist_mm,
            nearest: &self.nearest,
            evidence: &self.evidence,
        }
    }

    fn graph(&self, params: &VoronoiParams) -> (Vec<Place>, Vec<Segment>) {
        let mut b = VoronoiBuilder::new();
        let (p, s) = b.build(&self.view(), params);
        (p.to_vec(), s.to_vec())
    }
}

/// Cells 4-connected to `seed` through free cells.
fn reachable(occupied: &[bool], seed: usize) -> Vec<bool> {
    let mut seen = vec![false; occupied.len()];
    let mut stack = vec![seed];
    seen[seed] = true;
    while let Some(c) = stack.pop() {
        let (col, row) = (c % SIDE, c / SIDE);
        let mut push = |q: usize| {
            if !occupied[q] && !seen[q] {
                seen[q] = true;
                stack.push(q);
            }
        };
        if col > 0 {
            push(c - 1)
        }
        if col + 1 < SIDE {
            push(c + 1)
        }
        if row > 0 {
            push(c - SIDE)
        }
        if row + 1 < SIDE {
            push(c + SIDE)
        }
    }
    seen
}

fn nothing(_: f64, _: f64) -> bool {
    false
}

/// A corridor along x of `width` m centred on y = 3.75, 10 cm walls, across the whole grid.
fn corridor(width: f64) -> impl Fn(f64, f64) -> bool {
    move |_x, y| {
        let d = (y - 3.75).abs();
        d > width / 2.0 && d < width / 2.0 + 0.1
    }
}

fn junctions(p: &[Place]) -> usize {
    p.iter().filter(|p| p.degree >= 3).count()
}

#[test]
fn a_corridor_is_one_segment_between_two_ends_at_the_grids_edges() {
    let (p, s) = World::new(corridor(1.3), nothing).graph(&VoronoiParams::default());
    assert_eq!((p.len(), s.len()), (2, 1), "{p:?} {s:?}");
    for end in &p {
        assert!(end.frontier && end.degree == 1);
        assert!((end.y - 3.75).abs() <= RES, "{end:?}");
        assert!(end.x < 0.1 || end.x > 7.4, "{end:?}");
    }
    assert!((s[0].length - 7.4).abs() < 0.15, "{s:?}");
    assert!((s[0].min_clearance - 0.65).abs() < 0.03, "{s:?}");
}

#[test]
fn a_corridor_narrower_than_c_d_has_no_graph_and_one_wider_has() {
    let (p, _) = World::new(corridor(0.6), nothing).graph(&VoronoiParams::default());
    assert!(p.is_empty(), "{p:?}");
    // Negative control: the same corridor with c_d below its width.
    let small = VoronoiParams {
        min_gap_m: 0.5,
        ..VoronoiParams::default()
    };
    let (p, _) = World::new(corridor(0.6), nothing).graph(&small);
    assert_eq!(p.len(), 2, "{p:?}");
}

#[test]
fn a_t_junction_has_three_ends_and_one_junction_of_degree_three() {
    // The corridor along x, and a 1.2 m side corridor up from x = 3.75.
    let side = |x: f64, y: f64| {
        let d = (x - 3.75).abs();
        y > 4.4 && d > 0.6 && d < 0.7
    };
    let wall = |x: f64, y: f64| {
        let main = corridor(1.3)(x, y);
        let opening = y > 4.3 && (x - 3.75).abs() < 0.6;
        (main && !opening) || side(x, y)
    };
    let (p, s) = World::new(wall, nothing).graph(&VoronoiParams::default());
    assert_eq!((p.len(), s.len(), junctions(&p)), (4, 3, 1), "{p:?} {s:?}");
    let j = p.iter().find(|p| p.degree == 3).unwrap();
    assert!(
        (j.x - 3.75).abs() < 0.1 && (j.y - 3.75).abs() < 0.3,
        "{j:?}"
    );
    assert_eq!(p.iter().filter(|p| p.frontier && p.degree == 1).count(), 3);
}

#[test]
fn bumps_in_the_walls_and_a_closed_door_niche_make_no_places() {
    // Boxes of 5–15 cm on both walls, and a 1 m recess 15 cm deep (a closed door).
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let bumps: Vec<(f64, f64, f64)> = (0..12)
        .map(|_| {
            (
                rng.gen_range(0.3..7.2),
                rng.gen_range(0.05..0.15),
                if rng.gen_bool(0.5) { 1.0 } else { -1.0 },
            )
        })
        .collect();
    let wall = move |x: f64, y: f64| {
        let d = y - 3.75;
        let niche = (x - 5.0).abs() < 0.5 && d > 0.65 && d < 0.8;
        let bump = bumps.iter().any(|&(bx, size, sgn)| {
            (x - bx).abs() < size / 2.0 && sgn * d > 0.65 - size && sgn * d <= 0.65
        });
        (corridor(1.3)(x, y) && !niche) || bump || (niche_back(x, d))
    };
    fn niche_back(x: f64, d: f64) -> bool {
        let recess = (x - 5.0).abs() < 0.5 && d < 0.8;
        (x - 5.0).abs() < 0.6 && d > 0.65 && d < 0.9 && !recess
    }
    let w = World::new(wall, nothing);
    let (p, s) = w.graph(&VoronoiParams::default());
    assert_eq!((p.len(), s.len()), (2, 1), "{p:?} {s:?}");
    // Negative control: without removing spurs, the bumps and the niche leave junctions.
    let keep = VoronoiParams {
        spur_margin_m: f64::NEG_INFINITY,
        ..VoronoiParams::default()
    };
    let (p, _) = w.graph(&keep);
    assert!(junctions(&p) >= 1, "{p:?}");
}

#[test]
fn an_open_door_off_the_corridor_is_a_junction_with_a_way_into_the_room() {
    // A 90 cm door at x = 5 in the upper wall, the room behind it 3 m wide.
    let wall = |x: f64, y: f64| {
        let d = y - 3.75;
        let door = (x - 5.0).abs() < 0.45 && d > 0.6;
        let room = d > 0.75 && d < 3.0 && (x - 5.0).abs() < 1.5;
        let ax = (x - 5.0).abs();
        let side_walls = (1.5..1.6).contains(&ax) && d < 3.1;
        let back_wall = (3.0..3.1).contains(&d) && ax < 1.6;
        let room_walls = d > 0.6 && (side_walls || back_wall);
        (corridor(1.3)(x, y) && !door && !room) || room_walls
    };
    let (p, _) = World::new(wall, nothing).graph(&VoronoiParams::default());
    let j: Vec<&Place> = p.iter().filter(|p| p.degree >= 3).collect();
    assert!(
        j.iter()
            .any(|j| (j.x - 5.0).abs() < 0.3 && (j.y - 3.75).abs() < 0.4),
        "{p:?}"
    );
    // A place in the room, beyond the door.
    assert!(p.iter().any(|q| q.y > 4.6), "{p:?}");
}

#[test]
fn unknown_cells_carry_no_graph_and_its_ends_there_are_frontiers() {
    // The corridor's right half never seen.
    let w = World::new(corridor(1.3), |x, _| x > 4.0);
    let (p, s) = w.graph(&VoronoiParams::default());
    assert_eq!((p.len(), s.len()), (2, 1), "{p:?}");
    assert!(p.iter().all(|p| p.x < 4.05 && p.frontier), "{p:?}");
    assert!((s[0].length - 4.0).abs() < 0.15, "{s:?}");
}

#[test]
fn a_builder_reused_on_another_grid_gives_that_grids_graph() {
    let t = World::new(corridor(1.3), nothing);
    let narrow = World::new(corridor(0.6), nothing);
    let mut b = VoronoiBuilder::new();
    let params = VoronoiParams::default();
    let first = b.build(&t.view(), &params).0.len();
    assert_eq!(first, 2);
    assert_eq!(b.build(&narrow.view(), &params).0.len(), 0);
    assert_eq!(b.build(&t.view(), &params).0.len(), 2);
}
