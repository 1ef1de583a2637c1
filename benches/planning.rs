//! The CBCPP's collision search in the narrow-door scene of thesis Fig. 4.1 / Table 4.1, run 1
//! (`cargo bench --bench planning`): every curve of the default search space (l1, l2 ≤ 5 m,
//! δ = 75 mm, 66 × 66 curves, 100 points each) tested with the footprint on the distance grid,
//! with the shortcuts (enclosing circle, clearance skip) and, as the reference, without them.

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_chair::ChairConfig;
use rolland_planning::{
    candidate_curves, first_collision, first_collision_naive, ContourChecker, Direction,
    DistanceField, SearchSpace,
};
use rolland_world::{builtin_world, OccupancyMap};

struct World(OccupancyMap);

impl DistanceField for World {
    fn resolution(&self) -> f64 {
        self.0.resolution
    }
    fn distance(&self, x: f64, y: f64) -> f64 {
        // The world is walled all round, so its distances never exceed the way out.
        self.0.distance_at(x, y)
    }
}

fn bench(c: &mut Criterion) {
    let chair = ChairConfig::rolland3();
    let world = World(builtin_world("narrow_door").unwrap());
    let checker = ContourChecker::new(&chair.geometry.footprint, 0.025);
    let space = SearchSpace::default();
    let start = [0.0, 0.75, 0.0];
    let goal = [2.5, -1.0, -std::f64::consts::FRAC_PI_2];
    let curves: Vec<_> = candidate_curves(start, goal, Direction::Forward, &space)
        .map(|(_, _, c)| c)
        .collect();
    let free = curves
        .iter()
        .filter(|c| first_collision(c, Direction::Forward, 100, &checker, &world).is_none())
        .count();
    println!("{} curves, {} free of collision", curves.len(), free);
    let mut g = c.benchmark_group("cbcpp door scene");
    g.sample_size(10);
    g.bench_function("collision search, all curves, with shortcuts", |b| {
        b.iter(|| {
            curves
                .iter()
                .filter(|c| first_collision(c, Direction::Forward, 100, &checker, &world).is_none())
                .count()
        })
    });
    g.bench_function(
        "collision search, all curves, every contour point (reference)",
        |b| {
            b.iter(|| {
                curves
                    .iter()
                    .filter(|c| {
                        first_collision_naive(c, Direction::Forward, 100, &checker, &world)
                            .is_none()
                    })
                    .count()
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
