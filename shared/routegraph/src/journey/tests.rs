use super::*;
use crate::annotation::Annotations;
use crate::voronoi::VoronoiParams;
use std::f64::consts::FRAC_PI_2;

fn office() -> (Arc<FloorPlan>, Arc<OccupancyMap>) {
    let map = rolland_world::builtin_world("office").unwrap();
    let a = Annotations::builtin("office").unwrap();
    let graph = RouteGraph::build(&map, a, &VoronoiParams::default()).unwrap();
    let plan = FloorPlan {
        map: map.clone(),
        graph,
    };
    (Arc::new(plan), Arc::new(map))
}

const S: u64 = 1_000_000_000;

fn correction(now_ns: u64, status: u32) -> MapCorrection {
    MapCorrection {
        header: header(now_ns),
        status,
        ..Default::default()
    }
}

fn odom(now_ns: u64, pose: [f64; 3]) -> Odometry {
    Odometry {
        header: header(now_ns),
        pose: Pose2::new(pose[0], pose[1], pose[2]),
        ..Default::default()
    }
}

#[test]
fn targets_follow_the_route_no_farther_apart_than_the_spacing_and_the_last_stops() {
    let (g, map) = office();
    let r = g.graph.route(&map, [1.5, 6.0], "kitchen").unwrap();
    let p = JourneyParams::default();
    let t = targets_of(&r, &map, &p);
    let mut at = [1.5, 6.0];
    for x in &t {
        let d = (x.pose[0] - at[0]).hypot(x.pose[1] - at[1]);
        assert!(d <= p.spacing_m + 1e-9, "{d} between targets");
        assert!(
            map.distance_at(x.pose[0], x.pose[1]) > 0.3,
            "{x:?} on free floor"
        );
        at = [x.pose[0], x.pose[1]];
    }
    let last = t.last().unwrap();
    assert_eq!(last.speed, 0.0);
    assert!(
        (last.pose[2] + std::f64::consts::FRAC_PI_2).abs() < 1e-9,
        "the kitchen's heading"
    );
    assert!(t[..t.len() - 1]
        .iter()
        .all(|x| x.speed >= p.turn_mps - 1e-9));
}

/// Drives an ideal chair (odometry = map, correction identity) from target to target.
#[test]
fn the_navigator_hands_out_the_targets_in_turn_and_arrives() {
    let (g, _) = office();
    let mut n = Navigator::new(g, JourneyParams::default());
    n.go_to("kitchen");
    let mut chair = [1.5, 6.0, 0.0];
    let mut ids = Vec::new();
    for k in 0..200u64 {
        let now = k * S / 10;
        let (c, o) = (correction(now, LOC_TRACKING), odom(now, chair));
        let mut traj = Trajectory::boxed();
        traj.goal_id = *ids.last().unwrap_or(&0);
        traj.status = TRAJ_REACHED;
        let inputs = NavigatorInputs {
            correction: Some(&c),
            odom: Some(&o),
            trajectory: Some(&traj),
            grid: None,
        };
        let Some(goal) = n.step(now, &inputs) else {
            break;
        };
        assert_eq!(goal.active, 1);
        if ids.last() != Some(&goal.goal_id) {
            ids.push(goal.goal_id);
        }
        // The chair jumps onto its goal: the next step hands out the next target.
        chair = [goal.pose.x, goal.pose.y, goal.pose.theta];
    }
    assert_eq!(n.status().state, ROUTE_ARRIVED, "{:?}", n.status());
    assert!(ids.len() > 8, "{} targets", ids.len());
    assert!(
        (chair[0] - 20.0).hypot(chair[1] - 3.5) < 1e-6,
        "at the kitchen: {chair:?}"
    );
}

#[test]
fn an_unknown_place_is_refused_with_its_name_and_no_localisation_holds_the_chair() {
    let (g, _) = office();
    let mut n = Navigator::new(g, JourneyParams::default());
    n.go_to("kitchenette");
    assert_eq!(n.status().state, ROUTE_UNKNOWN_PLACE);
    assert_eq!(n.status().place.as_str(), "kitchenette");
    assert!(
        n.step(0, &NavigatorInputs::default()).is_none(),
        "no journey"
    );
    // Known place, but the localiser is lost: the goal is cancelled, the chair waits.
    n.go_to("kitchen");
    let (c, o) = (correction(S, LOC_LOST), odom(S, [1.5, 6.0, 0.0]));
    let inputs = NavigatorInputs {
        correction: Some(&c),
        odom: Some(&o),
        ..Default::default()
    };
    let g = n.step(S, &inputs).expect("a cancel");
    assert_eq!((g.active, n.status().state), (0, ROUTE_NOT_LOCALISED));
    // Negative control: tracking, the same step drives.
    let c = correction(S, LOC_TRACKING);
    let inputs = NavigatorInputs {
        correction: Some(&c),
        ..inputs
    };
    let g = n.step(S, &inputs).expect("a goal");
    assert_eq!((g.active, n.status().state), (1, ROUTE_DRIVING));
    // A stale correction is no localisation either.
    let g = n.step(3 * S, &inputs).expect("a cancel");
    assert_eq!((g.active, n.status().state), (0, ROUTE_NOT_LOCALISED));
}

#[test]
fn a_leg_planning_finds_no_way_along_is_replanned_then_given_up() {
    let (g, _) = office();
    let p = JourneyParams::default();
    let mut n = Navigator::new(g, p.clone());
    n.go_to("kitchen");
    let chair = [1.5, 6.0, 0.0];
    let mut traj = Trajectory::boxed();
    traj.status = TRAJ_NO_PATH;
    for k in 0..2000u64 {
        let now = k * S / 10;
        let (c, o) = (correction(now, LOC_TRACKING), odom(now, chair));
        let inputs = NavigatorInputs {
            correction: Some(&c),
            odom: Some(&o),
            trajectory: Some(&traj),
            grid: None,
        };
        match n.step(now, &inputs) {
            Some(g) if g.active == 1 => traj.goal_id = g.goal_id,
            _ => break,
        }
    }
    let s = n.status();
    assert_eq!(s.state, ROUTE_UNREACHABLE, "{s:?}");
    assert_eq!(s.replans, p.max_replans);
}

#[test]
fn journey_parameters_out_of_range_are_named() {
    let p = JourneyParams {
        turn_mps: 1.0,
        cruise_mps: 0.5,
        ..Default::default()
    };
    assert!(p.validate("x").unwrap_err().contains("x.turn_mps"));
    assert!(JourneyParams::default().validate("x").is_ok());
}

#[test]
fn a_door_found_that_the_floor_plan_lacks_joins_its_route_graph_once() {
    let (plan, _) = office();
    let before = plan.graph.annotations.doors.clone();
    let mut nav = Navigator::new(plan.clone(), JourneyParams::default());
    let mut list = DoorList::boxed();
    list.count = 3;
    // An annotated one (matched by the localiser), one the floor plan has within 0.4 m but
    // the localiser did not match, and a new one.
    let d0 = before[0].at;
    list.doors[0] = FoundDoor {
        x: d0[0],
        y: d0[1],
        width_m: 1.0,
        sightings: 5,
        annotated: 1,
    };
    list.doors[1] = FoundDoor {
        x: d0[0] + 0.2,
        annotated: 0,
        ..list.doors[0]
    };
    list.doors[2] = FoundDoor {
        x: 30.0,
        y: 1.0,
        annotated: 0,
        ..list.doors[0]
    };
    assert_eq!(nav.learn_doors(&list), 1);
    let doors = &nav.plan().graph.annotations.doors;
    assert_eq!(doors.len(), before.len() + 1);
    let new = doors.last().unwrap();
    assert_eq!((new.at, new.width_m), ([30.0, 1.0], 1.0));
    assert!(new.name.starts_with("found door"), "{}", new.name);
    // Seen again: nothing more; the plan built at start is left as it was.
    assert_eq!(nav.learn_doors(&list), 0);
    assert_eq!(plan.graph.annotations.doors, before);
}

#[test]
fn a_place_named_where_the_chair_stands_works_at_once_in_journeys_and_descriptions() {
    let (g, _) = office();
    let mut n = Navigator::new(g, JourneyParams::default());
    let (c, o) = (correction(S, LOC_LOST), odom(S, [15.0, 9.5, FRAC_PI_2]));
    let lost = NavigatorInputs {
        correction: Some(&c),
        odom: Some(&o),
        ..Default::default()
    };
    let e = n.name_here("my window", S, &lost).unwrap_err();
    assert!(e.contains("does not know where it is"), "{e}");
    let c = correction(S, LOC_TRACKING);
    let here = NavigatorInputs {
        correction: Some(&c),
        ..lost
    };
    let p = n.name_here("my window", S, &here).unwrap();
    assert_eq!((p.at, p.heading_deg), ([15.0, 9.5], Some(90.0)));
    // From the corridor: by name, and as a description's goal.
    let o = odom(S, [1.5, 6.0, 0.0]);
    let corridor = NavigatorInputs {
        odom: Some(&o),
        ..here
    };
    n.go_to("my window");
    assert!(n.step(S, &corridor).is_some_and(|g| g.active == 1));
    assert_eq!(n.status().state, ROUTE_DRIVING);
    n.describe("go along the corridor to my window");
    n.step(S, &corridor);
    let note = n.status().note.as_str().to_string();
    assert_eq!(n.status().state, ROUTE_DRIVING, "{note}");
    assert!(note.starts_with("target (15.0, 9.5"), "{note}");
    // Negative control: a name never given is no goal.
    n.describe("go along the corridor to her window");
    n.step(S, &corridor);
    assert_eq!(n.status().state, ROUTE_NOT_UNDERSTOOD);
}

#[test]
fn the_offered_routes_are_labelled_with_the_places_they_lead_to_names_given_on_the_spot_at_once() {
    let (g, _) = office();
    let mut n = Navigator::new(g, JourneyParams::default());
    let mut set = RouteSet::zeroed();
    set.count = 3;
    for (r, [x, y]) in set
        .routes
        .iter_mut()
        .zip([[19.6, 3.2], [3.0, 9.0], [15.2, 9.6]])
    {
        r.target = Pose2::new(x, y, 0.0);
    }
    let (c, o) = (correction(S, LOC_TRACKING), odom(S, [15.0, 9.5, FRAC_PI_2]));
    let here = NavigatorInputs {
        correction: Some(&c),
        odom: Some(&o),
        ..Default::default()
    };
    let names = |n: &Navigator, i: &NavigatorInputs| {
        let p = n.places_of(S, i, &set);
        p[..4]
            .iter()
            .map(|n| n.as_str().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&n, &here), ["kitchen", "room 1.01", "room 1.03", ""]);
    n.name_here("my window", S, &here).unwrap();
    assert_eq!(names(&n, &here), ["kitchen", "room 1.01", "my window", ""]);
    // Not localised: nothing is claimed.
    let c = correction(S, LOC_LOST);
    let lost = NavigatorInputs {
        correction: Some(&c),
        ..here
    };
    assert_eq!(names(&n, &lost), ["", "", "", ""]);
}
