//! The user interfaces: the scenario's scripted user (who asks for `(v, ω)` at given times
//! and names navigation targets), the quantitative head joystick on the head tracker
//! (`imu/head`, thesis Alg. 3, through [`rolland_head`]) and a proportional hand joystick
//! (`joystick/hand`), and the qualitative head joystick's gaze targets ([`gaze`]). Whatever
//! the input, `cmd/user` is published every cycle and `hmi/status` says what the interface is
//! doing and why the chair does not move, if it does not. Route sets, route descriptions and
//! BCI commands arrive as further inputs of this step.

pub mod choice;
pub mod choice_input;
pub mod gaze;
pub mod gestures;
pub mod names_file;
pub mod naming_menu;
pub mod params;

use choice::ChoiceParams;
use choice_input::ChoiceInput;
use gaze::GazeInput;
pub use params::{GazeParams, HandParams, HeadParams, HmiParams};
use rolland_head::{HeadJoystick, JoystickStatus, Reading};
use rolland_messages::*;
use rolland_process::{Needs, Setting, SetupError, StepError};
use rolland_routegraph::{FloorPlan, JourneyParams, NamedPlace, Navigator, NavigatorInputs};
use rolland_world::scenario::{PersonModel, Scenario};
use std::sync::Arc;

/// The input the user drives with.
pub enum Input {
    Script,
    Head(Box<HeadJoystick>),
    Gaze(Box<GazeInput>),
    Hand(HandParams),
    /// A route of the offered set, chosen by head gestures or the BCI.
    Choice(Box<ChoiceInput>),
}

impl Input {
    /// The input `params.input` names for `scenario`; `eye` is the chair's eye point.
    pub fn choose(params: &HmiParams, scenario: &Scenario, eye: [f64; 3]) -> Result<Self, String> {
        let joystick = || -> Result<HeadJoystick, String> {
            let (j, t, timing) = params.head.joystick()?;
            Ok(HeadJoystick::new(j, t, timing))
        };
        let head = || Ok(Self::Head(Box::new(joystick()?)));
        let gaze = || -> Result<Self, String> {
            params.gaze.check()?;
            let g = GazeInput::new(joystick()?, params.gaze.clone(), eye);
            Ok(Self::Gaze(Box::new(g)))
        };
        let choice = || -> Result<Self, String> {
            let head = match params.choice.source.as_str() {
                "head" => Some(choice_input::head_gestures(joystick()?, &params.gaze)),
                _ => None,
            };
            Ok(Self::Choice(Box::new(ChoiceInput::new(
                &params.choice,
                head,
            )?)))
        };
        // A BCI user gives the four directional commands (thesis §3.3).
        let bci = || -> Result<Self, String> {
            let p = ChoiceParams {
                mode: "directions".into(),
                source: "bci".into(),
                ..params.choice.clone()
            };
            Ok(Self::Choice(Box::new(ChoiceInput::new(&p, None)?)))
        };
        let hand = || -> Result<Self, String> {
            params.hand.check()?;
            Ok(Self::Hand(params.hand.clone()))
        };
        match params.input.as_str() {
            "scenario" => match scenario.person.as_ref().map(|p| p.model) {
                Some(PersonModel::Head) => head(),
                Some(PersonModel::Gaze) => gaze(),
                Some(PersonModel::Hand) => hand(),
                Some(PersonModel::Routes) => choice(),
                Some(PersonModel::Bci) => bci(),
                None => Ok(Self::Script),
            },
            "script" => Ok(Self::Script),
            "head" => head(),
            "gaze" => gaze(),
            "hand" => hand(),
            "choice" => choice(),
            other => Err(format!(
                "params.input: `{other}` is not one of scenario, script, head, gaze, hand, choice"
            )),
        }
    }
}

pub struct HmiState {
    scenario: Scenario,
    epoch_ns: u64,
    goals_sent: usize,
    gotos_sent: usize,
    /// Journeys of the scenario's tour begun.
    tour_sent: usize,
    /// Journeys to named places, on the floor plan (none without annotations).
    navigator: Option<Navigator>,
    /// The status of a journey asked for without a floor plan to drive on.
    route: RouteStatus,
    input: Input,
    /// `header.stamp_ns` of the newest request acted on.
    request_stamp_ns: u64,
    /// Stamp of the newest door list taken in.
    doors_stamp_ns: u64,
    /// The newest answer to a naming request, for `hmi/status`.
    naming: Naming,
    /// Places named on the spot not yet handed to the annotation file ([`Self::take_named`]).
    named: Vec<NamedPlace>,
    /// The writer of the scenario's annotation file (none: the world's are built in).
    names_file: Option<names_file::NamesFile>,
}

/// The newest answer to `HMI_REQUEST_NAME_HERE`.
#[derive(Debug, Clone, Copy, Default)]
struct Naming {
    state: u32,
    count: u32,
    name: Name,
    note: Text,
}

/// The newest reading of each input device, or `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct HmiInputs<'a> {
    pub head: Option<&'a HeadOrientation>,
    pub hand: Option<&'a HandJoystick>,
    /// For the gaze target: where the chair is, and the distance grid around it.
    pub odom: Option<&'a Odometry>,
    pub grid: Option<&'a DistanceGrid>,
    /// The newest request (`hmi/request`); acted on once per new `header.stamp_ns` (a new
    /// requester's publisher starts its `seq` again).
    pub request: Option<&'a HmiRequest>,
    /// For journeys to named places: where the odometry lies on the map, and what planning
    /// made of the target.
    pub correction: Option<&'a MapCorrection>,
    pub trajectory: Option<&'a Trajectory>,
    /// The doors found in the scans (`map/doors`): new ones join the floor plan's route graph.
    pub doors: Option<&'a DoorList>,
    /// For choosing a route: the offered set, and the BCI's newest command.
    pub routes: Option<&'a RouteSet>,
    pub bci: Option<&'a BciCommand>,
}

#[derive(Debug, Clone, Copy)]
pub struct HmiOutput {
    pub cmd_user: VelocityCommand,
    /// The current navigation target, republished every cycle (so a restarted planning
    /// process learns it), in the odometry frame; `None` before the first one.
    pub goal: Option<NavGoal>,
    pub status: HmiStatus,
    /// The journey's status, once one was asked for.
    pub route: Option<RouteStatus>,
}

impl HmiState {
    pub fn new(scenario: &Scenario, epoch_ns: u64) -> Self {
        Self::with_input(scenario, epoch_ns, Input::Script)
    }

    pub fn with_input(scenario: &Scenario, epoch_ns: u64, input: Input) -> Self {
        Self {
            scenario: scenario.clone(),
            epoch_ns,
            goals_sent: 0,
            gotos_sent: 0,
            tour_sent: 0,
            navigator: None,
            route: RouteStatus::default(),
            input,
            request_stamp_ns: 0,
            doors_stamp_ns: 0,
            naming: Naming::default(),
            named: Vec::new(),
            names_file: None,
        }
    }

    /// Journeys to named places drive on `plan`.
    pub fn with_floor_plan(mut self, plan: Arc<FloorPlan>, params: JourneyParams) -> Self {
        self.navigator = Some(Navigator::new(plan, params));
        self
    }

    /// A restarted hmi resumes at the scenario time `now_ns`, with the goal of that time.
    pub fn resume_at(&mut self, now_ns: u64) {
        let t = self.t(now_ns);
        self.goals_sent = self.scenario.goals.iter().take_while(|g| g.t < t).count();
        // The newest journey asked for before now is taken up again.
        self.gotos_sent = self.scenario.gotos.iter().take_while(|g| g.t < t).count();
        // A description is not: it meant the way from where it was given, not from here.
        if let Some(g) = self
            .gotos_sent
            .checked_sub(1)
            .map(|i| self.scenario.gotos[i].clone())
            .filter(|g| g.description.is_none())
        {
            self.go_to(&g.place);
        }
    }

    /// Starts the journey to `place`; without a floor plan it is refused as unknown.
    fn go_to(&mut self, place: &str) {
        match &mut self.navigator {
            Some(n) => n.go_to(place),
            None => {
                self.route.journey += 1;
                self.route.place = Name::new(place);
                self.route.state = ROUTE_UNKNOWN_PLACE;
            }
        }
    }

    /// Starts the journey a route description leads to; without a floor plan it is refused.
    fn describe(&mut self, text: &str) {
        match &mut self.navigator {
            Some(n) => n.describe(text),
            None => {
                self.route.journey += 1;
                self.route.place = Name::new("description");
                self.route.state = ROUTE_NOT_UNDERSTOOD;
                self.route.note = Text::new("no floor plan to interpret it on");
            }
        }
    }

    /// Names the chair's place `name` on the floor plan (refused without one, or while the
    /// chair is not localised); the answer goes out on `hmi/status`.
    fn name_here(&mut self, name: &str, now_ns: u64, inputs: &HmiInputs) {
        let nav = navigator_inputs(inputs);
        let named = match &mut self.navigator {
            Some(n) => n.name_here(name, now_ns, &nav),
            None => Err("no floor plan to name it on".into()),
        };
        let n = &mut self.naming;
        n.count += 1;
        n.name = Name::new(name);
        match named {
            Ok(p) => {
                n.state = NAMING_NAMED;
                let [x, y] = p.at;
                let h = p.heading_deg.unwrap_or(0.0);
                n.note = Text::new(&format!("named at ({x:.2}, {y:.2}), heading {h:.0}°"));
                self.named.push(p);
            }
            Err(why) => (n.state, n.note) = (NAMING_REFUSED, Text::new(&why)),
        }
    }

    /// The places named since the last call, for the annotation file (the process writes
    /// them; the step has no I/O).
    pub fn take_named(&mut self) -> Vec<NamedPlace> {
        std::mem::take(&mut self.named)
    }

    /// Hands the places named this step to the annotation file, and says on `status` (and
    /// the next ones) when one could not be saved — the name still works in this run.
    fn save_names(&mut self, status: &mut HmiStatus) {
        let mut unsaved = Vec::new();
        for place in self.take_named() {
            let handed = match &self.names_file {
                Some(f) => f.add(place),
                None => Err(
                    "the world's annotations are built in: name an annotation file \
                             in the scenario's [world] annotations to keep names"
                        .into(),
                ),
            };
            unsaved.extend(handed.err());
        }
        let outcomes = self.names_file.as_ref().map(|f| f.outcomes());
        unsaved.extend(outcomes.into_iter().flatten().filter_map(Result::err));
        if let Some(why) = unsaved.pop() {
            self.naming.note = Text::new(&format!("named for this run only: {why}"));
            status.naming_note = self.naming.note;
        }
    }

    /// The tour's next journey, once the one before has ended.
    fn next_of_tour(&mut self, t: f64) {
        let Some(tour) = self.scenario.tour.as_ref().filter(|tour| t >= tour.t) else {
            return;
        };
        let total = tour.places.len() * tour.laps as usize;
        let busy = self.navigator.as_ref().is_some_and(|n| n.under_way());
        if busy || self.tour_sent >= total {
            return;
        }
        let place = tour.places[self.tour_sent % tour.places.len()].clone();
        self.tour_sent += 1;
        self.go_to(&place);
    }

    /// The journey's goal and status this step.
    fn journey(
        &mut self,
        now_ns: u64,
        t: f64,
        inputs: &HmiInputs,
    ) -> (Option<NavGoal>, Option<RouteStatus>) {
        let doors = inputs
            .doors
            .filter(|d| d.header.stamp_ns != self.doors_stamp_ns);
        if let (Some(d), Some(n)) = (doors, self.navigator.as_mut()) {
            self.doors_stamp_ns = d.header.stamp_ns;
            n.learn_doors(d);
        }
        while let Some(g) = self
            .scenario
            .gotos
            .get(self.gotos_sent)
            .filter(|g| g.t <= t)
        {
            let g = g.clone();
            self.gotos_sent += 1;
            match &g.description {
                Some(text) => self.describe(text),
                None => self.go_to(&g.place),
            }
        }
        self.next_of_tour(t);
        let Some(n) = &mut self.navigator else {
            return (None, (self.route.journey > 0).then_some(self.route));
        };
        let goal = n.step(now_ns, &navigator_inputs(inputs));
        let status = *n.status();
        (goal, (status.journey > 0).then_some(status))
    }

    fn t(&self, now_ns: u64) -> f64 {
        now_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9
    }

    pub fn step(&mut self, now_ns: u64, inputs: &HmiInputs) -> HmiOutput {
        self.on_request(now_ns, inputs);
        let t = self.t(now_ns);
        let (journey_goal, route) = self.journey(now_ns, t, inputs);
        let mut status = HmiStatus::default();
        // The input device's reading is the sensor stamp of the request.
        let (v, omega, origin_ns) = match &mut self.input {
            Input::Script => {
                let (v, omega) = self.scenario.user_command_at(t);
                (v, omega, now_ns)
            }
            Input::Head(j) => head_request(j, now_ns, inputs.head, &mut status),
            Input::Gaze(g) => gaze_request(g, now_ns, inputs, &mut status),
            Input::Hand(p) => hand_request(p, now_ns, inputs.hand, &mut status),
            Input::Choice(c) => (0.0, 0.0, c.step(now_ns, inputs, &mut status)),
        };
        let header = Header {
            seq: 0,
            stamp_ns: now_ns,
            origin_ns,
        };
        let cmd_user = VelocityCommand {
            header,
            v,
            omega,
            ..Default::default()
        };
        (status.header, status.v, status.omega) = (header, v, omega);
        if let Some(name) = match &mut self.input {
            Input::Choice(c) => c.take_named(),
            _ => None,
        } {
            self.name_here(&name, now_ns, inputs);
        }
        let n = &self.naming;
        (status.naming, status.namings, status.named) = (n.state, n.count, n.name);
        status.naming_note = n.note;
        if let (Some(n), Some(routes)) = (&self.navigator, inputs.routes) {
            status.route_places = n.places_of(now_ns, &navigator_inputs(inputs), routes);
        }
        let goal = match &self.input {
            Input::Gaze(g) => g.goal(),
            Input::Choice(c) => c.goal(),
            _ => self.goal(t, header),
        };
        // A journey under way drives; its end (arrived, refused) leaves the goal cancelled.
        let goal = journey_goal.or(goal.filter(|_| route.is_none()));
        if let Some(g) = goal {
            (status.goal_id, status.goal_active) = (g.goal_id, g.active);
        }
        let route = route.map(|r| RouteStatus { header, ..r });
        HmiOutput {
            cmd_user,
            goal,
            status,
            route,
        }
    }

    /// A new calibration request starts the head joystick's calibration again.
    fn on_request(&mut self, now_ns: u64, inputs: &HmiInputs) {
        let stamp = self.request_stamp_ns;
        let Some(r) = inputs.request.filter(|r| r.header.stamp_ns != stamp) else {
            return;
        };
        self.request_stamp_ns = r.header.stamp_ns;
        match r.request {
            HMI_REQUEST_GOTO => self.go_to(r.place.as_str()),
            HMI_REQUEST_DESCRIBE => self.describe(r.text.as_str()),
            HMI_REQUEST_NAME_HERE => self.name_here(r.place.as_str(), now_ns, inputs),
            HMI_REQUEST_CANCEL => {
                if let Some(n) = &mut self.navigator {
                    n.cancel();
                }
            }
            _ => {}
        }
        if r.request == HMI_REQUEST_CALIBRATE {
            match &mut self.input {
                Input::Head(j) => j.calibrate(),
                Input::Gaze(g) => g.calibrate(),
                Input::Choice(c) => c.calibrate(),
                Input::Script | Input::Hand(_) => {}
            }
        }
    }

    fn goal(&mut self, t: f64, header: Header) -> Option<NavGoal> {
        while self
            .scenario
            .goals
            .get(self.goals_sent)
            .is_some_and(|g| g.t <= t)
        {
            self.goals_sent += 1;
        }
        self.goals_sent.checked_sub(1).map(|i| {
            let g = &self.scenario.goals[i];
            let [x, y, theta] = world_to_odom(self.scenario.start, g.pose);
            NavGoal {
                header,
                pose: Pose2::new(x, y, theta),
                goal_id: i as u32 + 1,
                active: 1,
                speed: g.speed,
            }
        })
    }
}

/// The gaze input: never a velocity of its own (planning drives), the target and the dwell
/// on `hmi/status`.
fn gaze_request(
    g: &mut GazeInput,
    now_ns: u64,
    inputs: &HmiInputs,
    status: &mut HmiStatus,
) -> (f64, f64, u64) {
    let (joystick, out) = g.step(now_ns, inputs.head, inputs.odom, inputs.grid);
    set_head_status(status, joystick);
    status.input = INPUT_GAZE;
    [status.gaze_x, status.gaze_y] = out.target.unwrap_or([f64::NAN; 2]);
    status.dwell = out.dwell;
    status.direction = out.direction.map_or(0, |d| d.code());
    status.directions = out.directions;
    (0.0, 0.0, inputs.head.map_or(now_ns, |h| h.header.origin_ns))
}

/// A tracker message as the head joystick reads it.
pub(crate) fn reading(h: &HeadOrientation) -> Reading {
    Reading {
        stamp_ns: h.header.stamp_ns,
        pitch: h.pitch,
        roll: h.roll,
        yaw: h.yaw,
    }
}

/// The head joystick's request and status for the newest tracker reading.
fn head_request(
    j: &mut HeadJoystick,
    now_ns: u64,
    head: Option<&HeadOrientation>,
    status: &mut HmiStatus,
) -> (f64, f64, u64) {
    let ((v, omega), s) = j.step(now_ns, head.map(reading));
    status.input = INPUT_HEAD_JOYSTICK;
    set_head_status(status, s);
    (v, omega, head.map_or(now_ns, |h| h.header.origin_ns))
}

pub(crate) fn set_head_status(status: &mut HmiStatus, s: JoystickStatus) {
    match s {
        JoystickStatus::Driving => status.state = HMI_DRIVING,
        JoystickStatus::Rearming => status.state = HMI_REARMING,
        JoystickStatus::TrackerFault(f) => {
            status.state = HMI_INPUT_FAULT;
            status.tracker_fault = f.code();
        }
        JoystickStatus::Calibrating {
            phase,
            fraction,
            refused,
        } => {
            status.state = HMI_CALIBRATING;
            status.calibration_phase = phase.code();
            status.calibration_progress = fraction;
            status.calibration_refused = match refused {
                Some(rolland_head::CalibrationError::TooSmall { axis: "pitch", .. }) => 1,
                Some(_) => 2,
                None => 0,
            };
        }
    }
}

/// The hand joystick's request: a silent, stale, non-finite or out-of-travel stick stops.
fn hand_request(
    p: &HandParams,
    now_ns: u64,
    hand: Option<&HandJoystick>,
    status: &mut HmiStatus,
) -> (f64, f64, u64) {
    status.input = INPUT_HAND_JOYSTICK;
    let fresh =
        hand.filter(|h| now_ns.saturating_sub(h.header.stamp_ns) as f64 <= p.timeout_ms * 1e6);
    let Some(h) = fresh else {
        status.state = HMI_INPUT_FAULT;
        status.tracker_fault = TRACKER_SILENT;
        return (0.0, 0.0, now_ns);
    };
    match p.request(h.forward, h.left) {
        Some((v, omega)) => (v, omega, h.header.origin_ns),
        None => {
            status.state = HMI_INPUT_FAULT;
            status.tracker_fault = if h.forward.is_finite() && h.left.is_finite() {
                TRACKER_OUT_OF_RANGE
            } else {
                TRACKER_NOT_FINITE
            };
            (0.0, 0.0, now_ns)
        }
    }
}

/// Scenario goals are given in the world frame; odometry starts at the origin of its own
/// frame at the start pose (as a localiser would, the scripted user knows where that was).
pub fn world_to_odom(start: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let (s, c) = start[2].sin_cos();
    let (dx, dy) = (p[0] - start[0], p[1] - start[1]);
    [
        c * dx + s * dy,
        -s * dx + c * dy,
        rolland_chair::normalize_angle(p[2] - start[2]),
    ]
}

/// `hmi`: the user interfaces (script, head joystick, hand joystick), publishing `cmd/user`,
/// `nav/goal` and `hmi/status`. A restarted hmi resumes the script where the run is; a
/// restarted head joystick calibrates again (the chair stands meanwhile).
impl rolland_process::Process for HmiState {
    const BINARY: &'static str = "rolland-hmi";
    const NEEDS: Needs = Needs {
        scenario: true,
        world: true,
    };
    const RESOURCE: &'static str = "route graph";
    type Params = HmiParams;
    /// The floor plan journeys drive on, if the world has annotations.
    type Resource = Option<Arc<FloorPlan>>;
    type Ports<B: Bus> = HmiPorts<B>;

    fn open<B: Bus>(bus: &mut B) -> Result<HmiPorts<B>, PortError> {
        Ok(HmiPorts {
            head: bus.reader(topics::IMU_HEAD)?,
            hand: bus.reader(topics::JOYSTICK_HAND)?,
            odom: bus.reader(topics::ODOM)?,
            grid: bus.reader(topics::GRID_DISTANCE)?,
            request: bus.reader(topics::HMI_REQUEST)?,
            correction: bus.reader(topics::MAP_CORRECTION)?,
            trajectory: bus.reader(topics::NAV_TRAJECTORY)?,
            doors: bus.reader(topics::MAP_DOORS)?,
            routes: bus.reader(topics::HMI_ROUTES)?,
            bci: bus.reader(topics::HMI_BCI)?,
            user: bus.writer(topics::CMD_USER)?,
            goal: bus.writer(topics::NAV_GOAL)?,
            status: bus.writer(topics::HMI_STATUS)?,
            route: bus.writer(topics::NAV_ROUTE)?,
        })
    }
    fn check(params: &HmiParams, setting: &Setting) -> Result<(), SetupError> {
        let scenario = setting.scenario()?;
        let named = |e: String| SetupError::Params(format!("processes.{}.{e}", setting.name));
        params.journey.validate("params.journey").map_err(named)?;
        Input::choose(params, scenario, setting.chair.geometry.eye)
            .map(|_| ())
            .map_err(named)
    }
    fn prepare(
        _: &HmiParams,
        setting: &Setting,
        _: Option<Vec<u8>>,
    ) -> Result<rolland_process::Prepared<Self::Resource>, SetupError> {
        Ok((floor_plan(setting)?, None, None))
    }
    fn set_up(
        params: &HmiParams,
        setting: &Setting,
        plan: Self::Resource,
    ) -> Result<Self, SetupError> {
        let scenario = setting.scenario()?;
        let input = Input::choose(params, scenario, setting.chair.geometry.eye)
            .map_err(|e| SetupError::Params(format!("processes.{}.{e}", setting.name)))?;
        let mut hmi = HmiState::with_input(scenario, setting.epoch_ns, input);
        if let Some(plan) = plan {
            hmi = hmi.with_floor_plan(plan, params.journey.clone());
            let file = scenario.annotations_path().map(names_file::NamesFile::new);
            hmi.names_file = file.transpose().map_err(SetupError::Params)?;
        }
        hmi.resume_at(setting.now_ns);
        Ok(hmi)
    }
    fn cycle<B: Bus>(&mut self, now_ns: u64, p: &mut HmiPorts<B>) -> Result<(), StepError> {
        p.head.refresh()?;
        p.hand.refresh()?;
        p.request.refresh()?;
        let gaze = matches!(self.input, Input::Gaze(_));
        let choice = matches!(self.input, Input::Choice(_));
        let journeys = self.navigator.is_some();
        if gaze || journeys || choice {
            p.odom.refresh()?;
            p.grid.refresh()?;
        }
        if journeys || choice {
            p.trajectory.refresh()?;
        }
        if journeys {
            p.correction.refresh()?;
            p.doors.refresh()?;
        }
        if choice {
            p.routes.refresh()?;
            p.bci.refresh()?;
        }
        let inputs = HmiInputs {
            head: p.head.latest(),
            hand: p.hand.latest(),
            odom: p.odom.latest().filter(|_| gaze || journeys || choice),
            grid: p.grid.latest().filter(|_| gaze || journeys || choice),
            request: p.request.latest(),
            correction: p.correction.latest().filter(|_| journeys),
            trajectory: p.trajectory.latest().filter(|_| journeys || choice),
            doors: p.doors.latest().filter(|_| journeys),
            routes: p.routes.latest().filter(|_| choice),
            bci: p.bci.latest().filter(|_| choice),
        };
        let mut out = self.step(now_ns, &inputs);
        self.save_names(&mut out.status);
        p.user.write_copy(&out.cmd_user)?;
        p.status.write_copy(&out.status)?;
        if let Some(g) = out.goal {
            p.goal.write_copy(&g)?;
        }
        if let Some(r) = out.route {
            p.route.write_copy(&r)?;
        }
        Ok(())
    }
}

/// What the navigator reads of the hmi's inputs.
fn navigator_inputs<'a>(inputs: &HmiInputs<'a>) -> NavigatorInputs<'a> {
    NavigatorInputs {
        correction: inputs.correction,
        odom: inputs.odom,
        trajectory: inputs.trajectory,
        grid: inputs.grid,
    }
}

/// The floor plan of the scenario's world with its route graph, if it has annotations.
fn floor_plan(setting: &Setting) -> Result<Option<Arc<FloorPlan>>, SetupError> {
    let (scenario, map) = (setting.scenario()?, setting.world()?);
    let prepare = |e: String| SetupError::Prepare(format!("processes.{}: {e}", setting.name));
    let Some(a) = rolland_routegraph::Annotations::of_scenario(scenario, map)
        .map_err(|e| prepare(e.to_string()))?
    else {
        return Ok(None);
    };
    let params = rolland_routegraph::VoronoiParams::default();
    let graph = rolland_routegraph::RouteGraph::build(map, a, &params)
        .map_err(|e| prepare(e.to_string()))?;
    Ok(Some(Arc::new(FloorPlan {
        map: map.clone(),
        graph,
    })))
}

/// The ports of [`HmiState`] as a process.
pub struct HmiPorts<B: Bus> {
    head: B::Reader<HeadOrientation>,
    hand: B::Reader<HandJoystick>,
    odom: B::Reader<Odometry>,
    grid: B::Reader<DistanceGrid>,
    request: B::Reader<HmiRequest>,
    correction: B::Reader<MapCorrection>,
    trajectory: B::Reader<Trajectory>,
    doors: B::Reader<DoorList>,
    routes: B::Reader<RouteSet>,
    bci: B::Reader<BciCommand>,
    user: B::Writer<VelocityCommand>,
    goal: B::Writer<NavGoal>,
    status: B::Writer<HmiStatus>,
    route: B::Writer<RouteStatus>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    impl HmiState {
        fn step0(&mut self, now_ns: u64) -> HmiOutput {
            self.step(now_ns, &HmiInputs::default())
        }
    }

    #[test]
    fn plays_the_script_and_holds_the_current_goal_in_the_odometry_frame() {
        let s = Scenario::parse(
            "duration_s = 5\n[world]\nbuiltin = \"office\"\n[start]\npose = [2, 6, 0]\n[[user]]\nt = 1\nv = 0.5\nomega = 0\n[[goal]]\nt = 2\npose = [5, 6, 0]\n",
            Path::new("s.toml"),
        )
        .unwrap();
        let mut h = HmiState::new(&s, 1_000);
        assert_eq!(h.step0(1_000 + 500_000_000).cmd_user.v, 0.0);
        assert_eq!(h.step0(1_000 + 1_500_000_000).cmd_user.v, 0.5);
        assert!(h.step0(1_000 + 1_900_000_000).goal.is_none());
        let g = h.step0(1_000 + 2_000_000_000).goal.expect("the goal");
        // In the odometry frame: 3 m ahead of the start.
        assert_eq!((g.pose.x, g.pose.y, g.goal_id), (3.0, 0.0, 1));
        assert_eq!(
            h.step0(1_000 + 2_100_000_000).goal.map(|g| g.goal_id),
            Some(1)
        );
        let mut h2 = HmiState::new(&s, 1_000);
        h2.resume_at(1_000 + 3_000_000_000);
        assert_eq!(
            h2.step0(1_000 + 3_000_000_000).goal.map(|g| g.goal_id),
            Some(1)
        );
    }

    fn head_hmi() -> HmiState {
        let s = Scenario::parse(
            "duration_s = 60\n[world]\nbuiltin = \"office\"\n[start]\npose = [2, 6, 0]\n\
             [user]\nmodel = \"head\"\nparticipant = \"trained\"\ncourse = [[2, 6], [9, 6]]\n",
            Path::new("s.toml"),
        )
        .unwrap();
        let input = Input::choose(&HmiParams::default(), &s, [0.25, 0.0, 1.2]).unwrap();
        assert!(matches!(input, Input::Head(_)));
        HmiState::with_input(&s, 0, input)
    }

    const MS: u64 = 1_000_000;

    fn reading(t_ms: u64, pitch_deg: f64, roll_deg: f64) -> HeadOrientation {
        let jitter = 1e-5 * ((t_ms / 20) % 5) as f64;
        HeadOrientation {
            header: Header {
                seq: t_ms,
                stamp_ns: t_ms * MS,
                origin_ns: t_ms * MS,
            },
            pitch: pitch_deg.to_radians() + jitter,
            roll: roll_deg.to_radians() + jitter,
            yaw: 0.3 + jitter,
        }
    }

    /// Drives `h` at 50 Hz from `from_ms` for `ms` with the head at (pitch, roll), the tracker
    /// at 100 Hz; the last output.
    fn drive(h: &mut HmiState, from_ms: u64, ms: u64, pitch: f64, roll: f64) -> HmiOutput {
        let mut out = None;
        for t in (from_ms..from_ms + ms).step_by(20) {
            let r = reading(t, pitch, roll);
            out = Some(h.step(
                t * MS,
                &HmiInputs {
                    head: Some(&r),
                    ..Default::default()
                },
            ));
        }
        out.expect("a step")
    }

    /// Calibrates (±40°), rests and pitches forward: the chair is asked to drive.
    fn calibrated_and_driving() -> (HmiState, u64) {
        let mut h = head_hmi();
        let mut t = 0;
        for (pitch, roll) in [(40.0, 0.0), (-40.0, 0.0), (0.0, 40.0), (0.0, -40.0)] {
            let out = drive(&mut h, t, 2020, pitch, roll);
            assert_eq!(out.cmd_user.v, 0.0, "no motion while calibrating");
            t += 2020;
        }
        let out = drive(&mut h, t, 600, 0.0, 0.0);
        assert_eq!(out.status.state, HMI_DRIVING, "{:?}", out.status);
        let out = drive(&mut h, t + 600, 400, 30.0, 0.0);
        assert!(out.cmd_user.v > 0.3, "{:?}", out.cmd_user);
        (h, t + 1000)
    }

    #[test]
    fn the_head_joystick_calibrates_then_drives_and_says_what_it_does() {
        let mut h = head_hmi();
        let out = drive(&mut h, 0, 500, 30.0, 0.0);
        assert_eq!(out.cmd_user.v, 0.0, "uncalibrated: no motion");
        assert_eq!(
            (
                out.status.input,
                out.status.state,
                out.status.calibration_phase
            ),
            (INPUT_HEAD_JOYSTICK, HMI_CALIBRATING, 1)
        );
        let (_, _) = calibrated_and_driving();
    }

    #[test]
    fn each_tracker_fault_stops_the_chair_and_is_named() {
        // (fault, what the tracker sends from the fault on, the code on hmi/status)
        type Tracker = fn(u64) -> Option<HeadOrientation>;
        let cases: [(&str, Tracker, u32); 4] = [
            ("silent", |_| None, TRACKER_SILENT),
            (
                "frozen",
                |t| {
                    Some(HeadOrientation {
                        header: Header {
                            stamp_ns: t * MS,
                            ..Default::default()
                        },
                        pitch: 0.5,
                        roll: 0.0,
                        yaw: 0.0,
                    })
                },
                TRACKER_FROZEN,
            ),
            (
                "not finite",
                |t| {
                    Some(HeadOrientation {
                        pitch: f64::NAN,
                        ..reading(t, 30.0, 0.0)
                    })
                },
                TRACKER_NOT_FINITE,
            ),
            (
                "out of range",
                |t| {
                    Some(HeadOrientation {
                        pitch: 2.0,
                        ..reading(t, 30.0, 0.0)
                    })
                },
                TRACKER_OUT_OF_RANGE,
            ),
        ];
        for (name, faulty, code) in cases {
            let (mut h, t0) = calibrated_and_driving();
            let mut last_good = reading(t0, 30.0, 0.0);
            let mut out = None;
            for t in (t0..t0 + 800).step_by(20) {
                let r = faulty(t);
                // A silent tracker leaves its last reading in the port.
                let r = match r {
                    Some(r) => r,
                    None => last_good,
                };
                last_good = r;
                out = Some(h.step(
                    t * MS,
                    &HmiInputs {
                        head: Some(&r),
                        ..Default::default()
                    },
                ));
            }
            let out = out.expect("a step");
            assert_eq!(out.cmd_user.v, 0.0, "{name}: the chair must stop");
            assert_eq!(
                (out.status.state, out.status.tracker_fault),
                (HMI_INPUT_FAULT, code),
                "{name}"
            );
        }
        // Negative control: the same time with a healthy tracker keeps driving.
        let (mut h, t0) = calibrated_and_driving();
        let out = drive(&mut h, t0, 800, 30.0, 0.0);
        assert!(out.cmd_user.v > 0.3 && out.status.tracker_fault == 0);
    }

    #[test]
    fn a_calibration_request_stops_the_chair_and_calibrates_again() {
        let (mut h, t0) = calibrated_and_driving();
        let req = |seq: u64| HmiRequest {
            header: Header {
                seq,
                stamp_ns: t0 * MS,
                origin_ns: t0 * MS,
            },
            request: HMI_REQUEST_CALIBRATE,
            ..Default::default()
        };
        let r = reading(t0, 30.0, 0.0);
        let q = req(1);
        let inputs = HmiInputs {
            head: Some(&r),
            request: Some(&q),
            ..Default::default()
        };
        let out = h.step(t0 * MS, &inputs);
        assert_eq!(out.cmd_user.v, 0.0);
        assert_eq!(
            (out.status.state, out.status.calibration_phase),
            (HMI_CALIBRATING, 1)
        );
        // The same request, seen again, does not start it over; a calibration follows.
        let mut t = t0 + 20;
        for (pitch, roll) in [(40.0, 0.0), (-40.0, 0.0), (0.0, 40.0), (0.0, -40.0)] {
            for k in (t..t + 2020).step_by(20) {
                let r = reading(k, pitch, roll);
                let inp = HmiInputs {
                    head: Some(&r),
                    request: Some(&q),
                    ..Default::default()
                };
                h.step(k * MS, &inp);
            }
            t += 2020;
        }
        let out = drive(&mut h, t, 600, 0.0, 0.0);
        assert_eq!(out.status.state, HMI_DRIVING, "{:?}", out.status);
        // Negative control: without a request the chair kept driving (calibrated_and_driving).
    }

    #[test]
    fn the_tracker_fault_codes_are_the_libraries() {
        use rolland_head::TrackerFault as F;
        for (f, code) in [
            (F::Silent, TRACKER_SILENT),
            (F::Frozen, TRACKER_FROZEN),
            (F::NotFinite, TRACKER_NOT_FINITE),
            (F::OutOfRange, TRACKER_OUT_OF_RANGE),
        ] {
            assert_eq!(f.code(), code, "{f}");
        }
    }

    #[test]
    fn a_faulty_hand_joystick_stops_the_chair() {
        let p = HandParams::default();
        let stick = |t_ms: u64, forward: f64| HandJoystick {
            header: Header {
                stamp_ns: t_ms * MS,
                ..Default::default()
            },
            forward,
            left: 0.0,
        };
        let mut st = HmiStatus::default();
        let (v, ..) = hand_request(&p, 10 * MS, Some(&stick(10, 0.5)), &mut st);
        assert!(
            v > 0.4 && st.state == HMI_DRIVING,
            "negative control: a healthy stick drives"
        );
        for (s, now_ms, code) in [
            (None, 10, TRACKER_SILENT),
            (Some(stick(0, 0.5)), 500, TRACKER_SILENT),
            (Some(stick(10, f64::NAN)), 10, TRACKER_NOT_FINITE),
            (Some(stick(10, 3.0)), 10, TRACKER_OUT_OF_RANGE),
        ] {
            let mut st = HmiStatus::default();
            let (v, w, _) = hand_request(&p, now_ms * MS, s.as_ref(), &mut st);
            assert_eq!(
                (v, w, st.state, st.tracker_fault),
                (0.0, 0.0, HMI_INPUT_FAULT, code)
            );
        }
    }

    #[test]
    fn bad_params_name_the_field() {
        let s = head_hmi().scenario;
        let mut p = HmiParams::default();
        p.head.transfer_omega = "quartic".into();
        let e = Input::choose(&p, &s, [0.25, 0.0, 1.2])
            .err()
            .expect("refused");
        assert!(
            e.contains("params.head.transfer_omega") && e.contains("quartic"),
            "{e}"
        );
        let mut p = HmiParams::default();
        p.head.dynamic_roll = 1.5;
        let e = Input::choose(&p, &s, [0.25, 0.0, 1.2])
            .err()
            .expect("refused");
        assert!(e.contains("params.head.dynamic_roll"), "{e}");
        let p = HmiParams {
            input: "feet".into(),
            ..Default::default()
        };
        assert!(Input::choose(&p, &s, [0.25, 0.0, 1.2])
            .err()
            .expect("refused")
            .contains("params.input"));
    }
}
