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

fn with_status(goal: &NavGoal, status: u32) -> Box<Trajectory> {
    let mut t = reached(goal);
    t.status = status;
    t
}

/// Steps `secs` of 100 ms with planning reporting `status` for the goal in force.
fn hold(rig: &mut Rig, set: &RouteSet, goal: NavGoal, status: u32, secs: f64) -> ChoiceOutcome {
    let (mut goal, mut out) = (goal, ChoiceOutcome::default());
    for _ in 0..(secs * 10.0).round() as usize {
        out = rig.step(Some(set), Some(&with_status(&goal, status)), None);
        goal = out.goal.unwrap_or(goal);
    }
    out
}

#[test]
fn goal_back_walks_the_routes_places_towards_the_chair() {
    let r = route("alfa", &[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [3.0, 2.0]]);
    let at = |k| goal_back(&r, k).map(|p| (p.x, p.y, (p.theta * 100.0).round() / 100.0));
    assert_eq!(at(0), Some((3.0, 2.0, 0.0)), "the goal itself");
    assert_eq!(
        at(1),
        Some((1.0, 2.0, 1.57)),
        "the place before, headed along the route"
    );
    assert_eq!(at(2), Some((1.0, 0.0, 0.0)));
    assert_eq!(at(3), None, "only the chair's own position is left");
    let stage = |k| fallback_goal(&r, k).map(|p| (p.x, p.y, p.theta.to_degrees().round()));
    assert_eq!(
        stage(0).map(|(x, y, _)| (x, y)),
        at(0).map(|(x, y, _)| (x, y))
    );
    assert_eq!(
        stage(1),
        Some((3.0, 2.0, 180.0)),
        "the goal, arriving backwards"
    );
    assert_eq!(stage(2), Some((1.0, 2.0, 90.0)));
    assert_eq!(stage(3), Some((1.0, 2.0, -90.0)));
    assert_eq!(stage(6), None);
}

#[test]
fn no_path_to_the_target_falls_back_along_the_route_then_stops() {
    let mut rig = Rig::new(ChoiceMode::Select);
    let set = junction(1, 4.0);
    rig.step(Some(&set), None, Some(UserCommand::Next));
    let goal = rig
        .step(Some(&set), None, Some(UserCommand::Confirm))
        .goal
        .unwrap();
    assert_eq!((goal.pose.x, goal.pose.y), (1.0, -3.0), "charlie's target");
    // Negative control: planning following its path as long: the goal stays.
    let out = hold(&mut rig, &set, goal, TRAJ_FOLLOW, 4.0);
    assert_eq!(out.goal.unwrap().goal_id, goal.goal_id);
    // Under fall_back_s of no path: still the target.
    let out = hold(&mut rig, &set, goal, TRAJ_NO_PATH, 2.5);
    assert_eq!(out.goal.unwrap().goal_id, goal.goal_id);
    // Past it: the target again, arriving backwards (facing north).
    let out = hold(&mut rig, &set, goal, TRAJ_NO_PATH, 1.0);
    let turned = out.goal.unwrap();
    assert_eq!(
        (turned.pose.x, turned.pose.y, turned.active),
        (1.0, -3.0, 1)
    );
    assert!((turned.pose.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    // No path that way either: the junction before the target, headed as the route comes
    // into it.
    let out = hold(&mut rig, &set, turned, TRAJ_NO_PATH, 3.0);
    let back = out.goal.unwrap();
    assert_eq!((back.pose.x, back.pose.y, back.active), (1.0, 0.0, 1));
    assert!(back.goal_id > goal.goal_id);
    assert_eq!(back.pose.theta, 0.0);
    assert_eq!(name(out.chosen), "charlie");
    // No path there either, nor backwards: nothing left but the chair's place, so it stops
    // and says why.
    let out = hold(&mut rig, &set, back, TRAJ_NO_PATH, 6.5);
    assert_eq!((out.goal.unwrap().active, out.note), (0, NOTE_NO_PATH));
    assert_eq!(name(out.chosen), "none");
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
