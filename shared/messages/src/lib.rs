//! Every payload exchanged between Rolland processes, with its service name (DESIGN.md §3).
//!
//! Payloads are `#[repr(C)]`, fixed-size, plain numbers only (no heap, no pointers, no `Drop`)
//! so iceoryx2 can hand them between processes without copying. Each type carries an explicit
//! iceoryx2 type name that includes [`SCHEMA_VERSION`]: two processes built from different
//! schema versions refuse to connect instead of misreading each other's bytes.
//!
//! All payloads are valid when zero-filled ([`Zeroable`]), which lets large ones (the grids) be
//! written in place into a loaned sample instead of being built on the stack.

use core::marker::PhantomData;
use iceoryx2::prelude::ZeroCopySend;

/// Bumped whenever any payload's layout changes; part of every iceoryx2 type name.
pub const SCHEMA_VERSION: u32 = 2;

/// Beams of one laser scan: Siemens LS4, 190° at 0.36° (thesis A.1 §3).
pub const MAX_BEAMS: usize = 528;
/// Evidence/distance grid side in cells: 300 × 300 cells of 2.5 cm = 7.5 m × 7.5 m (A.1 §4).
pub const GRID_SIDE: usize = 300;
pub const GRID_CELLS: usize = GRID_SIDE * GRID_SIDE;
pub const GRID_RESOLUTION_M: f32 = 0.025;
/// Poses of one trajectory.
pub const MAX_TRAJECTORY_POINTS: usize = 256;
pub const MAX_GRAPH_NODES: usize = 256;
pub const MAX_GRAPH_EDGES: usize = 512;
pub const MAX_ROUTES: usize = 16;
/// Places along one offered route, the chair's position first.
pub const MAX_ROUTE_POINTS: usize = 16;
/// Processes a supervisor can watch.
pub const MAX_PROCESSES: usize = 16;
/// Bytes of a fixed-size name (process names, route names).
pub const NAME_LEN: usize = 24;

/// Marker for payloads whose all-zero bit pattern is a valid value.
///
/// # Safety
/// Implement only for `#[repr(C)]` types made of integers, floats and arrays of them.
pub unsafe trait Zeroable: Sized {
    fn zeroed() -> Self {
        // SAFETY: guaranteed by the implementor.
        unsafe { core::mem::zeroed() }
    }

    /// A zero-filled value built on the heap: a grid by value would be a 90 KB (or larger)
    /// stack temporary.
    fn boxed() -> Box<Self> {
        let layout = std::alloc::Layout::new::<Self>();
        // SAFETY: all-zero is a valid value (guaranteed by the implementor) and the layout is
        // Self's own.
        unsafe {
            let p = std::alloc::alloc_zeroed(layout) as *mut Self;
            if p.is_null() {
                std::alloc::handle_alloc_error(layout);
            }
            Box::from_raw(p)
        }
    }
}

/// Common header of every payload.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.Header")]
pub struct Header {
    /// Per-publisher counter, starting at 1 (0 = never published).
    pub seq: u64,
    /// CLOCK_MONOTONIC time the data refers to (acquisition time for sensors).
    pub stamp_ns: u64,
    /// Oldest sensor stamp among the fresh inputs that produced this message; for sensor data
    /// it equals `stamp_ns`. Lets the latency tools measure sensor-to-motor latency.
    pub origin_ns: u64,
}

/// Access to the header every payload starts with.
pub trait Message: Zeroable + ZeroCopySend + core::fmt::Debug + 'static {
    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
    /// Corrupts the payload as fault `kind` (`FAULT_NON_FINITE`, `FAULT_ODOM_JUMP`) does to
    /// this message type; false if the kind means nothing for it.
    fn corrupt(&mut self, kind: u32, magnitude: f64) -> bool {
        let _ = (kind, magnitude);
        false
    }
}

macro_rules! message {
    ($($t:ty),* $(,)?) => {$(
        unsafe impl Zeroable for $t {}
        impl Message for $t {
            fn header(&self) -> &Header { &self.header }
            fn header_mut(&mut self) -> &mut Header { &mut self.header }
        }
    )*};
}

/// Messages a sensor or a command fault can corrupt.
macro_rules! corruptible_message {
    ($($t:ty => $corrupt:expr),* $(,)?) => {$(
        unsafe impl Zeroable for $t {}
        impl Message for $t {
            fn header(&self) -> &Header { &self.header }
            fn header_mut(&mut self) -> &mut Header { &mut self.header }
            fn corrupt(&mut self, kind: u32, magnitude: f64) -> bool {
                let f: fn(&mut $t, u32, f64) -> bool = $corrupt;
                f(self, kind, magnitude)
            }
        }
    )*};
}

/// A planar pose in metres and radians.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.Pose2")]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose2 {
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// `self ⊕ p`: `p`, given in the frame this pose places, in the outer frame (a pose in
    /// the odometry frame put on the map by the map ← odometry correction `self`).
    pub fn compose(&self, p: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * p.x - s * p.y,
            self.y + s * p.x + c * p.y,
            wrap_angle(self.theta + p.theta),
        )
    }

    /// `self⁻¹ ⊕ p`: the inverse of [`Pose2::compose`] (a pose on the map in the odometry
    /// frame).
    pub fn inverse_compose(&self, p: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        let (dx, dy) = (p.x - self.x, p.y - self.y);
        Pose2::new(
            c * dx + s * dy,
            -s * dx + c * dy,
            wrap_angle(p.theta - self.theta),
        )
    }
}

/// An angle in (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let d = a.rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// A fixed-size, NUL-padded UTF-8 string type: `new` truncates at a character boundary to
/// fit, `as_str` reads it back.
macro_rules! fixed_text {
    ($(#[$doc:meta])* $name:ident, $len:expr, $type_name:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, ZeroCopySend)]
        #[repr(C)]
        #[type_name($type_name)]
        pub struct $name {
            pub bytes: [u8; $len],
        }

        impl $name {
            /// Truncates at a character boundary to fit.
            pub fn new(s: &str) -> Self {
                let mut bytes = [0u8; $len];
                let mut end = s.len().min($len);
                while !s.is_char_boundary(end) {
                    end -= 1;
                }
                bytes[..end].copy_from_slice(&s.as_bytes()[..end]);
                Self { bytes }
            }
            pub fn as_str(&self) -> &str {
                let end = self.bytes.iter().position(|&b| b == 0).unwrap_or($len);
                core::str::from_utf8(&self.bytes[..end]).unwrap_or("?")
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self { bytes: [0; $len] }
            }
        }

        impl core::fmt::Debug for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "{:?}", self.as_str())
            }
        }
    };
}

fixed_text!(
    /// A fixed-size, NUL-padded UTF-8 name.
    Name,
    NAME_LEN,
    "rolland.v2.Name"
);

/// Bytes of a [`Text`]: a route description, or why one led nowhere.
pub const TEXT_LEN: usize = 240;

fixed_text!(
    /// A fixed-size, NUL-padded UTF-8 sentence (a route description, a reason).
    Text,
    TEXT_LEN,
    "rolland.v2.Text"
);

/// Which scanner a scan comes from.
pub const SCANNER_FRONT: u32 = 0;
pub const SCANNER_REAR: u32 = 1;

/// One laser scan (`laser/front`, `laser/rear`); ranges in the scanner's frame, beam `i` at
/// `angle_min + i * angle_increment`. A beam with no echo reads `range_max`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.LaserScan")]
pub struct LaserScan {
    pub header: Header,
    pub scanner: u32,
    pub beam_count: u32,
    pub angle_min: f32,
    pub angle_increment: f32,
    pub range_max: f32,
    pub _pad: u32,
    pub ranges: [f32; MAX_BEAMS],
}

/// Wheel odometry (`odom`): pose in the `odom` frame, measured speeds.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.Odometry")]
pub struct Odometry {
    pub header: Header,
    pub pose: Pose2,
    pub v: f64,
    pub omega: f64,
    /// Bit set of `BASE_*` flags.
    pub flags: u32,
    pub _pad: u32,
    /// Stamp of the `cmd/safe` the wheels are executing (0: none, the base brakes on its own):
    /// the last link of the latency chain, sensor to wheels.
    pub cmd_stamp_ns: u64,
}

/// The base is braking on its own (stale `cmd/safe` or supervisor stop).
pub const BASE_WATCHDOG_BRAKING: u32 = 1 << 0;
pub const BASE_SUPERVISOR_STOP: u32 = 1 << 1;
/// The base's drives are not enabled, or one has faulted (the base driver stops them).
pub const BASE_DRIVES_DOWN: u32 = 1 << 2;

/// Head orientation tracker reading (`imu/head`), Euler angles in radians.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.HeadOrientation")]
pub struct HeadOrientation {
    pub header: Header,
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
}

/// Hand joystick reading (`joystick/hand`): deflections in [−1, 1], forward and to the left.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.HandJoystick")]
pub struct HandJoystick {
    pub header: Header,
    pub forward: f64,
    pub left: f64,
}

/// What the user interface shows the user (`hmi/status`): the interface in use, what it is
/// doing and why the chair does not move, if it does not.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.HmiStatus")]
pub struct HmiStatus {
    pub header: Header,
    /// `INPUT_*`.
    pub input: u32,
    /// `HMI_*`.
    pub state: u32,
    /// While calibrating: the posture asked, 1..=4 (pitch forward, back, roll left, right).
    pub calibration_phase: u32,
    /// Why the calibration before was refused: 0 it was not, 1 pitch range, 2 roll range.
    pub calibration_refused: u32,
    /// `TRACKER_*` of a faulty head tracker; 0 healthy.
    pub tracker_fault: u32,
    pub _pad: u32,
    /// Share of the posture's time passed.
    pub calibration_progress: f64,
    /// The request published on `cmd/user`.
    pub v: f64,
    pub omega: f64,
    /// The qualitative head joystick: where the gaze meets the floor (odometry frame; NaN:
    /// nowhere it could go), the share of the dwell done, and the newest goal sent (0: none).
    pub gaze_x: f64,
    pub gaze_y: f64,
    pub dwell: f64,
    pub goal_id: u32,
    /// 1 while that goal is active (not withdrawn by a stop or a fault).
    pub goal_active: u32,
    /// The newest directional command by head gesture (`DIRECTION_*`, 0: none yet) and how
    /// many were given (a new one raises it), for the route graph's Alg. 4.
    pub direction: u32,
    pub directions: u32,
    /// Choosing a route (`choice` input): the highlighted route and the one driven (empty:
    /// none), and why the newest command did nothing or what ended the route (`NOTE_*` of
    /// `rolland_hmi::choice`).
    pub highlighted: Name,
    pub chosen: Name,
    pub choice_note: u32,
    /// The newest command the user gave (`CHOICE_*`) and how many so far.
    pub choice_command: u32,
    pub choice_commands: u32,
    /// The BCI's newest command as received (`BCI_*`).
    pub bci_command: u32,
    /// Naming the chair's place on the spot (`HMI_REQUEST_NAME_HERE`): `NAMING_*` of the
    /// newest request, how many were answered (a new answer raises it), the name, and where
    /// it was put or why not.
    pub naming: u32,
    pub namings: u32,
    pub named: Name,
    pub naming_note: Text,
    /// The naming menu's highlighted name while it is open (empty: closed).
    pub menu: Name,
    /// Per route of the newest `hmi/routes` set, in its order: the named place (or room,
    /// region) its target is at on the floor plan; empty where none.
    pub route_places: [Name; MAX_ROUTES],
}

/// The newest naming request named the place.
pub const NAMING_NAMED: u32 = 1;
/// … was refused (`naming_note` says why).
pub const NAMING_REFUSED: u32 = 2;

pub const CHOICE_PREVIOUS: u32 = 1;
pub const CHOICE_NEXT: u32 = 2;
pub const CHOICE_CONFIRM: u32 = 3;
pub const CHOICE_CANCEL: u32 = 4;
pub const CHOICE_AHEAD: u32 = 5;
pub const CHOICE_LEFT: u32 = 6;
pub const CHOICE_RIGHT: u32 = 7;
pub const CHOICE_TURN_AROUND: u32 = 8;

/// One block's decision of the brain-computer interface (`hmi/bci`): the command whose
/// stimulation frequency the EEG follows, or none.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.BciCommand")]
pub struct BciCommand {
    pub header: Header,
    /// `BCI_*`.
    pub command: u32,
    /// The stimulation frequency detected, Hz (0: none).
    pub frequency_hz: f32,
    /// The winning test statistic and the threshold it had to pass.
    pub statistic: f64,
    pub threshold: f64,
    /// Blocks decided since the detector started.
    pub block: u64,
}

/// A device driver's state (`DeviceStatus::state`).
pub const DEVICE_ABSENT: u32 = 0;
/// Opened; the start-up handshake under way.
pub const DEVICE_STARTING: u32 = 1;
/// Handing out data.
pub const DEVICE_STREAMING: u32 = 2;
/// Stopped after a fault, starting over.
pub const DEVICE_RECOVERING: u32 = 3;

/// A device driver's state and fault counts since it started (`laser/front/device`, …), once a
/// second and whenever its state changes: what the fault matrix and a technician read.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.DeviceStatus")]
pub struct DeviceStatus {
    pub header: Header,
    /// `DEVICE_*`.
    pub state: u32,
    /// Times the device was opened, and times it went away (unplugged, failed).
    pub opens: u32,
    pub lost: u32,
    /// Frames that did not parse (checksum, garbage, cut off).
    pub broken: u32,
    /// Answers that refused a command.
    pub refused: u32,
    /// Answers that did not come, and silences while streaming.
    pub timeouts: u32,
    /// Times the start-up handshake began again.
    pub restarts: u32,
    pub _pad: u32,
    /// Good data frames read, and messages published from them.
    pub frames: u64,
    pub published: u64,
    /// The device clock's drift against CLOCK_MONOTONIC, ppm (NaN until known), and the least
    /// latency from the device's stamp to the frame's arrival, ns.
    pub drift_ppm: f64,
    pub latency_ns: u64,
}

/// Channels an EEG window carries at most.
pub const MAX_EEG_CHANNELS: usize = 8;
/// Samples per channel an EEG window carries: 2 s at 256 Hz, so a reader that missed a few
/// windows still finds every sample of its next block.
pub const EEG_WINDOW_SAMPLES: usize = 512;

/// The newest samples of the EEG amplifier (`eeg/window`): `samples[..count]` by time, oldest
/// first, interleaved by channel (`samples[i * MAX_EEG_CHANNELS + c]`), µV. A reader takes only the newest message, so each
/// window repeats the last 2 s: the BCI cuts its blocks out of it by `end_index`.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.EegWindow")]
pub struct EegWindow {
    pub header: Header,
    pub sample_rate_hz: f32,
    /// Channels in use (≤ `MAX_EEG_CHANNELS`).
    pub channels: u32,
    /// Samples in use (≤ `EEG_WINDOW_SAMPLES`), from the start, the newest last.
    pub count: u32,
    /// The amplifier's index of the sample after the newest one.
    pub end_index: u64,
    pub samples: [f32; EEG_WINDOW_SAMPLES * MAX_EEG_CHANNELS],
}

impl Default for EegWindow {
    fn default() -> Self {
        Self {
            header: Header::default(),
            sample_rate_hz: 0.0,
            channels: 0,
            count: 0,
            end_index: 0,
            samples: [0.0; EEG_WINDOW_SAMPLES * MAX_EEG_CHANNELS],
        }
    }
}

/// No stimulation frequency stood out: no command.
pub const BCI_NONE: u32 = 0;
pub const BCI_AHEAD: u32 = 1;
pub const BCI_LEFT: u32 = 2;
pub const BCI_RIGHT: u32 = 3;
pub const BCI_TURN_AROUND: u32 = 4;

/// A request to the user interface (`hmi/request`) from the display or a carer's button
/// (`rolland calibrate`, the `c` key of `rolland drive`).
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.HmiRequest")]
pub struct HmiRequest {
    pub header: Header,
    /// `HMI_REQUEST_*`.
    pub request: u32,
    pub _pad: u32,
    /// `HMI_REQUEST_GOTO`: the place (or room, region) to drive to, by its annotated name;
    /// `HMI_REQUEST_NAME_HERE`: the name to give the chair's place.
    pub place: Name,
    /// `HMI_REQUEST_DESCRIBE`: the route description ("leave the room, turn left, …").
    pub text: Text,
}

/// Calibrate the head joystick again (the chair stands until it is done and the head rests).
pub const HMI_REQUEST_CALIBRATE: u32 = 1;
/// Drive to the place named in `place` (`rolland goto`).
pub const HMI_REQUEST_GOTO: u32 = 2;
/// Cancel the journey to a place: the chair stops.
pub const HMI_REQUEST_CANCEL: u32 = 3;
/// Drive where the route description in `text` leads (`rolland describe`).
pub const HMI_REQUEST_DESCRIBE: u32 = 4;
/// Name the place where the chair stands `place`, in the floor plan's annotation file
/// (`rolland annotate`); answered on `hmi/status`.
pub const HMI_REQUEST_NAME_HERE: u32 = 5;

/// Where the odometry frame lies on the floor plan (`map/correction`), from the localiser.
/// A pose `p` in the odometry frame is `correction ⊕ p` on the map; `pose` is the chair's.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.MapCorrection")]
pub struct MapCorrection {
    pub header: Header,
    pub correction: Pose2,
    pub pose: Pose2,
    /// The particles' spread: standard deviation of position (m) and heading (rad).
    pub spread_m: f64,
    pub spread_theta: f64,
    /// How well the scans fit the map at `pose`: the beams' mean score, 0..1.
    pub fit: f64,
    pub particles: u32,
    /// `LOC_*`.
    pub status: u32,
}

/// Particles spread around the initial pose (or the whole floor) have not yet come together.
pub const LOC_INITIALISING: u32 = 1;
pub const LOC_TRACKING: u32 = 2;
/// The scans have not fitted the map for a while, or the belief is spread over the floor:
/// `pose` is not to be driven by.
pub const LOC_LOST: u32 = 3;

/// Doors a `map/doors` list holds at most.
pub const MAX_DOORS: usize = 64;

/// A door found in the scans (thesis A.1 §6.3), on the map.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.FoundDoor")]
pub struct FoundDoor {
    pub x: f64,
    pub y: f64,
    pub width_m: f64,
    /// Pairs of scans it was seen in.
    pub sightings: u32,
    /// The annotated door it is (its index + 1); 0: a door the floor plan does not have.
    pub annotated: u32,
}

/// The doors found so far while driving (`map/doors`), from the localiser.
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.DoorList")]
pub struct DoorList {
    pub header: Header,
    pub count: u32,
    pub _pad: u32,
    pub doors: [FoundDoor; MAX_DOORS],
}

/// The journey to a named place (`nav/route`), from the user interface that asked for it.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.RouteStatus")]
pub struct RouteStatus {
    pub header: Header,
    /// `ROUTE_*`.
    pub state: u32,
    /// Which target of the chain is handed to planning (0-based), of how many.
    pub target: u32,
    pub targets: u32,
    /// Routes found again after a blocked segment.
    pub replans: u32,
    /// Counts the journeys asked for (a new request raises it; 0: none yet).
    pub journey: u32,
    pub _pad: u32,
    /// The place asked for (a description's: the room, region or place its target is in).
    pub place: Name,
    /// Along the route still to go, m.
    pub remaining_m: f64,
    /// `ROUTE_NOT_UNDERSTOOD`: why (the phrase that failed); a description's target otherwise.
    pub note: Text,
}

pub const ROUTE_IDLE: u32 = 0;
pub const ROUTE_DRIVING: u32 = 1;
pub const ROUTE_ARRIVED: u32 = 2;
/// No place, room or region has the name asked for.
pub const ROUTE_UNKNOWN_PLACE: u32 = 3;
/// The place is known but no route leads there (or the chair is not on the route graph).
pub const ROUTE_UNREACHABLE: u32 = 4;
/// The chair does not know where it is on the map (localisation lost or silent): it waits.
pub const ROUTE_NOT_LOCALISED: u32 = 5;
/// Cancelled by the user.
pub const ROUTE_CANCELLED: u32 = 6;
/// A route description was not understood or matched no place (`note` says which phrase).
pub const ROUTE_NOT_UNDERSTOOD: u32 = 7;

pub const DIRECTION_LEFT: u32 = 1;
pub const DIRECTION_FRONT_LEFT: u32 = 2;
pub const DIRECTION_FRONT: u32 = 3;
pub const DIRECTION_FRONT_RIGHT: u32 = 4;
pub const DIRECTION_RIGHT: u32 = 5;

pub const INPUT_SCRIPT: u32 = 0;
pub const INPUT_HEAD_JOYSTICK: u32 = 1;
pub const INPUT_HAND_JOYSTICK: u32 = 2;
pub const INPUT_GAZE: u32 = 3;
/// A route of the offered set, chosen by head gestures or the BCI.
pub const INPUT_CHOICE: u32 = 4;

/// The user's commands go through.
pub const HMI_DRIVING: u32 = 0;
/// The head joystick calibrates; the chair stands.
pub const HMI_CALIBRATING: u32 = 1;
/// The input device is faulty (`tracker_fault` says how); the chair stands.
pub const HMI_INPUT_FAULT: u32 = 2;
/// Calibrated or recovered, waiting for the head to rest in the dead zones.
pub const HMI_REARMING: u32 = 3;

pub const TRACKER_SILENT: u32 = 1;
pub const TRACKER_FROZEN: u32 = 2;
pub const TRACKER_NOT_FINITE: u32 = 3;
pub const TRACKER_OUT_OF_RANGE: u32 = 4;

/// A velocity command (`cmd/user`, `cmd/desired`, `cmd/safe`).
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.VelocityCommand")]
pub struct VelocityCommand {
    pub header: Header,
    /// Translational speed of `base_link`, m/s.
    pub v: f64,
    /// Rotational speed, rad/s, counter-clockwise positive.
    pub omega: f64,
    /// For `cmd/safe`: the `LIMIT_*` bits of what safety changed; 0 elsewhere.
    pub limited_by: u32,
    pub _pad: u32,
}

/// Why safety changed a command (bits of `limited_by`).
pub const LIMIT_SPEED: u32 = 1 << 0;
pub const LIMIT_ACCELERATION: u32 = 1 << 1;
pub const LIMIT_STALE_INPUT: u32 = 1 << 2;
pub const LIMIT_NOT_FINITE: u32 = 1 << 3;
pub const LIMIT_OBSTACLE: u32 = 1 << 4;
pub const LIMIT_SUPERVISOR_STOP: u32 = 1 << 5;

/// Evidence of a cell no scanner has seen (`EvidenceGrid::cells`): the safety layer counts it
/// as an obstacle.
pub const EVIDENCE_UNKNOWN: u8 = 127;
/// Evidence of a cell nothing is known of that is no unseen obstacle: seen once and faded
/// since, under the chair, or beside it at start-up up to a wall along its side — taken as
/// free by the safety layer, as unknown by the route graph.
pub const EVIDENCE_FADED: u8 = 126;
/// Evidence at or above this is an obstacle (`EvidenceGrid::cells`).
pub const EVIDENCE_OCCUPIED: u8 = 128;

/// The evidence grid (`grid/evidence`): 300 × 300 cells, one byte of occupancy evidence each,
/// unknown at [`EVIDENCE_UNKNOWN`], occupied from [`EVIDENCE_OCCUPIED`] up. Cell `(col, row)` covers
/// `[origin_x + col·res, origin_x + (col+1)·res) × [origin_y + row·res, …)` in the odom frame.
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.EvidenceGrid")]
pub struct EvidenceGrid {
    pub header: Header,
    pub origin_x: f64,
    pub origin_y: f64,
    pub resolution: f32,
    pub side: u32,
    pub cells: [u8; GRID_CELLS],
}

/// The distance grid (`grid/distance`): exact Euclidean distance from each cell to the
/// nearest occupied cell of the evidence grid it was computed from (same geometry, same
/// header), in millimetres (saturating at 65.535 m), and the index `row · side + col` of that
/// nearest cell (`NO_CELL` if the grid has none) — the Voronoi graph's generating points.
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.DistanceGrid")]
pub struct DistanceGrid {
    pub header: Header,
    pub origin_x: f64,
    pub origin_y: f64,
    pub resolution: f32,
    pub side: u32,
    pub cells_mm: [u16; GRID_CELLS],
    pub nearest: [u32; GRID_CELLS],
}

impl DistanceGrid {
    /// The distance to the nearest occupied cell at (x, y) in the grid's frame, m; `None` off
    /// the grid.
    pub fn distance_at(&self, x: f64, y: f64) -> Option<f64> {
        let res = self.resolution as f64;
        let side = (self.side as usize).min(GRID_SIDE);
        let col = ((x - self.origin_x) / res).floor();
        let row = ((y - self.origin_y) / res).floor();
        if !(col >= 0.0 && row >= 0.0 && (col as usize) < side && (row as usize) < side) {
            return None;
        }
        Some(self.cells_mm[row as usize * side + col as usize] as f64 * 1e-3)
    }
}

/// `DistanceGrid::nearest` of a grid without occupied cells.
pub const NO_CELL: u32 = u32::MAX;

#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.GraphNode")]
pub struct GraphNode {
    pub x: f32,
    pub y: f32,
    /// Distance to the nearest obstacle, m.
    pub clearance: f32,
    /// Route segments that meet here: 1 ends a line, 3 or more are a junction.
    pub degree: u32,
    /// 1: the place ends a line at the edge of what the grid knows (its edge, unknown cells),
    /// where the way goes on; 0: a junction or a dead end.
    pub frontier: u32,
}

#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.GraphEdge")]
pub struct GraphEdge {
    pub from: u16,
    pub to: u16,
    pub length: f32,
    /// Narrowest clearance along the edge, m.
    pub min_clearance: f32,
}

/// The Voronoi route graph (`graph/voronoi`).
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.VoronoiGraph")]
pub struct VoronoiGraph {
    pub header: Header,
    pub node_count: u32,
    pub edge_count: u32,
    pub nodes: [GraphNode; MAX_GRAPH_NODES],
    pub edges: [GraphEdge; MAX_GRAPH_EDGES],
}

/// A navigation target (`nav/goal`): reach `pose` (position and heading) at `speed` — the
/// thesis's goal state: 0 stops there, more passes through it (one target of several in a row).
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.NavGoal")]
pub struct NavGoal {
    pub header: Header,
    pub pose: Pose2,
    pub goal_id: u32,
    /// 1 = drive to `pose`, 0 = cancel.
    pub active: u32,
    /// Speed to pass the goal with, m/s (0: stop there).
    pub speed: f64,
}

#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.TrajectoryPoint")]
pub struct TrajectoryPoint {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub v: f64,
    pub omega: f64,
}

/// A timed path (`nav/trajectory`): poses with speeds, in the odometry frame. Published every
/// planning cycle; `status == TRAJ_FOLLOW` carries points to drive (`count` > 0), and so does
/// `TRAJ_REACHED` for a goal passed at speed (the run-out along its heading).
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.Trajectory")]
pub struct Trajectory {
    pub header: Header,
    pub goal_id: u32,
    /// `TRAJ_*`.
    pub status: u32,
    pub count: u32,
    /// Planned time of travel, s.
    pub duration_s: f32,
    /// What planning is doing for the goal: `NAV_*`.
    pub activity: u32,
    /// How long the chair has made no progress towards the goal, s (0 while it does).
    pub stalled_s: f32,
    pub points: [TrajectoryPoint; MAX_TRAJECTORY_POINTS],
}

/// No goal (none given, or cancelled): nothing to drive.
pub const TRAJ_IDLE: u32 = 0;
/// Drive along `points`.
pub const TRAJ_FOLLOW: u32 = 1;
/// The goal is reached within the tolerances: stand still (or, passed at speed, follow the
/// run-out until the next goal).
pub const TRAJ_REACHED: u32 = 2;
/// No free curve to the goal: stand still.
pub const TRAJ_NO_PATH: u32 = 3;
/// An input of planning (odometry, distance grid) is missing, stale or invalid: stand still.
pub const TRAJ_INPUT_FAULT: u32 = 4;
/// The way is blocked where the chair stands — ahead and behind — by something new (the
/// safety layer holds it): stand still and try again (`stalled_s` says for how long).
pub const TRAJ_BLOCKED: u32 = 5;

/// Planning has no goal, or the goal needs nothing more.
pub const NAV_NONE: u32 = 0;
/// Following one CBCPP curve to the goal (the thesis's method).
pub const NAV_CURVE: u32 = 1;
/// Following a manoeuvre: segments forwards and backwards where no single curve fits.
pub const NAV_MANOEUVRE: u32 = 2;
/// Backing off along the chair's own way, after it made no progress.
pub const NAV_BACKING_OFF: u32 = 3;

#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.RouteOption")]
pub struct RouteOption {
    /// ICAO word: alfa, bravo, …
    pub name: Name,
    /// The target place (odometry frame), heading along the route's last segment — or, where
    /// the chair would not fit at the route's goal so headed, the nearest heading it fits
    /// (`rolland_routegraph::fit`).
    pub target: Pose2,
    /// Where the chair is driven for it (`rolland_routegraph::route_set::goal_of`): the target,
    /// or short of a frontier, moved along the route to where the chair fits (odometry frame).
    pub goal: Pose2,
    /// Along the route, m.
    pub length: f64,
    pub point_count: u32,
    /// 1: the target is at the grid's edge, where the way goes on (the chair is driven to
    /// short of it: `rolland_routegraph::route_set::goal_of`).
    pub frontier: u32,
    /// The chair's position, then the places passed, the target last (odometry frame).
    pub points: [[f32; 2]; MAX_ROUTE_POINTS],
}

/// The routes the chair currently offers (`hmi/routes`).
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.RouteSet")]
pub struct RouteSet {
    pub header: Header,
    pub count: u32,
    pub _pad: u32,
    pub routes: [RouteOption; MAX_ROUTES],
}

/// What safety did with one command (`safety/check`).
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.SafetyCheck")]
pub struct SafetyCheck {
    pub header: Header,
    /// The desired command as received.
    pub requested_v: f64,
    pub requested_omega: f64,
    /// What was granted and published on `cmd/safe`.
    pub permitted_v: f64,
    pub permitted_omega: f64,
    pub limited_by: u32,
    /// `VERDICT_*`.
    pub verdict: u32,
    /// Occupied cells inside the checked command's virtual sensor.
    pub cells_hit: u32,
    /// `STALE_*` bits of the inputs that were missing, stale or invalid.
    pub stale_inputs: u32,
    /// Distance from the chair to the nearest hit cell, m (∞ if none).
    pub nearest_hit_m: f64,
    /// Time and distance of a full stop from the granted command, s and m.
    pub stop_time_s: f64,
    pub stop_distance_m: f64,
    /// `header.seq` of the inputs checked, `INPUT_*` order; 0: none had arrived.
    pub input_seqs: [u64; 4],
    /// The check's memory before this check: with the inputs, a replay reproduces the check
    /// exactly from any point of a recording.
    pub memory: SafetyMemory,
}

/// Order of [`SafetyCheck::input_seqs`].
pub const INPUT_DESIRED: usize = 0;
pub const INPUT_ODOM: usize = 1;
pub const INPUT_GRID: usize = 2;
pub const INPUT_STOP: usize = 3;

/// What the safety check carries from one check to the next.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.SafetyMemory")]
pub struct SafetyMemory {
    /// The command granted last (the ramp starts from it).
    pub v: f64,
    pub omega: f64,
    /// The speed scale held by the hysteresis, and the clear checks towards releasing it.
    pub hold_scale: f64,
    pub clear_streak: u32,
    pub _pad: u32,
    /// The previous check's time (0: none).
    pub last_ns: u64,
    /// `header.seq` of the desired command, odometry and grid last seen.
    pub seen: [u64; 3],
    /// The last odometry (seq 0: none), for the jump test, and until when it is suspect.
    pub last_odom_seq: u64,
    pub last_odom_stamp_ns: u64,
    pub last_odom_pose: Pose2,
    pub odom_suspect_until_ns: u64,
}

/// The virtual sensor of the requested command is clear: forwarded (within the limits).
pub const VERDICT_CLEAR: u32 = 0;
/// Not clear: the braking manoeuvre is commanded (`brake` mode, or nothing clear in `assist`).
pub const VERDICT_BRAKE: u32 = 1;
/// Not clear: slowed along the same curvature to the largest clear speed (`assist` mode).
pub const VERDICT_ASSIST: u32 = 2;
/// An input is missing, stale, not finite or invalid: stop.
pub const VERDICT_INPUT_FAULT: u32 = 3;

pub const STALE_DESIRED: u32 = 1 << 0;
pub const STALE_ODOM: u32 = 1 << 1;
pub const STALE_GRID: u32 = 1 << 2;
pub const STALE_SUPERVISOR: u32 = 1 << 3;

/// Ground truth of the simulated world (`sim/truth`), for reports and tests only: no process
/// of the navigation chain may read it.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.SimTruth")]
pub struct SimTruth {
    pub header: Header,
    pub pose: Pose2,
    pub v: f64,
    pub omega: f64,
    /// Distance travelled by `base_link`, m.
    pub distance_m: f64,
    /// Smallest distance between footprint and world seen so far, m.
    pub min_clearance_m: f64,
    /// Clearance now, m.
    pub clearance_m: f64,
    /// Number of collision events (footprint entering the world's obstacles).
    pub collisions: u32,
    pub in_collision: u32,
    /// The BCI light the simulated person looks at (1–4, as `BCI_*`), 0: none.
    pub bci_light: u32,
    /// The simulated person's selection errors so far: nods given the wrong way, moving the
    /// highlight away from the route they want.
    pub wrong_choices: u32,
}

/// Process states in heartbeats and supervisor state.
pub const PROC_DOWN: u32 = 0;
pub const PROC_STARTING: u32 = 1;
pub const PROC_UP: u32 = 2;
pub const PROC_STALLED: u32 = 3;
/// Non-critical process that exhausted its restarts.
pub const PROC_FAILED: u32 = 4;

/// Real-time settings the process asked for and got (bits of `Heartbeat::rt_refused`).
pub const RT_POLICY: u32 = 1 << 0;
pub const RT_AFFINITY: u32 = 1 << 1;
pub const RT_MEMLOCK: u32 = 1 << 2;
pub const RT_TIMER_SLACK: u32 = 1 << 3;

/// Per-process heartbeat (`<process>/heartbeat`), published every cycle.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.Heartbeat")]
pub struct Heartbeat {
    pub header: Header,
    pub process: Name,
    pub pid: u32,
    /// `RT_*` bits of settings the machine refused.
    pub rt_refused: u32,
    pub cycles: u64,
    pub period_ns: u64,
    pub deadline_ns: u64,
    /// Execution time of the last step.
    pub exec_ns: u64,
    pub exec_max_ns: u64,
    /// Start jitter of the last cycle: actual wake-up minus planned wake-up.
    pub jitter_ns: u64,
    pub jitter_max_ns: u64,
    pub overruns: u64,
    pub consecutive_overruns: u32,
    /// Step errors (bad input handled without panicking).
    pub step_errors: u32,
    /// `PHASE_*`: still setting up (alive, not cycling yet) or cycling.
    pub phase: u32,
}

/// `Heartbeat::phase`: the process cycles (every heartbeat of the cycle loop).
pub const PHASE_CYCLING: u32 = 0;
/// `Heartbeat::phase`: the process is alive but still setting up (e.g. building the safety
/// layer's table); the supervisor tells slow from hung by it. `cycles` is 0.
pub const PHASE_STARTING: u32 = 1;

/// Why the supervisor stopped the chair.
pub const CAUSE_NONE: u32 = 0;
pub const CAUSE_DIED: u32 = 1;
pub const CAUSE_STALLED: u32 = 2;
pub const CAUSE_OVERRUN: u32 = 3;
pub const CAUSE_NOT_STARTED: u32 = 4;
pub const CAUSE_OPERATOR: u32 = 5;

pub fn cause_name(cause: u32) -> &'static str {
    match cause {
        CAUSE_NONE => "none",
        CAUSE_DIED => "died",
        CAUSE_STALLED => "stalled",
        CAUSE_OVERRUN => "deadline overrun",
        CAUSE_NOT_STARTED => "not started",
        CAUSE_OPERATOR => "operator",
        _ => "unknown",
    }
}

/// The safe-stop order (`supervisor/stop`), published every supervisor cycle. The base brakes
/// while `stop != 0` and also when this message is stale: silence of the supervisor is a stop.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.SupervisorStop")]
pub struct SupervisorStop {
    pub header: Header,
    pub stop: u32,
    pub cause: u32,
    /// The process whose failure caused the stop.
    pub process: Name,
    /// When the cause was detected (CLOCK_MONOTONIC).
    pub since_ns: u64,
}

#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.ProcessHealth")]
pub struct ProcessHealth {
    pub name: Name,
    pub state: u32,
    pub critical: u32,
    pub pid: u32,
    pub restarts: u32,
    pub cycles: u64,
    pub last_exec_ns: u64,
    pub exec_max_ns: u64,
    pub overruns: u64,
    pub last_heartbeat_ns: u64,
}

/// Health of every process and the current stop (`supervisor/state`).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.SupervisorState")]
pub struct SupervisorState {
    pub header: Header,
    pub stop: SupervisorStop,
    pub count: u32,
    pub _pad: u32,
    pub processes: [ProcessHealth; MAX_PROCESSES],
}

/// Operator request to clear a latched stop (`supervisor/clear`), sent by `rolland clear`.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.ClearRequest")]
pub struct ClearRequest {
    pub header: Header,
    pub requester_pid: u32,
    pub _pad: u32,
}

/// A fault order (`fault/inject`), sent by `rolland fault` to the processes of a deployment
/// with `fault_injection = true`: the publisher of `topic` in `process` drops, duplicates,
/// delays or corrupts a `fraction` of its messages until `until_ns`. The chair's own
/// deployment leaves fault injection off, so no process there even listens.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("rolland.v2.FaultOrder")]
pub struct FaultOrder {
    pub header: Header,
    /// `FAULT_*`; `FAULT_NONE` cancels every order for `process`/`topic`.
    pub kind: u32,
    pub _pad: u32,
    pub process: Name,
    pub topic: Name,
    /// Share of the topic's messages affected, 0..=1 (drawn per message).
    pub fraction: f64,
    /// For `FAULT_DELAY`: how long each affected message is held back.
    pub delay_ns: u64,
    /// For `FAULT_ODOM_JUMP`: how far the pose jumps, m.
    pub magnitude: f64,
    /// The order ends at this CLOCK_MONOTONIC time.
    pub until_ns: u64,
    /// Seed of the per-message draws, so a fault run can be repeated.
    pub seed: u64,
}

pub const FAULT_NONE: u32 = 0;
/// The message is not sent (its sequence number is used up: subscribers see a gap).
pub const FAULT_DROP: u32 = 1;
/// The message is sent twice.
pub const FAULT_DUPLICATE: u32 = 2;
/// The message is sent `delay_ns` late, stamps unchanged.
pub const FAULT_DELAY: u32 = 3;
/// Laser ranges, odometry pose and speeds, command speeds become NaN.
pub const FAULT_NON_FINITE: u32 = 4;
/// The payload stays what it was when the fault began (a frozen device), stamps fresh.
pub const FAULT_FROZEN_DATA: u32 = 5;
/// The odometry pose jumps by `magnitude` metres ahead (once, and stays offset).
pub const FAULT_ODOM_JUMP: u32 = 6;
/// The header stamps stay what they were when the fault began (a stalled clock source).
pub const FAULT_STALLED_CLOCK: u32 = 7;
/// Device faults, carried out by the simulator on an emulated device (`topic` names the device,
/// one of [`DEVICE_NAMES`]): a share `fraction` of its frames get one byte changed …
pub const FAULT_DEVICE_CORRUPT: u32 = 8;
/// … a share of its frames is not sent …
pub const FAULT_DEVICE_DROP: u32 = 9;
/// … it is unplugged until the order ends, then plugged in again (powered up afresh).
pub const FAULT_DEVICE_UNPLUG: u32 = 10;
/// The base only: the left drive's heartbeats no longer reach the PC until the order ends.
pub const FAULT_DEVICE_HEARTBEAT_LOST: u32 = 11;
/// The base only: the CAN adapter's bus is off until the order ends (nothing sent or received).
pub const FAULT_DEVICE_BUS_OFF: u32 = 12;

/// The devices the simulator emulates, as device faults and `emulated:NAME` paths name them.
pub const DEVICE_NAMES: [&str; 4] = ["laser-front", "laser-rear", "head-tracker", "base"];

pub fn fault_kind_name(kind: u32) -> &'static str {
    match kind {
        FAULT_NONE => "none",
        FAULT_DROP => "drop",
        FAULT_DUPLICATE => "duplicate",
        FAULT_DELAY => "delay",
        FAULT_NON_FINITE => "non_finite",
        FAULT_FROZEN_DATA => "frozen",
        FAULT_ODOM_JUMP => "odom_jump",
        FAULT_STALLED_CLOCK => "stalled_clock",
        FAULT_DEVICE_CORRUPT => "corrupt_bytes",
        FAULT_DEVICE_DROP => "drop_frame",
        FAULT_DEVICE_UNPLUG => "unplug",
        FAULT_DEVICE_HEARTBEAT_LOST => "heartbeat_lost",
        FAULT_DEVICE_BUS_OFF => "bus_off",
        _ => "unknown",
    }
}

corruptible_message!(
    LaserScan => |s, kind, _| {
        let n = (s.beam_count as usize).min(MAX_BEAMS);
        (kind == FAULT_NON_FINITE).then(|| s.ranges[..n].fill(f32::NAN)).is_some()
    },
    Odometry => |o, kind, magnitude| match kind {
        FAULT_NON_FINITE => {
            (o.pose.x, o.pose.y, o.v) = (f64::NAN, f64::NAN, f64::NAN);
            true
        }
        FAULT_ODOM_JUMP => {
            o.pose.x += magnitude * o.pose.theta.cos();
            o.pose.y += magnitude * o.pose.theta.sin();
            true
        }
        _ => false,
    },
    VelocityCommand => |c, kind, _| {
        (kind == FAULT_NON_FINITE).then(|| (c.v, c.omega) = (f64::NAN, f64::NAN)).is_some()
    },
    HeadOrientation => |h, kind, _| {
        (kind == FAULT_NON_FINITE).then(|| h.pitch = f64::NAN).is_some()
    },
    HandJoystick => |j, kind, _| {
        (kind == FAULT_NON_FINITE).then(|| j.forward = f64::NAN).is_some()
    },
);

message!(
    FaultOrder,
    EvidenceGrid,
    DistanceGrid,
    VoronoiGraph,
    NavGoal,
    Trajectory,
    RouteSet,
    SafetyCheck,
    SimTruth,
    Heartbeat,
    SupervisorStop,
    SupervisorState,
    ClearRequest,
    HmiStatus,
    HmiRequest,
    MapCorrection,
    RouteStatus,
    DoorList,
    BciCommand,
    EegWindow,
    DeviceStatus,
);

/// A service name bound to its payload type, so a topic can only be opened with its own type.
#[derive(Debug)]
pub struct Topic<T> {
    pub name: &'static str,
    _payload: PhantomData<fn() -> T>,
}

impl<T> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Topic<T> {}

impl<T> Topic<T> {
    pub const fn new(name: &'static str) -> Self {
        Self {
            name,
            _payload: PhantomData,
        }
    }
}

pub mod ports;
pub use ports::{copy_payload, zero_payload, Bus, Census, PortError, PortFailure, Reader, Writer};

/// The services of the process set (DESIGN.md §2).
pub mod topics {
    use super::*;
    pub const LASER_FRONT: Topic<LaserScan> = Topic::new("laser/front");
    pub const LASER_REAR: Topic<LaserScan> = Topic::new("laser/rear");
    pub const ODOM: Topic<Odometry> = Topic::new("odom");
    pub const IMU_HEAD: Topic<HeadOrientation> = Topic::new("imu/head");
    pub const JOYSTICK_HAND: Topic<HandJoystick> = Topic::new("joystick/hand");
    pub const GRID_EVIDENCE: Topic<EvidenceGrid> = Topic::new("grid/evidence");
    pub const GRID_DISTANCE: Topic<DistanceGrid> = Topic::new("grid/distance");
    pub const GRAPH_VORONOI: Topic<VoronoiGraph> = Topic::new("graph/voronoi");
    pub const CMD_USER: Topic<VelocityCommand> = Topic::new("cmd/user");
    pub const CMD_DESIRED: Topic<VelocityCommand> = Topic::new("cmd/desired");
    pub const CMD_SAFE: Topic<VelocityCommand> = Topic::new("cmd/safe");
    pub const NAV_GOAL: Topic<NavGoal> = Topic::new("nav/goal");
    pub const NAV_TRAJECTORY: Topic<Trajectory> = Topic::new("nav/trajectory");
    pub const HMI_ROUTES: Topic<RouteSet> = Topic::new("hmi/routes");
    pub const HMI_STATUS: Topic<HmiStatus> = Topic::new("hmi/status");
    pub const HMI_REQUEST: Topic<HmiRequest> = Topic::new("hmi/request");
    pub const SAFETY_CHECK: Topic<SafetyCheck> = Topic::new("safety/check");
    pub const SIM_TRUTH: Topic<SimTruth> = Topic::new("sim/truth");
    pub const SUPERVISOR_STATE: Topic<SupervisorState> = Topic::new("supervisor/state");
    pub const SUPERVISOR_STOP: Topic<SupervisorStop> = Topic::new("supervisor/stop");
    pub const SUPERVISOR_CLEAR: Topic<ClearRequest> = Topic::new("supervisor/clear");
    pub const FAULT_INJECT: Topic<FaultOrder> = Topic::new("fault/inject");
    pub const MAP_CORRECTION: Topic<MapCorrection> = Topic::new("map/correction");
    pub const NAV_ROUTE: Topic<RouteStatus> = Topic::new("nav/route");
    pub const MAP_DOORS: Topic<DoorList> = Topic::new("map/doors");
    pub const HMI_BCI: Topic<BciCommand> = Topic::new("hmi/bci");
    pub const EEG_WINDOW: Topic<EegWindow> = Topic::new("eeg/window");
    pub const LASER_FRONT_DEVICE: Topic<DeviceStatus> = Topic::new("laser/front/device");
    pub const LASER_REAR_DEVICE: Topic<DeviceStatus> = Topic::new("laser/rear/device");
    pub const IMU_HEAD_DEVICE: Topic<DeviceStatus> = Topic::new("imu/head/device");
    pub const BASE_DEVICE: Topic<DeviceStatus> = Topic::new("base/device");

    /// Every topic's name (heartbeats aside: `<process>/heartbeat`).
    pub const NAMES: [&str; 31] = [
        LASER_FRONT.name,
        LASER_REAR.name,
        ODOM.name,
        IMU_HEAD.name,
        JOYSTICK_HAND.name,
        GRID_EVIDENCE.name,
        GRID_DISTANCE.name,
        GRAPH_VORONOI.name,
        CMD_USER.name,
        CMD_DESIRED.name,
        CMD_SAFE.name,
        NAV_GOAL.name,
        NAV_TRAJECTORY.name,
        HMI_ROUTES.name,
        HMI_STATUS.name,
        HMI_REQUEST.name,
        SAFETY_CHECK.name,
        SIM_TRUTH.name,
        SUPERVISOR_STATE.name,
        SUPERVISOR_STOP.name,
        SUPERVISOR_CLEAR.name,
        FAULT_INJECT.name,
        MAP_CORRECTION.name,
        NAV_ROUTE.name,
        MAP_DOORS.name,
        HMI_BCI.name,
        EEG_WINDOW.name,
        LASER_FRONT_DEVICE.name,
        LASER_REAR_DEVICE.name,
        IMU_HEAD_DEVICE.name,
        BASE_DEVICE.name,
    ];

    /// `<process>/heartbeat`: one service per process so a dead publisher's leftovers only
    /// touch its own service.
    pub fn heartbeat_service_name(process: &str) -> String {
        format!("{process}/heartbeat")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_truncate_on_char_boundary() {
        assert_eq!(Name::new("safety").as_str(), "safety");
        let long = "ä".repeat(20); // 40 bytes
        let n = Name::new(&long);
        assert!(n.as_str().len() <= NAME_LEN);
        assert!(n.as_str().chars().all(|c| c == 'ä'));
    }

    #[test]
    fn grid_payloads_have_the_thesis_geometry() {
        assert_eq!(GRID_CELLS, 90_000);
        assert!(core::mem::size_of::<EvidenceGrid>() >= 90_000);
        assert!(core::mem::size_of::<EvidenceGrid>() < 90_100);
        assert_eq!(MAX_BEAMS, 528);
    }

    #[test]
    fn type_names_carry_the_schema_version() {
        let name = unsafe { <LaserScan as ZeroCopySend>::type_name() };
        assert_eq!(name, format!("rolland.v{SCHEMA_VERSION}.LaserScan"));
    }
}
