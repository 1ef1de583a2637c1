//! The safety layer's check of every command before it reaches the motors (thesis A.1 §7,
//! A.5 §3.2, A.6 §3).
//!
//! Every desired command is limited in speed and acceleration and checked against the newest
//! evidence grid with its virtual sensor (the cells a full stop from that command would sweep):
//! clear → forwarded; not clear → in `brake` mode (the thesis) the braking manoeuvre is
//! commanded, in `assist` mode the largest speed along the same curvature whose virtual sensor
//! is clear (the thesis's "Drive Assistant"). A turn refused for space beside the chair that no
//! scanner has seen yet is granted its straight part in every mode ([`Candidates`]). An unsafe verdict is released only after
//! `release_cycles` clear checks in a row, so the chair does not flicker between the two.
//! A desired command, odometry, evidence grid or supervisor order that is missing, stale, not
//! finite or invalid brings the chair to rest. Only this step's output is published on `cmd/safe`.

use rolland_chair::{ramp_towards, ChairConfig, Limits, StopModel};
use rolland_messages::*;
use rolland_process::age_ns;
use rolland_process::{Prepared, Setting, SetupError, StepError};
use rolland_safety_layer::{cache, CheckScratch, GridView, SensorConfig, VirtualSensorTable};
use serde::Deserialize;
use std::sync::Arc;

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum SafetyMode {
    /// The thesis: an unsafe command is replaced by the braking manoeuvre.
    #[default]
    Brake,
    /// The Drive Assistant: an unsafe command is slowed along its curvature until it is safe.
    Assist,
    /// The steering Drive Assistant (A.7 §IV-B): an unsafe command becomes the nearest safe
    /// one, a small change of curvature first (around an obstacle, along a wall) and a loss of
    /// speed only after that.
    Steer,
}

impl SafetyMode {
    pub fn name(&self) -> &'static str {
        match self {
            SafetyMode::Brake => "brake",
            SafetyMode::Assist => "assist",
            SafetyMode::Steer => "steer",
        }
    }
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyParams {
    pub desired_timeout_ms: f64,
    pub odom_timeout_ms: f64,
    pub grid_timeout_ms: f64,
    pub stop_timeout_ms: f64,
    pub mode: SafetyMode,
    /// The virtual-sensor check; `false` only for negative controls in tests. A build
    /// without the `fault-injection` feature (the chair's) does not know the field, and a
    /// deployment that drives devices or does not ask for test switches refuses it
    /// ([`SafetyParams::judge`]).
    #[cfg(feature = "fault-injection")]
    pub obstacle_check: bool,
    /// Time from a verdict to the brakes acting, s.
    pub reaction_time_s: f64,
    /// Extra clearance around the chair, m.
    pub margin_m: f64,
    /// Clear checks in a row before an unsafe verdict is released.
    pub release_cycles: u32,
    /// `steer`: the largest change of ω tried before slowing down, rad/s.
    pub steer_omega_max: f64,
    pub theta_buckets: usize,
    pub v_step: f64,
    pub omega_step: f64,
    /// Odometry that moves further between two messages than the chair can (v_max · dt, plus
    /// this much) has jumped, m: the chair no longer knows where it is in its grid.
    pub odom_jump_m: f64,
    /// After a jump, odometry counts as faulty this long, ms: the scanners re-map the
    /// surroundings in the new frame meanwhile.
    pub odom_jump_hold_ms: f64,
    /// Keep the virtual-sensor table in the cache directory between starts
    /// (`rolland_runtime::cache`).
    pub table_cache: bool,
}

impl Default for SafetyParams {
    fn default() -> Self {
        let s = SensorConfig::default();
        Self {
            desired_timeout_ms: 100.0,
            odom_timeout_ms: 100.0,
            // Two scan periods of one scanner (scans alternate front/rear every 20 ms).
            grid_timeout_ms: 80.0,
            stop_timeout_ms: 200.0,
            mode: SafetyMode::Brake,
            #[cfg(feature = "fault-injection")]
            obstacle_check: true,
            reaction_time_s: s.reaction_time_s,
            margin_m: s.margin_m,
            release_cycles: 5,
            steer_omega_max: 0.3,
            theta_buckets: s.theta_buckets,
            v_step: s.v_step,
            omega_step: s.omega_step,
            odom_jump_m: 0.1,
            odom_jump_hold_ms: 1000.0,
            table_cache: true,
        }
    }
}

/// The floors of the check (below them it no longer protects the chair) and the longest any
/// input may be silent before the chair stops: only a test deployment may go past them.
pub const MARGIN_FLOOR_M: f64 = 0.01;
/// An input that stops this long lets the chair coast on commands checked with old data.
pub const INPUT_TIMEOUT_CEILING_MS: f64 = 200.0;

impl SafetyParams {
    /// Whether the obstacle check is on (always, in a build without the `fault-injection`
    /// feature).
    pub fn obstacle_check(&self) -> bool {
        #[cfg(feature = "fault-injection")]
        return self.obstacle_check;
        #[cfg(not(feature = "fault-injection"))]
        true
    }

    /// The parameters against the deployment around them: a check switched off or weakened
    /// below its floors — a margin under 1 cm, a reaction time shorter than a scan takes to
    /// reach the wheels (`facts.chain_ms`) or than the base follows its last command when
    /// `cmd/safe` stops (`facts.cmd_timeout_ms`) or the drives run it when the PC falls silent
    /// (`facts.drive_hold_ms`), an input timeout over 200 ms — is refused unless
    /// the deployment is a test one (`facts.test_switches`). The error names the field.
    pub fn judge(&self, facts: &rolland_process::DeploymentFacts) -> Result<(), String> {
        if facts.test_switches {
            return Ok(());
        }
        let why = "refused outside a test deployment (one with `fault_injection = true`, \
                   driving no device, in a build with the `fault-injection` feature)";
        if !self.obstacle_check() {
            return Err(format!(
                "params.obstacle_check: `false` switches the check off; {why}"
            ));
        }
        if self.margin_m < MARGIN_FLOOR_M {
            return Err(format!(
                "params.margin_m: {} m is under the floor of {MARGIN_FLOOR_M} m; {why}",
                self.margin_m
            ));
        }
        let out_m = rolland_chair::QUICK_STOP_OUT_M;
        if facts.drive_hold_ms > 0.0 && self.margin_m < out_m {
            return Err(format!(
                "params.margin_m: {} m is under the {out_m} m the drives' own stop may leave \
                 the predicted one by when the PC falls silent; {why}",
                self.margin_m
            ));
        }
        let chain_s = facts.chain_ms / 1000.0;
        if self.reaction_time_s < chain_s {
            return Err(format!(
                "params.reaction_time_s: {} s is shorter than a scan takes to reach the wheels \
                 in this deployment ({chain_s:.3} s: a scan period, the safety and the base \
                 periods); {why}",
                self.reaction_time_s
            ));
        }
        let timeout_s = facts.cmd_timeout_ms / 1000.0;
        if self.reaction_time_s < timeout_s {
            return Err(format!(
                "params.reaction_time_s: {} s is shorter than the base follows the last \
                 checked command when `cmd/safe` stops (the chair file's base.cmd_timeout_ms, \
                 {timeout_s:.3} s): raise it or lower the timeout; {why}",
                self.reaction_time_s
            ));
        }
        let hold_s = facts.drive_hold_ms / 1000.0;
        if self.reaction_time_s < hold_s {
            return Err(format!(
                "params.reaction_time_s: {} s is shorter than the drives run the last command \
                 when the PC falls silent ({hold_s:.3} s: the safety period, two base periods \
                 and the base's pc_heartbeat_timeout_ms): lower the timeout; {why}",
                self.reaction_time_s
            ));
        }
        for (f, v) in [
            ("desired_timeout_ms", self.desired_timeout_ms),
            ("odom_timeout_ms", self.odom_timeout_ms),
            ("grid_timeout_ms", self.grid_timeout_ms),
            ("stop_timeout_ms", self.stop_timeout_ms),
        ] {
            if v > INPUT_TIMEOUT_CEILING_MS {
                return Err(format!(
                    "params.{f}: {v} ms lets the chair coast on old inputs longer than \
                     {INPUT_TIMEOUT_CEILING_MS} ms; {why}"
                ));
            }
        }
        Ok(())
    }

    pub fn sensor_config(&self) -> SensorConfig {
        SensorConfig {
            reaction_time_s: self.reaction_time_s,
            margin_m: self.margin_m,
            theta_buckets: self.theta_buckets,
            v_step: self.v_step,
            omega_step: self.omega_step,
        }
    }

    /// The virtual-sensor table these parameters ask for (`None` without the obstacle check).
    pub fn build_table(
        &self,
        chair: &ChairConfig,
    ) -> Result<Option<Arc<VirtualSensorTable>>, String> {
        self.make_table(chair, None).map(|(t, _, _)| t)
    }

    /// The name the table is cached under (a hash of everything it depends on).
    pub fn table_file(&self, chair: &ChairConfig) -> String {
        cache::file_name(chair, &self.sensor_config(), GRID_RESOLUTION_M as f64)
    }

    /// The table from `cached` bytes if they are sound, else built: with the bytes to cache
    /// (when built) and why cached bytes were rejected. Pure; the caller keeps the bytes.
    #[allow(clippy::type_complexity)]
    pub fn make_table(
        &self,
        chair: &ChairConfig,
        cached: Option<&[u8]>,
    ) -> Result<
        (
            Option<Arc<VirtualSensorTable>>,
            Option<Vec<u8>>,
            Option<String>,
        ),
        String,
    > {
        for (f, v) in [
            ("desired_timeout_ms", self.desired_timeout_ms),
            ("odom_timeout_ms", self.odom_timeout_ms),
            ("grid_timeout_ms", self.grid_timeout_ms),
            ("stop_timeout_ms", self.stop_timeout_ms),
            ("odom_jump_m", self.odom_jump_m),
            ("odom_jump_hold_ms", self.odom_jump_hold_ms),
            ("steer_omega_max", self.steer_omega_max),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("params.{f}: must be a positive number"));
            }
        }
        if !self.obstacle_check() {
            return Ok((None, None, None));
        }
        let res = GRID_RESOLUTION_M as f64;
        let (table, store, rejected) =
            cache::from_cached_or_build(chair, &self.sensor_config(), res, cached)
                .map_err(|e| format!("params: {e}"))?;
        Ok((Some(Arc::new(table)), store, rejected))
    }
}

/// The newest sample of each input, or `None` if never received.
#[derive(Debug, Clone, Copy, Default)]
pub struct SafetyInputs<'a> {
    pub desired: Option<&'a VelocityCommand>,
    pub odom: Option<&'a Odometry>,
    pub grid: Option<&'a EvidenceGrid>,
    pub stop: Option<&'a SupervisorStop>,
}

pub struct SafetyState {
    limits: Limits,
    timeouts_ns: [u64; 4],
    mode: SafetyMode,
    steer_omega_max: f64,
    table: Option<Arc<VirtualSensorTable>>,
    hold: Hold,
    v: f64,
    omega: f64,
    last_ns: Option<u64>,
    seen: [u64; 3],
    odom_jump_m: f64,
    odom_jump_hold_ns: u64,
    /// The newest odometry checked for jumps: (seq, stamp, pose).
    last_odom: Option<(u64, u64, Pose2)>,
    /// Odometry counts as faulty until then (after a jump).
    odom_suspect_until_ns: u64,
    scratch: CheckScratch,
}

/// Scales tried along the requested curvature in `assist` mode, largest first.
const ASSIST_SCALES: [f64; 11] = [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.15, 0.1];
/// `steer`: the changes of ω tried at each speed, as shares of `steer_omega_max`, nearest
/// first (each to both sides, the side the user already turns to first).
const STEER_SHARES: [f64; 4] = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
const STEER_OFFSETS: usize = 2 * STEER_SHARES.len() - 1;

/// The commands tried for a request, best first: rank 0 is the request itself. Held verdicts
/// are kept as a quality in (0, 1] (1 − rank / len; 0 is the braking manoeuvre), so the
/// hysteresis compares any mode's candidates alike.
#[derive(Debug, Clone, Copy)]
struct Candidates {
    mode: SafetyMode,
    request: (f64, f64),
    steer_omega_max: f64,
    /// The request is refused for a cell no scanner has seen (beside the chair).
    refused_unseen: bool,
}

impl Candidates {
    /// The candidates along (or, in `steer`, near) the requested curvature.
    fn curved(&self) -> usize {
        match self.mode {
            SafetyMode::Brake => 1,
            SafetyMode::Assist => ASSIST_SCALES.len(),
            // Turning on the spot has no curvature to change.
            SafetyMode::Steer if self.request.0.abs() < 0.05 => ASSIST_SCALES.len(),
            SafetyMode::Steer => ASSIST_SCALES.len() * STEER_OFFSETS,
        }
    }

    /// After them, the request's straight part: a turn that would sweep where the scanners
    /// have not seen (beside the chair, just after start-up) is refused, and driving straight
    /// is what shows the chair its sides. `assist` and `steer` try it slower and slower;
    /// `brake` tries it at the requested speed, and only when the turn was refused for unseen
    /// space — before a wall it has seen it brakes, as in the thesis — or a chair just
    /// started whose user turns would be held for ever.
    fn straight(&self) -> usize {
        let (v, w) = self.request;
        match self.mode {
            _ if v.abs() < 0.05 || w == 0.0 => 0,
            SafetyMode::Brake => self.refused_unseen as usize,
            _ => ASSIST_SCALES.len(),
        }
    }

    fn len(&self) -> usize {
        self.curved() + self.straight()
    }

    fn quality(&self, rank: usize) -> f64 {
        1.0 - rank as f64 / self.len() as f64
    }

    fn rank(&self, quality: f64) -> usize {
        (((1.0 - quality) * self.len() as f64).round() as usize).min(self.len() - 1)
    }

    /// The command of `rank`: a speed scale, then (steer) a change of ω at that scale; past
    /// those, the straight part at a speed scale.
    fn get(&self, rank: usize) -> (f64, f64) {
        let (cv, cw) = self.request;
        let curved = self.curved();
        if rank >= curved {
            return (
                cv * ASSIST_SCALES[(rank - curved).min(ASSIST_SCALES.len() - 1)],
                0.0,
            );
        }
        let per_scale = curved / ASSIST_SCALES.len().min(curved);
        let scale = ASSIST_SCALES[(rank / per_scale).min(ASSIST_SCALES.len() - 1)];
        let k = rank % per_scale;
        let side = if cw < 0.0 { -1.0 } else { 1.0 };
        let offset = match k {
            0 => 0.0,
            k if k % 2 == 1 => side * STEER_SHARES[k.div_ceil(2)],
            k => -side * STEER_SHARES[k / 2],
        } * self.steer_omega_max;
        (cv * scale, (cw + offset) * scale)
    }
}

impl SafetyState {
    /// Builds the state and its virtual-sensor table (about 1.5 s on one core).
    pub fn new(chair: &ChairConfig, params: &SafetyParams) -> Result<Self, String> {
        Ok(Self::with_table(chair, params, params.build_table(chair)?))
    }

    /// With a table built before (the lockstep runner shares one across restarts).
    pub fn with_table(
        chair: &ChairConfig,
        params: &SafetyParams,
        table: Option<Arc<VirtualSensorTable>>,
    ) -> Self {
        let ms = |v: f64| (v * 1e6) as u64;
        let table_scratch = table
            .as_ref()
            .map_or_else(CheckScratch::default, |t| t.scratch());
        Self {
            limits: chair.limits.clone(),
            timeouts_ns: [
                ms(params.desired_timeout_ms),
                ms(params.odom_timeout_ms),
                ms(params.grid_timeout_ms),
                ms(params.stop_timeout_ms),
            ],
            mode: params.mode,
            steer_omega_max: params.steer_omega_max,
            table,
            hold: Hold {
                scale: 1.0,
                streak: 0,
                release_cycles: params.release_cycles,
            },
            v: 0.0,
            omega: 0.0,
            last_ns: None,
            seen: [0; 3],
            odom_jump_m: params.odom_jump_m,
            odom_jump_hold_ns: ms(params.odom_jump_hold_ms),
            last_odom: None,
            odom_suspect_until_ns: 0,
            scratch: table_scratch,
        }
    }

    pub fn mode(&self) -> SafetyMode {
        self.mode
    }

    /// What the check carries from one check to the next (recorded with every check).
    pub fn memory(&self) -> SafetyMemory {
        let (last_odom_seq, last_odom_stamp_ns, last_odom_pose) =
            self.last_odom.unwrap_or_default();
        SafetyMemory {
            v: self.v,
            omega: self.omega,
            hold_scale: self.hold.scale,
            clear_streak: self.hold.streak,
            _pad: 0,
            last_ns: self.last_ns.unwrap_or(0),
            seen: self.seen,
            last_odom_seq,
            last_odom_stamp_ns,
            last_odom_pose,
            odom_suspect_until_ns: self.odom_suspect_until_ns,
        }
    }

    /// Takes up a recorded memory: the next step is the one that was recorded with it.
    pub fn restore(&mut self, m: &SafetyMemory) {
        (self.v, self.omega) = (m.v, m.omega);
        (self.hold.scale, self.hold.streak) = (m.hold_scale, m.clear_streak);
        self.last_ns = (m.last_ns != 0).then_some(m.last_ns);
        self.seen = m.seen;
        self.last_odom = (m.last_odom_seq != 0).then_some((
            m.last_odom_seq,
            m.last_odom_stamp_ns,
            m.last_odom_pose,
        ));
        self.odom_suspect_until_ns = m.odom_suspect_until_ns;
    }

    /// The permitted command at `now_ns` and the record of the check: the inputs checked, the
    /// command limited to the chair's speeds, its virtual sensor checked (slowed or braked if
    /// not clear), the result ramped within the chair's accelerations.
    pub fn step(&mut self, now_ns: u64, input: &SafetyInputs) -> (VelocityCommand, SafetyCheck) {
        let memory = self.memory();
        let (req_v, req_w) = input.desired.map(|d| (d.v, d.omega)).unwrap_or((0.0, 0.0));
        let checked = self.check_inputs(now_ns, input);
        let (mut stale, mut limited) = (checked.stale, checked.limited);
        let input_fault = limited != 0;
        let (tv, tw) = if input_fault {
            (0.0, 0.0)
        } else {
            checked.command
        };
        let l = &self.limits;
        let (cv, cw) = (
            tv.clamp(-l.v_reverse_max, l.v_max),
            tw.clamp(-l.omega_max, l.omega_max),
        );
        if (cv, cw) != (tv, tw) {
            limited |= LIMIT_SPEED;
        }
        let dt = match self.last_ns.replace(now_ns) {
            Some(t) => (now_ns.saturating_sub(t) as f64 * 1e-9).min(0.1),
            None => 0.0,
        };
        let sensed = match (input_fault, input.grid, input.odom) {
            (false, Some(grid), Some(odom)) => self.check_obstacles(grid, odom, (cv, cw), dt),
            _ => Sensed::unchecked(input_fault, (cv, cw)),
        };
        (stale, limited) = (stale | sensed.stale, limited | sensed.limited);
        let (v, w) = ramp(&self.limits, (self.v, self.omega), sensed.granted, dt);
        if (v, w) != sensed.granted {
            limited |= LIMIT_ACCELERATION;
        }
        (self.v, self.omega) = (v, w);
        let header = Header {
            seq: 0,
            stamp_ns: now_ns,
            origin_ns: self.origin(now_ns, input),
        };
        let cmd = VelocityCommand {
            header,
            v,
            omega: w,
            limited_by: limited,
            _pad: 0,
        };
        let check = SafetyCheck {
            header,
            requested_v: req_v,
            requested_omega: req_w,
            permitted_v: v,
            permitted_omega: w,
            limited_by: limited,
            verdict: sensed.verdict,
            cells_hit: sensed.cells_hit,
            stale_inputs: stale,
            nearest_hit_m: sensed.nearest_hit_m,
            stop_time_s: sensed.stop.time_s,
            stop_distance_m: sensed.stop.distance_m,
            input_seqs: input_seqs(input),
            memory,
        };
        (cmd, check)
    }

    /// Which inputs are missing, stale, not finite or invalid (`STALE_*`, `LIMIT_*` bits), and
    /// the desired command if it is usable.
    fn check_inputs(&mut self, now_ns: u64, input: &SafetyInputs) -> CheckedInputs {
        let (mut stale, mut limited, mut command) = (0u32, 0u32, (0.0, 0.0));
        let timeouts = self.timeouts_ns;
        let old = |stamp: u64, i: usize| age_ns(now_ns, stamp) > timeouts[i];
        match input.desired {
            Some(d) if old(d.header.stamp_ns, 0) => stale |= STALE_DESIRED,
            Some(d) if !(d.v.is_finite() && d.omega.is_finite()) => limited |= LIMIT_NOT_FINITE,
            Some(d) => command = (d.v, d.omega),
            None => stale |= STALE_DESIRED,
        }
        match input.odom {
            Some(o) if old(o.header.stamp_ns, 1) => stale |= STALE_ODOM,
            Some(o) if !(o.pose.is_finite() && o.v.is_finite() && o.omega.is_finite()) => {
                stale |= STALE_ODOM;
                limited |= LIMIT_NOT_FINITE;
            }
            Some(o) if self.odom_jumped(now_ns, o) => stale |= STALE_ODOM,
            Some(_) => {}
            None => stale |= STALE_ODOM,
        }
        match input.grid {
            Some(g) if old(g.header.stamp_ns, 2) => stale |= STALE_GRID,
            Some(g) if !grid_is_valid(g) => {
                stale |= STALE_GRID;
                limited |= LIMIT_NOT_FINITE;
            }
            Some(_) => {}
            None => stale |= STALE_GRID,
        }
        match input.stop {
            Some(s) if s.stop == 0 && !old(s.header.stamp_ns, 3) => {}
            Some(s) if s.stop == 0 => stale |= STALE_SUPERVISOR,
            _ => limited |= LIMIT_SUPERVISOR_STOP,
        }
        if stale & !STALE_SUPERVISOR != 0 {
            limited |= LIMIT_STALE_INPUT;
        }
        if stale & STALE_SUPERVISOR != 0 {
            limited |= LIMIT_SUPERVISOR_STOP;
        }
        CheckedInputs {
            stale,
            limited,
            command,
        }
    }

    /// The virtual sensor of command `c` (v, ω) on the grid at the chair's pose: the best
    /// clear candidate ([`Candidates`]: the request in `brake`, slower along its curvature in
    /// `assist`, a small change of curvature then slower in `steer`), held by the hysteresis;
    /// braking if none is clear, and an input fault if the grid does not hold the chair.
    fn check_obstacles(
        &mut self,
        grid: &EvidenceGrid,
        odom: &Odometry,
        (cv, cw): (f64, f64),
        dt: f64,
    ) -> Sensed {
        let Some(table) = &self.table else {
            return Sensed::unchecked(false, (cv, cw)); // the obstacle check is off
        };
        if (cv, cw) == (0.0, 0.0) {
            return Sensed::unchecked(false, (cv, cw));
        }
        let res = grid.resolution as f64;
        let col = ((odom.pose.x - grid.origin_x) / res).floor() as i64;
        let row = ((odom.pose.y - grid.origin_y) / res).floor() as i64;
        let side = grid.side as i64;
        if !(0..side).contains(&col) || !(0..side).contains(&row) {
            // The grid does not contain the chair: it cannot vouch for anything.
            return Sensed {
                stale: STALE_GRID,
                limited: LIMIT_STALE_INPUT,
                ..Sensed::unchecked(true, (0.0, 0.0))
            };
        }
        let view = GridView {
            cells: &grid.cells,
            side: grid.side as usize,
            origin_x: grid.origin_x,
            origin_y: grid.origin_y,
            occupied: EVIDENCE_OCCUPIED,
            unseen: Some(EVIDENCE_UNKNOWN),
        };
        let pose = (odom.pose.x, odom.pose.y, odom.pose.theta);
        let (limits, from, scratch) = (&self.limits, (self.v, self.omega), &mut self.scratch);
        let mut check_command = |command: (f64, f64)| {
            let (rv, rw) = ramp(limits, from, command, dt);
            table.check(&view, pose, rv, rw, scratch)
        };
        let full = check_command((cv, cw));
        let candidates = Candidates {
            mode: self.mode,
            request: (cv, cw),
            steer_omega_max: self.steer_omega_max,
            refused_unseen: full.blocked_unseen,
        };
        let mut check = |rank: usize| check_command(candidates.get(rank));
        // The best clear candidate now (none: only the braking manoeuvre is safe).
        let best = (0..candidates.len()).find_map(|rank| {
            let c = if rank == 0 { full } else { check(rank) };
            c.clear.then_some((candidates.quality(rank), Some(c)))
        });
        let (quality, granted) = self
            .hold
            .grant(best.unwrap_or((0.0, None)), |q| check(candidates.rank(q)));
        let (verdict, limited) = match quality {
            q if q >= 1.0 => (VERDICT_CLEAR, 0),
            q if q > 0.0 => (VERDICT_ASSIST, LIMIT_OBSTACLE),
            _ => (VERDICT_BRAKE, LIMIT_OBSTACLE),
        };
        Sensed {
            verdict,
            limited,
            stale: 0,
            granted: if quality > 0.0 {
                candidates.get(candidates.rank(quality))
            } else {
                (0.0, 0.0)
            },
            cells_hit: full.cells_hit,
            nearest_hit_m: full.nearest_hit_m,
            stop: granted.map(|c| c.stop).unwrap_or_default(),
        }
    }

    /// Origin of the command: the oldest sensor stamp among the inputs that are new this
    /// cycle, i.e. the news this command is the first to act on (`now_ns` if none is new).
    fn origin(&mut self, now_ns: u64, input: &SafetyInputs) -> u64 {
        let seqs = [
            input.desired.map(|d| (d.header.seq, d.header.origin_ns)),
            input.odom.map(|o| (o.header.seq, o.header.origin_ns)),
            input.grid.map(|g| (g.header.seq, g.header.origin_ns)),
        ];
        let mut origin = u64::MAX;
        for (seen, s) in self.seen.iter_mut().zip(seqs) {
            if let Some((seq, o)) = s {
                if seq != *seen {
                    *seen = seq;
                    origin = origin.min(o);
                }
            }
        }
        if origin == u64::MAX {
            now_ns
        } else {
            origin
        }
    }
}

/// What [`SafetyState::check_inputs`] found.
struct CheckedInputs {
    stale: u32,
    limited: u32,
    /// The desired (v, ω), if usable; (0, 0) otherwise.
    command: (f64, f64),
}

/// What the virtual sensor decided for one command.
struct Sensed {
    verdict: u32,
    limited: u32,
    stale: u32,
    /// The command granted before the acceleration ramp.
    granted: (f64, f64),
    cells_hit: u32,
    nearest_hit_m: f64,
    stop: rolland_safety_layer::StopFigures,
}

impl Sensed {
    /// No obstacle check: an input fault (the chair stops) or nothing to check.
    fn unchecked(input_fault: bool, granted: (f64, f64)) -> Self {
        Sensed {
            verdict: if input_fault {
                VERDICT_INPUT_FAULT
            } else {
                VERDICT_CLEAR
            },
            limited: 0,
            stale: 0,
            granted,
            cells_hit: 0,
            nearest_hit_m: f64::INFINITY,
            stop: Default::default(),
        }
    }
}

/// The hysteresis of the granted speed scale: tighten at once, loosen only after
/// `release_cycles` checks in a row in which the larger scale was clear.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hold {
    scale: f64,
    streak: u32,
    release_cycles: u32,
}

impl Hold {
    /// The scale granted, given the largest clear one now (`best`) and a check of the held
    /// scale along the same curvature.
    fn grant<C: Copy + Clear>(
        &mut self,
        best: (f64, Option<C>),
        mut check: impl FnMut(f64) -> C,
    ) -> (f64, Option<C>) {
        if best.0 < self.scale {
            (self.streak, self.scale) = (0, best.0);
            return best;
        }
        if best.0 == self.scale {
            self.streak = 0;
            return best;
        }
        self.streak += 1;
        if self.streak >= self.release_cycles {
            (self.streak, self.scale) = (0, best.0);
            return best;
        }
        let held = self.scale;
        let c = (held > 0.0).then(|| check(held)).filter(|c| c.is_clear());
        if c.is_none() {
            self.scale = 0.0;
        }
        (self.scale, c)
    }
}

/// A check result that says whether it is clear.
trait Clear {
    fn is_clear(&self) -> bool;
}

impl Clear for rolland_safety_layer::Check {
    fn is_clear(&self) -> bool {
        self.clear
    }
}

/// The `header.seq` of each input (0: none), in `INPUT_*` order.
fn input_seqs(input: &SafetyInputs) -> [u64; 4] {
    let seq = |h: Option<&Header>| h.map_or(0, |h| h.seq);
    [
        seq(input.desired.map(|d| &d.header)),
        seq(input.odom.map(|o| &o.header)),
        seq(input.grid.map(|g| &g.header)),
        seq(input.stop.map(|s| &s.header)),
    ]
}

impl SafetyState {
    /// Whether odometry has jumped (moved further than the chair can) within the hold time.
    fn odom_jumped(&mut self, now_ns: u64, o: &Odometry) -> bool {
        if let Some((seq, stamp, pose)) = self.last_odom {
            if o.header.seq != seq {
                let dt = o.header.stamp_ns.saturating_sub(stamp) as f64 * 1e-9;
                let reach = self.limits.v_max.max(self.limits.v_reverse_max) * dt.min(1.0);
                let moved = (o.pose.x - pose.x).hypot(o.pose.y - pose.y);
                if moved > reach + self.odom_jump_m {
                    self.odom_suspect_until_ns = now_ns + self.odom_jump_hold_ns;
                }
            }
        }
        self.last_odom = Some((o.header.seq, o.header.stamp_ns, o.pose));
        now_ns < self.odom_suspect_until_ns
    }
}

/// The command `to` after one cycle's acceleration limits, from `from` (what was sent last).
/// To rest by the chair's [`StopModel`] (along the arc it drives, as the check predicts);
/// towards anything else each speed within its limit.
fn ramp(l: &Limits, from: (f64, f64), to: (f64, f64), dt: f64) -> (f64, f64) {
    if to == (0.0, 0.0) {
        return StopModel::of(l).brake(from.0, from.1, dt);
    }
    let slowing = to.0.abs() < from.0.abs() || to.0 * from.0 < 0.0;
    let dv = if slowing { l.decel_max } else { l.accel_max } * dt;
    (
        ramp_towards(from.0, to.0, dv),
        ramp_towards(from.1, to.1, l.alpha_max * dt),
    )
}

/// A grid the safety layer can use: the geometry it expects, finite numbers.
fn grid_is_valid(g: &EvidenceGrid) -> bool {
    g.origin_x.is_finite()
        && g.origin_y.is_finite()
        && g.side as usize == GRID_SIDE
        && (g.resolution - GRID_RESOLUTION_M).abs() < 1e-6
}

/// `safety`: checks every desired command against the newest evidence grid with its virtual
/// sensor and publishes the only command the base obeys (`cmd/safe`) with the record of the
/// check (`safety/check`). Its table is prepared once (cached) before the first cycle.
impl rolland_process::Process for SafetyState {
    const BINARY: &'static str = "rolland-safety";
    const RESOURCE: &'static str = "virtual sensors";
    type Params = SafetyParams;
    type Resource = Option<Arc<VirtualSensorTable>>;
    type Ports<B: Bus> = SafetyPorts<B>;

    fn check(params: &SafetyParams, setting: &Setting) -> Result<(), SetupError> {
        params
            .judge(&setting.deployment)
            .map_err(|e| SetupError::Params(format!("processes.{}.{e}", setting.name)))
    }
    fn resource_file(params: &SafetyParams, setting: &Setting) -> Option<String> {
        params.table_cache.then(|| params.table_file(setting.chair))
    }
    fn prepare(
        params: &SafetyParams,
        setting: &Setting,
        kept: Option<Vec<u8>>,
    ) -> Result<Prepared<Self::Resource>, SetupError> {
        params
            .make_table(setting.chair, kept.as_deref())
            .map_err(|e| SetupError::Params(format!("processes.{}.{e}", setting.name)))
    }
    fn open<B: Bus>(bus: &mut B) -> Result<SafetyPorts<B>, PortError> {
        Ok(SafetyPorts {
            desired: bus.reader(topics::CMD_DESIRED)?,
            odom: bus.reader(topics::ODOM)?,
            grid: bus.reader(topics::GRID_EVIDENCE)?,
            stop: bus.reader(topics::SUPERVISOR_STOP)?,
            cmd_safe: bus.writer(topics::CMD_SAFE)?,
            check: bus.writer(topics::SAFETY_CHECK)?,
        })
    }
    fn set_up(
        params: &SafetyParams,
        setting: &Setting,
        table: Self::Resource,
    ) -> Result<Self, SetupError> {
        Ok(SafetyState::with_table(setting.chair, params, table))
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut SafetyPorts<B>) -> Result<(), StepError> {
        p.desired.refresh()?;
        p.odom.refresh()?;
        p.grid.refresh()?;
        p.stop.refresh()?;
        let inputs = SafetyInputs {
            desired: p.desired.latest(),
            odom: p.odom.latest(),
            grid: p.grid.latest(),
            stop: p.stop.latest(),
        };
        let (cmd, record) = self.step(now_ns, &inputs);
        p.cmd_safe.write_copy(&cmd)?;
        p.check.write_copy(&record)?;
        Ok(())
    }
}

/// The ports of [`SafetyState`] as a process.
pub struct SafetyPorts<B: Bus> {
    desired: B::Reader<VelocityCommand>,
    odom: B::Reader<Odometry>,
    grid: B::Reader<EvidenceGrid>,
    stop: B::Reader<SupervisorStop>,
    cmd_safe: B::Writer<VelocityCommand>,
    check: B::Writer<SafetyCheck>,
}

#[cfg(test)]
mod tests {
    impl Clear for bool {
        fn is_clear(&self) -> bool {
            *self
        }
    }

    /// The hysteresis alone: tighten at once, loosen after `release_cycles` clear checks of
    /// the larger scale, and drop to braking when the held scale stops being clear.
    #[test]
    fn the_hold_tightens_at_once_and_loosens_only_after_its_release_cycles() {
        let mut hold = Hold {
            scale: 1.0,
            streak: 0,
            release_cycles: 3,
        };
        let clear = |_: f64| true;
        assert_eq!(
            hold.grant((0.5, Some(true)), clear),
            (0.5, Some(true)),
            "tightened"
        );
        for _ in 0..2 {
            assert_eq!(hold.grant((1.0, Some(true)), clear).0, 0.5, "held");
        }
        assert_eq!(
            hold.grant((1.0, Some(true)), clear).0,
            1.0,
            "released on the 3rd"
        );
        hold.grant((0.3, Some(true)), clear);
        let blocked = |_: f64| false;
        assert_eq!(
            hold.grant((0.6, Some(true)), blocked),
            (0.0, None),
            "held scale not clear"
        );
        assert_eq!(hold.scale, 0.0);
    }

    /// Negative control: without the hold (release after one cycle), the same sequence
    /// loosens at once.
    #[test]
    fn negative_control_a_hold_of_one_cycle_loosens_at_once() {
        let mut hold = Hold {
            scale: 1.0,
            streak: 0,
            release_cycles: 1,
        };
        hold.grant((0.5, Some(true)), |_| true);
        assert_eq!(hold.grant((1.0, Some(true)), |_| true).0, 1.0);
    }

    use super::*;
    use std::sync::OnceLock;

    const MS: u64 = 1_000_000;

    fn table() -> Option<Arc<VirtualSensorTable>> {
        static T: OnceLock<Option<Arc<VirtualSensorTable>>> = OnceLock::new();
        T.get_or_init(|| {
            SafetyParams::default()
                .build_table(&ChairConfig::rolland3())
                .unwrap()
        })
        .clone()
    }

    struct Fixture {
        desired: VelocityCommand,
        odom: Odometry,
        grid: Box<EvidenceGrid>,
        stop: SupervisorStop,
    }

    fn empty_grid(now: u64) -> Box<EvidenceGrid> {
        let mut g = EvidenceGrid::boxed();
        g.header = Header {
            seq: now,
            stamp_ns: now,
            origin_ns: now,
        };
        g.origin_x = -3.75;
        g.origin_y = -3.75;
        g.resolution = GRID_RESOLUTION_M;
        g.side = GRID_SIDE as u32;
        g
    }

    fn fresh(now: u64, v: f64, w: f64) -> Fixture {
        let h = |seq: u64| Header {
            seq,
            stamp_ns: now,
            origin_ns: now,
        };
        Fixture {
            desired: VelocityCommand {
                header: h(now),
                v,
                omega: w,
                ..Default::default()
            },
            odom: Odometry {
                header: h(now),
                ..Default::default()
            },
            grid: empty_grid(now),
            stop: SupervisorStop {
                header: h(now),
                ..Default::default()
            },
        }
    }

    fn run(s: &mut SafetyState, now: u64, f: &Fixture) -> (VelocityCommand, SafetyCheck) {
        s.step(
            now,
            &SafetyInputs {
                desired: Some(&f.desired),
                odom: Some(&f.odom),
                grid: Some(&f.grid),
                stop: Some(&f.stop),
            },
        )
    }

    fn state(mode: SafetyMode) -> SafetyState {
        let p = SafetyParams {
            mode,
            ..Default::default()
        };
        SafetyState::with_table(&ChairConfig::rolland3(), &p, table())
    }

    /// Drives at `v` towards a wall `gap` m ahead of base_link until the output settles.
    fn towards_wall(mode: SafetyMode, v: f64, gap: f64) -> Vec<(VelocityCommand, SafetyCheck)> {
        let mut s = state(mode);
        let mut out = Vec::new();
        let mut now = 0;
        // Get up to speed in open space first.
        for _ in 0..200 {
            now += 20 * MS;
            run(&mut s, now, &fresh(now, v, 0.0));
        }
        for _ in 0..100 {
            now += 20 * MS;
            let mut f = fresh(now, v, 0.0);
            let col = 150 + (gap / 0.025) as usize;
            for r in 0..GRID_SIDE {
                f.grid.cells[r * GRID_SIDE + col] = 255;
            }
            out.push(run(&mut s, now, &f));
        }
        out
    }

    #[test]
    fn limits_speed_and_acceleration() {
        let mut s = state(SafetyMode::Brake);
        let mut v = 0.0;
        for k in 1..=400 {
            let now = k * 20 * MS;
            let (out, _) = run(&mut s, now, &fresh(now, 5.0, 0.0));
            assert!(
                out.v >= v - 1e-12 && out.v - v <= 0.8 * 0.02 + 1e-9,
                "acceleration bound"
            );
            v = out.v;
        }
        assert_eq!(v, 1.5);
    }

    #[test]
    fn brake_mode_brakes_for_a_wall_ahead_and_assist_mode_slows_to_a_safe_speed() {
        let brake = towards_wall(SafetyMode::Brake, 1.5, 1.2);
        assert_eq!(brake[0].1.verdict, VERDICT_BRAKE);
        assert!(brake[0].1.cells_hit > 0 && brake[0].1.nearest_hit_m < 1.3);
        // The chair does not move in this test, so braking lasts until the (shorter) sensor
        // of the lower speed clears: it must brake at the deceleration limit till then.
        for k in 1..5 {
            assert!(
                brake[k].0.v < brake[k - 1].0.v,
                "braking: {:?}",
                brake.iter().take(6).map(|b| b.0.v).collect::<Vec<_>>()
            );
        }
        assert!(brake.iter().map(|b| b.0.v).fold(f64::MAX, f64::min) < 1.0);
        // Assist: a user pushing full speed at the wall from rest is slowed, not stopped dead.
        let mut s = state(SafetyMode::Assist);
        let mut last = (VelocityCommand::default(), SafetyCheck::default());
        for k in 1..=150u64 {
            let now = k * 20 * MS;
            let mut f = fresh(now, 1.5, 0.0);
            for r in 0..GRID_SIDE {
                f.grid.cells[r * GRID_SIDE + 150 + 48] = 255;
            }
            last = run(&mut s, now, &f);
        }
        assert_eq!(last.1.verdict, VERDICT_ASSIST);
        assert!(
            last.0.v > 0.3 && last.0.v < 1.2,
            "slowed to a safe speed: {}",
            last.0.v
        );
        // Negative control: the same drive without the wall is never limited by obstacles.
        let mut s = state(SafetyMode::Brake);
        for k in 1..=300u64 {
            let (_, c) = run(&mut s, k * 20 * MS, &fresh(k * 20 * MS, 1.5, 0.0));
            assert_eq!(c.verdict, VERDICT_CLEAR);
        }
    }

    /// Drives at 1 m/s straight at a box 1.2 m ahead whose edge is 3.5 cm inside the chair's
    /// width on the right, for 3 s with the chair held in place; the last second's outputs.
    fn at_a_box_on_the_right(mode: SafetyMode) -> Vec<(VelocityCommand, SafetyCheck)> {
        let mut s = state(mode);
        let mut out = Vec::new();
        for k in 1..=150u64 {
            let now = k * 20 * MS;
            let mut f = fresh(now, 1.0, 0.0);
            for r in 150 - 24..150 - 11 {
                for c in 150 + 44..150 + 52 {
                    f.grid.cells[r * GRID_SIDE + c] = 255;
                }
            }
            out.push(run(&mut s, now, &f));
        }
        out.split_off(100)
    }

    #[test]
    fn steer_mode_turns_around_an_obstacle_before_it_slows_and_grants_only_clear_commands() {
        let brake = at_a_box_on_the_right(SafetyMode::Brake);
        let assist = at_a_box_on_the_right(SafetyMode::Assist);
        let steer = at_a_box_on_the_right(SafetyMode::Steer);
        // Brake brakes, assist keeps the heading and slows: neither reaches the speed asked.
        assert!(brake.iter().any(|(_, c)| c.verdict == VERDICT_BRAKE));
        assert!(brake
            .iter()
            .chain(&assist)
            .all(|(o, _)| o.v < 0.95 && o.omega == 0.0));
        // Steer keeps the speed and turns a little to the left, away from the box (the ramp of
        // ω back towards the request is itself checked, and may be clear).
        for (o, c) in &steer {
            assert!(
                o.v > 0.99 && o.omega > 0.05 && o.omega <= 0.3 + 1e-9,
                "{o:?} {c:?}"
            );
            assert_ne!(c.verdict, VERDICT_BRAKE);
        }
        assert!(steer.iter().any(|(_, c)| c.verdict == VERDICT_ASSIST));
        let steer = steer[steer.len() - 1].0;
        // The granted command is one the same virtual sensors call clear.
        let t = table().expect("a table");
        let f = {
            let mut f = fresh(3_000 * MS, 1.0, 0.0);
            for r in 150 - 24..150 - 11 {
                for c in 150 + 44..150 + 52 {
                    f.grid.cells[r * GRID_SIDE + c] = 255;
                }
            }
            f
        };
        let view = GridView {
            cells: &f.grid.cells,
            side: f.grid.side as usize,
            origin_x: f.grid.origin_x,
            origin_y: f.grid.origin_y,
            occupied: EVIDENCE_OCCUPIED,
            unseen: Some(EVIDENCE_UNKNOWN),
        };
        let pose = (f.odom.pose.x, f.odom.pose.y, f.odom.pose.theta);
        let mut scratch = CheckScratch::default();
        assert!(
            t.check(&view, pose, steer.v, steer.omega, &mut scratch)
                .clear
        );
        // Negative control: the request itself is not clear there.
        assert!(!t.check(&view, pose, 1.0, 0.0, &mut scratch).clear);
    }

    /// Brake mode, from rest, asked for (0.5, ω) for 2 s on a grid where nothing but the
    /// floor under the chair is seen (a chair just started, as mapping leaves it), or on one
    /// with a wall seen 0.4 m to its left: the commands it sent.
    fn brake_mode_turning_left(unseen: bool, w: f64) -> Vec<(VelocityCommand, SafetyCheck)> {
        let mut s = state(SafetyMode::Brake);
        let [x0, x1, y0, y1] = ChairConfig::rolland3().footprint_bounds();
        let cell = |x: f64| (150.0 + (x / GRID_RESOLUTION_M as f64).floor()) as usize;
        let mut now = 0;
        (0..100)
            .map(|_| {
                now += 20 * MS;
                let mut f = fresh(now, 0.5, w);
                if unseen {
                    f.grid.cells.fill(EVIDENCE_UNKNOWN);
                    for r in cell(y0)..=cell(y1) {
                        f.grid.cells[r * GRID_SIDE + cell(x0)..=r * GRID_SIDE + cell(x1)].fill(0);
                    }
                } else {
                    for r in 166..168 {
                        f.grid.cells[r * GRID_SIDE + 130..r * GRID_SIDE + 190].fill(255);
                    }
                }
                run(&mut s, now, &f)
            })
            .collect()
    }

    #[test]
    fn brake_mode_drives_straight_on_where_a_turn_is_refused_for_unseen_space_only() {
        // It turns no more than one ramp step (α_max · dt) at a time, as the sides show.
        let started = brake_mode_turning_left(true, 0.8);
        for (cmd, _) in &started[50..] {
            assert!(cmd.v > 0.4 && cmd.omega.abs() <= 0.041, "{cmd:?}");
        }
        assert!(started.iter().any(|(_, k)| k.verdict == VERDICT_ASSIST));
        // Negative controls: the same turn before a wall the chair has seen is braked for, as
        // in the thesis; turning on the spot has no straight part, and is held.
        let walled = brake_mode_turning_left(false, 0.8);
        assert!(walled.iter().any(|(_, k)| k.verdict == VERDICT_BRAKE));
        assert!(walled.iter().all(|(c, _)| c.v < 0.3 && c.omega >= c.v));
        let straight = brake_mode_turning_left(false, 0.0);
        assert!(
            straight[straight.len() - 1].0.v > 0.4,
            "the wall is beside, not ahead"
        );
    }

    #[test]
    fn an_unsafe_verdict_is_released_only_after_several_clear_cycles() {
        let mut s = state(SafetyMode::Brake);
        let mut now = 0;
        for _ in 0..100 {
            now += 20 * MS;
            run(&mut s, now, &fresh(now, 0.5, 0.0));
        }
        now += 20 * MS;
        let mut f = fresh(now, 0.5, 0.0);
        for r in 0..GRID_SIDE {
            f.grid.cells[r * GRID_SIDE + 150 + 36] = 255; // 0.9 m ahead: 6 cm off the front
        }
        assert_eq!(run(&mut s, now, &f).1.verdict, VERDICT_BRAKE);
        let mut verdicts = Vec::new();
        for _ in 0..8 {
            now += 20 * MS;
            verdicts.push(run(&mut s, now, &fresh(now, 0.5, 0.0)).1.verdict);
        }
        assert_eq!(&verdicts[..4], &[VERDICT_BRAKE; 4], "held: {verdicts:?}");
        assert_eq!(verdicts[7], VERDICT_CLEAR, "released: {verdicts:?}");
    }

    #[test]
    fn stale_or_missing_inputs_bring_the_chair_to_rest() {
        for broken in 0..5 {
            let mut s = state(SafetyMode::Brake);
            let mut now = 0;
            for _ in 0..200 {
                now += 20 * MS;
                run(&mut s, now, &fresh(now, 1.0, 0.0));
            }
            let good = fresh(now, 1.0, 0.0);
            let mut out = (VelocityCommand::default(), SafetyCheck::default());
            for _ in 0..100 {
                now += 20 * MS;
                let mut f = fresh(now, 1.0, 0.0);
                match broken {
                    0 => f.desired = good.desired,
                    1 => f.odom = good.odom,
                    2 => f.grid.header = good.grid.header,
                    3 => f.stop = good.stop,
                    // Negative control: everything fresh, the chair keeps driving.
                    _ => {}
                }
                out = run(&mut s, now, &f);
            }
            if broken < 4 {
                assert_eq!(out.0.v, 0.0, "input {broken} stale must stop the chair");
                assert_eq!(out.1.verdict, VERDICT_INPUT_FAULT);
                assert_ne!(out.1.stale_inputs & (1 << broken), 0, "the cause is named");
            } else {
                assert_eq!(out.0.v, 1.0, "negative control");
            }
        }
    }

    #[test]
    fn an_odometry_jump_stops_the_chair_for_the_hold_time() {
        for jump in [0.0, 1.0] {
            let mut s = state(SafetyMode::Brake);
            let mut now = 0;
            let (mut x, mut out) = (0.0, Vec::new());
            for k in 0..150 {
                now += 20 * MS;
                // The chair at 1 m/s moves 2 cm a cycle; at cycle 100 odometry jumps.
                x += 0.02 + if k == 100 { jump } else { 0.0 };
                let mut f = fresh(now, 1.0, 0.0);
                f.odom.pose.x = x;
                f.grid.origin_x = x - 3.75;
                out.push(run(&mut s, now, &f));
            }
            let faulty: Vec<usize> = (0..150)
                .filter(|&k| out[k].1.stale_inputs & STALE_ODOM != 0)
                .collect();
            if jump == 0.0 {
                assert!(
                    faulty.is_empty(),
                    "negative control: steady motion is no jump"
                );
                assert_eq!(out[149].0.v, 1.0);
            } else {
                // Held 1 s = 50 cycles from the jump, then released.
                assert_eq!(faulty, (100..150).collect::<Vec<_>>());
                // Braking from 1 m/s at 1.5 m/s² takes 0.67 s (34 cycles).
                assert_eq!(out[140].0.v, 0.0, "stopped after the jump");
            }
        }
    }

    #[test]
    fn not_finite_commands_grids_and_missing_inputs_stop() {
        let mut s = state(SafetyMode::Brake);
        let (out, _) = run(&mut s, 20 * MS, &fresh(20 * MS, f64::NAN, 0.0));
        assert_eq!((out.v, out.omega), (0.0, 0.0));
        assert_ne!(out.limited_by & LIMIT_NOT_FINITE, 0);
        let mut f = fresh(40 * MS, 0.5, 0.0);
        f.grid.origin_x = f64::NAN;
        let (out, c) = run(&mut s, 40 * MS, &f);
        assert_eq!(out.v, 0.0);
        assert_ne!(c.stale_inputs & STALE_GRID, 0);
        let (out, _) = s.step(60 * MS, &SafetyInputs::default());
        assert_eq!(out.v, 0.0);
        assert_ne!(out.limited_by & LIMIT_STALE_INPUT, 0);
    }

    #[test]
    fn supervisor_stop_stops() {
        let mut s = state(SafetyMode::Brake);
        let mut now = 0;
        for _ in 0..200 {
            now += 20 * MS;
            run(&mut s, now, &fresh(now, 1.0, 0.0));
        }
        let mut out = VelocityCommand::default();
        for _ in 0..60 {
            now += 20 * MS;
            let mut f = fresh(now, 1.0, 0.0);
            f.stop.stop = 1;
            out = run(&mut s, now, &f).0;
        }
        assert_eq!(out.v, 0.0);
        assert_ne!(out.limited_by & LIMIT_SUPERVISOR_STOP, 0);
    }

    /// The reported trap: a 1.3 m corridor, the chair 8.7 cm from its right wall and turned
    /// 14° towards it. Drives (v, ω) for 3 s through the step, odometry following what was
    /// permitted; returns how far the chair got (on the spot: how far it turned, rad).
    /// `boxed_in` adds a wall 1 cm behind the chair.
    fn drive_out(mode: SafetyMode, v: f64, w: f64, boxed_in: bool) -> f64 {
        let mut s = state(mode);
        let th = -14f64.to_radians();
        // The lowest point of the footprint turned by θ: the front right corner.
        let low = [
            [0.84, -0.20],
            [0.80, -0.26],
            [0.40, -0.31],
            [-0.18, -0.31],
            [-0.21, -0.27],
        ]
        .iter()
        .map(|p: &[f64; 2]| th.sin() * p[0] + th.cos() * p[1])
        .fold(f64::INFINITY, f64::min);
        let wall_top = -3.75 + 100.0 * 0.025; // cells of row 99 end here
        let (mut x, mut y, mut t) = (0.0, wall_top + 0.087 - low, th);
        let (x0, y0) = (x, y);
        let mut now = 0;
        for _ in 0..150 {
            now += 20 * MS;
            let mut f = fresh(now, v, w);
            for c in 0..GRID_SIDE {
                f.grid.cells[99 * GRID_SIDE + c] = 255;
                f.grid.cells[(99 + 53) * GRID_SIDE + c] = 255;
            }
            if boxed_in {
                // A wall across the corridor 1 cm behind the chair's rear corners.
                let back = -0.21 * th.cos() - 0.01;
                let col = ((x + back - 0.02 + 3.75) / 0.025).floor() as usize;
                for r in 99..153 {
                    f.grid.cells[r * GRID_SIDE + col] = 255;
                }
            }
            f.odom.pose = Pose2 { x, y, theta: t };
            let (out, _) = run(&mut s, now, &f);
            (x, y, t) = rolland_chair::integrate_pose(x, y, t, out.v, out.omega, 0.02);
        }
        if v == 0.0 {
            (t - th).abs()
        } else {
            (x - x0).hypot(y - y0)
        }
    }

    #[test]
    fn the_chair_left_against_a_wall_turned_towards_it_drives_out() {
        for mode in [SafetyMode::Assist, SafetyMode::Brake] {
            for (v, w, what) in [
                (-0.3, 0.0, "straight back"),
                (-0.3, 0.5, "back, turning the nose away"),
                (0.3, 0.5, "forward, turning away"),
                (0.0, 0.5, "turning away on the spot"),
            ] {
                let d = drive_out(mode, v, w, false);
                let want = if v == 0.0 { 0.1 } else { 0.4 };
                assert!(d > want, "{mode:?}: {what}: moved {d:.3} m");
            }
            // Backing while the nose turns further towards the wall swings the front corner
            // into it: it gets out a little, then is held.
            let d = drive_out(mode, -0.3, -0.5, false);
            assert!(
                d > 0.02 && d < 0.4,
                "{mode:?}: back, turning the nose in: {d:.3} m"
            );
            // Negative control: boxed in by a wall behind, backing straight is refused.
            let d = drive_out(mode, -0.3, 0.0, true);
            assert!(d < 0.02, "{mode:?}: boxed in, backed {d:.3} m");
        }
    }

    #[test]
    fn origin_is_the_oldest_fresh_input() {
        let mut s = state(SafetyMode::Brake);
        let mut f = fresh(100 * MS, 0.5, 0.0);
        f.grid.header.origin_ns = 95 * MS;
        let (out, _) = run(&mut s, 100 * MS, &f);
        assert_eq!(out.header.origin_ns, 95 * MS);
        // Next cycle only the grid is new.
        f.grid.header = Header {
            seq: 2,
            stamp_ns: 118 * MS,
            origin_ns: 117 * MS,
        };
        let (out, _) = run(&mut s, 120 * MS, &f);
        assert_eq!(out.header.origin_ns, 117 * MS);
    }

    /// The safety parameters of a deployment that drives the base's drives: the default, with
    /// the margin that covers the drives' own stop.
    fn on_drives() -> SafetyParams {
        SafetyParams {
            margin_m: rolland_chair::QUICK_STOP_OUT_M,
            ..SafetyParams::default()
        }
    }

    /// A chair deployment (no test switches) refuses a check switched off or weakened below
    /// its floors, naming the field; a test deployment lets each through (the negative
    /// control of the refusal).
    #[test]
    fn a_chair_deployment_refuses_the_check_switched_off_or_weakened() {
        use rolland_process::DeploymentFacts;
        let chair = DeploymentFacts::default();
        let test = DeploymentFacts {
            test_switches: true,
            ..chair
        };
        assert_eq!(on_drives().judge(&chair), Ok(()));
        let weakened: Vec<(&str, SafetyParams)> = vec![
            #[cfg(feature = "fault-injection")]
            (
                "params.obstacle_check",
                SafetyParams {
                    obstacle_check: false,
                    ..on_drives()
                },
            ),
            (
                "params.margin_m",
                SafetyParams {
                    margin_m: 0.005,
                    ..on_drives()
                },
            ),
            (
                "params.reaction_time_s",
                SafetyParams {
                    reaction_time_s: 0.05,
                    ..on_drives()
                },
            ),
            (
                "params.grid_timeout_ms",
                SafetyParams {
                    grid_timeout_ms: 500.0,
                    ..on_drives()
                },
            ),
        ];
        for (field, p) in &weakened {
            let e = p.judge(&chair).unwrap_err();
            assert!(e.starts_with(field), "{field}: {e}");
            assert_eq!(p.judge(&test), Ok(()), "{field} in a test deployment");
        }
        // The reaction time is judged against the deployment's own chain, how long the base
        // follows the last command when `cmd/safe` stops, and how long the drives run it on
        // their own when the PC falls silent.
        for (facts, names) in [
            (
                DeploymentFacts {
                    chain_ms: 120.0,
                    ..chair
                },
                "params.reaction_time_s",
            ),
            (
                DeploymentFacts {
                    cmd_timeout_ms: 150.0,
                    ..chair
                },
                "base.cmd_timeout_ms",
            ),
            (
                DeploymentFacts {
                    drive_hold_ms: 190.0,
                    ..chair
                },
                "pc_heartbeat_timeout_ms",
            ),
        ] {
            let e = on_drives().judge(&facts).unwrap_err();
            assert!(
                e.starts_with("params.reaction_time_s") && e.contains(names),
                "{e}"
            );
        }
        // With drives, the margin covers the drives' own stop; the simulator has none.
        let thin = SafetyParams {
            margin_m: 0.02,
            ..on_drives()
        };
        assert_eq!(
            SafetyParams::default().margin_m,
            0.01,
            "the simulator's margin"
        );
        assert!(thin
            .judge(&chair)
            .unwrap_err()
            .starts_with("params.margin_m"));
        let simulated = DeploymentFacts {
            drive_hold_ms: 0.0,
            ..chair
        };
        assert_eq!(thin.judge(&simulated), Ok(()));
        assert_eq!(on_drives().judge(&chair), Ok(()));
    }

    /// The chair's build (without the `fault-injection` feature) does not know the switch:
    /// a deployment naming it is refused as it is parsed.
    #[cfg(not(feature = "fault-injection"))]
    #[test]
    fn the_chair_build_does_not_parse_the_switch() {
        let table: toml::Table = toml::from_str("obstacle_check = false").unwrap();
        let e =
            rolland_process::params::parse_params::<SafetyParams>(&table, "safety").unwrap_err();
        assert!(e.contains("obstacle_check"), "{e}");
    }
}
