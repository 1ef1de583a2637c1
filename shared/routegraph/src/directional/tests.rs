use super::*;
use rolland_messages::{Name, Pose2, Zeroable};

fn route(name: &str, points: &[[f32; 2]]) -> RouteOption {
    let mut r = RouteOption {
        name: Name::new(name),
        ..RouteOption::default()
    };
    r.points[..points.len()].copy_from_slice(points);
    r.point_count = points.len() as u32;
    let t = points[points.len() - 1];
    r.target = Pose2::new(t[0] as f64, t[1] as f64, 0.0);
    r
}

/// The chair at the origin facing east, a junction 1 m ahead, a way behind.
fn junction() -> Box<RouteSet> {
    let mut set = RouteSet::boxed();
    let routes = [
        route("alfa", &[[0.0, 0.0], [1.0, 0.0], [4.0, 0.0]]),
        route("bravo", &[[0.0, 0.0], [1.0, 0.0], [1.0, 3.0]]),
        route("charlie", &[[0.0, 0.0], [1.0, 0.0], [1.0, -3.0]]),
        route("delta", &[[0.0, 0.0], [-3.0, 0.0]]),
    ];
    set.routes[..4].copy_from_slice(&routes);
    set.count = 4;
    set
}

fn chosen(set: &RouteSet, heading: f64, cmd: Command) -> Option<(String, f64, usize)> {
    best_route(set, heading, cmd, 0.1)
        .map(|(i, s, b)| (set.routes[i].name.as_str().to_string(), s, b))
}

#[test]
fn each_command_takes_the_route_that_way() {
    let set = junction();
    let expect = [
        (Command::Ahead, "alfa", 0),
        (Command::Left, "bravo", 1),
        (Command::Right, "charlie", 1),
        (Command::TurnAround, "delta", 0),
    ];
    for (cmd, name, branch) in expect {
        let (got, score, b) = chosen(&set, 0.0, cmd).unwrap();
        assert_eq!(got, name, "{cmd:?}");
        assert!((score - 1.0).abs() < 1e-9, "{cmd:?}: {score}");
        assert_eq!(b, branch, "{cmd:?}");
    }
}

#[test]
fn straight_ahead_is_ahead_of_the_chair() {
    // Facing west, ahead is the way behind before.
    let (got, score, _) = chosen(&junction(), std::f64::consts::PI, Command::Ahead).unwrap();
    assert_eq!(got, "delta");
    assert!((score - 1.0).abs() < 1e-9);
}

#[test]
fn negative_control_no_route_that_way_is_no_choice() {
    let mut set = RouteSet::boxed();
    set.routes[0] = route("alfa", &[[0.0, 0.0], [1.0, 0.0], [4.0, 0.0]]);
    set.count = 1;
    for cmd in [Command::Left, Command::Right, Command::TurnAround] {
        assert_eq!(chosen(&set, 0.0, cmd), None, "{cmd:?}");
    }
    assert!(chosen(&set, 0.0, Command::Ahead).is_some());
    assert_eq!(chosen(&RouteSet::boxed(), 0.0, Command::Ahead), None);
}

#[test]
fn a_turn_scores_the_front_of_every_other_place() {
    // Left at the junction, then a right-angle bend: σ_turn · σ_front(90°) = 1 · 0.5⁴.
    let bent = route("echo", &[[0.0, 0.0], [1.0, 0.0], [1.0, 3.0], [4.0, 3.0]]);
    let (s, b) = route_score(&bent, 0.0, Command::Left);
    assert!((s - 0.0625).abs() < 1e-9, "{s}");
    assert_eq!(b, 1);
    // Straight ahead along it: two right angles, 0.5⁴ · 0.5⁴.
    let (s, _) = route_score(&bent, 0.0, Command::Ahead);
    assert!((s - 0.0625 * 0.0625).abs() < 1e-9, "{s}");
}

#[test]
fn a_jog_shorter_than_a_segment_is_no_turn() {
    let jog = route("foxtrot", &[[0.0, 0.0], [2.0, 0.0], [2.1, 0.1], [4.0, 0.1]]);
    let (s, _) = route_score(&jog, 0.0, Command::Ahead);
    assert!(s > 0.99, "{s}");
}

#[test]
fn go_left_is_the_next_left() {
    // A door beside the chair whose way bends a little behind it, and a left 3 m on that
    // ends straight: the door is meant.
    let mut set = RouteSet::boxed();
    set.routes[0] = route("hotel", &[[0.0, 0.0], [0.0, 2.7], [-0.7, 3.7]]);
    set.routes[1] = route("juliett", &[[0.0, 0.0], [2.9, -0.1], [2.9, 0.9]]);
    set.count = 2;
    assert_eq!(chosen(&set, 0.0, Command::Left).unwrap().0, "hotel");
    // Negative control: without the door, the later left is taken.
    set.routes[0] = set.routes[1];
    set.count = 1;
    let (name, score, _) = chosen(&set, 0.0, Command::Left).unwrap();
    assert_eq!(name, "juliett");
    assert!(score < 0.7, "a left 2.9 m on scores less: {score}");
}

#[test]
fn a_junction_just_passed_still_has_its_left() {
    // The chair 0.46 m past the junction, facing north along the cross corridor (odometry
    // frame of a run: east is its +x).
    let mut set = RouteSet::boxed();
    set.routes[0] = route("juliett", &[[14.44, 0.07], [13.99, 0.06], [13.94, 3.79]]);
    set.routes[1] = route("hotel", &[[14.44, 0.07], [13.99, 0.06], [17.74, 0.11]]);
    set.routes[2] = route("delta", &[[14.44, 0.07], [13.99, 0.06], [10.26, 0.01]]);
    set.count = 3;
    assert_eq!(chosen(&set, 0.0, Command::Left).unwrap().0, "juliett");
    assert_eq!(chosen(&set, 0.0, Command::Ahead).unwrap().0, "hotel");
    assert_eq!(chosen(&set, 0.0, Command::TurnAround).unwrap().0, "delta");
    // Negative control: 1.5 m past it, the junction is behind: left is no longer offered.
    for r in &mut set.routes[..3] {
        r.points[0] = [15.5, 0.07];
    }
    assert_eq!(chosen(&set, 0.0, Command::Left), None);
}
