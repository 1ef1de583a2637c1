//! How stable the Voronoi graph is from grid to grid: the thesis lost 3 of 15 route-selection
//! runs to a diagram whose places came and went (A.8 §IV), so it is measured.
//!
//! Places are compared in the world frame, frame by frame: a place matched to one of the frame
//! before (the nearest within `match_m`) has moved by its *jitter*; one without is *new*, one
//! of the frame before without a successor *gone*. Against a world's known places (a junction
//! at each door, a dead end at a corridor's end) a place in the region looked at that is none
//! of them is *spurious*; how many frames in a row the same one lasts is the figure the issue's
//! target is on. A known place within `view_m` of the chair that has been found and is then
//! missing has *vanished* (before it is first found it is only not seen yet: a door far ahead
//! along a corridor shows no room behind it).

/// A known place of the world: a place found within `radius_m` of `at` is it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownPlace {
    pub at: [f64; 2],
    pub radius_m: f64,
}

/// One graph: the chair's position and its places that are not frontiers, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    pub chair: [f64; 2],
    pub places: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityParams {
    /// A place within this of one of the frame before is that one, m.
    pub match_m: f64,
    /// Known places this near the chair are expected in its graph, m.
    pub view_m: f64,
}

impl Default for StabilityParams {
    fn default() -> Self {
        Self {
            match_m: 0.3,
            view_m: 3.0,
        }
    }
}

/// What a sequence of graphs did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Stability {
    pub frames: usize,
    pub places_per_frame: f64,
    /// Movement of matched places between consecutive graphs, m.
    pub jitter_p50_m: f64,
    pub jitter_p99_m: f64,
    pub jitter_max_m: f64,
    pub new_places: usize,
    pub gone_places: usize,
    /// Frames with a spurious place in the region looked at.
    pub spurious_frames: usize,
    /// The most frames in a row one spurious place lasted (target: ≤ 1).
    pub longest_spurious_frames: usize,
    /// Known places in view, summed over frames, once found; of them, missing.
    pub known_in_view: usize,
    pub known_vanished: usize,
    /// The most frames in a row a known place in view, once found, was missing.
    pub longest_vanished_frames: usize,
    /// Known places found at all, of those that came into view.
    pub known_found: usize,
    pub known_viewed: usize,
}

/// The stability of `frames` against `known`, spurious places counted where `looked_at`.
pub fn stability(
    frames: &[Observed],
    known: &[KnownPlace],
    looked_at: impl Fn([f64; 2]) -> bool,
    p: &StabilityParams,
) -> Stability {
    let mut s = Stability {
        frames: frames.len(),
        ..Stability::default()
    };
    let mut jitter = Vec::new();
    // Spurious places of the frame before, with how many frames each has lasted.
    let mut spurious: Vec<([f64; 2], usize)> = Vec::new();
    let mut missing_run = vec![0usize; known.len()];
    let mut found = vec![false; known.len()];
    let mut viewed = vec![false; known.len()];
    for (k, f) in frames.iter().enumerate() {
        s.places_per_frame += f.places.len() as f64;
        if k > 0 {
            let before = &frames[k - 1].places;
            for q in &f.places {
                match nearest(before, *q).filter(|&d| d <= p.match_m) {
                    Some(d) => jitter.push(d),
                    None => s.new_places += 1,
                }
            }
            s.gone_places += before
                .iter()
                .filter(|q| nearest(&f.places, **q).is_none_or(|d| d > p.match_m))
                .count();
        }
        let is_known = |q: [f64; 2]| known.iter().any(|kp| dist(kp.at, q) <= kp.radius_m);
        let now: Vec<([f64; 2], usize)> = f
            .places
            .iter()
            .filter(|&&q| looked_at(q) && !is_known(q))
            .map(|&q| {
                let lasted = spurious
                    .iter()
                    .filter(|(b, _)| dist(*b, q) <= p.match_m)
                    .map(|(_, n)| *n)
                    .max()
                    .unwrap_or(0);
                (q, lasted + 1)
            })
            .collect();
        s.spurious_frames += usize::from(!now.is_empty());
        let longest = now.iter().map(|(_, n)| *n).max().unwrap_or(0);
        s.longest_spurious_frames = s.longest_spurious_frames.max(longest);
        spurious = now;
        for (i, kp) in known.iter().enumerate() {
            if dist(kp.at, f.chair) > p.view_m {
                missing_run[i] = 0;
                continue;
            }
            viewed[i] = true;
            let here = f.places.iter().any(|&q| dist(kp.at, q) <= kp.radius_m);
            found[i] |= here;
            if !found[i] {
                continue;
            }
            s.known_in_view += 1;
            missing_run[i] = if here { 0 } else { missing_run[i] + 1 };
            s.known_vanished += usize::from(!here);
            s.longest_vanished_frames = s.longest_vanished_frames.max(missing_run[i]);
        }
    }
    s.known_found = found.iter().filter(|&&f| f).count();
    s.known_viewed = viewed.iter().filter(|&&v| v).count();
    s.places_per_frame /= frames.len().max(1) as f64;
    jitter.sort_by(f64::total_cmp);
    let q = |x: f64| match jitter.len() {
        0 => 0.0,
        n => jitter[((x * n as f64).ceil() as usize).clamp(1, n) - 1],
    };
    (s.jitter_p50_m, s.jitter_p99_m, s.jitter_max_m) = (q(0.5), q(0.99), q(1.0));
    s
}

/// One route set: the time, the chair's position and each route's name and target, world
/// frame.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedRoutes {
    pub t_s: f64,
    pub chair: [f64; 2],
    pub routes: Vec<(String, [f64; 2])>,
}

/// How steadily route sets name the same physical routes (§3.1.1).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct NameStability {
    pub frames: usize,
    pub routes_per_frame: f64,
    /// Physical routes followed (a target tracked from frame to frame).
    pub tracks: usize,
    /// Times a tracked route was offered under another name than before.
    pub name_changes: usize,
    /// `name_changes` per minute of the frames' span.
    pub changes_per_minute: f64,
}

/// A route target within this of a tracked one — where it was, or where it would be had it
/// moved with the chair (a target at the grid's edge does, in the grid's 0.5 m steps) — is
/// the same physical route, m; judged on the world, independently of how names are kept.
pub const SAME_ROUTE_M: f64 = 0.6;
/// A physical route unseen for this long is forgotten, s (no shorter than the names' memory,
/// or renaming after an absence would go uncounted).
pub const TRACK_MEMORY_S: f64 = 5.0;

/// Name changes of the same physical route over `frames`: targets are followed on the world
/// (nearest first); one that comes back under another name has been renamed.
pub fn name_stability(frames: &[NamedRoutes]) -> NameStability {
    struct Track {
        name: String,
        at: [f64; 2],
        t_s: f64,
        chair: [f64; 2],
    }
    let mut tracks: Vec<Track> = Vec::new();
    let mut s = NameStability {
        frames: frames.len(),
        ..NameStability::default()
    };
    for f in frames {
        tracks.retain(|t| f.t_s - t.t_s <= TRACK_MEMORY_S);
        s.routes_per_frame += f.routes.len() as f64;
        let mut pairs = Vec::new();
        for (r, (_, at)) in f.routes.iter().enumerate() {
            for (k, t) in tracks.iter().enumerate() {
                let moved = [
                    t.at[0] + f.chair[0] - t.chair[0],
                    t.at[1] + f.chair[1] - t.chair[1],
                ];
                let d = dist(*at, t.at).min(dist(*at, moved));
                if d <= SAME_ROUTE_M {
                    pairs.push((d, r, k));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (mut route_done, mut track_done) =
            (vec![false; f.routes.len()], vec![false; tracks.len()]);
        for (_, r, k) in pairs {
            if route_done[r] || track_done[k] {
                continue;
            }
            (route_done[r], track_done[k]) = (true, true);
            let (name, at) = &f.routes[r];
            s.name_changes += usize::from(*name != tracks[k].name);
            tracks[k] = Track {
                name: name.clone(),
                at: *at,
                t_s: f.t_s,
                chair: f.chair,
            };
        }
        for (_, (name, at)) in f.routes.iter().enumerate().filter(|(r, _)| !route_done[*r]) {
            s.tracks += 1;
            tracks.push(Track {
                name: name.clone(),
                at: *at,
                t_s: f.t_s,
                chair: f.chair,
            });
        }
    }
    s.routes_per_frame /= frames.len().max(1) as f64;
    let span_s = match (frames.first(), frames.last()) {
        (Some(a), Some(b)) => b.t_s - a.t_s,
        _ => 0.0,
    };
    s.changes_per_minute = match span_s > 0.0 {
        true => s.name_changes as f64 / (span_s / 60.0),
        false => 0.0,
    };
    s
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn nearest(of: &[[f64; 2]], q: [f64; 2]) -> Option<f64> {
    of.iter().map(|&b| dist(b, q)).min_by(f64::total_cmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(chair: f64, places: &[[f64; 2]]) -> Observed {
        Observed {
            chair: [chair, 0.0],
            places: places.to_vec(),
        }
    }

    #[test]
    fn a_place_that_flickers_counts_once_per_run_and_a_known_one_missing_is_missed() {
        let known = [KnownPlace {
            at: [2.0, 0.0],
            radius_m: 0.4,
        }];
        let frames = [
            frame(0.0, &[[2.0, 0.0]]),
            frame(0.1, &[[2.05, 0.0], [4.0, 0.0]]),
            frame(0.2, &[[2.0, 0.0], [4.1, 0.0]]),
            frame(0.3, &[[4.0, 0.0]]),
            frame(0.4, &[]),
            frame(0.5, &[[2.0, 0.0]]),
        ];
        let s = stability(&frames, &known, |_| true, &StabilityParams::default());
        assert_eq!(s.longest_spurious_frames, 3, "{s:?}");
        assert_eq!(s.spurious_frames, 3);
        assert_eq!(
            (s.known_in_view, s.known_vanished, s.longest_vanished_frames),
            (6, 2, 2)
        );
        assert_eq!((s.known_found, s.known_viewed), (1, 1));
        // Not yet found is not vanished.
        let late = [frame(0.0, &[]), frame(0.1, &[[2.0, 0.0]])];
        let s = stability(&late, &known, |_| true, &StabilityParams::default());
        assert_eq!((s.known_in_view, s.known_vanished), (1, 0), "{s:?}");
        let s = stability(&frames, &known, |_| true, &StabilityParams::default());
        assert_eq!((s.new_places, s.gone_places), (2, 2), "{s:?}");
        assert!((s.jitter_max_m - 0.1).abs() < 1e-9, "{s:?}");
        // Outside the region looked at, nothing is spurious.
        let s = stability(&frames, &known, |q| q[0] < 3.0, &StabilityParams::default());
        assert_eq!(s.longest_spurious_frames, 0);
    }

    fn named(t_s: f64, chair: f64, routes: &[(&str, [f64; 2])]) -> NamedRoutes {
        NamedRoutes {
            t_s,
            chair: [chair, 0.0],
            routes: routes.iter().map(|(n, a)| (n.to_string(), *a)).collect(),
        }
    }

    #[test]
    fn a_renamed_route_is_counted_as_a_name_change() {
        // The corridor ahead slides with the chair (by a whole metre once); a door stays put;
        // then the door's route comes back after a frame's absence as "charlie".
        let frames = [
            named(0.0, 0.0, &[("alfa", [3.0, 0.0]), ("bravo", [1.0, 2.0])]),
            named(0.5, 1.0, &[("alfa", [4.0, 0.0]), ("bravo", [1.05, 2.0])]),
            named(1.0, 1.3, &[("alfa", [4.3, 0.0])]),
            named(1.5, 1.6, &[("alfa", [4.6, 0.0]), ("charlie", [1.0, 2.0])]),
        ];
        let s = name_stability(&frames);
        assert_eq!((s.name_changes, s.tracks), (1, 2), "{s:?}");
        assert!((s.changes_per_minute - 40.0).abs() < 1e-9, "{s:?}");
        // Negative control: the same names throughout are no change.
        let mut same = frames.clone();
        same[3].routes[1].0 = "bravo".into();
        assert_eq!(name_stability(&same).name_changes, 0);
        // A route far from any before is a new one, not a renamed one.
        let far = [
            frames[0].clone(),
            named(0.5, 0.0, &[("delta", [-3.0, 0.0])]),
        ];
        assert_eq!(name_stability(&far).name_changes, 0);
    }
}
