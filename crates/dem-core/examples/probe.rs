//! Step-cost probe: `cargo run --release --example probe` (env: N = lattice side, default 25;
//! STEPS = timed steps, default 2000, in CHUNKS = 10 chunks; SCENARIO = injection (default: injection with leak-off) or
//! tectonic (the criterion bench's set-up: 69/34.5 MPa borders, column fluid); FRICTION = the
//! contact friction coefficient, default 0, then dt = 9e-5 s). Prints the
//! time per step, the per-stage split, and a checksum of the final state (bitwise: the same
//! checksum at any thread count, and before/after an optimisation that must not change results).
use dem_core::model::FluidModel;
use dem_core::{Params, Simulation};

fn main() {
    let n: usize = std::env::var("N").map(|v| v.parse().unwrap()).unwrap_or(25);
    let steps: u64 = std::env::var("STEPS").map(|v| v.parse().unwrap()).unwrap_or(2000);
    let scenario = std::env::var("SCENARIO").unwrap_or_else(|_| "injection".into());
    let (params, warm) = match scenario.as_str() {
        "tectonic" => (
            Params::tectonic_benchmark(),
            1100,
        ),
        _ => (Params { fluid_model: FluidModel::Injection, leakoff: true, ..Params::default() }, 100),
    };
    let friction: f64 = std::env::var("FRICTION").map(|v| v.parse().unwrap()).unwrap_or(0.0);
    // The tangential springs stiffen the contacts: dt = 9e-5 s as in the friction rows of
    // docs/PERFORMANCE.md (the plain 2 K / m bound of the critical step refused 1e-4 s there).
    let dt = if friction > 0.0 { 9e-5 } else { params.dt };
    let params = Params { contact_friction: friction, dt, ..params };
    let mut sim = Simulation::from_lattice(params, n, n, 4.8, 1.0, 1).unwrap();
    sim.step(warm).unwrap();
    // The timed steps in chunks; the minimum over chunks (total and per stage) is robust to
    // other load on the machine, the mean is printed too.
    let chunks: u64 = std::env::var("CHUNKS").map(|v| v.parse().unwrap()).unwrap_or(10);
    let per = (steps / chunks).max(1);
    let (mut best, mut total) = (f64::INFINITY, 0.0);
    let mut best_stage: Vec<(&'static str, f64)> = Vec::new();
    for _ in 0..chunks {
        sim.timers = Default::default();
        let t = std::time::Instant::now();
        sim.step(per).unwrap();
        let el = t.elapsed().as_secs_f64() / per as f64;
        total += el;
        best = best.min(el);
        let named = sim.stage_times();
        if best_stage.is_empty() {
            best_stage = named.iter().map(|&(k, _)| (k, f64::INFINITY)).collect();
        }
        for (b, (_, s)) in best_stage.iter_mut().zip(named) {
            b.1 = b.1.min(s / per as f64);
        }
    }
    println!(
        "{scenario} {n}x{n}: min {:.1} us/step (mean {:.1}), pairs {}, beams {}, threads {}",
        best * 1e6,
        total / chunks as f64 * 1e6,
        sim.neighbors.pairs.len(),
        sim.model.beams.len(),
        rayon::current_num_threads()
    );
    print!("min per stage (us):");
    for (name, s) in best_stage {
        print!(" {name}={:.1}", s * 1e6);
    }
    println!();
    // FNV-1a over the bits of the kinematic state and the beam strains.
    let b = &sim.model.bodies;
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |x: f64| {
        for byte in x.to_bits().to_le_bytes() {
            h = (h ^ byte as u64).wrapping_mul(0x100000001b3);
        }
    };
    for i in 0..b.len() {
        for x in [b.position[i].x, b.position[i].y, b.angle[i], b.velocity[i].x, b.velocity[i].y, b.angular_velocity[i]] {
            eat(x);
        }
    }
    for &x in &sim.model.beams.strain_tensile {
        eat(x);
    }
    eat(sim.state.pressure);
    eat(sim.elastic_energy().expect("elastic energy"));
    println!("checksum {h:016x} broken {}", sim.model.beams.n_broken());
}
