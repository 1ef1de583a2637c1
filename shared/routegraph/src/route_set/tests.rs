use super::*;
use rolland_messages::{GraphEdge, GraphNode, Zeroable};

fn graph(places: &[[f64; 2]], edges: &[(usize, usize)]) -> Box<VoronoiGraph> {
    let mut g = VoronoiGraph::boxed();
    for (i, p) in places.iter().enumerate() {
        g.nodes[i] = GraphNode {
            x: p[0] as f32,
            y: p[1] as f32,
            clearance: 0.5,
            degree: edges.iter().filter(|e| e.0 == i || e.1 == i).count() as u32,
            frontier: 0,
        };
    }
    for (k, &(a, b)) in edges.iter().enumerate() {
        g.edges[k] = GraphEdge {
            from: a as u16,
            to: b as u16,
            length: dist(places[a], places[b]) as f32,
            min_clearance: 0.5,
        };
    }
    g.node_count = places.len() as u32;
    g.edge_count = edges.len() as u32;
    g
}

/// A junction 1 m ahead: the corridor goes on east, branches north and south.
fn junction(shift: f64) -> Box<VoronoiGraph> {
    let p = |x: f64, y: f64| [x + shift, y];
    graph(
        &[p(1.0, 0.0), p(4.0, 0.0), p(1.0, 3.0), p(1.0, -3.0)],
        &[(0, 1), (0, 2), (0, 3)],
    )
}

fn offered(set: &RouteSet) -> Vec<(String, [f64; 2])> {
    set.routes[..set.count as usize]
        .iter()
        .map(|r| (r.name.as_str().to_string(), [r.target.x, r.target.y]))
        .collect()
}

fn name_at(set: &RouteSet, at: [f64; 2]) -> Option<String> {
    offered(set)
        .into_iter()
        .find(|(_, t)| dist(*t, at) < 0.3)
        .map(|(n, _)| n)
}

const S: u64 = 1_000_000_000;

fn always(_: [f64; 2], _: [f64; 2]) -> bool {
    true
}

#[test]
fn the_routes_are_those_whose_target_no_other_route_passes() {
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&junction(0.0), [0.0, 0.0, 0.0], S, always, &mut set);
    let routes = offered(&set);
    assert_eq!(routes.len(), 3, "{routes:?}");
    // The junction itself lies on all three: it is no route of its own.
    assert!(name_at(&set, [1.0, 0.0]).is_none(), "{routes:?}");
    for t in [[4.0, 0.0], [1.0, 3.0], [1.0, -3.0]] {
        assert!(name_at(&set, t).is_some(), "no route to {t:?}: {routes:?}");
    }
    let north = set.routes[..3].iter().find(|r| r.target.y > 2.0).unwrap();
    assert_eq!(north.point_count, 3);
    assert_eq!(&north.points[..3], &[[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]]);
    assert!((north.length - 4.0).abs() < 1e-6);
    assert!((north.target.theta - FRAC_PI_2).abs() < 1e-6);
    let names: Vec<_> = routes.iter().map(|r| r.0.as_str()).collect();
    for n in ["alfa", "bravo", "charlie"] {
        assert!(names.contains(&n), "{names:?}");
    }
}

use std::f64::consts::FRAC_PI_2;

#[test]
fn a_place_behind_a_wall_is_not_joined_and_an_unreached_part_offers_nothing() {
    // The graph's junction is 1 m away but behind a wall; another part, 2.5 m away, is clear
    // to reach: it is joined instead (nearer places through walls are not).
    let g = graph(
        &[[0.0, 1.0], [3.0, 1.0], [2.5, 0.0], [2.5, -3.0]],
        &[(0, 1), (2, 3)],
    );
    let wall = |a: [f64; 2], b: [f64; 2]| a[1].max(b[1]) <= 0.5;
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&g, [0.0, 0.0, 0.0], S, wall, &mut set);
    let routes = offered(&set);
    assert_eq!(routes.len(), 1, "{routes:?}");
    assert!(name_at(&set, [2.5, -3.0]).is_some(), "{routes:?}");
    // Negative control: without the wall, the near part is joined and offered too.
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    b.build(&g, [0.0, 0.0, 0.0], S, always, &mut set);
    assert!(name_at(&set, [3.0, 1.0]).is_some(), "{:?}", offered(&set));
}

#[test]
fn a_place_at_the_chair_is_no_route() {
    let g = graph(&[[0.5, 0.0], [0.5, 3.0]], &[(0, 1)]);
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&g, [0.0, 0.0, 0.0], S, always, &mut set);
    assert_eq!(offered(&set).len(), 1);
    assert!(name_at(&set, [0.5, 3.0]).is_some());
}

#[test]
fn names_stay_with_their_routes_while_the_chair_drives() {
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&junction(0.0), [0.0, 0.0, 0.0], S, always, &mut set);
    let first = offered(&set);
    // The places jitter by 5 cm and the corridor's end slides ahead with the grid.
    for k in 1..40 {
        let jitter = if k % 2 == 0 { 0.05 } else { -0.05 };
        let ego = [0.02 * k as f64, 0.0, 0.0];
        let mut g = junction(jitter);
        g.nodes[1].x += 0.1 * k as f32;
        b.build(&g, ego, S + k * S / 10, always, &mut set);
        for (name, t) in &first {
            let moved = if t[0] > 3.0 {
                [t[0] + 0.1 * k as f64, t[1]]
            } else {
                *t
            };
            assert_eq!(name_at(&set, moved).as_ref(), Some(name), "frame {k}");
        }
    }
}

#[test]
fn a_route_that_flickers_out_keeps_its_name_and_a_freed_name_is_not_reused_at_once() {
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&junction(0.0), [0.0, 0.0, 0.0], S, always, &mut set);
    let north = name_at(&set, [1.0, 3.0]).unwrap();
    // One frame without the northern branch.
    let without = graph(&[[1.0, 0.0], [4.0, 0.0], [1.0, -3.0]], &[(0, 1), (0, 2)]);
    b.build(&without, [0.0, 0.0, 0.0], S + S / 10, always, &mut set);
    assert_eq!(offered(&set).len(), 2);
    b.build(
        &junction(0.0),
        [0.0, 0.0, 0.0],
        S + 2 * S / 10,
        always,
        &mut set,
    );
    assert_eq!(name_at(&set, [1.0, 3.0]), Some(north.clone()));
    // Gone for longer than remember_s: a new name, not one just given up.
    for t in 2..8 {
        b.build(&without, [0.0, 0.0, 0.0], t * S, always, &mut set);
    }
    b.build(&junction(0.0), [0.0, 0.0, 0.0], 8 * S, always, &mut set);
    let renamed = name_at(&set, [1.0, 3.0]).unwrap();
    assert_ne!(renamed, north);
    assert_eq!(renamed, "delta");
}

#[test]
fn negative_control_without_the_matching_every_frame_renames() {
    let params = RouteSetParams {
        same_target_m: 0.05,
        remember_s: 0.0,
        ..RouteSetParams::default()
    };
    let mut b = RouteSetBuilder::new(params);
    let mut set = RouteSet::boxed();
    b.build(&junction(0.0), [0.0, 0.0, 0.0], S, always, &mut set);
    let before = name_at(&set, [1.0, 3.0]);
    b.build(&junction(0.1), [0.0, 0.0, 0.0], 2 * S, always, &mut set);
    assert_ne!(name_at(&set, [1.1, 3.0]), before);
}

#[test]
fn a_set_beyond_the_message_keeps_the_routes_offered_before() {
    // A star of 30 branches: 16 fit the message, and the 16 offered stay offered when the
    // branches change lengths.
    let star = |grow: f64| {
        let mut places = vec![[0.0, 0.0]];
        let mut edges = Vec::new();
        for k in 0..30 {
            let a = k as f64 * std::f64::consts::TAU / 30.0;
            let r = 2.0 + ((k * 7) % 30) as f64 * 0.05 + if k % 2 == 0 { grow } else { 0.0 };
            places.push([r * a.cos(), r * a.sin()]);
            edges.push((0, k + 1));
        }
        graph(&places, &edges)
    };
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&star(0.0), [0.0, 0.0, 0.0], S, always, &mut set);
    assert_eq!(set.count as usize, MAX_ROUTES);
    let mut first: Vec<_> = offered(&set).into_iter().map(|r| r.0).collect();
    b.build(&star(0.5), [0.0, 0.0, 0.0], S + S / 10, always, &mut set);
    let mut then: Vec<_> = offered(&set).into_iter().map(|r| r.0).collect();
    first.sort();
    then.sort();
    assert_eq!(first, then);
}

#[test]
fn parameters_out_of_range_are_named() {
    let bad = RouteSetParams {
        same_target_m: f64::NAN,
        ..RouteSetParams::default()
    };
    let e = bad
        .validate("processes.routegraph.params.routes")
        .unwrap_err();
    assert!(e.contains("routes.same_target_m"), "{e}");
    assert!(RouteSetParams::default().validate("x").is_ok());
}

#[test]
fn a_route_to_the_grids_edge_is_driven_to_a_metre_short_of_it() {
    let mut g = junction(0.0);
    g.nodes[1].frontier = 1;
    let mut b = RouteSetBuilder::new(RouteSetParams::default());
    let mut set = RouteSet::boxed();
    b.build(&g, [0.0, 0.0, 0.0], S, always, &mut set);
    let routes = &set.routes[..set.count as usize];
    let east = routes.iter().find(|r| r.target.x > 2.0).unwrap();
    assert_eq!((east.target.x, east.frontier), (4.0, 1));
    let goal = goal_of(east);
    assert!(
        (goal.x - 3.0).abs() < 1e-6 && goal.y.abs() < 1e-6,
        "{goal:?}"
    );
    // Negative control: a dead end (no frontier) is driven to itself.
    let north = routes.iter().find(|r| r.target.y > 2.0).unwrap();
    assert_eq!(goal_of(north), north.target);
}
