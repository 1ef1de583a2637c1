//! The `localisation` process: the filter on the scans and odometry of the chair, publishing
//! where the odometry frame lies on the floor plan (`map/correction`) for every front scan.
//!
//! Not critical: nothing that keeps the chair from a collision reads it (the safety layer and
//! the planner work on the local grids, in the odometry frame). What drives by the map — the
//! journey to a named place — stops when the correction is stale or says `lost`.
//!
//! Beside the filter, the doors in the scans (thesis A.1 §6.3): while tracking, both scans at
//! the estimated pose go to a [`DoorFinder`]; the doors found so far, matched against the
//! annotated ones, are published on `map/doors`.

use crate::{Estimate, LikelihoodField, Mcl, MclParams, ScanView};
use rolland_messages::*;
use rolland_process::{Needs, Setting, SetupError, StepError};
use rolland_routegraph::door_detection::DoorFinder;
use rolland_routegraph::{Door, GlobalVoronoi, VoronoiParams};

/// A found door is an annotated one when their centres are this near, m.
pub const DOOR_MATCH_M: f64 = 0.4;

/// Doors found while driving, and the floor plan's own to match them against.
pub struct DoorSearch {
    pub finder: DoorFinder,
    pub annotated: Vec<Door>,
}

impl DoorSearch {
    /// On `map`: the Voronoi layer's lines a door must cross, built here once.
    pub fn new(map: &rolland_world::OccupancyMap, annotated: Vec<Door>) -> Self {
        let lines = GlobalVoronoi::of_map(map, &VoronoiParams::default()).paths;
        Self {
            finder: DoorFinder::new(Some(lines), MAX_BEAMS),
            annotated,
        }
    }
}

/// `[processes.localisation.params]`.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LocalisationParams {
    /// `start`: particles around the scenario's start pose; `global`: over the whole floor.
    pub init: String,
    pub init_sd_m: f64,
    pub init_sd_deg: f64,
    pub min_particles: usize,
    pub max_particles: usize,
    /// Beams used per scan.
    pub beams: usize,
    /// The likelihood field's σ, m.
    pub sigma_m: f64,
    /// The filter weighs the scans again once the chair has moved this far or turned this
    /// much (AMCL's update_min_d / _a; standing still, the same scan again would only make
    /// the cloud over-confident) — or this long has passed.
    pub update_min_m: f64,
    pub update_min_deg: f64,
    pub update_max_s: f64,
    /// Lost: the best pose's beam score below `lost_fit`, or the cloud wider than
    /// `lost_spread_m`, for `lost_s`.
    pub lost_fit: f64,
    pub lost_spread_m: f64,
    pub lost_s: f64,
    /// Tracking again: spread within this, m.
    pub tracking_spread_m: f64,
    /// Odometry older than this stops the updates (the correction then goes stale).
    pub odom_timeout_ms: f64,
}

impl Default for LocalisationParams {
    fn default() -> Self {
        let m = MclParams::default();
        Self {
            init: "start".into(),
            init_sd_m: 0.2,
            init_sd_deg: 10.0,
            min_particles: m.min_particles,
            max_particles: m.max_particles,
            beams: m.beams,
            sigma_m: 0.1,
            update_min_m: 0.02,
            update_min_deg: 1.0,
            update_max_s: 0.5,
            lost_fit: 0.08,
            lost_spread_m: 0.5,
            lost_s: 2.0,
            tracking_spread_m: 0.15,
            odom_timeout_ms: 200.0,
        }
    }
}

impl LocalisationParams {
    /// The first field out of range, named under `section`.
    pub fn validate(&self, section: &str) -> Result<(), String> {
        let bad = |f: &str, m: &str| Err(format!("{section}.{f}: {m}"));
        if self.init != "start" && self.init != "global" {
            return bad(
                "init",
                &format!("`{}` is not one of start, global", self.init),
            );
        }
        let positive = [
            ("init_sd_m", self.init_sd_m),
            ("init_sd_deg", self.init_sd_deg),
            ("sigma_m", self.sigma_m),
            ("update_max_s", self.update_max_s),
            ("lost_spread_m", self.lost_spread_m),
            ("lost_s", self.lost_s),
            ("tracking_spread_m", self.tracking_spread_m),
            ("odom_timeout_ms", self.odom_timeout_ms),
        ];
        for (f, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(f, "must be a number > 0");
            }
        }
        for (f, v) in [
            ("update_min_m", self.update_min_m),
            ("update_min_deg", self.update_min_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(f, "must be a number ≥ 0");
            }
        }
        if !(0.0..1.0).contains(&self.lost_fit) {
            return bad("lost_fit", "must be within [0, 1)");
        }
        if self.min_particles == 0 || self.min_particles > self.max_particles {
            return bad("min_particles", "must be within 1..=max_particles");
        }
        if self.max_particles > 100_000 {
            return bad("max_particles", "must be at most 100000");
        }
        if !(1..=MAX_BEAMS).contains(&self.beams) {
            return bad("beams", &format!("must be within 1..={MAX_BEAMS}"));
        }
        Ok(())
    }

    fn mcl(&self) -> MclParams {
        MclParams {
            min_particles: self.min_particles,
            max_particles: self.max_particles,
            beams: self.beams,
            ..MclParams::default()
        }
    }
}

/// The process's state: the filter and what it last did.
pub struct LocalisationState {
    params: LocalisationParams,
    mcl: Mcl,
    mounts: [[f64; 3]; 2],
    status: u32,
    /// Since when the belief has been poor (lost once it lasts `lost_s`).
    poor_since_ns: Option<u64>,
    /// Odometry pose and time of the last correction.
    corrected_at: Option<([f64; 3], u64)>,
    seen_scan: [u64; 2],
    /// The newest estimate and the odometry pose it was made at.
    last: Option<(Estimate, [f64; 3])>,
    doors: Option<DoorSearch>,
    /// Whether the finder looked since the doors were last published.
    looked: bool,
}

/// The scans and odometry one step reads.
#[derive(Debug, Clone, Copy, Default)]
pub struct LocalisationInputs<'a> {
    pub odom: Option<&'a Odometry>,
    pub front: Option<&'a LaserScan>,
    pub rear: Option<&'a LaserScan>,
}

impl LocalisationState {
    /// A filter on `map`; the scanners at `mounts` (base_link).
    pub fn new(
        params: LocalisationParams,
        map: &rolland_world::OccupancyMap,
        mounts: [[f64; 3]; 2],
        seed: u64,
    ) -> Self {
        let field = LikelihoodField::new(map, params.sigma_m, 0.3);
        Self {
            mcl: Mcl::new(field, params.mcl(), seed),
            params,
            mounts,
            status: LOC_INITIALISING,
            poor_since_ns: None,
            corrected_at: None,
            seen_scan: [0; 2],
            last: None,
            doors: None,
            looked: false,
        }
    }

    /// Looks for doors in the scans while tracking.
    pub fn with_doors(mut self, doors: DoorSearch) -> Self {
        self.doors = Some(doors);
        self
    }

    /// Whether the finder has looked again since the doors were last taken.
    pub fn doors_changed(&self) -> bool {
        self.looked
    }

    /// The doors found so far into `out`, matched against the annotated ones.
    pub fn take_doors(&mut self, out: &mut DoorList) {
        if let Some(d) = &self.doors {
            d.finder.fill(&d.annotated, DOOR_MATCH_M, out);
        }
        self.looked = false;
    }

    /// Particles around `pose` on the map, or over the whole floor.
    pub fn init(&mut self, pose: Option<[f64; 3]>) {
        let p = &self.params;
        match pose {
            Some(pose) => self
                .mcl
                .init_at(pose, p.init_sd_m, p.init_sd_deg.to_radians()),
            None => self.mcl.init_global(),
        }
        (self.status, self.poor_since_ns, self.corrected_at) = (LOC_INITIALISING, None, None);
    }

    /// One step at `now_ns`: moves the particles by the odometry, weighs them by the new scans
    /// when the chair has moved (or a while has passed); the correction, or `None` without
    /// fresh odometry.
    pub fn step(&mut self, now_ns: u64, inputs: &LocalisationInputs) -> Option<MapCorrection> {
        let timeout_ns = (self.params.odom_timeout_ms * 1e6) as u64;
        let odom = inputs.odom.filter(|o| {
            o.pose.is_finite() && now_ns.saturating_sub(o.header.stamp_ns) <= timeout_ns
        })?;
        let at = [odom.pose.x, odom.pose.y, odom.pose.theta];
        self.mcl.predict(at);
        let (scans, n) = self.new_scans(inputs);
        if n > 0 && self.due(at, now_ns) {
            self.mcl.correct(&scans[..n]);
            self.corrected_at = Some((at, now_ns));
            let e = self.mcl.estimate();
            self.judge(&e, now_ns);
            if let Some(d) = self.doors.as_mut().filter(|_| self.status == LOC_TRACKING) {
                self.looked |= d.finder.look(e.pose, &scans[..n]);
            }
            self.last = Some((e, at));
        }
        let (e, made_at) = self.last?;
        Some(correction(&e, made_at, self.status, odom.header))
    }

    /// The scans not weighed yet whose ranges are all usable numbers (a scan with a
    /// non-finite range is refused whole: it is a faulty scanner's), and how many there are.
    fn new_scans<'a>(&mut self, inputs: &LocalisationInputs<'a>) -> ([ScanView<'a>; 2], usize) {
        let mut views = [ScanView {
            mount: [0.0; 3],
            angle_min: 0.0,
            angle_increment: 0.0,
            range_max: 0.0,
            ranges: &[],
        }; 2];
        let mut n_views = 0;
        for (i, scan) in [inputs.front, inputs.rear].into_iter().enumerate() {
            let Some(s) = scan.filter(|s| s.header.seq != self.seen_scan[i]) else {
                continue;
            };
            self.seen_scan[i] = s.header.seq;
            let n = (s.beam_count as usize).min(MAX_BEAMS);
            let ranges = &s.ranges[..n];
            let sound = ranges.iter().all(|r| !r.is_nan())
                && s.angle_min.is_finite()
                && s.angle_increment.is_finite()
                && s.range_max.is_finite();
            if sound && n > 0 {
                views[n_views] = ScanView {
                    mount: self.mounts[i],
                    angle_min: s.angle_min as f64,
                    angle_increment: s.angle_increment as f64,
                    range_max: s.range_max as f64,
                    ranges,
                };
                n_views += 1;
            }
        }
        (views, n_views)
    }

    /// Whether the chair has moved enough (or enough time passed) to weigh the scans again.
    fn due(&self, at: [f64; 3], now_ns: u64) -> bool {
        let Some((then, t)) = self.corrected_at else {
            return true;
        };
        let p = &self.params;
        let moved = (at[0] - then[0]).hypot(at[1] - then[1]) >= p.update_min_m;
        let turned = angle_diff(at[2], then[2]).abs() >= p.update_min_deg.to_radians();
        let waited = now_ns.saturating_sub(t) as f64 * 1e-9 >= p.update_max_s;
        moved || turned || waited
    }

    /// Tracking, initialising or lost, from the estimate.
    fn judge(&mut self, e: &Estimate, now_ns: u64) {
        let p = &self.params;
        let poor = e.fit < p.lost_fit || e.spread_m > p.lost_spread_m;
        if !poor {
            self.poor_since_ns = None;
            if e.spread_m <= p.tracking_spread_m {
                self.status = LOC_TRACKING;
            }
            return;
        }
        let since = *self.poor_since_ns.get_or_insert(now_ns);
        if now_ns.saturating_sub(since) as f64 * 1e-9 >= p.lost_s {
            self.status = LOC_LOST;
        }
    }
}

/// The correction that puts odometry pose `at` onto the estimate.
fn correction(e: &Estimate, at: [f64; 3], status: u32, odom: Header) -> MapCorrection {
    let [x, y, th] = e.pose;
    let c_th = angle_diff(th, at[2]);
    let (s, c) = c_th.sin_cos();
    let correction = Pose2::new(
        x - (c * at[0] - s * at[1]),
        y - (s * at[0] + c * at[1]),
        c_th,
    );
    MapCorrection {
        header: Header {
            seq: 0,
            stamp_ns: odom.stamp_ns,
            origin_ns: odom.origin_ns,
        },
        correction,
        pose: Pose2::new(x, y, th),
        spread_m: e.spread_m,
        spread_theta: e.spread_theta,
        fit: e.fit,
        particles: e.particles as u32,
        status,
    }
}

/// `a − b` wrapped into (−π, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

/// A pose in the odometry frame on the map (`c ⊕ p`).
pub fn odom_to_map(c: &Pose2, p: [f64; 3]) -> [f64; 3] {
    let m = c.compose(&Pose2::new(p[0], p[1], p[2]));
    [m.x, m.y, m.theta]
}

/// A pose on the map in the odometry frame (`c⁻¹ ⊕ p`).
pub fn map_to_odom(c: &Pose2, p: [f64; 3]) -> [f64; 3] {
    let o = c.inverse_compose(&Pose2::new(p[0], p[1], p[2]));
    [o.x, o.y, o.theta]
}

/// A set-up this long after the run's start is a restart: the chair may have left its start.
const RESTART_AFTER_NS: u64 = 2_000_000_000;

/// `localisation`: Monte Carlo localisation on the scenario's floor plan. A restarted
/// process localises globally (its belief died with it; iceoryx2 keeps no sample of a dead
/// publisher) and says `initialising` until the cloud has come together.
impl rolland_process::Process for LocalisationState {
    const BINARY: &'static str = "rolland-localisation";
    const NEEDS: Needs = Needs {
        scenario: true,
        world: true,
    };
    type Params = LocalisationParams;
    type Resource = ();
    type Ports<B: Bus> = LocalisationPorts<B>;

    fn check(params: &LocalisationParams, setting: &Setting) -> Result<(), SetupError> {
        let section = format!("processes.{}.params", setting.name);
        params.validate(&section).map_err(SetupError::Params)
    }
    fn open<B: Bus>(bus: &mut B) -> Result<LocalisationPorts<B>, PortError> {
        Ok(LocalisationPorts {
            front: bus.reader(topics::LASER_FRONT)?,
            rear: bus.reader(topics::LASER_REAR)?,
            odom: bus.reader(topics::ODOM)?,
            correction: bus.writer(topics::MAP_CORRECTION)?,
            doors: bus.writer(topics::MAP_DOORS)?,
        })
    }
    fn set_up(params: &LocalisationParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let (scenario, map) = (setting.scenario()?, setting.world()?);
        let s = &setting.chair.scanners;
        let mounts = [s.front.pose, s.rear.pose];
        let annotated = rolland_routegraph::Annotations::of_scenario(scenario, map)
            .map_err(|e| SetupError::Prepare(format!("processes.{}: {e}", setting.name)))?
            .map(|a| a.doors)
            .unwrap_or_default();
        let mut state = LocalisationState::new(params.clone(), map, mounts, scenario.seed ^ 0x10c)
            .with_doors(DoorSearch::new(map, annotated));
        let restarted = setting.now_ns.saturating_sub(setting.epoch_ns) > RESTART_AFTER_NS;
        state.init((params.init == "start" && !restarted).then_some(scenario.start));
        Ok(state)
    }
    fn cycle<B: Bus>(
        &mut self,
        now_ns: u64,
        p: &mut LocalisationPorts<B>,
    ) -> Result<(), StepError> {
        p.front.refresh()?;
        p.rear.refresh()?;
        p.odom.refresh()?;
        let inputs = LocalisationInputs {
            odom: p.odom.latest(),
            front: p.front.latest(),
            rear: p.rear.latest(),
        };
        if let Some(c) = self.step(now_ns, &inputs) {
            p.correction.write_copy(&c)?;
            if self.doors_changed() {
                let stamps = (c.header.stamp_ns, c.header.origin_ns);
                p.doors.write(Some(stamps), |list| self.take_doors(list))?;
            }
        }
        Ok(())
    }
}

/// The ports of [`LocalisationState`] as a process.
pub struct LocalisationPorts<B: Bus> {
    front: B::Reader<LaserScan>,
    rear: B::Reader<LaserScan>,
    odom: B::Reader<Odometry>,
    correction: B::Writer<MapCorrection>,
    doors: B::Writer<DoorList>,
}

#[cfg(test)]
mod tests;
