//! One planning cycle of the CBCPP: the best collision-free curve of the search space, by time
//! of travel, and its trajectory.
//!
//! The thesis evaluates every curve of the search space. Here the curves are first ordered by a
//! cheap lower bound of their time of travel (the time to cover the length of their control
//! polygon's chord sampling at full speed, from rest to rest), and taken in that order: a curve
//! whose bound is no better than the best time found so far cannot win, and neither can any
//! after it, so the search ends there. The collision test of a curve skips poses that the last
//! tested pose's free margin proves free ([`curve_is_free`]). Both only skip what cannot change
//! the answer: the chosen curve's time equals that of the exhaustive search
//! ([`Planner::plan_exhaustive`], the thesis's method and the reference in tests and benches).

use crate::collision::heading_on;
use crate::profile::{speed_profile_into, Speeds};
use crate::search::Ends;
use crate::{
    curve_is_free, first_collision, ContourChecker, CubicBezier, Direction, DistanceField,
    Inflated, ProfileLimits, SearchSpace, Squares, StopSweep, TrajectorySample,
};

/// The extended search space (A.5 §5.2.2, eq. 7): the goal shifted sideways by ±l3, used when
/// the basic space has no free curve.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtendedSpace {
    pub l3_max: f64,
    pub l3_step: f64,
    /// The l1, l2 increment within each shifted space (coarser than the basic one: there are
    /// 2 · l3_max / l3_step of them).
    pub delta: f64,
}

impl Default for ExtendedSpace {
    fn default() -> Self {
        Self {
            l3_max: 1.0,
            l3_step: 0.1,
            delta: 0.25,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    pub space: SearchSpace,
    pub extended: ExtendedSpace,
    /// Points per curve (λ = i / samples).
    pub samples: usize,
    pub forward: ProfileLimits,
    /// Limits driving backwards (v_max is the reverse speed limit); `None`: forwards only.
    pub backward: Option<ProfileLimits>,
    /// Clearance every contour point of every pose of a curve keeps from the occupied cells'
    /// squares, m; when positive, every distance the planner measures is to the squares
    /// ([`crate::Squares`]). 0: the thesis's footprint test on the cell centres.
    pub clearance_m: f64,
}

impl Default for PlannerConfig {
    /// Autonomous driving is gentler than the chair's limits: 0.8 m/s, 0.8 rad/s, 0.5 m/s²
    /// up, 0.8 m/s² down, 0.3 m/s backwards; 1.5 m/s per metre of clearance.
    fn default() -> Self {
        let forward = ProfileLimits {
            v_max: 0.8,
            omega_max: 0.8,
            accel_max: 0.5,
            decel_max: 0.8,
            alpha_max: 1.0,
            clearance_gain: 1.5,
            v_start: 0.0,
            stop: StopSweep::NONE,
            v_end: 0.0,
        };
        Self {
            space: SearchSpace::default(),
            extended: ExtendedSpace::default(),
            samples: 100,
            backward: Some(ProfileLimits {
                v_max: 0.3,
                ..forward.clone()
            }),
            forward,
            clearance_m: 0.0,
        }
    }
}

/// The chosen curve and its trajectory.
#[derive(Debug, Clone)]
pub struct Plan {
    pub direction: Direction,
    pub curve: CubicBezier,
    pub l1: f64,
    pub l2: f64,
    /// Sideways shift of the goal (0 in the basic space).
    pub l3: f64,
    /// Time of travel, s.
    pub cost: f64,
    pub trajectory: Vec<TrajectorySample>,
}

/// What one cycle did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlanStats {
    pub curves: usize,
    /// Curves whose time of travel was computed (before or without a collision test).
    pub costed: usize,
    pub collision_tests: usize,
    pub free: usize,
    pub extended: bool,
    /// The goal's pose itself is not free: no curve was tried.
    pub goal_blocked: bool,
}

/// One search over the collected candidates (ordered or exhaustive).
type SearchFn<F> = fn(&mut Planner, &F, [f64; 3], [f64; 3], &mut PlanStats) -> Option<Plan>;

const CLEARANCE_STRIDE: usize = 4;
/// Every this many (l1, l2) steps a curve is a probe.
const PROBE_STRIDE: usize = 8;

impl Plan {
    fn new(k: &Candidate, curve: CubicBezier, cost: f64) -> Self {
        Plan {
            direction: k.dir,
            curve,
            l1: k.l1,
            l2: k.l2,
            l3: k.l3,
            cost,
            trajectory: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Candidate {
    bound: f64,
    /// Costed first, before the ordered search, to start it with a good time to beat.
    probe: bool,
    l1: f64,
    l2: f64,
    l3: f64,
    dir: Direction,
    /// Place in the collection: ties in the sort keep it (a stable sort would allocate).
    order: u32,
}

pub struct Planner {
    pub config: PlannerConfig,
    checker: ContourChecker,
    candidates: Vec<Candidate>,
    speeds: Speeds,
    /// Buffers of the chosen plan's trajectory, kept between plans (see [`Planner::recycle`]).
    profile: Speeds,
    spare_trajectory: Vec<TrajectorySample>,
    shifts: Vec<f64>,
}

impl Planner {
    /// `footprint`: the chair's outline, sampled at `contour_spacing` (≤ the grid's cell).
    pub fn new(config: PlannerConfig, footprint: &[[f64; 2]], contour_spacing: f64) -> Self {
        Self {
            checker: ContourChecker::new(footprint, contour_spacing),
            candidates: Vec::new(),
            speeds: Speeds::default(),
            profile: Speeds::default(),
            spare_trajectory: Vec::new(),
            shifts: Vec::new(),
            config,
        }
    }

    pub fn checker(&self) -> &ContourChecker {
        &self.checker
    }

    /// The best free curve from `start` to `goal` (x, y, θ), or `None` ("no path").
    ///
    /// As in the thesis, the direction of motion is chosen first (eq. 4.2's sign): backwards
    /// when the goal lies behind the chair facing roughly its way, forwards otherwise. The
    /// other direction is searched only when that one has no free curve, and the extended
    /// space only when neither has.
    pub fn plan(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> (Option<Plan>, PlanStats) {
        if self.config.clearance_m > 0.0 {
            return self.staged(&Squares(field), start, goal, Self::search);
        }
        self.staged(field, start, goal, Self::search)
    }

    /// [`Planner::plan`] for a chair moving at `v` (m/s, negative backwards): curves in the
    /// direction of motion start at that speed, the others from rest.
    pub fn plan_moving(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        v: f64,
        goal: [f64; 3],
    ) -> (Option<Plan>, PlanStats) {
        self.config.forward.v_start = v.max(0.0);
        if let Some(b) = self.config.backward.as_mut() {
            b.v_start = (-v).max(0.0);
        }
        let out = self.plan(field, start, goal);
        self.config.forward.v_start = 0.0;
        if let Some(b) = self.config.backward.as_mut() {
            b.v_start = 0.0;
        }
        out
    }

    /// The thesis's method: every curve of each stage tested with the footprint at all its
    /// points (circle prefilter and contour skip rule of §4.2.3), every free one costed.
    pub fn plan_exhaustive(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
    ) -> (Option<Plan>, PlanStats) {
        if self.config.clearance_m > 0.0 {
            return self.staged(&Squares(field), start, goal, Self::search_all);
        }
        self.staged(field, start, goal, Self::search_all)
    }

    fn staged<F: DistanceField>(
        &mut self,
        field: &F,
        start: [f64; 3],
        goal: [f64; 3],
        search: SearchFn<F>,
    ) -> (Option<Plan>, PlanStats) {
        let mut stats = PlanStats::default();
        // Every curve ends on the goal's pose: where that is not free, none is (a goal beyond
        // the grid's edge, or in a wall), and testing them all would only take time.
        let inflated = Inflated {
            field,
            by: self.config.clearance_m,
        };
        let (s, c) = goal[2].sin_cos();
        if self
            .checker
            .free_margin(&inflated, goal[0], goal[1], c, s)
            .is_none()
        {
            stats.goal_blocked = true;
            return (None, stats);
        }
        let dirs: &[Direction] = match (&self.config.backward, preferred_direction(start, goal)) {
            (None, _) => &[Direction::Forward],
            (Some(_), Direction::Forward) => &[Direction::Forward, Direction::Backward],
            (Some(_), Direction::Backward) => &[Direction::Backward, Direction::Forward],
        };
        let basic = self.config.space.clone();
        let e = self.config.extended.clone();
        let extended = SearchSpace {
            delta: e.delta,
            ..basic.clone()
        };
        let mut shifts = std::mem::take(&mut self.shifts);
        fill_shifts(&e, &mut shifts);
        let mut found = None;
        'stages: for (space, shifts) in [(&basic, &[0.0][..]), (&extended, &shifts[..])] {
            if shifts.is_empty() {
                continue;
            }
            stats.extended = shifts[0] != 0.0;
            for &dir in dirs {
                self.collect(start, goal, space, shifts, dir);
                found = search(self, field, start, goal, &mut stats);
                if found.is_some() {
                    break 'stages;
                }
            }
        }
        self.shifts = shifts;
        (found, stats)
    }

    /// Gives a used plan's buffers back, so that the next plan's trajectory allocates nothing.
    pub fn recycle(&mut self, plan: Plan) {
        self.spare_trajectory = plan.trajectory;
    }

    fn collect(
        &mut self,
        start: [f64; 3],
        goal: [f64; 3],
        space: &SearchSpace,
        shifts: &[f64],
        dir: Direction,
    ) {
        self.candidates.clear();
        let mut out = std::mem::take(&mut self.candidates);
        let n1 = (space.l1_max / space.delta).floor() as usize;
        let n2 = (space.l2_max / space.delta).floor() as usize;
        let limits = self.limits(dir).clone();
        {
            let limits = &limits;
            let ends = Ends::new(start, goal);
            for &l3 in shifts {
                for i in 1..=n1 {
                    for j in 1..=n2 {
                        let (l1, l2) = (i as f64 * space.delta, j as f64 * space.delta);
                        let c = ends.curve(dir, l1, l2, l3);
                        out.push(Candidate {
                            bound: min_time(polyline_length(&c, 8), limits),
                            probe: i % PROBE_STRIDE == PROBE_STRIDE / 2
                                && j % PROBE_STRIDE == PROBE_STRIDE / 2,
                            l1,
                            l2,
                            l3,
                            dir,
                            order: out.len() as u32,
                        });
                    }
                }
            }
        }
        // Probes first (a coarse sample of the space), then the rest by their bound.
        out.sort_unstable_by(|a, b| {
            let key = b.probe.cmp(&a.probe).then(a.bound.total_cmp(&b.bound));
            key.then(a.order.cmp(&b.order))
        });
        self.candidates = out;
    }

    fn search(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        stats: &mut PlanStats,
    ) -> Option<Plan> {
        let mut best: Option<Plan> = None;
        let candidates = std::mem::take(&mut self.candidates);
        stats.curves += candidates.len();
        let ends = Ends::new(start, goal);
        for k in &candidates {
            if best.as_ref().is_some_and(|b| k.bound >= b.cost) {
                if k.probe {
                    continue;
                }
                break; // no later curve can be faster
            }
            let c = ends.curve(k.dir, k.l1, k.l2, k.l3);
            stats.costed += 1;
            // The cost (∞ for a curve with a cusp) is cheaper than the collision test: only a curve that would be the new
            // best is tested.
            let cost = self.cost(
                field,
                &c,
                k.dir,
                best.as_ref().map_or(f64::INFINITY, |b| b.cost),
            );
            if best.as_ref().is_some_and(|b| cost >= b.cost) {
                continue;
            }
            stats.collision_tests += 1;
            let inflated = Inflated {
                field,
                by: self.config.clearance_m,
            };
            if !curve_is_free(&c, k.dir, self.config.samples, &self.checker, &inflated) {
                continue;
            }
            stats.free += 1;
            best = Some(Plan::new(k, c, cost));
        }
        self.candidates = candidates;
        best.map(|b| self.finish(field, b))
    }

    fn search_all(
        &mut self,
        field: &impl DistanceField,
        start: [f64; 3],
        goal: [f64; 3],
        stats: &mut PlanStats,
    ) -> Option<Plan> {
        let mut best: Option<Plan> = None;
        let candidates = std::mem::take(&mut self.candidates);
        stats.curves += candidates.len();
        let ends = Ends::new(start, goal);
        for k in &candidates {
            let c = ends.curve(k.dir, k.l1, k.l2, k.l3);
            if c.has_cusp(self.config.samples) {
                continue;
            }
            stats.collision_tests += 1;
            let inflated = Inflated {
                field,
                by: self.config.clearance_m,
            };
            let hit = first_collision(&c, k.dir, self.config.samples, &self.checker, &inflated);
            if hit.is_some() {
                continue;
            }
            stats.free += 1;
            stats.costed += 1;
            let cost = self.cost(field, &c, k.dir, f64::INFINITY);
            if best.as_ref().is_none_or(|b| cost < b.cost) {
                best = Some(Plan::new(k, c, cost));
            }
        }
        self.candidates = candidates;
        best.map(|b| self.finish(field, b))
    }

    /// Time of travel along a curve (its speed profile's), or ∞ once it cannot beat
    /// `give_up`. The clearance bounding the speed is the footprint's circle cover, looked up
    /// at every `CLEARANCE_STRIDE`-th point, the points between taking the smaller of their
    /// two neighbours' (the speed bound is a comfort rule; collisions are tested at every
    /// point with the exact contour).
    fn cost(
        &mut self,
        field: &impl DistanceField,
        c: &CubicBezier,
        dir: Direction,
        give_up: f64,
    ) -> f64 {
        let limits = match (dir, &self.config.backward) {
            (Direction::Backward, Some(b)) => b,
            _ => &self.config.forward,
        };
        let checker = &self.checker;
        let mut prev = (1.0, 0.0);
        // Where the room for the full stop bounds the speed, the footprint's own clearance
        // (the circle cover's would cost speed for its overhang of a few centimetres).
        let exact_below = if limits.stop == StopSweep::NONE {
            0.0
        } else {
            limits.stop.keep_m + limits.stop.distance(limits.v_max, f64::INFINITY)
        };
        let clearance = |lam: f64, p: [f64; 2]| {
            let h = heading_on(c, dir, lam).unwrap_or(prev);
            prev = h;
            let cover = checker.cover_clearance(field, p[0], p[1], h.0, h.1);
            if cover >= exact_below {
                return cover;
            }
            let own = checker.clearance(field, p[0], p[1], h.0, h.1, exact_below);
            own.max(cover)
        };
        self.speeds.travel_time_bounded(
            c,
            self.config.samples,
            CLEARANCE_STRIDE,
            clearance,
            limits,
            give_up,
        )
    }

    fn limits(&self, dir: Direction) -> &ProfileLimits {
        match (dir, &self.config.backward) {
            (Direction::Backward, Some(b)) => b,
            _ => &self.config.forward,
        }
    }

    /// The chosen curve's trajectory (its clearance was overwritten by later candidates).
    fn finish(&mut self, field: &impl DistanceField, mut plan: Plan) -> Plan {
        let cost = self.cost(field, &plan.curve, plan.direction, f64::INFINITY);
        debug_assert_eq!(cost, plan.cost);
        let limits = match (plan.direction, &self.config.backward) {
            (Direction::Backward, Some(b)) => b,
            _ => &self.config.forward,
        };
        let mut trajectory = std::mem::take(&mut self.spare_trajectory);
        let clearance = self.speeds.used_clearance();
        let (curve, dir) = (&plan.curve, plan.direction);
        speed_profile_into(
            &mut self.profile,
            &mut trajectory,
            curve,
            dir,
            clearance,
            limits,
        );
        plan.trajectory = trajectory;
        plan
    }
}

/// Backwards when the goal is behind the chair and faces within 90° of the chair's heading
/// (reversing into a place); forwards otherwise.
fn preferred_direction(start: [f64; 3], goal: [f64; 3]) -> Direction {
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let ahead = dx * start[2].cos() + dy * start[2].sin();
    let aligned = (goal[2] - start[2]).cos() > 0.0;
    if ahead < 0.0 && aligned {
        Direction::Backward
    } else {
        Direction::Forward
    }
}

/// The lateral shifts of the extended space, ±l3_step, ±2·l3_step, … into `out`.
fn fill_shifts(e: &ExtendedSpace, out: &mut Vec<f64>) {
    let n = if e.l3_step > 0.0 {
        (e.l3_max / e.l3_step).floor() as usize
    } else {
        0
    };
    out.clear();
    out.extend((1..=n).flat_map(|i| {
        let l3 = i as f64 * e.l3_step;
        [l3, -l3]
    }));
}

/// Length of the polyline through `n + 1` points of the curve: never more than its length.
fn polyline_length(c: &CubicBezier, n: usize) -> f64 {
    let mut prev = c.point(0.0);
    let mut len = 0.0;
    for i in 1..=n {
        let p = c.point(i as f64 / n as f64);
        len += ((p[0] - prev[0]).powi(2) + (p[1] - prev[1]).powi(2)).sqrt();
        prev = p;
    }
    len
}

/// The shortest time to cover `len` from rest to rest within v_max and the acceleration
/// limits: a lower bound of any profile's time over that length.
fn min_time(len: f64, l: &ProfileLimits) -> f64 {
    let (a, d, v) = (l.accel_max, l.decel_max, l.v_max);
    if l.v_start > 0.0 || l.v_end > 0.0 {
        return len / v; // on the move: no ramp to count
    }
    let ramp = v * v / (2.0 * a) + v * v / (2.0 * d);
    if len >= ramp {
        v / a + v / d + (len - ramp) / v
    } else {
        // Peak speed vp with vp²/2a + vp²/2d = len.
        let vp = (2.0 * len * a * d / (a + d)).sqrt();
        vp / a + vp / d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rolland_chair::ChairConfig;
    use rolland_world::{builtin_world, OccupancyMap};

    use crate::test_world::World;

    fn planner(space: SearchSpace) -> Planner {
        let chair = ChairConfig::rolland3();
        Planner::new(
            PlannerConfig {
                space,
                ..PlannerConfig::default()
            },
            &chair.geometry.footprint,
            0.025,
        )
    }

    #[test]
    fn the_ordered_search_finds_the_exhaustive_searchs_best_time_in_the_door_scene() {
        let w = World(builtin_world("narrow_door").unwrap());
        let space = SearchSpace {
            delta: 0.15,
            ..SearchSpace::default()
        };
        let mut p = planner(space);
        let (start, goal) = ([0.0, 0.75, 0.0], [2.5, -1.0, -std::f64::consts::FRAC_PI_2]);
        let (fast, fs) = p.plan(&w, start, goal);
        let (slow, ss) = p.plan_exhaustive(&w, start, goal);
        let (fast, slow) = (fast.expect("a path"), slow.expect("a path"));
        assert_eq!(fast.cost, slow.cost);
        assert_eq!(fast.direction, Direction::Forward);
        assert!(fs.collision_tests < ss.collision_tests, "{fs:?} vs {ss:?}");
        assert!(!fs.extended);
        // The trajectory runs from the start to the goal, at rest at both ends, free all along.
        let (a, b) = (fast.trajectory[0], *fast.trajectory.last().unwrap());
        assert!((a.x, a.y, a.v) == (0.0, 0.75, 0.0));
        assert!((b.x - 2.5).abs() < 1e-9 && (b.y + 1.0).abs() < 1e-9 && b.v == 0.0);
        assert!((b.t - fast.cost).abs() < 1e-9);
        let fp = rolland_world::Footprint::new(&ChairConfig::rolland3().geometry.footprint, 0.025);
        for s in &fast.trajectory {
            assert!(!w.0.footprint_collides(&fp, s.x, s.y, s.theta), "{s:?}");
        }
    }

    #[test]
    fn a_goal_behind_the_chair_is_reached_backwards() {
        let w = World(builtin_world("narrow_door").unwrap());
        let mut p = planner(SearchSpace {
            delta: 0.15,
            ..SearchSpace::default()
        });
        let (plan, _) = p.plan(&w, [2.0, 0.75, 0.0], [0.5, 0.75, 0.0]);
        let plan = plan.expect("a path");
        assert_eq!(
            plan.direction,
            Direction::Backward,
            "{:?} {}",
            plan.curve,
            plan.cost
        );
        assert!(plan.trajectory[50].v < 0.0);
    }

    #[test]
    fn an_obstacle_on_the_straight_line_needs_the_extended_search_space() {
        // A 6 m × 3 m room with a box between aligned start and goal.
        let mut m = OccupancyMap::new(240, 120, 0.025, 0.0, 0.0);
        m.fill_rect(0.0, 0.0, 6.0, 0.1);
        m.fill_rect(0.0, 2.9, 6.0, 3.0);
        m.fill_rect(0.0, 0.0, 0.1, 3.0);
        m.fill_rect(5.9, 0.0, 6.0, 3.0);
        m.fill_rect(2.9, 1.3, 3.2, 1.7);
        let w = World(m.finish());
        let mut p = planner(SearchSpace {
            delta: 0.15,
            ..SearchSpace::default()
        });
        let (start, goal) = ([1.0, 1.5, 0.0], [5.0, 1.5, 0.0]);
        let (plan, stats) = p.plan(&w, start, goal);
        assert!(stats.extended, "{stats:?}");
        let plan = plan.expect("a path in the extended space");
        assert!(plan.l3 != 0.0);
        // Negative control: the basic space alone has no free curve.
        let mut basic_only = planner(SearchSpace {
            delta: 0.15,
            ..SearchSpace::default()
        });
        basic_only.config.extended.l3_max = 0.0;
        assert!(basic_only.plan(&w, start, goal).0.is_none());
    }
}
