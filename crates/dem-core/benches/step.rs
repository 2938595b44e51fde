//! One step of the rock under tectonic stress (25x25 and 100x100 polygons), fluid on (column
//! law, the paper's Sec. IV set-up), and `clip::overlap` alone on sliver, separated and deep
//! pairs. `cargo bench -p dem-core --bench step [-- clip]` (RAYON_NUM_THREADS sets the workers
//! of the step); docs/PERFORMANCE.md has the numbers.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dem_core::geometry::clip::overlap;
use dem_core::geometry::Vec2;
use dem_core::{Params, Simulation};

fn loaded(n: usize) -> Simulation {
    let params = Params::tectonic_benchmark();
    let mut sim = Simulation::from_lattice(params, n, n, 4.8, 1.0, 1).expect("valid set-up");
    // Past the ramp and settling, into the fluid phase.
    sim.step(1100).expect("stable");
    sim
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    for n in [25usize, 100] {
        let mut sim = loaded(n);
        group.throughput(Throughput::Elements((n * n) as u64));
        group.sample_size(if n >= 100 { 20 } else { 50 });
        group.bench_with_input(BenchmarkId::from_parameter(format!("{n}x{n}")), &n, |b, _| {
            b.iter(|| sim.step(1).expect("stable"))
        });
    }
    group.finish();
}

/// `clip::overlap` alone, single-threaded, on three sets of pairs: the candidate pairs of the
/// loaded 25x25 rock that overlap (compressed bonded neighbours: slivers a few micrometres deep),
/// those that do not, and deep overlaps of random regular 5- to 8-gons. Reported per pair.
fn bench_clip(c: &mut Criterion) {
    let sim = loaded(25);
    let b = &sim.model.bodies;
    let rock = |i: usize, j: usize| (b.vertices(i).to_vec(), b.position[i], b.vertices(j).to_vec(), b.position[j]);
    let (mut slivers, mut separated) = (Vec::new(), Vec::new());
    for &(i, j) in &sim.neighbors.pairs {
        let pair = rock(i, j);
        if overlap(&pair.0, pair.1, &pair.2, pair.3).is_some() {
            slivers.push(pair);
        } else {
            separated.push(pair);
        }
    }
    let mut rng = dem_core::geometry::rng::SplitMix64::new(11);
    let regular = |n: usize, r: f64, at: Vec2, phase: f64| -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let t = phase + std::f64::consts::TAU * k as f64 / n as f64;
                at + Vec2::new(r * t.cos(), r * t.sin())
            })
            .collect()
    };
    let deep: Vec<_> = (0..2000)
        .map(|_| {
            let (na, nb) = (5 + (rng.next_u64() % 4) as usize, 5 + (rng.next_u64() % 4) as usize);
            let at = Vec2::new(rng.next_f64() * 100.0, rng.next_f64() * 100.0);
            let off = Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * 2.4;
            let pa = regular(na, 2.4, at, rng.next_f64());
            let pb = regular(nb, 2.4, at + off, rng.next_f64());
            (pa, at, pb, at + off)
        })
        .collect();
    let mut group = c.benchmark_group("clip");
    for (name, pairs) in [("sliver_pairs_25x25", &slivers), ("separated_pairs_25x25", &separated), ("deep_random_pairs", &deep)] {
        group.throughput(Throughput::Elements(pairs.len() as u64));
        group.bench_function(name, |bench| {
            bench.iter(|| {
                let mut area = 0.0;
                for (va, ca, vb, cb) in pairs.iter() {
                    if let Some(o) = overlap(std::hint::black_box(va), *ca, vb, *cb) {
                        area += o.area;
                    }
                }
                area
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_step, bench_clip);
criterion_main!(benches);
