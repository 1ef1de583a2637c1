//! One CBCPP planning cycle in the narrow-door scene of thesis Fig. 4.1 / Table 4.1, run 1
//! (`cargo bench --bench planning`): the planner (cost-ordered search, free-margin skipping
//! along each curve) with the default search space (l1, l2 ≤ 5 m, δ = 75 mm, forwards and
//! backwards) and a 4× denser one (δ = 37.5 mm), beside the thesis's own method (every curve
//! tested at all 100 points with the enclosing-circle prefilter and the contour skip rule,
//! every free curve costed).

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_chair::ChairConfig;
use rolland_navigation::planning::PlanningParams;
use rolland_planning::{
    dwa_command, nd_command, ContourChecker, DwaConfig, Manoeuvre, ManoeuvrePlanner,
    MillimetreGrid, NdConfig, Planner, PlannerConfig, SearchSpace,
};
use rolland_world::{builtin_world, DoorSide, DoorWorld, OccupancyMap};

/// The world's exact distances as the mapping would publish them (mm per cell).
fn distance_grid(m: &OccupancyMap) -> Vec<u16> {
    (0..m.height)
        .flat_map(|r| (0..m.width).map(move |c| (r, c)))
        .map(|(r, c)| {
            let x = m.origin_x + (c as f64 + 0.5) * m.resolution;
            let y = m.origin_y + (r as f64 + 0.5) * m.resolution;
            (m.distance_at(x, y) * 1000.0).round().min(65535.0) as u16
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let chair = ChairConfig::rolland3();
    let map = builtin_world("narrow_door").unwrap();
    let cells = distance_grid(&map);
    let world = MillimetreGrid::new(
        &cells,
        map.width,
        map.height,
        [map.origin_x, map.origin_y],
        map.resolution,
    )
    .unwrap();
    let start = [0.0, 0.75, 0.0];
    let goal = [2.5, -1.0, -std::f64::consts::FRAC_PI_2];
    let planner = |delta: f64| {
        let config = PlannerConfig {
            space: SearchSpace {
                delta,
                ..SearchSpace::default()
            },
            ..PlannerConfig::default()
        };
        Planner::new(config, &chair.geometry.footprint, 0.025)
    };
    let mut default = planner(0.075);
    let mut dense = planner(0.0375);
    for (name, p) in [("default", &mut default), ("dense", &mut dense)] {
        let (plan, fast) = p.plan(&world, start, goal);
        let (reference, slow) = p.plan_exhaustive(&world, start, goal);
        println!(
            "{name}: {} curves; planner costed {}, tested {}, thesis method {} ({} free); time of travel {:.3} s vs {:.3} s",
            fast.curves,
            fast.costed,
            fast.collision_tests,
            slow.collision_tests,
            slow.free,
            plan.map_or(f64::NAN, |p| p.cost),
            reference.map_or(f64::NAN, |p| p.cost),
        );
    }
    // Criterion reports means; the target is on the tail, so time single cycles too.
    let pct = |name: &str, n: usize, f: &mut dyn FnMut() -> bool| {
        let mut t: Vec<f64> = (0..n)
            .map(|_| {
                let s = std::time::Instant::now();
                assert!(f());
                s.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        t.sort_by(f64::total_cmp);
        let q = |p: f64| t[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        println!(
            "{name}: p50 {:.2} ms, p99 {:.2} ms over {n} cycles",
            q(0.5),
            q(0.99)
        );
        q(0.5)
    };
    let fast = pct("planner, default", 300, &mut || {
        default.plan(&world, start, goal).0.is_some()
    });
    pct("planner, dense", 100, &mut || {
        dense.plan(&world, start, goal).0.is_some()
    });
    let slow = pct("thesis method, default", 40, &mut || {
        default.plan_exhaustive(&world, start, goal).0.is_some()
    });
    println!("thesis method / planner (medians): {:.1}×", slow / fast);
    // The baselines, one cycle each at the start of the same scene, the chair at 0.4 m/s.
    let dwa = DwaConfig::default();
    let checker = ContourChecker::new(&chair.geometry.footprint, 0.025);
    let nd = NdConfig::default();
    let goal2 = [goal[0], goal[1]];
    pct("DWA cycle", 300, &mut || {
        dwa_command(&dwa, &checker, &world, start, (0.4, 0.0), goal2).is_some()
    });
    pct("ND cycle", 300, &mut || {
        nd_command(&nd, &world, start, goal2).is_some()
    });
    // The default (combined) planner: the same scene with the safety layer's clearance and
    // the room for its full stop; then its manoeuvre search in the 90 cm door off a 1.3 m
    // corridor, from the thesis's start and from 1 m further back (partial: the goal is at
    // the grid's edge), against the default CBCPP cycle of the same run.
    let params = PlanningParams::default();
    let config = params.config(&chair, "planning").unwrap();
    let mut combined = Planner::new(config.clone(), &chair.geometry.footprint, 0.025);
    let kept = pct(
        "combined planner's CBCPP, Table 4.1 run 1",
        300,
        &mut || combined.plan(&world, start, goal).0.is_some(),
    );
    println!(
        "combined CBCPP / default CBCPP (medians): {:.2}×",
        kept / fast
    );
    let door = DoorWorld {
        door_m: 0.9,
        corridor_m: 1.3,
        side: DoorSide::Right,
        door_x_m: 2.0,
        dead_end_x_m: None,
    }
    .map();
    let door_cells = distance_grid(&door);
    let door_field = MillimetreGrid::new(
        &door_cells,
        door.width,
        door.height,
        [door.origin_x, door.origin_y],
        door.resolution,
    )
    .unwrap();
    let recovery = params.recovery(&config).manoeuvre;
    let mut search = ManoeuvrePlanner::new(recovery, &chair.geometry.footprint, 0.025);
    let mut m = Manoeuvre::default();
    let door_goal = [2.45, -1.0, -std::f64::consts::FRAC_PI_2];
    for (name, from) in [
        ("thesis start", [0.0, 0.65, 0.0]),
        ("1 m back", [-1.0, 0.65, 0.0]),
    ] {
        let (found, stats) = search.plan(&door_field, from, door_goal, &mut m);
        println!(
            "manoeuvre search, {name}: found {found}, {stats:?}, {} changes of motion",
            m.cusps
        );
        let t = pct(
            &format!("manoeuvre search, door 90 cm / 1.3 m, {name}"),
            40,
            &mut || search.plan(&door_field, from, door_goal, &mut m).0,
        );
        println!(
            "manoeuvre search ({name}) / default CBCPP cycle (medians): {:.1}×",
            t / fast
        );
    }
    let mut g = c.benchmark_group("cbcpp door scene");
    g.sample_size(20);
    g.bench_function("planning cycle, default search (δ 75 mm)", |b| {
        b.iter(|| default.plan(&world, start, goal).0.is_some())
    });
    g.bench_function("planning cycle, dense search (δ 37.5 mm)", |b| {
        b.iter(|| dense.plan(&world, start, goal).0.is_some())
    });
    g.sample_size(10);
    g.bench_function("thesis method, default search (reference)", |b| {
        b.iter(|| default.plan_exhaustive(&world, start, goal).0.is_some())
    });
    g.bench_function("DWA cycle (baseline)", |b| {
        b.iter(|| dwa_command(&dwa, &checker, &world, start, (0.4, 0.0), goal2))
    });
    g.bench_function("ND cycle (baseline)", |b| {
        b.iter(|| nd_command(&nd, &world, start, goal2))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
