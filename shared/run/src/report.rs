//! The run report. Field names are an interface: other tools read them.

use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct Percentiles {
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
    pub samples: usize,
}

/// The nearest-rank `q` quantile of sorted, non-empty `v`.
pub fn nearest_rank(v: &[u64], q: f64) -> u64 {
    v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

impl Percentiles {
    /// Nearest-rank percentiles of `values` (in any unit; scaled by `scale`).
    pub fn of(values: &[u64], scale: f64) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let mut v = values.to_vec();
        v.sort_unstable();
        let rank = |q: f64| nearest_rank(&v, q) as f64 * scale;
        Self {
            p50: rank(0.50),
            p99: rank(0.99),
            max: v[v.len() - 1] as f64 * scale,
            samples: v.len(),
        }
    }
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StopReport {
    /// When the cause was detected, s since the run's start.
    pub t_s: f64,
    /// e.g. "safety: died".
    pub cause: String,
    pub process: String,
    /// From the cause to the chair at rest, ms (`null` if it never came to rest in the run).
    pub stopped_after_ms: Option<f64>,
    /// Distance travelled between cause and rest, m.
    pub distance_m: Option<f64>,
    /// The chair's odometer (ground truth) when it came to rest, m.
    pub odometer_at_rest_m: Option<f64>,
    /// When the stop was cleared, s since the run's start (`null`: still latched at the end).
    pub cleared_t_s: Option<f64>,
}

/// A fault injected by the run (scenario `[[fault]]`), at the time it was carried out.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FaultReport {
    pub t_s: f64,
    pub action: String,
    pub process: Option<String>,
    /// The pid signalled, if any.
    pub pid: Option<u32>,
    /// The topic of a topic fault.
    pub topic: Option<String>,
    /// What the chair did about it (`null` for `cont` and `clear`, which end faults).
    pub outcome: Option<FaultOutcome>,
}

/// From a fault to the chair at rest, and back to driving.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct FaultOutcome {
    /// From the injection to the first stop order for it, ms (`null`: nothing stopped the
    /// chair): a supervisor stop, a safety input-fault verdict, or the base's own watchdog.
    pub detected_ms: Option<f64>,
    /// Who stopped the chair and why, e.g. "supervisor: safety died",
    /// "safety: input fault (grid)", "base: cmd/safe stale".
    pub cause: Option<String>,
    /// Every distinct stop order in the fault's window, in order (the first is `cause`).
    pub causes: Vec<String>,
    /// The supervisor's cause, if it latched a stop for this fault.
    pub supervisor_cause: Option<String>,
    /// Speed at detection, m/s (ground truth).
    pub speed_mps: Option<f64>,
    /// Distance from detection to rest, m (ground truth).
    pub stopping_distance_m: Option<f64>,
    /// Highest speed between detection and rest, m/s: above `speed_mps` when the order
    /// reached the wheels late (this VM stalls the whole set for up to 0.2 s at times).
    pub peak_speed_mps: Option<f64>,
    /// The chair's own braking distance from the peak speed at its deceleration limit, m.
    pub braking_distance_m: Option<f64>,
    /// From the injection to rest, ms.
    pub at_rest_ms: Option<f64>,
    /// When the chair drove again (above 5 cm/s) after coming to rest, s since the start.
    pub drove_again_t_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct ProcessReport {
    pub critical: bool,
    pub cycles: u64,
    pub overruns: u64,
    pub restarts: u32,
    pub exec_us: Percentiles,
    /// State at the end of the run: up, down, stalled, starting, failed.
    pub state: String,
    /// Real-time settings the machine refused (names).
    pub rt_refused: Vec<String>,
}

/// How well the chair knew where it was on the map (`map/correction` against `sim/truth`):
/// the correction applied to the odometry of the same instant, against the true pose.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct LocalisationReport {
    pub corrections: u64,
    /// While tracking: mean and largest position error, m, and mean heading error, degrees.
    pub mean_error_m: f64,
    pub max_error_m: f64,
    pub mean_heading_error_deg: f64,
    /// Time spent initialising and lost, s (between corrections that said so).
    pub initialising_s: f64,
    pub lost_s: f64,
    /// The last status: `none`, `initialising`, `tracking`, `lost`.
    pub final_status: String,
}

/// Doors found in the scans while driving (`map/doors`) against the floor plan's annotated
/// doors the chair passed within [`DOOR_PASSED_M`].
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct DoorReport {
    /// Annotated doors passed and found, by name.
    pub found: Vec<String>,
    /// Annotated doors passed and not found.
    pub missed: Vec<String>,
    /// Found doors no annotated door is near: (x, y, width) — false doors where the floor
    /// plan names every door, new ones where it does not.
    pub not_annotated: Vec<[f64; 3]>,
}

/// An annotated door counts as passed when the chair came this near, m.
pub const DOOR_PASSED_M: f64 = 3.0;

/// One journey to a named place (`nav/route`).
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct JourneyReport {
    pub place: String,
    /// When it was asked for, s since the run's start.
    pub asked_t_s: f64,
    /// Its last state: `driving`, `arrived`, `unknown place`, `unreachable`,
    /// `not localised`, `cancelled`, `not understood` (a route description).
    pub state: String,
    /// A description's target, or why it led nowhere (empty for a named place).
    #[serde(skip_serializing_if = "String::is_empty")]
    pub note: String,
    pub arrived_t_s: Option<f64>,
    pub targets: u32,
    pub replans: u32,
    /// Driven meanwhile (the simulator's truth), m.
    pub distance_m: f64,
    /// Time spent waiting for the localiser, s.
    pub not_localised_s: f64,
}

/// What autonomous navigation did (`nav/trajectory`, and the chair's motion).
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct NavigationReport {
    /// Planning cycles by outcome.
    pub follow_cycles: u64,
    pub no_path_cycles: u64,
    pub input_fault_cycles: u64,
    /// Cycles blocked where the chair stands (`TRAJ_BLOCKED`).
    pub blocked_cycles: u64,
    /// Following cycles by what planning did: one curve, a manoeuvre, backing off.
    pub curve_cycles: u64,
    pub manoeuvre_cycles: u64,
    pub backing_off_cycles: u64,
    /// Times a back-off began (the chair had made no progress for `stalled_after_s`).
    pub back_offs: u32,
    /// The longest time planning reported no progress, s.
    pub max_stalled_s: f64,
    /// Time the safety layer braked while the chair drove autonomously, ms: the planner
    /// and the safety layer disagree, or something new was in the way.
    pub autonomous_braking_ms: f64,
    /// Planning's last word: `idle`, `follow`, `reached`, `no path`, `input fault`,
    /// `blocked`.
    pub final_status: String,
    /// When planning first reported the newest goal reached, s since the run's start.
    pub reached_t_s: Option<f64>,
    /// The newest goal's id (0: none).
    pub goal_id: u32,
    /// Changes of the direction of travel (forwards ↔ backwards, above 2 cm/s).
    pub reversals: u32,
    /// The last odometry pose [x, y, θ] (the frame goals are driven in; the thesis's
    /// Fig. 4.2 plots odometry).
    pub final_odom_pose: Option<[f64; 3]>,
}

/// What the safety layer did (thesis A.6 Table 1: time of safety-layer interventions).
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct SafetyReport {
    /// `brake`, `assist`, or `off` (no obstacle check: negative controls only).
    pub mode: String,
    /// Total time the virtual-sensor check overrode the requested command, ms.
    pub interventions_ms: f64,
    /// Of that, time spent braking (not merely slowed), ms.
    pub braking_ms: f64,
    /// Total time an input fault (missing, stale, invalid) held the chair, ms.
    pub input_fault_ms: f64,
    pub checks: u64,
    /// Each time an input fault began (after the start-up): when, and which inputs.
    pub input_faults: Vec<InputFaultReport>,
}

/// What the user interface did (`hmi/status`).
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct HmiReport {
    /// `script`, `head` (joystick), `gaze` (the qualitative head joystick), `hand`
    /// (joystick), `choice` (routes chosen by head gestures or the BCI); `none` if no status
    /// was seen.
    pub input: String,
    /// Commands the user gave the route choice (gestures or BCI commands counted).
    pub choice_commands: u32,
    /// Times the route being driven vanished from the set and the chair stopped (the thesis's
    /// aborts from Voronoi instability).
    pub route_vanished: u32,
    /// The simulated person's selection errors (`SimTruth::wrong_choices`: gestures given the
    /// wrong way); 0 without one.
    pub wrong_choices: u32,
    /// Navigation goals the interface sent (the gaze's confirmed targets: the thesis's "go"
    /// commands).
    pub goals_sent: u32,
    /// When the head joystick's calibration was accepted, s since the run's start.
    pub calibrated_t_s: Option<f64>,
    /// Time in each state, s: calibrating, waiting for the head to rest, input device
    /// faulty, passing the user's commands.
    pub calibrating_s: f64,
    pub rearming_s: f64,
    pub input_fault_s: f64,
    pub driving_s: f64,
    /// Each time the input device became faulty: when, and why (`silent`, `frozen`,
    /// `not finite`, `out of range`).
    pub input_faults: Vec<HmiFaultReport>,
}

/// The BCI's commands (`hmi/bci`) against the light the simulated person looked at
/// (`sim/truth`).
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct BciReport {
    /// Looks at a light the person began.
    pub looks: u32,
    /// Commands sent: of the light looked at, of another one, while none was looked at.
    pub commands: u32,
    pub correct: u32,
    pub wrong: u32,
    pub unintended: u32,
    /// `correct / commands`.
    pub accuracy: Option<f64>,
    /// From a look's start to its light's command, mean, s.
    pub mean_time_to_command_s: Option<f64>,
}

/// A device driver's newest status (`laser/front/device`, …): its state and fault counts.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct DeviceReport {
    /// absent, starting, streaming, recovering.
    pub state: String,
    pub opens: u32,
    pub lost: u32,
    pub broken: u32,
    pub refused: u32,
    pub timeouts: u32,
    pub restarts: u32,
    pub frames: u64,
    pub published: u64,
    /// The device clock's drift, ppm (`None` until known).
    pub drift_ppm: Option<f64>,
    /// The newest frame's arrival after its device stamp, ms.
    pub latency_ms: f64,
}

impl DeviceReport {
    pub fn of(s: &rolland_messages::DeviceStatus) -> Self {
        use rolland_messages::*;
        Self {
            state: match s.state {
                DEVICE_ABSENT => "absent",
                DEVICE_STARTING => "starting",
                DEVICE_STREAMING => "streaming",
                DEVICE_RECOVERING => "recovering",
                _ => "unknown",
            }
            .into(),
            opens: s.opens,
            lost: s.lost,
            broken: s.broken,
            refused: s.refused,
            timeouts: s.timeouts,
            restarts: s.restarts,
            frames: s.frames,
            published: s.published,
            drift_ppm: s.drift_ppm.is_finite().then_some(s.drift_ppm),
            latency_ms: s.latency_ns as f64 * 1e-6,
        }
    }
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct HmiFaultReport {
    pub t_s: f64,
    pub cause: String,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct InputFaultReport {
    pub t_s: f64,
    /// Of `desired`, `odom`, `grid`, `supervisor`, `not_finite`.
    pub inputs: Vec<String>,
}

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct LatencyReport {
    pub scan_to_cmd_safe: Percentiles,
}

/// Private memory of one process over the run (`RssAnon`: heap and stacks, where a leak
/// grows), sampled every 5 s after a 10 s warm-up; a restarted process starts a new series.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct MemoryReport {
    pub samples: u32,
    /// The first sample after the warm-up, kB.
    pub baseline_kb: u64,
    pub last_kb: u64,
    pub max_kb: u64,
    /// Last minus baseline, kB.
    pub growth_kb: i64,
}

/// What a long run needs to show: deadlines kept and memory flat.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct SoakReport {
    /// Overruns of every process together (cycles that missed their deadline).
    pub deadline_misses: u64,
    pub memory: BTreeMap<String, MemoryReport>,
    /// No process grew by more than `FLAT_KB` after the warm-up (`null`: not sampled, as in
    /// lockstep runs).
    pub memory_flat: Option<bool>,
    pub flat_limit_kb: u64,
}

/// A process counts as flat if it grew by at most this after the warm-up, kB.
pub const FLAT_KB: u64 = 1024;

#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct Report {
    pub scenario: String,
    pub deployment: String,
    /// "realtime" or "lockstep".
    pub mode: String,
    pub seed: u64,
    pub duration_s: f64,
    pub collisions: u32,
    pub distance_m: f64,
    pub final_pose: [f64; 3],
    pub min_clearance_m: f64,
    pub stops: Vec<StopReport>,
    pub faults: Vec<FaultReport>,
    pub processes: BTreeMap<String, ProcessReport>,
    pub latency_ms: LatencyReport,
    pub safety: SafetyReport,
    pub hmi: HmiReport,
    pub navigation: NavigationReport,
    pub localisation: LocalisationReport,
    pub journeys: Vec<JourneyReport>,
    pub doors: DoorReport,
    pub bci: BciReport,
    /// The drivers' devices by status topic (`laser/front/device`): empty without drivers.
    pub devices: BTreeMap<String, DeviceReport>,
    pub soak: SoakReport,
    /// The SVG of the run, if one was written.
    pub svg: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<u64> = (1..=100).collect();
        let p = Percentiles::of(&v, 1.0);
        assert_eq!((p.p50, p.p99, p.max, p.samples), (50.0, 99.0, 100.0, 100));
        let p = Percentiles::of(&[7], 0.5);
        assert_eq!((p.p50, p.p99, p.max), (3.5, 3.5, 3.5));
        assert_eq!(Percentiles::of(&[], 1.0).samples, 0);
    }
}
