//! Autonomous navigation end to end: the door experiment of thesis Table 4.1 through the
//! `rolland` tool (lockstep), and trajectory tracking against the simulator's slip.

mod common;
use common::*;
use rolland_chair::ChairConfig;
use rolland_messages::*;
use rolland_navigation::control::{ControlInputs, ControlParams, ControlState, VelocityLoop};
use rolland_planning::{speed_profile, CubicBezier, Direction, PlannerConfig};
use rolland_simulator::SimState;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;
use std::path::Path;
use std::process::Command;

#[test]
fn the_door_experiment_runs_the_three_planners_and_the_cbcpp_passes_all_four() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("door.json");
    warm_table_cache();
    let out = Command::new(bin("rolland"))
        .current_dir(repo())
        .args(["experiment", "door", "--planner", "all", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success());
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 12, "4 configurations × 3 planners");
    for r in rows {
        // Whatever a planner does, the safety layer keeps the chair off the walls.
        assert_eq!(r["collisions"], 0, "{r}");
        assert!(Path::new(r["svg"].as_str().unwrap()).exists());
        if r["planner"] == "cbcpp" {
            assert_eq!(r["reached"], true, "{r}");
            assert!(f(&r["heading_error_deg"]) <= 5.0, "{r}");
            assert!(f(&r["position_error_m"]) <= 0.10, "{r}");
        }
    }
    for p in ["cbcpp", "dwa", "nd"] {
        assert_eq!(rows.iter().filter(|r| r["planner"] == p).count(), 4, "{p}");
    }
    assert!(dir.path().join("door.txt").exists());
    warm_table_cache();
    let out = Command::new(bin("rolland"))
        .current_dir(repo())
        .args(["experiment", "door", "--planner", "astar", "--report"])
        .arg(dir.path().join("x.json"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("astar"));
}

/// A trajectory east from (0, y0) to (3, y0 + rise), an S-bend unless `rise` is 0, as
/// planning would send it.
fn path(y0: f64, rise: f64) -> Box<Trajectory> {
    let curve = CubicBezier::new([0.0, y0], [1.5, y0], [1.5, y0 + rise], [3.0, y0 + rise]);
    // Planning's own autonomy limits.
    let limits = PlannerConfig::default().forward;
    let samples = speed_profile(&curve, Direction::Forward, &[1.0; 101], &limits);
    let mut t = Trajectory::boxed();
    t.goal_id = 1;
    t.status = TRAJ_FOLLOW;
    t.count = samples.len() as u32;
    for (p, s) in t.points.iter_mut().zip(&samples) {
        *p = TrajectoryPoint {
            x: s.x,
            y: s.y,
            theta: s.theta,
            v: s.v,
            omega: s.omega,
        };
    }
    t
}

/// Drives the simulator (slip and encoder noise as configured for the chair) with control
/// tracking `traj` for 12 s; returns the largest and the final distance of the true pose
/// from the path, over the second half of the run.
fn track(params: &ControlParams, traj: &mut Trajectory) -> (f64, f64) {
    let t = track_to_end(params, traj);
    (t.worst, t.last)
}

/// What [`track`] measured, and how far the chair ended from the path's end.
struct Tracked {
    worst: f64,
    last: f64,
    short_of_end: f64,
}

fn track_to_end(params: &ControlParams, traj: &mut Trajectory) -> Tracked {
    let s = Scenario::parse(
        "duration_s = 20\nseed = 3\n[world]\nbuiltin = \"office\"\n[start]\npose = [0.0, 0.0, 0.0]\n",
        Path::new("tracking.toml"),
    )
    .unwrap();
    let chair = ChairConfig::rolland3();
    let mut world = rolland_world::OccupancyMap::new(400, 400, 0.025, -5.0, -5.0);
    world.fill_rect(-5.0, -5.0, 5.0, -4.9);
    let _ = Footprint::new(&chair.geometry.footprint, 0.0125);
    let mut sim = SimState::new(world.finish(), &chair, &s, 0);
    let mut control = ControlState::new(params);
    let go = SupervisorStop::default();
    let mut cmd = VelocityCommand::default();
    let mut odom: Option<Odometry>;
    let path: Vec<[f64; 2]> = traj.points[..traj.count as usize]
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    let off_path = |x: f64, y: f64| {
        path.windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let t = (((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                ((a[0] + t * dx - x).powi(2) + (a[1] + t * dy - y).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let end = path.last().copied().unwrap_or_default();
    let (mut worst, mut last, mut short_of_end) = (0.0f64, 0.0, 0.0);
    for k in 0..1200u64 {
        let now = k * 10_000_000;
        let stop = SupervisorStop {
            header: Header {
                seq: k + 1,
                stamp_ns: now,
                origin_ns: now,
            },
            ..go
        };
        let tick = sim.step(now, Some(&cmd), Some(&stop));
        odom = Some(tick.odom);
        if k % 2 == 0 {
            traj.header.stamp_ns = now; // planning would resend it every 100 ms
            let user = VelocityCommand {
                header: Header {
                    seq: k + 1,
                    stamp_ns: now,
                    origin_ns: now,
                },
                ..Default::default()
            };
            let inputs = ControlInputs {
                user: Some(&user),
                trajectory: Some(traj),
                odom: odom.as_ref(),
            };
            cmd = control.step(now, &inputs).0;
            cmd.header.stamp_ns = now;
        }
        if k % 100 == 0 && std::env::var("TRACK_DEBUG").is_ok() {
            println!(
                "{k} truth {:.3} {:.3} {:.3} cmd {:.3} {:.3}",
                tick.truth.pose.x, tick.truth.pose.y, tick.truth.pose.theta, cmd.v, cmd.omega
            );
        }
        if k >= 600 {
            last = off_path(tick.truth.pose.x, tick.truth.pose.y);
            worst = worst.max(last);
        }
        short_of_end = (tick.truth.pose.x - end[0]).hypot(tick.truth.pose.y - end[1]);
    }
    Tracked {
        worst,
        last,
        short_of_end,
    }
}

#[test]
fn tracking_holds_the_chair_on_an_s_bend_under_slip() {
    let (worst, last) = track(&ControlParams::default(), &mut path(0.0, 1.0));
    println!("S-bend: worst {worst:.3} m, final {last:.3} m off the path in the second half");
    assert!(worst < 0.05, "worst {worst}");
}

/// Issue 13 item 6: the project's tracking (reference 5 cm past the closest point, eq. 4.5 on
/// top of a feed-forward) against eq. 4.4 at the closest point and eq. 4.5 as printed, same
/// gains, same S-bend and slip. docs/DRIVING.md quotes these figures.
#[test]
fn the_projects_tracking_holds_the_s_bend_where_the_printed_equations_do_not() {
    let project = ControlParams::default();
    let closest = ControlParams {
        lookahead_m: 0.0,
        ..project.clone()
    };
    let printed_pid = ControlParams {
        velocity_loop: VelocityLoop::Printed,
        ..project.clone()
    };
    let printed = ControlParams {
        velocity_loop: VelocityLoop::Printed,
        ..closest.clone()
    };
    let runs = [
        ("project", &project),
        ("eq. 4.4 at the closest point", &closest),
        ("eq. 4.5 as printed", &printed_pid),
        ("both as printed", &printed),
    ]
    .map(|(name, p)| (name, track_to_end(p, &mut path(0.0, 1.0))));
    for (name, t) in &runs {
        println!(
            "S-bend, {name}: second half worst {:.3} m, final {:.3} m off the path; {:.3} m short of its end",
            t.worst, t.last, t.short_of_end
        );
    }
    // The project's ends within the goal tolerance of the path's end (its speed falls to 0
    // there; planning would have replanned from where the chair is).
    let p = &runs[0].1;
    assert!(
        p.worst < 0.05 && p.short_of_end < 0.15,
        "project: {:.3}, {:.3}",
        p.worst,
        p.short_of_end
    );
    // A law that stops short or strays further is worse; each printed form is one or the other.
    for (name, t) in &runs[1..] {
        assert!(
            t.short_of_end > 0.5 || t.worst > p.worst,
            "{name} tracks as well as the project's: worst {:.3}, short {:.3}",
            t.worst,
            t.short_of_end
        );
    }
}

#[test]
fn tracking_brings_a_chair_beside_its_path_onto_it() {
    // The path runs 25 cm to the chair's left.
    let (worst, last) = track(&ControlParams::default(), &mut path(0.25, 0.0));
    println!("offset start: worst {worst:.3} m, final {last:.3} m in the second half");
    assert!(worst < 0.05 && last < 0.03, "worst {worst}, final {last}");
    // Negative control: without feedback (eq. 4.4's gains and the PID at 0) it stays off.
    let open_loop = ControlParams {
        c2: 0.0,
        c3: 0.0,
        kp_v: 0.0,
        ki_v: 0.0,
        kp_w: 0.0,
        ki_w: 0.0,
        ..ControlParams::default()
    };
    let (worst, _) = track(&open_loop, &mut path(0.25, 0.0));
    println!("open loop: worst {worst:.3} m");
    assert!(
        worst >= 0.2,
        "without feedback the chair should stay off: {worst}"
    );
}

#[test]
fn a_stale_distance_grid_stops_autonomous_driving() {
    let dir = tempfile::tempdir().unwrap();
    let deployment = repo().join("rt_config/sim.toml");
    let scenario = |fault: bool| {
        let mut text = String::from(
            "name = \"door, mapping frozen\"\nduration_s = 8\nseed = 2\n[world]\nbuiltin = \"narrow_door\"\n\
             [start]\npose = [0.0, 0.75, 0.0]\n[[goal]]\nt = 0.5\npose = [2.5, -1.0, -1.5707963267948966]\n",
        );
        if fault {
            // Mapping freezes mid-way: no new evidence grid, no new distance grid.
            text += "[[fault]]\nt = 4.0\naction = \"stop\"\nprocess = \"mapping\"\n";
        }
        write(dir.path(), &format!("s{fault}.toml"), &text)
    };
    let run = |fault: bool, duration: &str| {
        let r = rolland_run(
            dir.path(),
            &deployment,
            &scenario(fault),
            &["--lockstep", "--duration", duration],
        );
        assert!(r.output.status.success(), "{}", r.stderr);
        r.report
    };
    // Mapping stops at 4 s; the supervisor kills and restarts it 2 s after it stalls, so
    // the chair must be at rest from about 4.5 s until then.
    let frozen_5 = run(true, "5");
    let frozen_6 = run(true, "6");
    let normal_6 = run(false, "6");
    let (d5, d6, dn) = (
        f(&frozen_5["distance_m"]),
        f(&frozen_6["distance_m"]),
        f(&normal_6["distance_m"]),
    );
    println!("frozen: {d5:.3} m at 5 s, {d6:.3} m at 6 s; normal: {dn:.3} m at 6 s");
    assert!((d6 - d5).abs() < 0.005, "still moving: {d5} → {d6}");
    assert!(d6 < dn - 0.3, "frozen {d6} vs normal {dn}");
    // Planning said why (its input went stale); without the fault it never does.
    assert!(
        frozen_6["navigation"]["input_fault_cycles"]
            .as_u64()
            .unwrap()
            > 0
    );
    assert_eq!(normal_6["navigation"]["input_fault_cycles"], 0);
    assert_eq!(frozen_6["collisions"], 0);
}
