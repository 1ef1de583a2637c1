//! Simulated people: a person in the chair steering along a reference course with the head
//! tracker or a hand joystick, seeing the chair's motion and the display (`hmi/status`).
//!
//! The person sees the chair's pose a reaction time late, aims at a point a lookahead ahead
//! on the course (pure pursuit), wants the cruising speed on straights and less when the aim
//! is far off or the end is near, and moves the device to get it, correcting the pitch (or
//! the stick) by the speed they see against the speed they want. The head is a damped
//! second-order system (overshoot), with tremor and noise on top. An untrained head user
//! steers straight sections the way the thesis saw (A.7 §IV-B): nothing until the course
//! is visibly off, then a roll of up to ±40° until it is back, in alternation; a trained one
//! steers continuously. During a calibration the person takes the posture the display asks
//! for, and rests the head when it asks for rest.

use crate::bci_person::{first_turn, look, wanted, Looking, STOP_BEFORE_M};
use crate::gauss;
use crate::route_person::{
    decide, gesture, no_route_nearer, Gesturing, NodToward, SeenRoute, AIM_AHEAD_M, END_M,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rolland_chair::normalize_angle;
use rolland_messages::*;
use rolland_world::scenario::{Participant, PersonModel, PersonSpec};

const DT_HISTORY_S: f64 = 0.01;
const HISTORY: usize = 128;
/// What the person believes full deflection gives: m/s, rad/s.
const V_TOP: f64 = 1.0;
const OMEGA_TOP: f64 = 0.8;
/// The dead zone the person has learnt to get past (the joystick's is 10°).
const BELIEVED_DEAD_ZONE: f64 = 0.21;
/// How far ahead along the course a gaze user looks, m (the hmi takes up to 3.5 m).
const GAZE_REACH_M: f64 = 3.0;

/// The person's traits, drawn per participant from the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traits {
    pub reaction_s: f64,
    pub lookahead_m: f64,
    pub cruise_mps: f64,
    /// Comfortable head deflection from rest to each side, rad.
    pub pitch_range: f64,
    pub roll_range: f64,
    pub rest_pitch: f64,
    pub rest_roll: f64,
    /// Head dynamics: natural frequency (Hz) and damping ratio.
    pub head_hz: f64,
    pub head_damping: f64,
    /// Tremor: amplitude (rad) at about 5 Hz, and noise per reading (rad).
    pub tremor: f64,
    pub noise: f64,
    /// Intermittent steering on straights (untrained head users): the aim error that starts
    /// a correction (rad) and the roll share of the range of that correction; 0: continuous.
    pub correction_threshold: f64,
    pub correction_share: f64,
}

impl Traits {
    pub fn draw(model: PersonModel, participant: Participant, rng: &mut impl Rng) -> Self {
        let mut u = |a: f64, b: f64| rng.gen_range(a..=b);
        let deg = f64::to_radians;
        let untrained = participant == Participant::Untrained;
        let (reaction_s, head_damping, tremor) = match (model, untrained) {
            (PersonModel::Hand, true) => (u(0.18, 0.28), 0.8, 0.0),
            (PersonModel::Hand, false) => (u(0.12, 0.2), 0.8, 0.0),
            (
                PersonModel::Head | PersonModel::Gaze | PersonModel::Routes | PersonModel::Bci,
                true,
            ) => (u(0.35, 0.6), u(0.35, 0.55), deg(u(0.5, 1.5))),
            (
                PersonModel::Head | PersonModel::Gaze | PersonModel::Routes | PersonModel::Bci,
                false,
            ) => (u(0.2, 0.3), u(0.6, 0.8), deg(u(0.3, 0.8))),
        };
        let intermittent = model == PersonModel::Head && untrained;
        Self {
            reaction_s,
            lookahead_m: u(1.2, 1.8),
            cruise_mps: u(0.8, 1.0),
            pitch_range: deg(u(35.0, 50.0)),
            roll_range: deg(u(35.0, 48.0)),
            rest_pitch: deg(u(-3.0, 3.0)),
            rest_roll: deg(u(-3.0, 3.0)),
            head_hz: u(1.0, 1.6),
            head_damping,
            tremor,
            noise: if model == PersonModel::Head {
                deg(0.2)
            } else {
                0.01
            },
            correction_threshold: if intermittent { deg(u(3.0, 6.0)) } else { 0.0 },
            correction_share: if intermittent { u(0.6, 1.0) } else { 0.0 },
        }
    }
}

/// What the person does with the device this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeviceInput {
    /// Head orientation (pitch, roll, yaw), rad.
    Head { pitch: f64, roll: f64, yaw: f64 },
    /// Stick deflection (forward, left) in [−1, 1].
    Hand { forward: f64, left: f64 },
    /// The BCI's light looked at (`rolland_bci::STIMULATION_HZ`'s index), if any.
    Bci { light: Option<usize> },
}

/// A damped second-order axis: the head moving toward where the person wants it.
#[derive(Debug, Clone, Copy, Default)]
struct Axis {
    angle: f64,
    rate: f64,
}

impl Axis {
    fn follow(&mut self, target: f64, hz: f64, damping: f64, dt: f64) -> f64 {
        let wn = std::f64::consts::TAU * hz;
        let accel = wn * wn * (target - self.angle) - 2.0 * damping * wn * self.rate;
        self.rate += accel * dt;
        self.angle += self.rate * dt;
        self.angle
    }
}

pub struct Person {
    model: PersonModel,
    pub traits: Traits,
    course: Vec<[f64; 2]>,
    rng: ChaCha8Rng,
    tremor_phase: f64,
    /// Poses seen, one per 10 ms, newest at `next - 1`.
    history: [[f64; 3]; HISTORY],
    filled: usize,
    next: usize,
    last_t: Option<f64>,
    /// The course segment the person is on.
    segment: usize,
    speed_effort: f64,
    turn_effort: f64,
    /// Since when the chair has not moved although the person wants it to, s.
    stuck_since: Option<f64>,
    /// Getting free (turning on the spot, or backing off) until this time, s.
    freeing_until: f64,
    freeing: (f64, f64),
    /// The sign of the correction under way (intermittent steering), 0: none.
    correcting: f64,
    pitch: Axis,
    roll: Axis,
    arrived: bool,
    eye: [f64; 3],
    gaze: GazeChoice,
    /// The routes on the display, on the world, and the nod under way.
    routes: Vec<SeenRoute>,
    gesturing: Gesturing,
    /// Untrained: the share of nods given the wrong way.
    wrong_way: f64,
    /// Nods given the wrong way so far (the route choice's selection errors).
    pub wrong_choices: u32,
    /// A BCI user's eyes.
    looking: Looking,
}

/// A gaze user's choice of spot (the qualitative head joystick).
#[derive(Debug, Clone, Copy, Default)]
struct GazeChoice {
    /// The spot looked at, world frame.
    spot: Option<[f64; 2]>,
    /// The newest goal the display showed as sent, and since when the person waits for the
    /// chair to get there.
    goal_id: u32,
    waiting_since: Option<f64>,
    still_since: Option<f64>,
    /// How far ahead the person looks, m (shortened after a spot the chair did not reach).
    reach: f64,
}

impl Person {
    /// `eye`: the chair's eye point (x, y in base_link, height), where the gaze starts.
    pub fn new(spec: &PersonSpec, scenario_seed: u64, eye: [f64; 3]) -> Self {
        let seed = spec.seed.unwrap_or(scenario_seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e15_0002);
        let traits = Traits::draw(spec.model, spec.participant, &mut rng);
        let tremor_phase = rng.gen_range(0.0..std::f64::consts::TAU);
        Self {
            model: spec.model,
            traits,
            course: spec.course.clone(),
            rng,
            tremor_phase,
            history: [[0.0; 3]; HISTORY],
            filled: 0,
            next: 0,
            last_t: None,
            segment: 0,
            speed_effort: 0.0,
            turn_effort: 0.0,
            stuck_since: None,
            freeing_until: 0.0,
            freeing: (0.0, 0.0),
            correcting: 0.0,
            pitch: Axis {
                angle: traits.rest_pitch,
                rate: 0.0,
            },
            roll: Axis {
                angle: traits.rest_roll,
                rate: 0.0,
            },
            arrived: false,
            eye,
            gaze: GazeChoice {
                reach: GAZE_REACH_M,
                ..Default::default()
            },
            routes: Vec::with_capacity(MAX_ROUTES),
            gesturing: Gesturing::Looking,
            wrong_way: match spec.participant {
                Participant::Untrained => 0.1,
                Participant::Trained => 0.0,
            },
            wrong_choices: 0,
            looking: Looking::Around,
        }
    }

    /// The routes the display shows (`hmi/routes`, odometry frame), put on the world with the
    /// chair at `odom` and truly at `truth`: what the person sees of them.
    pub fn see_routes(&mut self, set: Option<&RouteSet>, odom: [f64; 3], truth: [f64; 3]) {
        self.routes.clear();
        let Some(set) = set else {
            return;
        };
        let (s, c) = (truth[2] - odom[2]).sin_cos();
        for r in &set.routes[..(set.count as usize).min(MAX_ROUTES)] {
            // Where the chair would drive for it (short of the grid's edge).
            let goal = rolland_routegraph::route_set::goal_of(r);
            let world = |x: f64, y: f64| {
                let (dx, dy) = (x - odom[0], y - odom[1]);
                [truth[0] + c * dx - s * dy, truth[1] + s * dx + c * dy]
            };
            let n = (r.point_count as usize).min(MAX_ROUTE_POINTS);
            let points = r.points[..n].iter().map(|p| [p[0] as f64, p[1] as f64]);
            let target = world(goal.x, goal.y);
            let mut seen = SeenRoute::to(r.name, target, first_turn(points, odom));
            // The line as far as the chair would drive: its places, the goal last.
            for (k, p) in r.points[..n.saturating_sub(1)].iter().enumerate() {
                seen.line[k] = world(p[0] as f64, p[1] as f64);
            }
            seen.line_len = n.max(1);
            seen.line[seen.line_len - 1] = target;
            self.routes.push(seen);
        }
    }

    /// The person has reached the end of the course and rests.
    pub fn arrived(&self) -> bool {
        self.arrived
    }

    /// One tick at `t` s: the chair's true pose (world) and the display.
    pub fn step(&mut self, t: f64, pose: [f64; 3], display: Option<&HmiStatus>) -> DeviceInput {
        let dt = self
            .last_t
            .map_or(DT_HISTORY_S, |l| (t - l).clamp(0.0, 0.1));
        self.last_t = Some(t);
        self.remember(pose);
        let seen = self.seen(self.traits.reaction_s);
        let before = self.seen(self.traits.reaction_s + 0.2);
        let seen_motion = Motion {
            v: (seen[0] - before[0]).hypot(seen[1] - before[1]) / 0.2,
            omega: normalize_angle(seen[2] - before[2]) / 0.2,
        };
        let (v_want, aim) = self.intent(seen);
        let want = self.unless_stuck(t, v_want, aim, seen_motion);
        match self.model {
            PersonModel::Gaze => self.gaze(t, pose, seen_motion, dt, display),
            PersonModel::Routes => self.choose_route(t, pose, dt, display),
            PersonModel::Bci => self.look_at_lights(t, display),
            PersonModel::Hand => self.hand(want, seen_motion, dt),
            PersonModel::Head => self.head(t, want, seen_motion, dt, pose[2], aim, display),
        }
    }

    /// What the person wants: `(v, aim)` from the course, or, when the chair has stood for
    /// 1.5 s although they want to move (held by the safety layer), 2 s of getting free:
    /// turning on the spot toward the aim, or backing off if the aim is straight ahead.
    fn unless_stuck(&mut self, t: f64, v_want: f64, aim: f64, seen: Motion) -> Want {
        if t < self.freeing_until {
            let (v, omega) = self.freeing;
            return Want {
                v,
                omega,
                aim,
                freeing: true,
            };
        }
        if v_want > 0.1 && seen.v < 0.05 && seen.omega.abs() < 0.05 {
            let since = *self.stuck_since.get_or_insert(t);
            if t - since > 1.5 {
                self.stuck_since = None;
                self.freeing_until = t + 2.0;
                self.freeing = if aim.abs() > 0.3 {
                    (0.0, 0.5 * aim.signum())
                } else {
                    (-0.25, 0.0)
                };
            }
        } else {
            self.stuck_since = None;
        }
        let omega = self.pursuit_omega(v_want, aim);
        Want {
            v: v_want,
            omega,
            aim,
            freeing: false,
        }
    }

    fn remember(&mut self, pose: [f64; 3]) {
        self.history[self.next] = pose;
        self.next = (self.next + 1) % HISTORY;
        self.filled = (self.filled + 1).min(HISTORY);
    }

    /// The pose seen `delay_s` ago (the oldest remembered if earlier).
    fn seen(&self, delay_s: f64) -> [f64; 3] {
        let back = ((delay_s / DT_HISTORY_S).round() as usize + 1).min(self.filled.max(1));
        self.history[(self.next + HISTORY - back) % HISTORY]
    }

    /// The speed wanted and the aim error (rad, left positive) for the pose seen.
    fn intent(&mut self, p: [f64; 3]) -> (f64, f64) {
        let end = self.course[self.course.len() - 1];
        let to_end = (end[0] - p[0]).hypot(end[1] - p[1]);
        if to_end < 0.35 || self.arrived {
            self.arrived = true;
            return (0.0, 0.0);
        }
        let target = self.lookahead_point(p);
        let aim = normalize_angle((target[1] - p[1]).atan2(target[0] - p[0]) - p[2]);
        let slow_for_aim = (1.0 - aim.abs() / 1.2).clamp(0.25, 1.0);
        let slow_for_end = (to_end / 2.0).clamp(0.2, 1.0);
        (self.traits.cruise_mps * slow_for_aim * slow_for_end, aim)
    }

    /// The point a lookahead ahead of the chair's projection on the course.
    fn lookahead_point(&mut self, p: [f64; 3]) -> [f64; 2] {
        self.course_point_ahead(p, self.traits.lookahead_m)
    }

    /// The point `ahead` m along the course from the chair's projection on it.
    fn course_point_ahead(&mut self, p: [f64; 3], ahead: f64) -> [f64; 2] {
        // Move on along the course once past a segment's end.
        while self.segment + 2 < self.course.len() {
            let (a, b) = (self.course[self.segment], self.course[self.segment + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let s = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy).max(1e-9);
            if s < 1.0 {
                break;
            }
            self.segment += 1;
        }
        let mut left = ahead;
        let mut from = project(p, self.course[self.segment], self.course[self.segment + 1]);
        for i in self.segment + 1..self.course.len() {
            let to = self.course[i];
            let d = (to[0] - from[0]).hypot(to[1] - from[1]);
            if d >= left {
                let k = left / d;
                return [
                    from[0] + k * (to[0] - from[0]),
                    from[1] + k * (to[1] - from[1]),
                ];
            }
            left -= d;
            from = to;
        }
        from
    }

    /// The speed share asked of the device, corrected by the speed seen against the speed
    /// wanted (the person presses on while the chair is slower than wanted).
    fn speed_share(&mut self, want: &Want, seen: Motion, dt: f64) -> f64 {
        if want.v <= 0.0 || want.freeing {
            self.speed_effort = 0.0;
            return (want.v / V_TOP).clamp(-1.0, 0.0);
        }
        self.speed_effort = (self.speed_effort + 0.8 * (want.v - seen.v) * dt).clamp(-0.3, 0.5);
        (want.v / V_TOP + self.speed_effort).clamp(0.0, 1.0)
    }

    /// The turn share asked, corrected by the turn seen against the turn wanted (a device
    /// that turns less than believed is pressed further).
    fn turn_share(&mut self, want: &Want, seen: Motion, dt: f64) -> f64 {
        if want.omega == 0.0 {
            self.turn_effort = 0.0;
            return 0.0;
        }
        self.turn_effort =
            (self.turn_effort + 0.6 * (want.omega - seen.omega) * dt).clamp(-0.4, 0.4);
        (want.omega / OMEGA_TOP + self.turn_effort).clamp(-1.0, 1.0)
    }

    /// Pure pursuit's turn rate at the speed wanted; slow, a turn on the spot toward the aim.
    fn pursuit_omega(&self, v_want: f64, aim: f64) -> f64 {
        if v_want == 0.0 {
            return 0.0;
        }
        if v_want < 0.3 {
            return 0.6 * aim.signum() * aim.abs().min(0.5) / 0.5;
        }
        let kappa = 2.0 * aim.sin() / self.traits.lookahead_m;
        (kappa * v_want).clamp(-OMEGA_TOP, OMEGA_TOP)
    }

    fn hand(&mut self, want: Want, seen: Motion, dt: f64) -> DeviceInput {
        let forward = self.speed_share(&want, seen, dt);
        let left = self.turn_share(&want, seen, dt);
        let n = self.traits.noise;
        DeviceInput::Hand {
            forward: (forward + gauss(&mut self.rng, n)).clamp(-1.0, 1.0),
            left: (left + gauss(&mut self.rng, n)).clamp(-1.0, 1.0),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn head(
        &mut self,
        t: f64,
        want: Want,
        seen: Motion,
        dt: f64,
        heading: f64,
        aim: f64,
        display: Option<&HmiStatus>,
    ) -> DeviceInput {
        let tr = self.traits;
        let (pitch_share, roll_share) = match display.map(|d| (d.state, d.calibration_phase)) {
            // The display asks for a posture: the person takes it fully.
            Some((HMI_CALIBRATING, _)) => calibration_posture(display),
            Some((HMI_DRIVING, _)) => {
                let p = self.speed_share(&want, seen, dt);
                (p, self.roll_intent(&want, seen, dt))
            }
            // Not up yet, faulty, or asking for rest: the head rests.
            _ => {
                (self.speed_effort, self.turn_effort) = (0.0, 0.0);
                (0.0, 0.0)
            }
        };
        let calibrating = display.is_some_and(|d| d.state == HMI_CALIBRATING);
        let deflect = |share: f64, range: f64| {
            if calibrating {
                share * range
            } else if share.abs() < 0.02 {
                0.0
            } else {
                share.signum() * (BELIEVED_DEAD_ZONE + share.abs() * (range - BELIEVED_DEAD_ZONE))
            }
        };
        let pitch_target = tr.rest_pitch + deflect(pitch_share, tr.pitch_range);
        let roll_target = tr.rest_roll + deflect(roll_share, tr.roll_range);
        let pitch = self
            .pitch
            .follow(pitch_target, tr.head_hz, tr.head_damping, dt);
        let roll = self
            .roll
            .follow(roll_target, tr.head_hz, tr.head_damping, dt);
        let tremor = tr.tremor * (std::f64::consts::TAU * 5.0 * t + self.tremor_phase).sin();
        let n = tr.noise;
        DeviceInput::Head {
            pitch: (pitch + 0.3 * tremor + gauss(&mut self.rng, n)).clamp(-1.5, 1.5),
            roll: (roll + tremor + gauss(&mut self.rng, n)).clamp(-3.0, 3.0),
            // Looking toward where they are going: free, never an input.
            yaw: normalize_angle(heading + 0.7 * aim),
        }
    }

    /// A gaze user: looks at a spot on the course `reach` ahead and holds the gaze there
    /// until the display shows the goal sent; then looks ahead at rest (no spot) until the
    /// chair is within 0.8 m of the spot or has stopped short of it (then the next spot is
    /// nearer).
    fn gaze(
        &mut self,
        t: f64,
        pose: [f64; 3],
        seen: Motion,
        dt: f64,
        display: Option<&HmiStatus>,
    ) -> DeviceInput {
        let driving = display.filter(|d| d.state == HMI_DRIVING);
        let spot = driving.and_then(|d| self.gaze_spot(t, pose, seen, d));
        let tr = self.traits;
        let (pitch_target, yaw) = match spot {
            Some(s) => {
                let (sn, cs) = pose[2].sin_cos();
                let e = [
                    pose[0] + cs * self.eye[0] - sn * self.eye[1],
                    pose[1] + sn * self.eye[0] + cs * self.eye[1],
                ];
                let d = (s[0] - e[0]).hypot(s[1] - e[1]);
                (
                    tr.rest_pitch + self.eye[2].atan2(d),
                    (s[1] - e[1]).atan2(s[0] - e[0]),
                )
            }
            None => {
                // Calibrating: the posture asked; otherwise at rest, looking ahead.
                let share = calibration_posture(display);
                self.roll.follow(
                    tr.rest_roll + share.1 * tr.roll_range,
                    tr.head_hz,
                    tr.head_damping,
                    dt,
                );
                (tr.rest_pitch + share.0 * tr.pitch_range, pose[2])
            }
        };
        let pitch = self
            .pitch
            .follow(pitch_target, tr.head_hz, tr.head_damping, dt);
        let roll = if spot.is_some() {
            self.roll
                .follow(tr.rest_roll, tr.head_hz, tr.head_damping, dt)
        } else {
            self.roll.angle
        };
        let tremor = tr.tremor * (std::f64::consts::TAU * 5.0 * t + self.tremor_phase).sin();
        DeviceInput::Head {
            pitch: (pitch + 0.3 * tremor + gauss(&mut self.rng, tr.noise)).clamp(-1.5, 1.5),
            roll: (roll + tremor + gauss(&mut self.rng, tr.noise)).clamp(-3.0, 3.0),
            yaw: normalize_angle(yaw + 0.3 * tremor + gauss(&mut self.rng, tr.noise)),
        }
    }

    /// A route chooser: the calibration's postures when asked, otherwise nods toward the
    /// route wanted (`route_person`).
    fn choose_route(
        &mut self,
        t: f64,
        pose: [f64; 3],
        dt: f64,
        display: Option<&HmiStatus>,
    ) -> DeviceInput {
        let tr = self.traits;
        let (mut share, mut yaw) = (calibration_posture(display), 0.0);
        if let Some(d) = display.filter(|d| d.state == HMI_DRIVING) {
            let next = match self.gesturing {
                Gesturing::Looking => self.next_nod(pose, d),
                _ => None,
            };
            let ((pitch, rel_yaw), state) =
                gesture(self.gesturing, t, d.choice_commands, tr.reaction_s, || next);
            (share, yaw, self.gesturing) = ((pitch, 0.0), rel_yaw, state);
        }
        let pitch = self.pitch.follow(
            tr.rest_pitch + share.0 * tr.pitch_range,
            tr.head_hz,
            tr.head_damping,
            dt,
        );
        let roll = self.roll.follow(
            tr.rest_roll + share.1 * tr.roll_range,
            tr.head_hz,
            tr.head_damping,
            dt,
        );
        let tremor = tr.tremor * (std::f64::consts::TAU * 5.0 * t + self.tremor_phase).sin();
        DeviceInput::Head {
            pitch: (pitch + 0.3 * tremor + gauss(&mut self.rng, tr.noise)).clamp(-1.5, 1.5),
            roll: (roll + tremor + gauss(&mut self.rng, tr.noise)).clamp(-3.0, 3.0),
            yaw: normalize_angle(pose[2] + yaw + gauss(&mut self.rng, tr.noise)),
        }
    }

    /// A BCI user: looks at the light of the direction wanted (`bci_person`).
    fn look_at_lights(&mut self, t: f64, display: Option<&HmiStatus>) -> DeviceInput {
        let Some(d) = display.filter(|d| d.state == HMI_DRIVING) else {
            return DeviceInput::Bci { light: None };
        };
        let seen = self.seen(self.traits.reaction_s);
        let aim = self.course_point_ahead(seen, AIM_AHEAD_M);
        let end = self.course[self.course.len() - 1];
        self.arrived |= (end[0] - seen[0]).hypot(end[1] - seen[1]) < STOP_BEFORE_M;
        let (routes, arrived) = (&self.routes, self.arrived);
        let (light, looking) = look(
            self.looking,
            t,
            d.choice_commands,
            self.traits.reaction_s,
            || wanted(routes, seen, aim, arrived, d),
        );
        self.looking = looking;
        DeviceInput::Bci { light }
    }

    /// The next nod: toward the route wanted, or, at the course's end, ahead to stop.
    fn next_nod(&mut self, pose: [f64; 3], d: &HmiStatus) -> Option<NodToward> {
        let end = self.course[self.course.len() - 1];
        if (end[0] - pose[0]).hypot(end[1] - pose[1]) < END_M {
            self.arrived = true;
        }
        let (highlighted, chosen) = (d.highlighted, d.chosen);
        if self.arrived {
            let driving = chosen != Name::default() && chosen == highlighted;
            return driving.then_some(NodToward::Ahead);
        }
        let seen = self.seen(self.traits.reaction_s);
        let aim = self.course_point_ahead(seen, AIM_AHEAD_M);
        if no_route_nearer(&self.routes, seen, aim) {
            // Nearer the aim than anything offered: stop here, if driving.
            let driving = chosen != Name::default() && chosen == highlighted;
            return driving.then_some(NodToward::Ahead);
        }
        let nod = decide(&self.routes, seen, aim, highlighted, chosen)?;
        let wrong = self.rng.gen_bool(self.wrong_way) && nod != NodToward::Ahead;
        self.wrong_choices += wrong as u32;
        Some(match (nod, wrong) {
            (NodToward::Left, true) => NodToward::Right,
            (NodToward::Right, true) => NodToward::Left,
            (n, _) => n,
        })
    }

    /// The spot to look at now, if any.
    fn gaze_spot(
        &mut self,
        t: f64,
        pose: [f64; 3],
        seen: Motion,
        d: &HmiStatus,
    ) -> Option<[f64; 2]> {
        let end = self.course[self.course.len() - 1];
        if (end[0] - pose[0]).hypot(end[1] - pose[1]) < 0.6 {
            self.arrived = true;
        }
        if self.arrived {
            return None;
        }
        if d.goal_id > self.gaze.goal_id {
            self.gaze.goal_id = d.goal_id;
            self.gaze.waiting_since = Some(t);
        }
        if let Some(since) = self.gaze.waiting_since {
            let spot = self.gaze.spot.unwrap_or(end);
            let near = (spot[0] - pose[0]).hypot(spot[1] - pose[1]) < 0.8;
            let still = seen.v.abs() < 0.03 && seen.omega.abs() < 0.03;
            let still_for = match (still, self.gaze.still_since) {
                (false, _) => {
                    self.gaze.still_since = None;
                    0.0
                }
                (true, None) => {
                    self.gaze.still_since = Some(t);
                    0.0
                }
                (true, Some(s)) => t - s,
            };
            let gave_up = (t - since > 3.0 && still_for > 2.0) || t - since > 30.0;
            if !(near || gave_up) {
                return None;
            }
            self.gaze.reach = if near {
                GAZE_REACH_M
            } else {
                (self.gaze.reach - 0.5).max(1.5)
            };
            self.gaze.waiting_since = None;
            self.gaze.spot = None;
        }
        if self.gaze.spot.is_none() {
            let seen_pose = self.seen(self.traits.reaction_s);
            self.gaze.spot = Some(self.course_point_ahead(seen_pose, self.gaze.reach));
        }
        self.gaze.spot
    }

    /// The roll share: in a curve, continuous; on a straight, an untrained person corrects
    /// only once the aim is visibly off, and then fully, until the aim has crossed over.
    fn roll_intent(&mut self, want: &Want, seen: Motion, dt: f64) -> f64 {
        let share = self.turn_share(want, seen, dt);
        let (tr, aim) = (self.traits, want.aim);
        if tr.correction_threshold == 0.0 || share.abs() > 0.35 || want.freeing || want.v < 0.3 {
            self.correcting = 0.0;
            return share;
        }
        if self.correcting == 0.0 && aim.abs() > tr.correction_threshold {
            self.correcting = aim.signum();
        } else if self.correcting != 0.0 && aim * self.correcting <= 0.0 {
            self.correcting = 0.0;
        }
        self.correcting * tr.correction_share
    }
}

/// The posture the display asks for while calibrating, as (pitch, roll) shares of the
/// person's range (forward, back, left, right); (0, 0) otherwise.
fn calibration_posture(display: Option<&HmiStatus>) -> (f64, f64) {
    match display.map(|d| (d.state, d.calibration_phase)) {
        Some((HMI_CALIBRATING, 1)) => (1.0, 0.0),
        Some((HMI_CALIBRATING, 2)) => (-1.0, 0.0),
        Some((HMI_CALIBRATING, 3)) => (0.0, 1.0),
        Some((HMI_CALIBRATING, 4)) => (0.0, -1.0),
        _ => (0.0, 0.0),
    }
}

/// The chair's motion as the person sees it, m/s and rad/s.
#[derive(Debug, Clone, Copy)]
struct Motion {
    v: f64,
    omega: f64,
}

/// What the person wants of the chair this tick.
#[derive(Debug, Clone, Copy)]
struct Want {
    v: f64,
    omega: f64,
    /// The aim error, rad, left positive.
    aim: f64,
    /// Getting free after being held (no corrections, no pressing on).
    freeing: bool,
}

fn project(p: [f64; 3], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let s =
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy).max(1e-9)).clamp(0.0, 1.0);
    [a[0] + s * dx, a[1] + s * dy]
}
