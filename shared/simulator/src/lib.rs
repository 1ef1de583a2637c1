//! The simulated chair in its world: replaces the laser, base and imu drivers.
//!
//! Rolland III as a differential drive about the rear-axle midpoint, following `cmd/safe`
//! through the same [`BaseWatchdog`] the real base uses, with wheel slip on the true motion
//! and encoder noise on odometry; two 190° scanners ray-cast in the world; the head tracker
//! follows the scenario's scripted head, or the simulated person ([`person`]) moves the head
//! tracker or a hand joystick. Ground truth (collisions, clearance, distance) is
//! published on `sim/truth` for reports only.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rolland_chair::{integrate_pose, BaseWatchdog, ChairConfig, ScannerConfig};
use rolland_messages::*;
use rolland_process::{Needs, Setting, SetupError, StepError};
use rolland_world::scenario::{PersonModel, Scenario};
use rolland_world::{Footprint, OccupancyMap};

pub mod bci_person;
pub mod devices;
pub mod eeg_amp;
pub mod person;
pub mod route_person;
pub mod walkers;
use eeg_amp::EegAmp;
use person::{DeviceInput, Person};
use walkers::Walker;

/// How far the simulated world catches up after the simulator was late.
/// A BCI user's SSVEP over the EEG's background when the scenario does not say, dB.
pub const DEFAULT_SNR_DB: f64 = -16.0;
const MAX_CATCH_UP_NS: u64 = 250_000_000;
/// Integration and collision-check step: 10 ms, 1.5 cm at full speed.
const SUB_STEP_NS: u64 = 10_000_000;
/// A collision is over once the footprint is this far from the obstacle again, m.
const COLLISION_RELEASE_M: f64 = 0.02;

/// `[processes.sim.params]`.
#[derive(Debug, Clone, serde::Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Publish the scans, odometry, head tracker and ground truth; `false` for a replay,
    /// where `rolland replay` publishes the recorded sensor side instead.
    pub sensors: bool,
    /// Publish the head tracker; `false` when a person at the keyboard is it (`rolland drive`).
    pub head_tracker: bool,
    /// Devices presented on pseudo-terminals for the real drivers to read, instead of their
    /// topics (names of [`devices::DEVICES`]; a live set only).
    pub emulate: Vec<String>,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            sensors: true,
            head_tracker: true,
            emulate: Vec::new(),
        }
    }
}

pub struct SimState {
    world: OccupancyMap,
    footprint: Footprint,
    chair: ChairConfig,
    watchdog: BaseWatchdog,
    scenario_epoch_ns: u64,
    scenario: Scenario,
    rng: ChaCha8Rng,
    last_ns: Option<u64>,
    /// True pose and wheel speeds.
    pose: (f64, f64, f64),
    v: f64,
    omega: f64,
    /// Odometry (dead reckoning from noisy encoders).
    odom_pose: (f64, f64, f64),
    odom_v: f64,
    odom_omega: f64,
    base_flags: u32,
    next_scan_ns: [u64; 2],
    distance_m: f64,
    clearance_m: f64,
    min_clearance_m: f64,
    collisions: u32,
    in_collision: bool,
    /// As a process: publishes the sensor side (`SimParams::sensors`) and the head tracker.
    publishes_sensors: bool,
    publishes_head: bool,
    /// The simulated person of the scenario, if any, and the display they see.
    person: Option<Person>,
    display: Option<HmiStatus>,
    /// People walking (the scenario's `[[walker]]`s).
    walkers: Vec<Walker>,
    /// A BCI user's EEG amplifier.
    eeg: Option<Box<EegAmp>>,
    /// The scanners presented as devices (front, rear), whose topics the drivers publish.
    emulated: [Option<devices::EmulatedScanner>; 2],
    /// The head tracker presented as a device.
    emulated_head: Option<devices::EmulatedTracker>,
    /// The base presented as devices (two drives behind an slcan adapter), and the motion its
    /// drives make, (v, ω).
    emulated_base: Option<Box<devices::EmulatedBase>>,
    drive_motion: Option<(f64, f64)>,
    /// Its section's name, which device faults are addressed to.
    name: String,
}

/// What one simulator step produced.
#[derive(Debug, Clone, Copy)]
pub struct SimTick {
    pub odom: Odometry,
    pub head: HeadOrientation,
    pub truth: SimTruth,
    /// The hand joystick, if the scenario's person uses one.
    pub hand: Option<HandJoystick>,
    /// Which scanners (front, rear) finished a scan this tick; render them with
    /// [`SimState::render_scan`].
    pub scans_due: [bool; 2],
    /// An EEG window is due (a BCI user's); fill it with [`SimState::fill_eeg`].
    pub eeg_due: bool,
}

impl SimState {
    pub fn new(
        world: OccupancyMap,
        chair: &ChairConfig,
        scenario: &Scenario,
        epoch_ns: u64,
    ) -> Self {
        let footprint = Footprint::new(&chair.geometry.footprint, world.resolution * 0.5);
        let [x, y, th] = scenario.start;
        let clearance = world.footprint_clearance(&footprint, x, y, th);
        let phase =
            |s: &ScannerConfig| epoch_ns + (s.phase_s.max(0.0) * 1e9) as u64 + scan_period_ns(s);
        Self {
            watchdog: BaseWatchdog::new(chair),
            next_scan_ns: [phase(&chair.scanners.front), phase(&chair.scanners.rear)],
            world,
            footprint,
            chair: chair.clone(),
            scenario_epoch_ns: epoch_ns,
            scenario: scenario.clone(),
            rng: ChaCha8Rng::seed_from_u64(scenario.seed ^ 0x5151_0001),
            last_ns: None,
            pose: (x, y, th),
            v: 0.0,
            omega: 0.0,
            // Odometry starts at the origin of its own frame, as a real base does.
            odom_pose: (0.0, 0.0, 0.0),
            odom_v: 0.0,
            odom_omega: 0.0,
            base_flags: 0,
            distance_m: 0.0,
            clearance_m: clearance,
            min_clearance_m: clearance,
            collisions: 0,
            in_collision: false,
            publishes_sensors: true,
            publishes_head: true,
            person: scenario
                .person
                .as_ref()
                .map(|p| Person::new(p, scenario.seed, chair.geometry.eye)),
            display: None,
            walkers: scenario.walkers.iter().map(Walker::new).collect(),
            eeg: scenario
                .person
                .as_ref()
                .filter(|p| p.model == PersonModel::Bci)
                .map(|p| {
                    let seed = p.seed.unwrap_or(scenario.seed);
                    Box::new(EegAmp::new(p.snr_db.unwrap_or(DEFAULT_SNR_DB), seed))
                }),
            emulated: [None, None],
            emulated_head: None,
            emulated_base: None,
            drive_motion: None,
            name: "sim".into(),
        }
    }

    /// Presents the devices `names` on pseudo-terminals in `run_dir` (see [`devices`]).
    pub fn emulate(
        &mut self,
        names: &[String],
        run_dir: &std::path::Path,
        now_ns: u64,
    ) -> Result<(), String> {
        let wanted = |i: usize| names.iter().any(|n| n == devices::DEVICES[i]);
        for i in 0..self.emulated.len() {
            if wanted(i) {
                let (s, name) = (self.scanner(i).clone(), devices::DEVICES[i]);
                let scanner = devices::EmulatedScanner::create(run_dir, name, &s, now_ns)?;
                self.emulated[i] = Some(scanner);
            }
        }
        if wanted(devices::HEAD_TRACKER) {
            let name = devices::DEVICES[devices::HEAD_TRACKER];
            self.emulated_head = Some(devices::EmulatedTracker::create(run_dir, name)?);
        }
        if wanted(devices::BASE) {
            let base = devices::EmulatedBase::create(run_dir, devices::DEVICES[devices::BASE])?;
            self.emulated_base = Some(Box::new(base));
        }
        Ok(())
    }

    /// A fault order for this simulator's emulated devices (others are not its business).
    fn on_fault(&mut self, order: &FaultOrder, now_ns: u64) {
        let named = |i: usize| {
            let topic = order.topic.as_str();
            topic == devices::DEVICES[i] || topic.is_empty()
        };
        for (i, scanner) in self.emulated.iter_mut().enumerate() {
            if let (true, Some(scanner)) = (named(i), scanner.as_mut()) {
                scanner.on_fault(order, now_ns);
            }
        }
        if let (true, Some(tracker)) = (named(devices::HEAD_TRACKER), self.emulated_head.as_mut()) {
            tracker.on_fault(order, now_ns);
        }
        if let (true, Some(base)) = (named(devices::BASE), self.emulated_base.as_mut()) {
            base.on_fault(order, now_ns);
        }
    }

    /// Serves the emulated devices: answers their drivers, sends the scans and samples due.
    fn serve_devices(&mut self, now_ns: u64, head: &HeadOrientation) {
        if let Some(tracker) = self.emulated_head.as_mut() {
            tracker.serve(now_ns, head);
        }
        for i in 0..self.emulated.len() {
            let Some(mut scanner) = self.emulated[i].take() else {
                continue;
            };
            if scanner.answer(now_ns) {
                let (angles, ranges) = scanner.beams();
                let mm = |r: f64| (r * 1000.0).round() as u32;
                self.cast_beams(i, now_ns, angles.iter().copied(), |k, r| ranges[k] = mm(r));
                scanner.send_scan(now_ns);
            } else {
                scanner.flush();
            }
            self.emulated[i] = Some(scanner);
        }
    }

    /// The newest EEG window of a BCI user's amplifier, into `w`.
    pub fn fill_eeg(&mut self, w: &mut EegWindow) {
        if let Some(e) = self.eeg.as_mut() {
            e.fill(w);
        }
    }

    /// The routes the display (`hmi/routes`) shows the simulated person.
    pub fn set_routes(&mut self, routes: Option<&RouteSet>) {
        let (o, t) = (self.odom_pose, self.pose);
        if let Some(p) = self.person.as_mut() {
            p.see_routes(routes, [o.0, o.1, o.2], [t.0, t.1, t.2]);
        }
    }

    /// What the display (`hmi/status`) shows the simulated person.
    pub fn set_display(&mut self, status: Option<HmiStatus>) {
        self.display = status;
    }

    pub fn person(&self) -> Option<&Person> {
        self.person.as_ref()
    }

    pub fn world(&self) -> &OccupancyMap {
        &self.world
    }

    /// One simulation step at `now_ns`, driving with the newest `cmd/safe` and
    /// `supervisor/stop` (or their absence).
    pub fn step(
        &mut self,
        now_ns: u64,
        cmd_safe: Option<&VelocityCommand>,
        stop: Option<&SupervisorStop>,
    ) -> SimTick {
        // The world keeps moving while the simulator is late (as a real base keeps running
        // while the PC freezes): catch up in sub-steps, each with its own watchdog decision
        // and collision check, up to MAX_CATCH_UP; beyond that (a stopped simulator) the
        // world waits.
        let last = self.last_ns.unwrap_or(now_ns);
        self.last_ns = Some(now_ns);
        let behind = now_ns.saturating_sub(last).min(MAX_CATCH_UP_NS);
        let steps = behind.div_ceil(SUB_STEP_NS).max(1);
        let start = now_ns - behind;
        for k in 1..=steps {
            let t = start + behind * k / steps;
            let dt = (behind / steps) as f64 * 1e-9;
            // An emulated base moves as its drives turn; the driver's watchdog decides.
            let cmd = match self.drive_motion {
                Some((v, omega)) => rolland_chair::BaseCommand {
                    v,
                    omega,
                    watchdog_braking: false,
                    supervisor_stop: false,
                },
                None => self.watchdog.command(
                    t,
                    cmd_safe.map(|c| (c.header.stamp_ns, c.v, c.omega)),
                    stop.map(|s| (s.header.stamp_ns, s.stop != 0)),
                    self.v,
                    self.omega,
                    dt,
                ),
            };
            self.base_flags = (if cmd.watchdog_braking {
                BASE_WATCHDOG_BRAKING
            } else {
                0
            }) | (if cmd.supervisor_stop {
                BASE_SUPERVISOR_STOP
            } else {
                0
            });
            self.v = cmd.v;
            self.omega = cmd.omega;
            if dt > 0.0 {
                let since_start = t.saturating_sub(self.scenario_epoch_ns) as f64 * 1e-9;
                self.advance(since_start, dt);
            }
        }

        let stamp = now_ns;
        let h = Header {
            seq: 0,
            stamp_ns: stamp,
            origin_ns: stamp,
        };
        let (ox, oy, oth) = self.odom_pose;
        let odom = Odometry {
            header: h,
            pose: Pose2::new(ox, oy, oth),
            v: self.odom_v,
            omega: self.odom_omega,
            flags: self.base_flags,
            _pad: 0,
            cmd_stamp_ns: match (cmd_safe, self.base_flags) {
                (Some(c), 0) => c.header.stamp_ns,
                _ => 0,
            },
        };
        let t = now_ns.saturating_sub(self.scenario_epoch_ns) as f64 * 1e-9;
        let (x, y, th) = self.pose;
        let (roll, pitch, yaw) = self.scenario.head_at(t);
        let mut head = HeadOrientation {
            header: h,
            roll,
            pitch,
            yaw,
        };
        let mut hand = None;
        let mut light = None;
        if let Some(p) = self.person.as_mut() {
            match p.step(t, [x, y, th], self.display.as_ref()) {
                DeviceInput::Head { pitch, roll, yaw } => {
                    (head.pitch, head.roll, head.yaw) = (pitch, roll, yaw);
                }
                DeviceInput::Hand { forward, left } => {
                    hand = Some(HandJoystick {
                        header: h,
                        forward,
                        left,
                    })
                }
                DeviceInput::Bci { light: l } => light = l,
            }
        }
        let eeg_due = self.eeg.as_mut().is_some_and(|e| e.advance(t, light));
        let truth = SimTruth {
            header: h,
            pose: Pose2::new(x, y, th),
            v: self.v,
            omega: self.omega,
            distance_m: self.distance_m,
            min_clearance_m: self.min_clearance_m,
            clearance_m: self.clearance_m,
            collisions: self.collisions,
            in_collision: self.in_collision as u32,
            bci_light: light.map_or(0, |l| l as u32 + 1),
            wrong_choices: self.person.as_ref().map_or(0, |p| p.wrong_choices),
        };
        let mut scans_due = [false; 2];
        for (i, s) in [&self.chair.scanners.front, &self.chair.scanners.rear]
            .into_iter()
            .enumerate()
        {
            if now_ns >= self.next_scan_ns[i] {
                scans_due[i] = true;
                let p = scan_period_ns(s);
                // Keep the scan clock's phase; skip scans missed during a stall.
                while self.next_scan_ns[i] <= now_ns {
                    self.next_scan_ns[i] += p;
                }
            }
        }
        SimTick {
            odom,
            head,
            truth,
            hand,
            scans_due,
            eeg_due,
        }
    }

    /// The people walking: where each is (if set out by `t`) and its radius.
    pub fn walkers_at(&self, t: f64) -> impl Iterator<Item = ([f64; 2], f64)> + '_ {
        self.walkers
            .iter()
            .filter_map(move |w| w.at(t).map(|p| (p, w.radius())))
    }

    /// The footprint's clearance at `pose` from the world and the people in it.
    fn clearance_at(&self, t: f64, pose: [f64; 3]) -> f64 {
        let [x, y, th] = pose;
        let walls = self.world.footprint_clearance(&self.footprint, x, y, th);
        self.walkers_at(t).fold(walls, |c, (p, r)| {
            c.min(walkers::clearance_to(&self.footprint, pose, p, r))
        })
    }

    fn advance(&mut self, t: f64, dt: f64) {
        let (x, y, th) = self.pose;
        for w in &mut self.walkers {
            w.step(t, dt, [x, y, th], &self.footprint);
        }
        // Slip: the ground takes a little less or more than the wheels give.
        let slip = self.chair.base.slip;
        let v_true = self.v * (1.0 + gauss(&mut self.rng, slip));
        let w_true = self.omega * (1.0 + gauss(&mut self.rng, slip));
        let (nx, ny, nth) = integrate_pose(x, y, th, v_true, w_true, dt);
        let clearance = self.clearance_at(t, [nx, ny, nth]);
        if clearance <= 0.0 {
            // The chair hit something: it stays where it touched and its wheels stall.
            if !self.in_collision {
                self.collisions += 1;
            }
            self.in_collision = true;
            self.v = 0.0;
            self.omega = 0.0;
            self.clearance_m = 0.0;
            self.min_clearance_m = 0.0;
        } else {
            // A chair pressed against a wall is one collision, not one per step.
            if clearance >= COLLISION_RELEASE_M {
                self.in_collision = false;
            }
            self.distance_m += ((nx - x).powi(2) + (ny - y).powi(2)).sqrt();
            self.pose = (nx, ny, nth);
            self.clearance_m = clearance;
            self.min_clearance_m = self.min_clearance_m.min(clearance);
        }
        // Encoders measure the wheels (which spin as commanded, slip or not) with noise.
        let enc = self.chair.base.encoder_noise;
        let b = self.chair.geometry.axle_width_m;
        let (vl, vr) = rolland_chair::wheel_speeds(self.v, self.omega, b);
        let vl = vl * (1.0 + gauss(&mut self.rng, enc));
        let vr = vr * (1.0 + gauss(&mut self.rng, enc));
        self.odom_v = (vl + vr) / 2.0;
        self.odom_omega = (vr - vl) / b;
        let (ox, oy, oth) = self.odom_pose;
        self.odom_pose = integrate_pose(ox, oy, oth, self.odom_v, self.odom_omega, dt);
    }

    /// Puts the chair at `pose` (world frame) without driving there: for experiments that
    /// need the scans seen from given poses (door detection along a route). The running
    /// simulation never calls it.
    pub fn place_at(&mut self, pose: [f64; 3]) {
        self.pose = (pose[0], pose[1], pose[2]);
    }

    /// Ray-casts scanner `which` (0 front, 1 rear) from the true pose into `out`.
    pub fn render_scan(&mut self, which: usize, stamp_ns: u64, out: &mut LaserScan) {
        let s = self.scanner(which).clone();
        let n = s.beams.min(MAX_BEAMS);
        let fov = s.fov_deg.to_radians();
        let inc = fov / (n - 1) as f64;
        let amin = -fov / 2.0;
        out.header = Header {
            seq: 0,
            stamp_ns,
            origin_ns: stamp_ns,
        };
        out.scanner = which as u32;
        out.beam_count = n as u32;
        out.angle_min = amin as f32;
        out.angle_increment = inc as f32;
        out.range_max = s.range_max_m as f32;
        let angles = (0..n).map(|i| amin + inc * i as f64);
        self.cast_beams(which, stamp_ns, angles, |i, r| out.ranges[i] = r as f32);
        for r in out.ranges.iter_mut().skip(n) {
            *r = 0.0;
        }
    }

    fn scanner(&self, which: usize) -> &ScannerConfig {
        match which {
            0 => &self.chair.scanners.front,
            _ => &self.chair.scanners.rear,
        }
    }

    /// What scanner `which` measures from the true pose at `stamp_ns` along each of `angles`
    /// (rad in the scanner's frame): `put(i, metres)`; nothing in range reads `range_max_m`.
    pub fn cast_beams(
        &mut self,
        which: usize,
        stamp_ns: u64,
        angles: impl Iterator<Item = f64>,
        mut put: impl FnMut(usize, f64),
    ) {
        let s = self.scanner(which).clone();
        let (x, y, th) = self.pose;
        let [sx, sy, sth] = s.pose;
        let (sin, cos) = th.sin_cos();
        let ox = x + cos * sx - sin * sy;
        let oy = y + sin * sx + cos * sy;
        let t = stamp_ns.saturating_sub(self.scenario_epoch_ns) as f64 * 1e-9;
        for (i, a) in angles.enumerate() {
            let a = th + sth + a;
            let walls = self.world.cast_ray(ox, oy, a, s.range_max_m);
            let r = self.walkers_at(t).fold(walls, |r, (p, radius)| {
                walkers::ray_to([ox, oy], a, p, radius, r).unwrap_or(r)
            });
            let r = if r >= s.range_max_m {
                s.range_max_m
            } else {
                // The LS4 reports in 5 mm steps.
                let noisy = (r + gauss(&mut self.rng, s.range_noise_m)).clamp(0.0, s.range_max_m);
                (noisy / 0.005).round() * 0.005
            };
            put(i, r);
        }
    }
}

/// A zero-mean Gaussian sample; no noise for a zero (or invalid) deviation.
pub(crate) fn gauss(rng: &mut ChaCha8Rng, sd: f64) -> f64 {
    match Normal::new(0.0, sd) {
        Ok(n) if sd > 0.0 => n.sample(rng),
        _ => 0.0,
    }
}

fn scan_period_ns(s: &ScannerConfig) -> u64 {
    (1e9 / s.rate_hz) as u64
}

/// `sim`: the simulated chair and world, in place of the laser, base and imu drivers. Drives
/// with `cmd/safe` through the base watchdog; publishes the drivers' topics and the ground
/// truth, or (`params.sensors = false`, a replay) nothing but its heartbeat.
impl rolland_process::Process for SimState {
    const BINARY: &'static str = "rolland-sim";
    const NEEDS: Needs = Needs {
        scenario: true,
        world: true,
    };
    type Params = SimParams;
    type Resource = ();
    type Ports<B: Bus> = SimPorts<B>;

    fn check(params: &SimParams, setting: &Setting) -> Result<(), SetupError> {
        let field = format!("processes.{}.params.emulate", setting.name);
        for (k, name) in params.emulate.iter().enumerate() {
            if !devices::DEVICES.contains(&name.as_str()) {
                let known = devices::DEVICES;
                return Err(SetupError::Params(format!(
                    "{field}: `{name}` is not a device the simulator emulates ({known:?})"
                )));
            }
            if params.emulate[..k].contains(name) {
                return Err(SetupError::Params(format!("{field}: `{name}` twice")));
            }
        }
        if !params.sensors && !params.emulate.is_empty() {
            return Err(SetupError::Params(format!(
                "{field}: a simulator without sensors (a replay) emulates no devices"
            )));
        }
        Ok(())
    }

    fn open<B: Bus>(bus: &mut B) -> Result<SimPorts<B>, PortError> {
        Ok(SimPorts {
            cmd_safe: bus.reader(topics::CMD_SAFE)?,
            stop: bus.reader(topics::SUPERVISOR_STOP)?,
            display: bus.reader(topics::HMI_STATUS)?,
            routes: bus.reader(topics::HMI_ROUTES)?,
            hand: bus.writer(topics::JOYSTICK_HAND)?,
            lasers: [
                bus.writer(topics::LASER_FRONT)?,
                bus.writer(topics::LASER_REAR)?,
            ],
            odom: bus.writer(topics::ODOM)?,
            head: bus.writer(topics::IMU_HEAD)?,
            truth: bus.writer(topics::SIM_TRUTH)?,
            eeg: bus.writer(topics::EEG_WINDOW)?,
            faults: bus.reader(topics::FAULT_INJECT)?,
        })
    }
    fn set_up(params: &SimParams, setting: &Setting, (): ()) -> Result<Self, SetupError> {
        let world = setting.world()?.clone();
        let mut sim = SimState::new(world, setting.chair, setting.scenario()?, setting.epoch_ns);
        sim.publishes_sensors = params.sensors;
        sim.publishes_head = params.head_tracker;
        sim.name = setting.name.to_string();
        if !params.emulate.is_empty() {
            let field = format!("processes.{}.params.emulate", setting.name);
            let run_dir = setting.run_dir.filter(|_| setting.live).ok_or_else(|| {
                SetupError::Params(format!(
                    "{field}: emulated devices exist only in a live set (rolland run)"
                ))
            })?;
            sim.emulate(&params.emulate, run_dir, setting.now_ns)
                .map_err(|e| SetupError::Params(format!("{field}: {e}")))?;
        }
        Ok(sim)
    }
    fn cycle<B: Bus>(&mut self, now: u64, p: &mut SimPorts<B>) -> Result<(), StepError> {
        p.cmd_safe.refresh()?;
        p.stop.refresh()?;
        p.display.refresh()?;
        self.set_display(p.display.latest().copied());
        p.routes.refresh()?;
        self.set_routes(p.routes.latest());
        if p.faults.refresh()? {
            if let Some(order) = p
                .faults
                .latest()
                .filter(|o| o.process.as_str() == self.name)
            {
                let order = *order;
                self.on_fault(&order, now);
            }
        }
        if let Some(base) = self.emulated_base.as_mut() {
            let [l, r] = base.serve(now);
            let axle = self.chair.geometry.axle_width_m;
            self.drive_motion = Some(((l + r) / 2.0, (r - l) / axle));
        }
        let tick = self.step(now, p.cmd_safe.latest(), p.stop.latest());
        if !self.publishes_sensors {
            return Ok(()); // a replay publishes the sensor side
        }
        self.serve_devices(now, &tick.head);
        for (i, laser) in p.lasers.iter_mut().enumerate() {
            // An emulated scanner's scans reach the set through its driver.
            if tick.scans_due[i] && self.emulated[i].is_none() {
                laser.write(Some((now, now)), |scan| self.render_scan(i, now, scan))?;
            }
        }
        // An emulated base's odometry reaches the set through its driver.
        if self.emulated_base.is_none() {
            p.odom.write_copy(&tick.odom)?;
        }
        // An emulated tracker's samples reach the set through its driver.
        if self.publishes_head && self.emulated_head.is_none() {
            p.head.write_copy(&tick.head)?;
        }
        if let Some(hand) = &tick.hand {
            p.hand.write_copy(hand)?;
        }
        p.truth.write_copy(&tick.truth)?;
        if tick.eeg_due {
            p.eeg.write(Some((now, now)), |w| self.fill_eeg(w))?;
        }
        Ok(())
    }
}

/// The ports of [`SimState`] as a process.
pub struct SimPorts<B: Bus> {
    cmd_safe: B::Reader<VelocityCommand>,
    stop: B::Reader<SupervisorStop>,
    /// What the simulated person sees on the display.
    display: B::Reader<HmiStatus>,
    routes: B::Reader<RouteSet>,
    hand: B::Writer<HandJoystick>,
    lasers: [B::Writer<LaserScan>; 2],
    odom: B::Writer<Odometry>,
    head: B::Writer<HeadOrientation>,
    truth: B::Writer<SimTruth>,
    eeg: B::Writer<EegWindow>,
    /// Device faults for the emulated devices.
    faults: B::Reader<FaultOrder>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scenario(extra: &str) -> Scenario {
        let text = format!("duration_s = 10\nseed = 1\n[world]\nbuiltin = \"office\"\n[start]\npose = [1.0, 6.0, 0.0]\n{extra}");
        Scenario::parse(&text, Path::new("t.toml")).unwrap()
    }

    fn cmd(now: u64, v: f64, w: f64) -> VelocityCommand {
        VelocityCommand {
            header: Header {
                seq: 1,
                stamp_ns: now,
                origin_ns: now,
            },
            v,
            omega: w,
            ..Default::default()
        }
    }

    fn go(now: u64) -> SupervisorStop {
        SupervisorStop {
            header: Header {
                seq: 1,
                stamp_ns: now,
                origin_ns: now,
            },
            ..Default::default()
        }
    }

    fn sim(s: &Scenario) -> SimState {
        let chair = ChairConfig::rolland3();
        let fp = Footprint::new(&chair.geometry.footprint, 0.0125);
        SimState::new(s.load_world(&fp).unwrap(), &chair, s, 0)
    }

    #[test]
    fn drives_forward_and_odometry_follows_roughly() {
        let s = scenario("");
        let mut sim = sim(&s);
        let mut t = 0;
        let mut last = None;
        for _ in 0..300 {
            t += 10_000_000;
            last = Some(sim.step(t, Some(&cmd(t, 0.5, 0.0)), Some(&go(t))));
        }
        let tick = last.unwrap();
        assert!(tick.truth.pose.x > 1.0 + 1.0, "{:?}", tick.truth.pose);
        assert!((tick.odom.pose.x - (tick.truth.pose.x - 1.0)).abs() < 0.1);
        assert_eq!(tick.truth.collisions, 0);
    }

    #[test]
    fn brakes_without_cmd_safe() {
        let s = scenario("");
        let mut sim = sim(&s);
        let mut t = 0;
        for _ in 0..200 {
            t += 10_000_000;
            sim.step(t, Some(&cmd(t, 1.0, 0.0)), Some(&go(t)));
        }
        let c = cmd(t, 1.0, 0.0);
        let mut tick = sim.step(t, Some(&c), Some(&go(t)));
        assert!(tick.truth.v > 0.9);
        for _ in 0..150 {
            t += 10_000_000;
            tick = sim.step(t, Some(&c), Some(&go(t)));
        }
        assert_eq!(tick.truth.v, 0.0);
        assert_ne!(tick.odom.flags & BASE_WATCHDOG_BRAKING, 0);
    }

    #[test]
    fn driving_into_a_wall_is_a_collision() {
        // Facing the corridor's north wall 0.6 m ahead, full speed.
        let s = scenario("").clone();
        let mut s2 = s.clone();
        s2.start = [3.0, 5.8, std::f64::consts::FRAC_PI_2];
        let mut sim = sim(&s2);
        let mut t = 0;
        let mut tick = None;
        for _ in 0..400 {
            t += 10_000_000;
            tick = Some(sim.step(t, Some(&cmd(t, 1.5, 0.0)), Some(&go(t))));
        }
        let tick = tick.unwrap();
        assert_eq!(tick.truth.collisions, 1);
        assert_eq!(tick.truth.min_clearance_m, 0.0);
    }

    #[test]
    fn scans_see_the_corridor_walls() {
        let s = scenario("");
        let mut sim = sim(&s);
        let mut scan = LaserScan {
            ..unsafe { core::mem::zeroed() }
        };
        sim.render_scan(0, 5, &mut scan);
        assert_eq!(scan.beam_count, 528);
        // Beam at +90° (left; beam 0 is at −95°) sees the corridor's north wall 1 m away.
        let left = scan.ranges[(185.0 / 190.0 * 527.0_f64).round() as usize];
        assert!((left - 1.0).abs() < 0.03, "{left}");
        let ahead = scan.ranges[264];
        assert!(ahead > 10.0, "{ahead}");
    }

    #[test]
    fn a_person_walking_is_seen_by_the_scanners_and_can_be_hit() {
        // A person (nearly) standing in the corridor 4 m ahead of the chair.
        let person = "[[walker]]\npath = [[5.0, 6.0], [5.05, 6.0]]\nspeed = 0.01\n";
        let drive = |extra: &str| {
            let mut sim = sim(&scenario(extra));
            let mut scan: LaserScan = unsafe { core::mem::zeroed() };
            sim.render_scan(0, 5, &mut scan);
            let (mut t, mut tick) = (0, None);
            for _ in 0..400 {
                t += 10_000_000;
                tick = Some(sim.step(t, Some(&cmd(t, 1.0, 0.0)), Some(&go(t))));
            }
            (scan.ranges[264], tick.unwrap().truth)
        };
        let (ahead, truth) = drive(person);
        assert!((2.8..3.2).contains(&ahead), "the person ahead: {ahead} m");
        assert_eq!(truth.collisions, 1);
        assert!(
            truth.pose.x < 4.3,
            "stopped at the person: {:?}",
            truth.pose
        );
        // Negative control: the same drive without the person.
        let (ahead, truth) = drive("");
        assert!(ahead > 10.0, "{ahead}");
        assert_eq!(truth.collisions, 0);
    }

    #[test]
    fn same_seed_same_world() {
        let s = scenario("");
        let (mut a, mut b) = (sim(&s), sim(&s));
        let mut t = 0;
        for _ in 0..100 {
            t += 10_000_000;
            let ta = a.step(t, Some(&cmd(t, 0.7, 0.1)), Some(&go(t)));
            let tb = b.step(t, Some(&cmd(t, 0.7, 0.1)), Some(&go(t)));
            assert_eq!(ta.odom.pose, tb.odom.pose);
        }
    }
}
