use super::*;

const MS: u64 = 1_000_000;

fn route(name: &str, points: &[[f32; 2]]) -> RouteOption {
    let mut r = RouteOption {
        name: Name::new(name),
        ..RouteOption::default()
    };
    r.points[..points.len()].copy_from_slice(points);
    r.point_count = points.len() as u32;
    let (a, b) = (points[points.len() - 2], points[points.len() - 1]);
    let heading = ((b[1] - a[1]) as f64).atan2((b[0] - a[0]) as f64);
    r.target = Pose2::new(b[0] as f64, b[1] as f64, heading);
    r.goal = r.target;
    r
}

/// The chair at the origin facing east: a junction 1 m ahead, a way behind.
fn junction(stamp_ns: u64, east_end: f32) -> Box<RouteSet> {
    let mut set = RouteSet::boxed();
    let routes = [
        route("alfa", &[[0.0, 0.0], [1.0, 0.0], [east_end, 0.0]]),
        route("bravo", &[[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]]),
        route("charlie", &[[0.0, 0.0], [1.0, 0.0], [1.0, -3.0]]),
        route("delta", &[[0.0, 0.0], [-3.0, 0.0]]),
    ];
    set.routes[..4].copy_from_slice(&routes);
    set.count = 4;
    set.header.stamp_ns = stamp_ns;
    set
}

fn odom() -> Odometry {
    Odometry::default()
}

fn reached(goal: &NavGoal) -> Box<Trajectory> {
    let mut t = Trajectory::boxed();
    t.goal_id = goal.goal_id;
    t.status = TRAJ_REACHED;
    t
}

struct Rig {
    chooser: RouteChooser,
    t_ns: u64,
}

impl Rig {
    fn new(mode: ChoiceMode) -> Self {
        Self {
            chooser: RouteChooser::new(mode, ChoiceParams::default()),
            t_ns: 0,
        }
    }
    fn step(
        &mut self,
        set: Option<&RouteSet>,
        t: Option<&Trajectory>,
        c: Option<UserCommand>,
    ) -> ChoiceOutcome {
        self.t_ns += 100 * MS;
        self.chooser.step(self.t_ns, set, Some(&odom()), t, c)
    }
}

fn name(n: Option<Name>) -> &'static str {
    match n.as_ref().map(|n| n.as_str()) {
        Some("alfa") => "alfa",
        Some("bravo") => "bravo",
        Some("charlie") => "charlie",
        Some("delta") => "delta",
        Some(_) => "other",
        None => "none",
    }
}

#[test]
fn stepping_through_the_set_goes_left_to_right_from_the_route_ahead() {
    let mut rig = Rig::new(ChoiceMode::Select);
    let set = junction(1, 4.0);
    assert_eq!(name(rig.step(Some(&set), None, None).highlighted), "alfa");
    // Left to right: delta (behind, on the left going round), bravo, alfa, charlie.
    let next = |rig: &mut Rig| {
        name(
            rig.step(Some(&set), None, Some(UserCommand::Next))
                .highlighted,
        )
    };
    assert_eq!(next(&mut rig), "charlie");
    assert_eq!(next(&mut rig), "delta");
    assert_eq!(next(&mut rig), "bravo");
    let out = rig.step(Some(&set), None, Some(UserCommand::Previous));
    assert_eq!(name(out.highlighted), "delta");
    assert!(out.goal.is_none(), "browsing drives nowhere");
}

#[test]
fn confirm_drives_the_highlighted_route_and_confirming_it_again_stops() {
    let mut rig = Rig::new(ChoiceMode::Select);
    let set = junction(1, 4.0);
    rig.step(Some(&set), None, Some(UserCommand::Next));
    let out = rig.step(Some(&set), None, Some(UserCommand::Confirm));
    let goal = out.goal.unwrap();
    assert_eq!(name(out.chosen), "charlie");
    assert_eq!((goal.active, goal.pose.x, goal.pose.y), (1, 1.0, -3.0));
    let out = rig.step(Some(&set), None, Some(UserCommand::Confirm));
    assert_eq!(name(out.chosen), "none");
    let stop = out.goal.unwrap();
    assert_eq!((stop.active, stop.goal_id), (0, goal.goal_id));
    assert_eq!(out.note, NOTE_STOPPED);
}

#[test]
fn cancel_stops_at_any_time_in_either_mode() {
    for mode in [ChoiceMode::Select, ChoiceMode::Directions] {
        let mut rig = Rig::new(mode);
        let set = junction(1, 4.0);
        let go = match mode {
            ChoiceMode::Select => UserCommand::Confirm,
            ChoiceMode::Directions => UserCommand::Direction(Command::Left),
        };
        assert_eq!(rig.step(Some(&set), None, Some(go)).goal.unwrap().active, 1);
        let out = rig.step(Some(&set), None, Some(UserCommand::Cancel));
        assert_eq!(out.goal.unwrap().active, 0, "{mode:?}");
    }
}

#[test]
fn the_goal_follows_the_routes_target_and_a_vanished_route_stops() {
    let mut rig = Rig::new(ChoiceMode::Select);
    let first = rig.step(Some(&junction(1, 4.0)), None, Some(UserCommand::Confirm));
    let id = first.goal.unwrap().goal_id;
    // The corridor's end slides ahead: a new goal there.
    let out = rig.step(Some(&junction(2, 4.5)), None, None);
    let goal = out.goal.unwrap();
    assert_eq!((goal.pose.x, goal.active), (4.5, 1));
    assert!(goal.goal_id > id);
    // Missing for half a second: driving on (negative control of the stop below).
    let mut without = junction(3, 4.5);
    without.routes[0] = without.routes[3];
    without.count = 3;
    for k in 0..5 {
        without.header.stamp_ns = 3 + k;
        assert_eq!(rig.step(Some(&without), None, None).goal.unwrap().active, 1);
    }
    // Missing for longer than vanished_s: stopped.
    let mut out = rig.step(Some(&without), None, None);
    for _ in 0..10 {
        out = rig.step(Some(&without), None, None);
    }
    assert_eq!(out.goal.unwrap().active, 0);
    assert_eq!(out.note, NOTE_ROUTE_VANISHED);
}

#[test]
fn lost_odometry_stops_the_chair_within_vanished_s() {
    let mut rig = Rig::new(ChoiceMode::Select);
    let set = junction(1, 4.0);
    rig.step(Some(&set), None, Some(UserCommand::Confirm));
    let mut out = ChoiceOutcome::default();
    for k in 0..15 {
        out = rig
            .chooser
            .step(k * 100 * MS + 10, Some(&set), None, None, None);
    }
    assert_eq!(out.goal.unwrap().active, 0);
}

#[test]
fn a_route_chosen_from_the_set_ends_at_its_target() {
    let mut rig = Rig::new(ChoiceMode::Select);
    let set = junction(1, 4.0);
    let goal = rig
        .step(Some(&set), None, Some(UserCommand::Confirm))
        .goal
        .unwrap();
    let out = rig.step(Some(&set), Some(&reached(&goal)), None);
    assert_eq!((out.goal.unwrap().active, out.note), (0, NOTE_ARRIVED));
}

#[test]
fn a_turn_goes_on_straight_ahead_once_its_target_is_reached() {
    let mut rig = Rig::new(ChoiceMode::Directions);
    let set = junction(1, 4.0);
    let out = rig.step(
        Some(&set),
        None,
        Some(UserCommand::Direction(Command::Left)),
    );
    assert_eq!(name(out.chosen), "bravo");
    // At the northern end, facing north: ahead is a new corridor going on north.
    let mut there = RouteSet::boxed();
    there.routes[0] = route("echo", &[[0.0, 0.0], [0.0, 3.0]]);
    there.routes[1] = route("foxtrot", &[[0.0, 0.0], [0.0, -3.0]]);
    there.count = 2;
    there.header.stamp_ns = 2;
    let north = Odometry {
        pose: Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        ..Odometry::default()
    };
    let goal = out.goal.unwrap();
    let out = rig.chooser.step(
        10 * MS * 100,
        Some(&there),
        Some(&north),
        Some(&reached(&goal)),
        None,
    );
    assert_eq!(name(out.chosen), "other", "echo, straight on");
    assert_eq!(out.chosen.unwrap().as_str(), "echo");
    assert_eq!(out.goal.unwrap().active, 1);
    // Straight ahead again while going straight ahead: stop.
    let ahead = Some(UserCommand::Direction(Command::Ahead));
    let out = rig
        .chooser
        .step(11 * MS * 100, Some(&there), Some(&north), None, ahead);
    assert_eq!(out.goal.unwrap().active, 0);
}

#[test]
fn a_command_no_route_fits_is_refused_and_the_chair_goes_on() {
    let mut rig = Rig::new(ChoiceMode::Directions);
    let mut corridor = RouteSet::boxed();
    corridor.routes[0] = route("alfa", &[[0.0, 0.0], [4.0, 0.0]]);
    corridor.count = 1;
    let out = rig.step(
        Some(&corridor),
        None,
        Some(UserCommand::Direction(Command::Ahead)),
    );
    assert_eq!(name(out.chosen), "alfa");
    let out = rig.step(
        Some(&corridor),
        None,
        Some(UserCommand::Direction(Command::Left)),
    );
    assert_eq!(
        (name(out.chosen), out.note),
        ("alfa", NOTE_NO_ROUTE_THAT_WAY)
    );
    assert_eq!(out.goal.unwrap().active, 1);
}

#[test]
fn parameters_out_of_range_are_named() {
    let bad = ChoiceParams {
        mode: "wander".into(),
        ..ChoiceParams::default()
    };
    assert!(bad.check().unwrap_err().contains("choice.mode"));
    let bad = ChoiceParams {
        vanished_s: -1.0,
        ..ChoiceParams::default()
    };
    assert!(bad.check().unwrap_err().contains("choice.vanished_s"));
    assert_eq!(
        ChoiceParams::default().check(),
        Ok((ChoiceMode::Select, false))
    );
}
