//! The Voronoi graph's stability in the office corridor (`rolland experiment voronoi` and its
//! test): every graph of a run put on the world and compared with the corridor's places.

use crate::recorder::{RouteSetFrame, RunTrace, VoronoiFrame};
use rolland_routegraph::{
    name_stability, stability, KnownPlace, NameStability, Observed, Stability, StabilityParams,
};

/// The office corridor: x ∈ [0.1, 23.9], y ∈ [5, 7].
const CORRIDOR_X: (f64, f64) = (0.1, 23.9);
const CORRIDOR_Y: (f64, f64) = (5.0, 7.0);

/// The office corridor's places: a junction within 0.5 m of each door's centre, a dead end
/// within 0.6 m of 0.8 m before each end wall.
pub fn office_corridor_places() -> Vec<KnownPlace> {
    let doors = rolland_world::office_door_centres()
        .into_iter()
        .map(|at| KnownPlace { at, radius_m: 0.5 });
    let ends = [0.9, 23.1].map(|x| KnownPlace {
        at: [x, 6.0],
        radius_m: 0.6,
    });
    doors.chain(ends).collect()
}

/// The stability of the graphs of `trace` stamped within `[from_s, to_s)`, spurious places
/// counted in the corridor.
pub fn office_corridor_stability(
    trace: &RunTrace,
    (from_s, to_s): (f64, f64),
    params: &StabilityParams,
) -> Stability {
    let frames: Vec<Observed> = trace
        .voronoi
        .iter()
        .filter(|f| (from_s..to_s).contains(&f.t_s))
        .map(VoronoiFrame::observed)
        .collect();
    let in_corridor = |q: [f64; 2]| {
        (CORRIDOR_X.0..=CORRIDOR_X.1).contains(&q[0])
            && (CORRIDOR_Y.0..=CORRIDOR_Y.1).contains(&q[1])
    };
    stability(&frames, &office_corridor_places(), in_corridor, params)
}

/// How steadily the route sets of `trace` stamped within `[from_s, to_s)` name their routes.
pub fn route_name_stability(trace: &RunTrace, (from_s, to_s): (f64, f64)) -> NameStability {
    let frames: Vec<_> = trace
        .route_sets
        .iter()
        .filter(|f| (from_s..to_s).contains(&f.t_s))
        .map(RouteSetFrame::named)
        .collect();
    name_stability(&frames)
}
