//! Route descriptions (`cargo bench --bench descriptions`): Algorithm 2 on the built-in
//! building's global route graph (216 places) — a short description from the corridor, the
//! longest of the benchmark (five route segments through a junction to the cafeteria), and
//! one that finds no match (the whole search tree, nothing pruned by a leaf). Parsing is
//! included: it is what a user's sentence costs from text to target.

use criterion::{criterion_group, criterion_main, Criterion};
use rolland_routegraph::description::{parse, InterpretParams, Interpreter};
use rolland_routegraph::{Annotations, RouteGraph, VoronoiParams};

fn bench(c: &mut Criterion) {
    let map = rolland_world::builtin_world("building").expect("the built-in building");
    let a = Annotations::builtin("building").expect("its annotations");
    let graph = RouteGraph::build(&map, a, &VoronoiParams::default()).expect("its route graph");
    let it = Interpreter::new(&graph, &map, InterpretParams::default());
    let office = [10.0, 19.5, -std::f64::consts::FRAC_PI_2];
    let cases = [
        (
            "short, from the corridor",
            [5.0, 15.2, 0.0],
            "take the second door on the left",
        ),
        (
            "five segments to the cafeteria",
            office,
            "leave the room, turn left, go along the corridor until the first junction on the \
             left, turn left, go until the first door on the right, the cafeteria is on the right",
        ),
        (
            "no match",
            office,
            "leave the room, turn left, take the sixth door on the left",
        ),
    ];
    let mut g = c.benchmark_group("route description");
    for (name, start, text) in cases {
        g.bench_function(name, |b| {
            b.iter(|| {
                let d = parse(text).ok();
                d.map(|d| it.interpret(start, &d).map(|i| i.score))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
