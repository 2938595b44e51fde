//! Bitwise the same trajectory at any thread count, and checkpoints that continue exactly.

mod common;

use common::*;
use dem_core::model::FluidModel;
use dem_core::{Params, Simulation};

fn fracturing_params() -> Params {
    Params { fluid_model: FluidModel::Column, p0: 60e6, threshold_tensile: 2e-3, threshold_shear: 2e-3, threshold_angle: 2e-3, sigma_x: 20e6, sigma_y: 10e6, stress_ramp_time: 0.02, settle_max_time: 0.02, ..Params::default() }
}

fn run_with_threads(threads: usize, steps: u64) -> (Vec<u64>, usize) {
    run_params_with_threads(fracturing_params(), threads, steps)
}

fn run_params_with_threads(params: Params, threads: usize, steps: u64) -> (Vec<u64>, usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(params, lattice(40, 40, 4.8, 11)).unwrap();
        sim.step(steps).unwrap();
        (state_bits(&sim), sim.model.beams.n_broken())
    })
}

#[test]
fn same_trajectory_with_one_and_two_threads() {
    let (one, broken_one) = run_with_threads(1, 1500);
    let (two, broken_two) = run_with_threads(2, 1500);
    assert_eq!(broken_one, broken_two);
    assert!(one == two, "trajectories differ between 1 and 2 threads");
}

#[test]
fn same_trajectory_with_one_and_two_threads_with_contact_friction() {
    let params = Params { contact_friction: 0.6, p0: 120e6, ..fracturing_params() };
    let (one, broken_one) = run_params_with_threads(params.clone(), 1, 1500);
    let (two, broken_two) = run_params_with_threads(params, 2, 1500);
    assert!(broken_one > 0, "the run breaks beams");
    assert_eq!(broken_one, broken_two);
    assert!(one == two, "frictional trajectories differ between 1 and 2 threads");
}

#[test]
fn checkpoint_restore_continues_bitwise() {
    let params = Params { leakoff: true, leakoff_every: 50, ..fracturing_params() };
    let mut straight = Simulation::new(params.clone(), lattice(12, 12, 4.8, 5)).unwrap();
    straight.step(800).unwrap();
    let mut first = Simulation::new(params, lattice(12, 12, 4.8, 5)).unwrap();
    first.step(400).unwrap();
    let bytes = first.checkpoint();
    drop(first);
    let mut restored = Simulation::restore(&bytes).unwrap();
    restored.step(400).unwrap();
    assert_eq!(state_bits(&straight), state_bits(&restored));
    assert_eq!(straight.state.pressure.to_bits(), restored.state.pressure.to_bits());
    assert_eq!(straight.state.lost_volume.to_bits(), restored.state.lost_volume.to_bits());
    assert_eq!(straight.state.events.len(), restored.state.events.len());
    assert!(Simulation::restore(&bytes[..bytes.len() / 2]).is_err());
    assert!(Simulation::restore(b"not a checkpoint").is_err());
}
