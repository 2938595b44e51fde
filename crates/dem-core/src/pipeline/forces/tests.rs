use super::*;
use crate::geometry::rng::SplitMix64;

/// Loads on random items, gathered by the library (parallel per-polygon lists above
/// `MIN_PARALLEL_GATHER` items, a serial pass below) and by a plain scatter in item order.
fn gathered(n_bodies: usize, n_items: usize, seed: u64) -> ((Vec<Vec2>, Vec<f64>), (Vec<Vec2>, Vec<f64>)) {
    let mut rng = SplitMix64::new(seed);
    let mut pick = |n: usize| (rng.next_f64() * n as f64) as usize % n;
    let ends: Vec<[usize; 2]> = (0..n_items)
        .map(|k| {
            let first = pick(n_bodies);
            let second = if k % 3 == 0 { NO_BODY } else { (first + 1 + pick(n_bodies - 1)) % n_bodies };
            [first, second]
        })
        .collect();
    let mut rng = SplitMix64::new(seed ^ 0x5eed);
    let mut value = || rng.next_f64() - 0.5;
    let mut loads = ItemLoads::default();
    loads.declare(ends.iter().copied());
    for k in 0..n_items {
        loads.load[k] = (k % 7 != 0).then(|| Load {
            force_on_first: Vec2::new(value(), value()),
            torque_on_first: value(),
            torque_on_second: value(),
        });
    }
    let start_force: Vec<Vec2> = (0..n_bodies).map(|i| Vec2::new(i as f64, -(i as f64))).collect();
    let start_torque: Vec<f64> = (0..n_bodies).map(|i| 0.5 * i as f64).collect();
    let (mut force, mut torque) = (start_force.clone(), start_torque.clone());
    loads.gather(&mut force, &mut torque);
    let (mut plain_force, mut plain_torque) = (start_force, start_torque);
    for (k, e) in ends.iter().enumerate() {
        let Some(l) = loads.load[k] else { continue };
        plain_force[e[0]] = plain_force[e[0]] + l.force_on_first;
        plain_torque[e[0]] += l.torque_on_first;
        if e[1] != NO_BODY {
            plain_force[e[1]] = plain_force[e[1]] - l.force_on_first;
            plain_torque[e[1]] += l.torque_on_second;
        }
    }
    ((force, torque), (plain_force, plain_torque))
}

#[test]
fn the_gather_sums_every_polygon_in_item_order_at_any_size_and_thread_count() {
    for (n_bodies, n_items) in [(40, 100), (500, 5000)] {
        let reference = gathered(n_bodies, n_items, 7).1;
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (library, plain) = pool.install(|| gathered(n_bodies, n_items, 7));
            assert_eq!(library, plain, "{n_items} items, {threads} threads");
            assert_eq!(plain, reference);
        }
    }
}

#[test]
fn declaring_other_items_rebuilds_the_lists() {
    let mut loads = ItemLoads::default();
    let many = |shift: usize| (0..2000).map(move |k| [(k + shift) % 50, NO_BODY]);
    loads.declare(many(0));
    loads.load.iter_mut().for_each(|l| *l = Some(Load { force_on_first: Vec2::new(1.0, 0.0), ..Load::default() }));
    let (mut force, mut torque) = (vec![Vec2::ZERO; 50], vec![0.0; 50]);
    loads.gather(&mut force, &mut torque);
    assert!(force.iter().all(|f| f.x == 40.0));
    // Now every item acts on polygon 0 only: the per-polygon lists must follow.
    loads.declare((0..2000).map(|_| [0, NO_BODY]));
    let (mut force, mut torque) = (vec![Vec2::ZERO; 50], vec![0.0; 50]);
    loads.gather(&mut force, &mut torque);
    assert_eq!(force[0].x, 2000.0);
    assert!(force[1..].iter().all(|f| f.x == 0.0));
}
