//! Scenarios: the world, the start pose, the scripted user, targets and faults of a run.
//!
//! ```toml
//! duration_s = 30.0
//! seed = 1
//! [world]
//! builtin = "office"          # or: map = "maps/floor.yaml" (relative to this file), or a
//!                             # generated [world.door] / [world.clutter] (see `generated`)
//! # annotations = "maps/floor.annotations.yaml"   # rooms, doors, places (a built-in: its own)
//! [start]
//! pose = [1.5, 6.0, 0.0]      # x, y (m), θ (rad) in the world
//! [[user]]                    # from t on, the user asks for (v, ω)
//! t = 1.0
//! v = 0.8
//! omega = 0.0
//! # … or, instead of the script, a simulated person steering along a course with the head
//! # tracker (`imu/head`) or a hand joystick (`joystick/hand`):
//! # [user]
//! # model = "head"            # or "hand", "gaze", "routes"
//! # participant = "untrained" # or "trained"
//! # seed = 3                  # the participant's own (default: the scenario's)
//! # course = [[1.5, 6.0], [8.0, 6.0], [12.0, 9.0]]   # x, y (m) in the world
//! [[head]]                    # head orientation tracker (roll, pitch, yaw in rad)
//! t = 0.0
//! roll = 0.0
//! pitch = 0.0
//! yaw = 0.0
//! [[goal]]                    # nav/goal at t
//! t = 5.0
//! pose = [10.0, 6.0, 0.0]
//! speed = 0.0                 # pass it at this speed, m/s (default 0: stop there)
//! [[goto]]                    # a journey to a named place (the world's annotations)
//! t = 6.0
//! place = "kitchen"           # … or: description = "leave the room, turn left, …"
//! # [tour]                    # or: journeys one after another, the next once one ends
//! # t = 3.0
//! # places = ["kitchen", "lift", "reception"]
//! # laps = 2
//! [[walker]]                  # a person walking back and forth along a path (x, y in m)
//! t = 0.0                     # sets out at t (default 0)
//! path = [[2.0, 5.4], [12.0, 5.4]]
//! speed = 1.0                 # m/s (default 1.0)
//! radius = 0.25               # m (default 0.25)
//! [[fault]]                   # kill (SIGKILL), stop (SIGSTOP), cont (SIGCONT), clear
//! t = 8.0
//! action = "kill"
//! process = "safety"
//! [[fault]]                   # a topic fault: drop, duplicate, delay, non_finite, frozen,
//! t = 9.0                     # odom_jump, stalled_clock — done by the process publishing it
//! action = "delay"
//! process = "mapping"
//! topic = "grid/evidence"
//! fraction = 1.0              # share of the messages affected (default 1)
//! delay_ms = 20.0
//! duration_s = 2.0            # default: to the end of the run (hog: 2 s)
//! [[fault]]                   # a CPU hog on the core the process runs on
//! t = 12.0
//! action = "hog"
//! process = "safety"
//! ```

use crate::generated::{ClutterWorld, DoorWorld};
use crate::{builtin_world, load_ros_map, Footprint, OccupancyMap, BUILTIN_WORLDS};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Why a scenario file was refused (the one configuration error).
pub type ScenarioError = rolland_chair::ConfigError;

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    pub builtin: Option<String>,
    pub map: Option<String>,
    /// A generated corridor with a door (see [`crate::generated`]).
    pub door: Option<DoorWorld>,
    /// A generated room with seeded clutter.
    pub clutter: Option<ClutterWorld>,
    /// The floor plan's annotation file (rooms, doors, named places), relative to the
    /// scenario; a built-in world brings its own.
    #[serde(default)]
    pub annotations: Option<String>,
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    pub pose: [f64; 3],
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct UserCommand {
    pub t: f64,
    pub v: f64,
    pub omega: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HeadPose {
    pub t: f64,
    #[serde(default)]
    pub roll: f64,
    #[serde(default)]
    pub pitch: f64,
    #[serde(default)]
    pub yaw: f64,
}

/// How the simulated person reaches the chair.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PersonModel {
    /// Head movements on the head orientation tracker (`imu/head`).
    Head,
    /// A hand joystick (`joystick/hand`): the comparison row of thesis A.6 Table 1.
    Hand,
    /// Looking at spots on the floor along the course and holding the gaze there (the
    /// qualitative head joystick).
    Gaze,
    /// Choosing routes of the offered set by nods toward them (the route choice).
    Routes,
    /// Directional commands by looking at the BCI's flickering lights; the simulator makes
    /// the EEG (`eeg/window`) at the person's `snr_db`.
    Bci,
}

/// How practised the simulated person is with the interface.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Participant {
    Untrained,
    Trained,
}

/// A simulated person steering along a reference course (`[user]` as a table).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PersonSpec {
    pub model: PersonModel,
    pub participant: Participant,
    /// The participant's own seed (default: the scenario's).
    #[serde(default)]
    pub seed: Option<u64>,
    /// The reference course, x and y (m) in the world, from the start on.
    pub course: Vec<[f64; 2]>,
    /// A BCI user's SSVEP over the EEG's background, dB (default −16).
    #[serde(default)]
    pub snr_db: Option<f64>,
}

/// `user`: the script (an array of tables) or a simulated person (a table).
fn parse_user(
    value: Option<toml::Value>,
) -> Result<(Vec<UserCommand>, Option<PersonSpec>), (String, String)> {
    match value {
        None => Ok((Vec::new(), None)),
        Some(v @ toml::Value::Array(_)) => v
            .try_into()
            .map(|u| (u, None))
            .map_err(|e: toml::de::Error| ("user".into(), e.message().to_string())),
        Some(v @ toml::Value::Table(_)) => {
            let p: PersonSpec = v
                .try_into()
                .map_err(|e: toml::de::Error| ("user".into(), e.message().to_string()))?;
            if p.course.len() < 2 {
                return Err(("user.course".into(), "needs at least two points".into()));
            }
            if p.snr_db.is_some_and(|s| !(-60.0..=40.0).contains(&s)) {
                return Err(("user.snr_db".into(), "must be within −60–40 dB".into()));
            }
            if let Some(i) = p
                .course
                .iter()
                .position(|c| !pose_in_reach(&[c[0], c[1], 0.0]))
            {
                return Err((
                    format!("user.course[{i}]"),
                    "x, y must be within ±10000 m".into(),
                ));
            }
            Ok((Vec::new(), Some(p)))
        }
        Some(_) => Err((
            "user".into(),
            "an array of [[user]] commands or one [user] table of a simulated person".into(),
        )),
    }
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    pub t: f64,
    pub pose: [f64; 3],
    /// Speed to pass the goal with, m/s (default 0: stop there).
    #[serde(default)]
    pub speed: f64,
}

/// A journey (`[[goto]]`): at `t`, drive to the place, room or region named `place`, or
/// where the route `description` leads (exactly one of the two).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GotoSpec {
    pub t: f64,
    #[serde(default)]
    pub place: String,
    #[serde(default)]
    pub description: Option<String>,
}

/// A tour (`[tour]`): from `t` on, journeys to `places` one after another — the next as soon
/// as one ends (arrived, or refused) — `laps` times round.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TourSpec {
    #[serde(default = "tour_start")]
    pub t: f64,
    pub places: Vec<String>,
    #[serde(default = "one_lap")]
    pub laps: u32,
}

fn tour_start() -> f64 {
    3.0
}
fn one_lap() -> u32 {
    1
}

/// A person walking (`[[walker]]`): from `t` on, back and forth along `path` at `speed`;
/// the simulator's moving obstacle (a circle of `radius`), giving way to the chair.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WalkerSpec {
    #[serde(default)]
    pub t: f64,
    pub path: Vec<[f64; 2]>,
    #[serde(default = "walking_speed")]
    pub speed: f64,
    #[serde(default = "person_radius")]
    pub radius: f64,
}

fn walking_speed() -> f64 {
    1.0
}
fn person_radius() -> f64 {
    0.25
}

impl WalkerSpec {
    fn check(&self) -> Result<(), (&'static str, String)> {
        if !(0.0..=86_400.0).contains(&self.t) {
            return Err(("t", "must be within 0..=86400 s".into()));
        }
        if self.path.len() < 2 {
            return Err(("path", "needs two points or more".into()));
        }
        if let Some(i) = self
            .path
            .iter()
            .position(|p| !pose_in_reach(&[p[0], p[1], 0.0]))
        {
            return Err(("path", format!("point {i}: {POSE_REACH}")));
        }
        if self
            .path
            .windows(2)
            .any(|w| (w[0][0] - w[1][0]).hypot(w[0][1] - w[1][1]) < 0.01)
        {
            return Err(("path", "consecutive points must be ≥ 1 cm apart".into()));
        }
        if !(self.speed.is_finite() && self.speed > 0.0 && self.speed <= 2.5) {
            return Err(("speed", "must be in (0, 2.5] m/s".into()));
        }
        if !(0.1..=0.6).contains(&self.radius) {
            return Err(("radius", "must be within 0.1..=0.6 m".into()));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FaultAction {
    Kill,
    Stop,
    Cont,
    Clear,
    /// A busy thread on the core the process runs on.
    Hog,
    Drop,
    Duplicate,
    Delay,
    NonFinite,
    Frozen,
    OdomJump,
    StalledClock,
    /// Device faults of an emulated device (`topic` names it: `laser-front`, `laser-rear`, …).
    CorruptBytes,
    DropFrame,
    Unplug,
    /// The base's device faults (`topic = "base"`): a drive's heartbeat lost, the bus off.
    HeartbeatLost,
    BusOff,
}

impl FaultAction {
    /// The `FAULT_*` kind of a topic fault (`None` for signals, hog and clear).
    pub fn topic_kind(self) -> Option<u32> {
        use rolland_messages::*;
        Some(match self {
            FaultAction::Drop => FAULT_DROP,
            FaultAction::Duplicate => FAULT_DUPLICATE,
            FaultAction::Delay => FAULT_DELAY,
            FaultAction::NonFinite => FAULT_NON_FINITE,
            FaultAction::Frozen => FAULT_FROZEN_DATA,
            FaultAction::OdomJump => FAULT_ODOM_JUMP,
            FaultAction::StalledClock => FAULT_STALLED_CLOCK,
            FaultAction::CorruptBytes => FAULT_DEVICE_CORRUPT,
            FaultAction::DropFrame => FAULT_DEVICE_DROP,
            FaultAction::Unplug => FAULT_DEVICE_UNPLUG,
            FaultAction::HeartbeatLost => FAULT_DEVICE_HEARTBEAT_LOST,
            FaultAction::BusOff => FAULT_DEVICE_BUS_OFF,
            _ => return None,
        })
    }

    /// A fault of an emulated device, carried out by the simulator.
    pub fn device_fault(self) -> bool {
        matches!(
            self,
            FaultAction::CorruptBytes
                | FaultAction::DropFrame
                | FaultAction::Unplug
                | FaultAction::HeartbeatLost
                | FaultAction::BusOff
        )
    }

    pub fn name(self) -> &'static str {
        match self {
            FaultAction::Kill => "kill",
            FaultAction::Stop => "stop",
            FaultAction::Cont => "cont",
            FaultAction::Clear => "clear",
            FaultAction::Hog => "hog",
            other => rolland_messages::fault_kind_name(other.topic_kind().unwrap_or(0)),
        }
    }
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    pub t: f64,
    pub action: FaultAction,
    #[serde(default)]
    pub process: Option<String>,
    /// The topic of a topic fault (published by `process`).
    #[serde(default)]
    pub topic: Option<String>,
    #[serde(default = "one")]
    pub fraction: f64,
    #[serde(default)]
    pub delay_ms: f64,
    /// How far an odometry jump goes, m.
    #[serde(default = "half")]
    pub magnitude_m: f64,
    /// How long a topic fault or hog lasts, s.
    #[serde(default)]
    pub duration_s: Option<f64>,
}

impl FaultAction {
    pub const ALL: [FaultAction; 17] = [
        FaultAction::Kill,
        FaultAction::Stop,
        FaultAction::Cont,
        FaultAction::Clear,
        FaultAction::Hog,
        FaultAction::Drop,
        FaultAction::Duplicate,
        FaultAction::Delay,
        FaultAction::NonFinite,
        FaultAction::Frozen,
        FaultAction::OdomJump,
        FaultAction::StalledClock,
        FaultAction::CorruptBytes,
        FaultAction::DropFrame,
        FaultAction::Unplug,
        FaultAction::HeartbeatLost,
        FaultAction::BusOff,
    ];

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }
}

impl FaultSpec {
    /// A fault of `action` on `process` with the defaults of a scenario entry.
    pub fn new(t: f64, action: FaultAction, process: Option<&str>) -> Self {
        Self {
            t,
            action,
            process: process.map(String::from),
            topic: None,
            fraction: 1.0,
            delay_ms: 0.0,
            magnitude_m: 0.5,
            duration_s: None,
        }
    }

    /// Checks the fields that go with the action; the failing field and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        let bad = |f: &str, m: String| Err((f.to_string(), m));
        if self.action != FaultAction::Clear && self.process.is_none() {
            return bad("process", "this fault needs a process".into());
        }
        if self.duration_s.is_some_and(|d| !(d > 0.0 && d <= 86_400.0)) {
            return bad("duration_s", "must be within (0, 86400] s".into());
        }
        let Some(kind) = self.action.topic_kind() else {
            return Ok(());
        };
        let Some(topic) = &self.topic else {
            return bad("topic", "a topic fault needs the topic".into());
        };
        if let Some(devices) = self
            .action
            .device_fault()
            .then_some(rolland_messages::DEVICE_NAMES)
        {
            if !devices.contains(&topic.as_str()) {
                let known = devices.join(", ");
                return bad(
                    "topic",
                    format!("a device fault names the device: one of {known}"),
                );
            }
            let base_only = matches!(
                self.action,
                FaultAction::HeartbeatLost | FaultAction::BusOff
            );
            if base_only && topic != "base" {
                return bad(
                    "topic",
                    format!("{} is a fault of the base", self.action.name()),
                );
            }
            if !(0.0..=1.0).contains(&self.fraction) {
                return bad("fraction", "must be within 0..=1".into());
            }
            return Ok(());
        }
        let names = &rolland_messages::topics::NAMES;
        if !names.contains(&topic.as_str()) && !topic.ends_with("/heartbeat") {
            return bad(
                "topic",
                format!("unknown topic `{topic}`; topics: {}", names.join(", ")),
            );
        }
        let fits = match kind {
            rolland_messages::FAULT_NON_FINITE => CORRUPTIBLE.contains(&topic.as_str()),
            rolland_messages::FAULT_ODOM_JUMP => topic == "odom",
            _ => true,
        };
        if !fits {
            return bad(
                "topic",
                format!("`{}` does not apply to `{topic}`", self.action.name()),
            );
        }
        if !(0.0..=1.0).contains(&self.fraction) {
            return bad("fraction", "must be within 0..=1".into());
        }
        if !(0.0..=60_000.0).contains(&self.delay_ms) {
            return bad("delay_ms", "must be within 0..=60000 ms".into());
        }
        if !(-100.0..=100.0).contains(&self.magnitude_m) {
            return bad("magnitude_m", "must be within ±100 m".into());
        }
        Ok(())
    }
}

const POSE_REACH: &str = "x, y must be within ±10000 m, θ within ±100 rad";

/// A pose a world can hold: finite, x and y within 10 km, θ within ±100 rad.
fn pose_in_reach(p: &[f64; 3]) -> bool {
    p[0].abs() <= 10_000.0 && p[1].abs() <= 10_000.0 && p[2].abs() <= 100.0
}

fn one() -> f64 {
    1.0
}
fn half() -> f64 {
    0.5
}

/// Topics a sensor or command fault can corrupt, and the odometry a jump needs.
const CORRUPTIBLE: [&str; 8] = [
    "laser/front",
    "laser/rear",
    "odom",
    "imu/head",
    "joystick/hand",
    "cmd/user",
    "cmd/desired",
    "cmd/safe",
];

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: Option<String>,
    duration_s: f64,
    #[serde(default)]
    seed: u64,
    world: WorldSpec,
    start: StartSpec,
    #[serde(default)]
    user: Option<toml::Value>,
    #[serde(default)]
    head: Vec<HeadPose>,
    #[serde(default)]
    goal: Vec<GoalSpec>,
    #[serde(default)]
    goto: Vec<GotoSpec>,
    #[serde(default)]
    tour: Option<TourSpec>,
    #[serde(default)]
    walker: Vec<WalkerSpec>,
    #[serde(default)]
    fault: Vec<FaultSpec>,
}

/// A loaded, validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub path: PathBuf,
    pub name: String,
    pub duration_s: f64,
    pub seed: u64,
    pub world: WorldSpec,
    pub start: [f64; 3],
    pub user: Vec<UserCommand>,
    /// A simulated person in place of the script.
    pub person: Option<PersonSpec>,
    pub head: Vec<HeadPose>,
    pub goals: Vec<GoalSpec>,
    pub gotos: Vec<GotoSpec>,
    pub tour: Option<TourSpec>,
    /// People walking (the simulator's moving obstacles).
    pub walkers: Vec<WalkerSpec>,
    pub faults: Vec<FaultSpec>,
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let p = path.display().to_string();
        let f: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: p.clone(),
            message: e.to_string(),
        })?;
        let bad = |field: String, message: &str| ScenarioError::Invalid {
            path: p.clone(),
            field,
            message: message.into(),
        };
        if !(f.duration_s.is_finite() && f.duration_s > 0.0 && f.duration_s <= 86_400.0) {
            return Err(bad("duration_s".into(), "must be in (0, 86400] s"));
        }
        let w = &f.world;
        let given = [
            w.builtin.is_some(),
            w.map.is_some(),
            w.door.is_some(),
            w.clutter.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(bad(
                "world".into(),
                "give exactly one of `builtin`, `map`, `door` or `clutter`",
            ));
        }
        if let Some(b) = &w.builtin {
            if !BUILTIN_WORLDS.contains(&b.as_str()) {
                return Err(bad(
                    "world.builtin".into(),
                    &format!(
                        "unknown world `{b}`; built-ins: {}",
                        BUILTIN_WORLDS.join(", ")
                    ),
                ));
            }
        }
        if let Some(Err((field, m))) = w.door.map(|d| d.check()) {
            return Err(bad(format!("world.door.{field}"), &m));
        }
        if let Some(Err((field, m))) = w.clutter.map(|c| c.check()) {
            return Err(bad(format!("world.clutter.{field}"), &m));
        }
        if !pose_in_reach(&f.start.pose) {
            return Err(bad("start.pose".into(), POSE_REACH));
        }
        let (user, person) = parse_user(f.user).map_err(|(field, m)| bad(field, &m))?;
        let check_times = |times: Vec<f64>, table: &str| -> Result<(), ScenarioError> {
            let mut last = -1.0;
            for (i, t) in times.into_iter().enumerate() {
                if !(0.0..=86_400.0).contains(&t) {
                    return Err(bad(format!("{table}[{i}].t"), "must be within 0..=86400 s"));
                }
                if t < last {
                    return Err(bad(format!("{table}[{i}].t"), "times must not decrease"));
                }
                last = t;
            }
            Ok(())
        };
        check_times(user.iter().map(|u| u.t).collect(), "user")?;
        check_times(f.head.iter().map(|u| u.t).collect(), "head")?;
        check_times(f.goal.iter().map(|u| u.t).collect(), "goal")?;
        check_times(f.goto.iter().map(|u| u.t).collect(), "goto")?;
        for (i, g) in f.goto.iter().enumerate() {
            match (&g.description, g.place.trim().is_empty()) {
                (None, true) => {
                    return Err(bad(format!("goto[{i}].place"), "must name a place"));
                }
                (Some(_), false) => {
                    let why = "a place or a description, not both";
                    return Err(bad(format!("goto[{i}].description"), why));
                }
                (Some(d), true) if d.trim().is_empty() => {
                    return Err(bad(
                        format!("goto[{i}].description"),
                        "must describe a route",
                    ));
                }
                _ => {}
            }
        }
        if let Some(tour) = &f.tour {
            if !(0.0..=86_400.0).contains(&tour.t) {
                return Err(bad("tour.t".into(), "must be within 0..=86400 s"));
            }
            if tour.places.is_empty() || tour.places.iter().any(|p| p.trim().is_empty()) {
                return Err(bad("tour.places".into(), "must name one place or more"));
            }
            if !(1..=1000).contains(&tour.laps) {
                return Err(bad("tour.laps".into(), "must be within 1..=1000"));
            }
        }
        for (i, w) in f.walker.iter().enumerate() {
            w.check()
                .map_err(|(name, message)| bad(format!("walker[{i}].{name}"), &message))?;
        }
        check_times(f.fault.iter().map(|u| u.t).collect(), "fault")?;
        for (i, u) in user.iter().enumerate() {
            // Non-finite user commands are allowed on purpose: tests feed them to safety.
            if u.v.abs() > 100.0 || u.omega.abs() > 100.0 {
                return Err(bad(
                    format!("user[{i}]"),
                    "v and omega must be within ±100 (NaN is allowed for fault tests)",
                ));
            }
        }
        for (i, h) in f.head.iter().enumerate() {
            if ![h.roll, h.pitch, h.yaw].iter().all(|v| v.abs() <= 3.2) {
                return Err(bad(format!("head[{i}]"), "angles must be within ±3.2 rad"));
            }
        }
        for (i, g) in f.goal.iter().enumerate() {
            if !pose_in_reach(&g.pose) {
                return Err(bad(format!("goal[{i}].pose"), POSE_REACH));
            }
            if !(g.speed.is_finite() && (0.0..=1.5).contains(&g.speed)) {
                return Err(bad(
                    format!("goal[{i}].speed"),
                    "must be within 0..=1.5 m/s",
                ));
            }
        }
        for (i, fl) in f.fault.iter().enumerate() {
            fl.check()
                .map_err(|(name, message)| bad(format!("fault[{i}].{name}"), &message))?;
        }
        Ok(Self {
            path: path.to_path_buf(),
            name: f.name.unwrap_or_else(|| {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            duration_s: f.duration_s,
            seed: f.seed,
            world: f.world,
            start: f.start.pose,
            user,
            person,
            head: f.head,
            goals: f.goal,
            gotos: f.goto,
            tour: f.tour,
            walkers: f.walker,
            faults: f.fault,
        })
    }

    /// Checks faults name processes of the deployment.
    pub fn check_processes(&self, known: &[&str]) -> Result<(), ScenarioError> {
        for (i, fl) in self.faults.iter().enumerate() {
            if let Some(p) = &fl.process {
                let signal = matches!(
                    fl.action,
                    FaultAction::Kill | FaultAction::Stop | FaultAction::Cont
                );
                let known_here = known.contains(&p.as_str()) || p == "supervisor" && signal;
                if !known_here {
                    return Err(ScenarioError::Invalid {
                        path: self.path.display().to_string(),
                        field: format!("fault[{i}].process"),
                        message: format!(
                            "no process `{p}` in the deployment (has: {})",
                            known.join(", ")
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// The annotation file the scenario names, relative to its own folder.
    pub fn annotations_path(&self) -> Option<PathBuf> {
        let a = Path::new(self.world.annotations.as_ref()?);
        Some(match a.is_absolute() {
            true => a.to_path_buf(),
            false => self.path.parent().unwrap_or(Path::new(".")).join(a),
        })
    }

    /// Loads the world and checks the chair starts free in it.
    pub fn load_world(&self, footprint: &Footprint) -> Result<OccupancyMap, ScenarioError> {
        let p = self.path.display().to_string();
        let w = &self.world;
        let world = match (&w.builtin, &w.map, &w.door, &w.clutter) {
            (Some(b), ..) => builtin_world(b).ok_or_else(|| ScenarioError::Invalid {
                path: p.clone(),
                field: "world.builtin".into(),
                message: format!("unknown world `{b}`"),
            })?,
            (None, Some(m), ..) => {
                let mp = Path::new(m);
                let mp = if mp.is_absolute() {
                    mp.to_path_buf()
                } else {
                    self.path.parent().unwrap_or(Path::new(".")).join(mp)
                };
                load_ros_map(&mp).map_err(|e| ScenarioError::Invalid {
                    path: p.clone(),
                    field: "world.map".into(),
                    message: e.to_string(),
                })?
            }
            (None, None, Some(d), _) => d.map(),
            (None, None, None, Some(c)) => c.map(),
            (None, None, None, None) => {
                return Err(ScenarioError::Invalid {
                    path: p,
                    field: "world".into(),
                    message: "no world".into(),
                })
            }
        };
        let [x, y, th] = self.start;
        if !world.pose_is_free(footprint, x, y, th) {
            return Err(ScenarioError::Invalid {
                path: p,
                field: "start.pose".into(),
                message: format!("the chair at ({x}, {y}, {th}) overlaps an obstacle of the world"),
            });
        }
        for (i, w) in self.walkers.iter().enumerate() {
            if let Some(at) = walker_through_walls(&world, w) {
                return Err(ScenarioError::Invalid {
                    path: p,
                    field: format!("walker[{i}].path"),
                    message: format!(
                        "the person walks into an obstacle of the world at ({:.2}, {:.2})",
                        at[0], at[1]
                    ),
                });
            }
        }
        Ok(world)
    }

    /// The scripted user's request at `t` seconds into the run.
    pub fn user_command_at(&self, t: f64) -> (f64, f64) {
        self.user
            .iter()
            .take_while(|u| u.t <= t)
            .last()
            .map(|u| (u.v, u.omega))
            .unwrap_or((0.0, 0.0))
    }

    pub fn head_at(&self, t: f64) -> (f64, f64, f64) {
        self.head
            .iter()
            .take_while(|h| h.t <= t)
            .last()
            .map(|h| (h.roll, h.pitch, h.yaw))
            .unwrap_or((0.0, 0.0, 0.0))
    }
}

/// Where, if anywhere, a walker's path (sampled every 5 cm) brings its circle onto an
/// obstacle.
fn walker_through_walls(world: &OccupancyMap, w: &WalkerSpec) -> Option<[f64; 2]> {
    w.path.windows(2).find_map(|seg| {
        let (a, b) = (seg[0], seg[1]);
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.05).ceil().max(1.0) as usize;
        (0..=n)
            .map(|k| {
                let f = k as f64 / n as f64;
                [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
            })
            .find(|p| world.distance_at(p[0], p[1]) - world.resolution * 0.5 < w.radius)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: &str = r#"
duration_s = 10
seed = 3
[world]
builtin = "office"
[start]
pose = [1.5, 6.0, 0.0]
[[user]]
t = 1.0
v = 0.5
omega = 0.0
[[user]]
t = 4.0
v = 0.0
omega = 0.2
[[fault]]
t = 2.0
action = "kill"
process = "safety"
"#;

    #[test]
    fn user_script_is_piecewise_constant() {
        let s = Scenario::parse(S, Path::new("s.toml")).unwrap();
        assert_eq!(s.user_command_at(0.5), (0.0, 0.0));
        assert_eq!(s.user_command_at(1.0), (0.5, 0.0));
        assert_eq!(s.user_command_at(9.0), (0.0, 0.2));
        let fp = Footprint::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.0125,
        );
        s.load_world(&fp).unwrap();
    }

    #[test]
    fn a_simulated_person_replaces_the_script() {
        let head = "duration_s = 10\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.5, 6, 0]\n\
                    [user]\nmodel = \"head\"\nparticipant = \"untrained\"\nseed = 4\n\
                    course = [[1.5, 6], [8, 6]]\n";
        let s = Scenario::parse(head, Path::new("p.toml")).unwrap();
        let p = s.person.as_ref().expect("a person");
        assert_eq!(
            (p.model, p.participant, p.seed),
            (PersonModel::Head, Participant::Untrained, Some(4))
        );
        assert!(s.user.is_empty());
        for (bad, field) in [
            ("course = [[1.5, 6], [8, 6]]", "course = [[1.5, 6]]"),
            ("model = \"head\"", "model = \"feet\""),
            (
                "course = [[1.5, 6], [8, 6]]",
                "course = [[1.5, 6], [8e9, 6]]",
            ),
        ]
        .map(|(from, to)| (head.replace(from, to), from))
        {
            let e = Scenario::parse(&bad, Path::new("p.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("p.toml") && e.contains("user"), "{field}: {e}");
        }
    }

    #[test]
    fn a_walker_is_checked_field_by_field_and_against_the_walls() {
        let fp = Footprint::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.0125,
        );
        let with =
            |w: &str| Scenario::parse(&format!("{S}\n[[walker]]\n{w}\n"), Path::new("s.toml"));
        let e = with("path = [[2.0, 5.5]]").unwrap_err().to_string();
        assert!(
            e.contains("walker[0].path") && e.contains("two points"),
            "{e}"
        );
        let e = with("path = [[2.0, 5.5], [9.0, 5.5]]\nspeed = 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("walker[0].speed"), "{e}");
        // Across the corridor's south wall into a room: refused with where it hits.
        let s = with("path = [[2.0, 5.5], [2.0, 3.0]]").unwrap();
        let e = s.load_world(&fp).unwrap_err().to_string();
        assert!(
            e.contains("walker[0].path") && e.contains("(2.00, 5.2"),
            "{e}"
        );
        // Negative control: along the corridor it is accepted.
        let s = with("path = [[2.0, 5.5], [9.0, 5.5]]").unwrap();
        assert!(s.load_world(&fp).is_ok());
        assert_eq!(s.walkers[0].speed, 1.0);
    }

    #[test]
    fn a_goto_names_a_place_or_describes_a_route_not_both() {
        let with = |goto: &str| {
            Scenario::parse(
                &format!("{S}[[goto]]\nt = 1.0\n{goto}\n"),
                Path::new("s.toml"),
            )
        };
        let s = with("description = \"take the second door on the left\"").unwrap();
        assert_eq!(
            s.gotos[0].description.as_deref(),
            Some("take the second door on the left")
        );
        assert!(with("place = \"kitchen\"").is_ok());
        let e = with("place = \"kitchen\"\ndescription = \"turn left\"")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("goto[0].description") && e.contains("not both"),
            "{e}"
        );
        let e = with("description = \"  \"").unwrap_err().to_string();
        assert!(e.contains("goto[0].description"), "{e}");
        let e = with("").unwrap_err().to_string();
        assert!(e.contains("goto[0].place"), "{e}");
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let e = Scenario::parse(&S.replace("t = 4.0", "t = 0.5"), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.toml") && e.contains("user[1].t"), "{e}");
        let e = Scenario::parse(&S.replace("\"office\"", "\"moon\""), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("world.builtin") && e.contains("moon"), "{e}");
        let e = Scenario::parse(
            &S.replace("action = \"kill\"", "action = \"explode\""),
            Path::new("s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("s.toml") && e.contains("explode"), "{e}");
        let s = Scenario::parse(
            &S.replace("[1.5, 6.0, 0.0]", "[0.0, 0.0, 0.0]"),
            Path::new("s.toml"),
        )
        .unwrap();
        let fp = Footprint::new(
            &rolland_chair::ChairConfig::rolland3().geometry.footprint,
            0.0125,
        );
        let e = s.load_world(&fp).unwrap_err().to_string();
        assert!(e.contains("start.pose"), "{e}");
        let e = Scenario::parse(S, Path::new("s.toml"))
            .unwrap()
            .check_processes(&["sim"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("fault[0].process") && e.contains("safety"),
            "{e}"
        );
    }

    #[test]
    fn the_base_faults_name_the_base() {
        let mut f = FaultSpec::new(1.0, FaultAction::BusOff, Some("sim"));
        f.topic = Some("laser-front".into());
        let (field, why) = f.check().unwrap_err();
        assert!(field == "topic" && why.contains("bus_off"), "{why}");
        f.topic = Some("base".into());
        assert_eq!(f.check(), Ok(()));
        let lost = FaultAction::from_name("heartbeat_lost");
        assert_eq!(lost, Some(FaultAction::HeartbeatLost));
    }
}
