//! Mirror symmetry: the problem mirrored in the diagonal (the rock x <-> y and sigma_x <->
//! sigma_y) follows the mirrored trajectory, to rounding. The code numbers pairs and beams by
//! geometry, so a mirrored rock sums its forces in another order: the two runs agree to rounding,
//! not bitwise. Why it matters: a swapped-stress run is the unswapped problem on a mirrored rock
//! (docs/CALIBRATION.md "Figs. 4-9: the chord of a grazing contact"). The fluid pressure is held
//! constant, or the fluid outlined by whole sides: the default outline (each wet side's start
//! vertex) depends on the walk's orientation, which a mirror reverses (docs/MODEL.md §9).

mod common;

use common::*;
use dem_core::geometry::voronoi::{from_polygons, Tessellation};
use dem_core::geometry::Vec2;
use dem_core::model::{ChordRule, FluidModel, FluidOutline};
use dem_core::{Params, Simulation};

const CELL: f64 = 4.8;

/// The cells of `t` (or their mirror images in the line y = x), rebuilt by `from_polygons`, so
/// that both runs get their topology from the same code; cell `c` of one is cell `c` of the other.
fn rebuilt(t: &Tessellation, mirror: bool) -> Tessellation {
    let polygons: Vec<Vec<Vec2>> = (0..t.n_cells())
        .map(|c| {
            let mut p = t.cell_polygon(c);
            if mirror {
                // The reflection turns the order of the vertices: reverse to stay counter-clockwise.
                p = p.into_iter().rev().map(|v| Vec2::new(v.y, v.x)).collect();
            }
            p
        })
        .collect();
    from_polygons(&polygons, 1e-9 * CELL).unwrap()
}

fn frictional_constant_pressure(sigma_x: f64, sigma_y: f64) -> Params {
    Params {
        fluid_model: FluidModel::Constant,
        p0: 40e6,
        sigma_x,
        sigma_y,
        contact_friction: 0.6,
        contact_chord: ChordRule::AreaGradient,
        stress_ramp_time: 0.02,
        settle_max_time: 0.02,
        ..Params::default()
    }
}

/// Runs `params` (sigma_x and sigma_y swapped for the mirror) on the rock and on its mirror
/// image; returns both and the plain run's positions at the start.
fn plain_and_mirrored(params: &Params, steps: u64) -> (Simulation, Simulation, Vec<Vec2>) {
    let rock = lattice(10, 10, CELL, 4);
    let run = |mirror: bool| {
        let (sigma_x, sigma_y) = if mirror { (params.sigma_y, params.sigma_x) } else { (params.sigma_x, params.sigma_y) };
        let mut sim = Simulation::new(Params { sigma_x, sigma_y, ..params.clone() }, rebuilt(&rock, mirror)).unwrap();
        let start = sim.model.bodies.position.clone();
        sim.step(steps).unwrap();
        (sim, start)
    };
    let ((plain, start), (mirrored, _)) = (run(false), run(true));
    (plain, mirrored, start)
}

#[test]
fn the_mirrored_column_law_follows_the_mirrored_trajectory_with_whole_sides() {
    let params = Params {
        fluid_model: FluidModel::Column,
        fluid_outline: FluidOutline::WholeSides,
        ..frictional_constant_pressure(30e6, 10e6)
    };
    let (plain, mirrored, _) = plain_and_mirrored(&params, 1500);
    let (a0, b0) = (plain.region.initial_area, mirrored.region.initial_area);
    assert!((a0 - b0).abs() < 1e-9 * a0, "A0 {a0} and {b0} m^2");
    let (pa, pb) = (plain.state.pressure, mirrored.state.pressure);
    // The column law felt the opening: the comparison is of a pressure that moved.
    assert!(params.p0 - pa > 1e3, "p fell by only {} Pa", params.p0 - pa);
    assert!((pa - pb).abs() < 1e-6 * (params.p0 - pa), "pressures {pa} and {pb} Pa");
    let (a, b) = (&plain.model.bodies, &mirrored.model.bodies);
    for c in 0..a.len() {
        let moved = a.position[c] - Vec2::new(b.position[c].y, b.position[c].x);
        assert!(moved.norm() < 1e-9 * CELL, "cell {c}: positions differ by {} m", moved.norm());
    }
}

#[test]
fn the_mirrored_problem_follows_the_mirrored_trajectory() {
    let (plain, mirrored, start) = plain_and_mirrored(&frictional_constant_pressure(30e6, 10e6), 1500);
    let (a, b) = (&plain.model.bodies, &mirrored.model.bodies);
    assert_eq!(a.len(), b.len());
    let mut largest_move: f64 = 0.0;
    for c in 0..a.len() {
        let moved = a.position[c] - Vec2::new(b.position[c].y, b.position[c].x);
        largest_move = largest_move.max((a.position[c] - start[c]).norm());
        assert!(moved.norm() < 1e-9 * CELL, "cell {c}: positions differ by {} m", moved.norm());
        // A reflection turns rotations the other way.
        assert!((a.angle[c] + b.angle[c]).abs() < 1e-9, "cell {c}: angles {} and {}", a.angle[c], b.angle[c]);
    }
    // The comparison means something only if the rock moved well beyond the tolerance.
    assert!(largest_move > 1e-5, "the rock hardly moved ({largest_move} m)");
    assert_eq!(plain.model.beams.n_broken(), mirrored.model.beams.n_broken());
}
