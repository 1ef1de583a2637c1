//! No heap allocation in any step's steady-state cycle: a counting global allocator watches
//! every step of the process set — simulator, hmi, mapping (with both grids), the route
//! graph, planning (its search, collision test and speed profile reuse their buffers),
//! control, safety — over many cycles after a warm-up, driving the office demo's route.
//! A real-time cycle that allocates can stall on the allocator's lock or on a page fault.

use rolland_chair::ChairConfig;
use rolland_hmi::HmiState;
use rolland_localisation::process::{DoorSearch, LocalisationInputs};
use rolland_localisation::{LocalisationParams, LocalisationState};
use rolland_mapping::{MappingParams, MappingState};
use rolland_messages::*;
use rolland_navigation::control::{ControlInputs, ControlParams, ControlState};
use rolland_navigation::planning::{PlanningInputs, PlanningParams, PlanningState};
use rolland_routegraph::{RouteGraphParams, RouteGraphState};
use rolland_safety::{SafetyInputs, SafetyParams, SafetyState};
use rolland_simulator::SimState;
use rolland_world::scenario::Scenario;
use rolland_world::Footprint;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts the allocations of the thread that asked for it only: the tests run side by side.
struct Counting;
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note_allocation() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        note_allocation();
        unsafe { System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f`.
fn counted<R>(f: impl FnOnce() -> R) -> (R, u64) {
    ALLOCATIONS.with(|a| a.set(0));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCATIONS.with(Cell::get))
}

const STEPS: [&str; 9] = [
    "sim",
    "scan",
    "hmi",
    "mapping",
    "planning",
    "control",
    "safety",
    "routegraph",
    "localisation",
];

/// Driving autonomously: the thesis's narrow door (Table 4.1), so planning plans and re-plans.
const GOALS: &str =
    "name = \"door\"\nduration_s = 40\nseed = 2\n[world]\nbuiltin = \"narrow_door\"\n\
    [start]\npose = [0.0, 0.75, 0.0]\n[[goal]]\nt = 0.5\npose = [2.5, -1.0, -1.5707963267948966]\n";

/// Runs the set on `scenario` for `cycles` 10 ms ticks (after `warm_up`); allocations per
/// step, and how many planning cycles had a trajectory to follow.
fn allocations_per_step(scenario: &Scenario, warm_up: u64, cycles: u64) -> ([u64; 9], u64) {
    let chair = ChairConfig::rolland3();
    let world = scenario
        .load_world(&Footprint::new(&chair.geometry.footprint, 0.0125))
        .expect("its world");
    let epoch = 1_000_000_000;
    let mut sim = SimState::new(world.clone(), &chair, scenario, epoch);
    let mut hmi = HmiState::new(scenario, epoch);
    let mut mapping = MappingState::new(&chair, &MappingParams::default());
    let planning_params = PlanningParams::default();
    let config = planning_params.config(&chair, "planning").expect("planner");
    let mut planning = PlanningState::new(&chair, &planning_params, config);
    let mut control = ControlState::new(&ControlParams::default());
    let mut safety = SafetyState::new(&chair, &SafetyParams::default()).expect("safety");
    let (mut scans, mut grid, mut distance) = (
        [LaserScan::boxed(), LaserScan::boxed()],
        EvidenceGrid::boxed(),
        DistanceGrid::boxed(),
    );
    let mut trajectory = Trajectory::boxed();
    let mut routegraph = RouteGraphState::new(RouteGraphParams::default());
    let mut graph = VoronoiGraph::boxed();
    let mut route_set = RouteSet::boxed();
    let s = &chair.scanners;
    let mut localisation = LocalisationState::new(
        LocalisationParams::default(),
        &world,
        [s.front.pose, s.rear.pose],
        1,
    )
    .with_doors(DoorSearch::new(&world, Vec::new()));
    localisation.init(Some(scenario.start));
    let mut doors = DoorList::boxed();
    let (mut cmd_safe, mut user, mut goal) = (None, None, None);
    let mut odom = None;
    let mut seq = 0u64;
    let mut total = [0u64; 9];
    let mut following = 0;
    for k in 0..warm_up + cycles {
        let now = epoch + k * 10_000_000;
        let stop = SupervisorStop {
            header: Header {
                seq: k + 1,
                stamp_ns: now,
                origin_ns: now,
            },
            ..Default::default()
        };
        let mut count = [0u64; 9];
        let (tick, n) = counted(|| sim.step(now, cmd_safe.as_ref(), Some(&stop)));
        count[0] = n;
        odom = Some(tick.odom);
        for (i, due) in tick.scans_due.into_iter().enumerate() {
            if due {
                count[1] += counted(|| sim.render_scan(i, now, &mut scans[i])).1;
                seq += 1;
                scans[i].header.seq = seq;
            }
        }
        if k % 2 == 0 {
            let inputs = rolland_hmi::HmiInputs {
                head: Some(&tick.head),
                hand: tick.hand.as_ref(),
                odom: odom.as_ref(),
                grid: None,
                request: None,
                correction: None,
                trajectory: None,
                doors: None,
                routes: None,
                bci: None,
            };
            let (out, n) = counted(|| hmi.step(now, &inputs));
            count[2] = n;
            user = Some(out.cmd_user);
            goal = out.goal.or(goal);
        }
        let (out, n) = counted(|| {
            let out = mapping.step(now, [Some(&*scans[0]), Some(&*scans[1])], odom.as_ref());
            if let Some((s, o)) = out.publish {
                mapping.write_grid(&mut grid);
                grid.header = Header {
                    seq: k + 1,
                    stamp_ns: s,
                    origin_ns: o,
                };
                if out.distance {
                    mapping.update_distance();
                    mapping.write_distance(&mut distance);
                    distance.header = grid.header;
                }
            }
            out
        });
        count[3] = n;
        if out.distance {
            count[7] = counted(|| {
                routegraph.step(&distance, &grid, &mut graph);
                routegraph.route_set(&graph, &distance, odom.as_ref(), &mut route_set);
            })
            .1;
        }
        if tick.scans_due[0] {
            let inputs = LocalisationInputs {
                odom: odom.as_ref(),
                front: Some(&scans[0]),
                rear: Some(&scans[1]),
            };
            count[8] = counted(|| {
                localisation.step(now, &inputs);
                if localisation.doors_changed() {
                    localisation.take_doors(&mut doors);
                }
            })
            .1;
        }
        if k % 10 == 0 {
            let inputs = PlanningInputs {
                goal: goal.as_ref(),
                odom: odom.as_ref(),
                grid: Some(&distance),
            };
            count[4] = counted(|| planning.step(now, &inputs, &mut trajectory)).1;
            following += u64::from(trajectory.status == TRAJ_FOLLOW);
        }
        if k % 2 == 0 {
            let inputs = ControlInputs {
                user: user.as_ref(),
                trajectory: Some(&trajectory),
                odom: odom.as_ref(),
            };
            let ((d, _), n) = counted(|| control.step(now, &inputs));
            count[5] = n;
            let desired = Some(d);
            let inputs = SafetyInputs {
                desired: desired.as_ref(),
                odom: odom.as_ref(),
                grid: Some(&grid),
                stop: Some(&stop),
            };
            let ((c, _), n) = counted(|| safety.step(now, &inputs));
            count[6] = n;
            cmd_safe = Some(c);
        }
        if k >= warm_up {
            for (t, c) in total.iter_mut().zip(count) {
                *t += c;
            }
        }
    }
    if let Some(o) = odom {
        eprintln!("{}: odometry at the end: {:?}", scenario.name, o.pose);
    }
    (total, following)
}

fn report(total: &[u64; 9]) -> String {
    let steps = STEPS.iter().zip(total).map(|(s, n)| format!("{s} {n}"));
    steps.collect::<Vec<_>>().join(", ")
}

mod common;

/// Both scenarios: (manual, autonomous) allocations per step.
fn both_scenarios() -> ([u64; 9], [u64; 9]) {
    // The demo: manual driving through the office (the grid window re-centres as it goes).
    let mut demo = Scenario::load(&common::repo().join("scenarios/office_demo.toml"))
        .expect("the office demo scenario");
    // A person walking the corridor the other way: the simulator's walkers must not
    // allocate either (their look-ahead walks a copy of each).
    demo.walkers.push(rolland_world::scenario::WalkerSpec {
        t: 0.0,
        path: vec![[14.0, 5.45], [3.0, 5.45]],
        speed: 1.0,
        radius: 0.25,
    });
    // 5 s of warm-up, then 25 s.
    let (manual, _) = allocations_per_step(&demo, 500, 2500);
    eprintln!("manual, allocations in 2500 cycles: {}", report(&manual));
    let goals = Scenario::parse(GOALS, std::path::Path::new("goals.toml")).expect("goals");
    let (auto, following) = allocations_per_step(&goals, 500, 3000);
    eprintln!("goals, allocations in 3000 cycles: {}", report(&auto));
    assert!(
        following > 20,
        "planning planned: {following} cycles with a trajectory"
    );
    (manual, auto)
}

#[test]
fn no_step_allocates_in_its_steady_state_cycle() {
    let (manual, auto) = both_scenarios();
    let none = |t: &[u64; 9]| t.iter().all(|&n| n == 0);
    assert!(
        none(&manual) && none(&auto),
        "{} / {}",
        report(&manual),
        report(&auto)
    );
}

/// Negative control: the counter sees an allocation where there is one.
#[test]
fn the_counter_sees_an_allocation() {
    let (v, n) = counted(|| vec![0u8; 1024]);
    assert_eq!(v.len(), 1024);
    assert!(n >= 1, "{n}");
}
