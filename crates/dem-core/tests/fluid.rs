//! The fluid region, its boundary walk, pressure laws and stop rules.

mod common;

use common::*;
use dem_core::geometry::polygon::mass_properties;
use dem_core::model::FluidModel;
use dem_core::pipeline::Phase;
use dem_core::{Params, Simulation, StopReason};

/// Column law with thresholds low enough that a few tens of MPa break beams (Table I's 2% needs
/// about 1 GPa in this model: see docs/REPRODUCTION.md).
fn column(p0: f64) -> Params {
    let t = 1e-3;
    Params { fluid_model: FluidModel::Column, p0, threshold_tensile: t, threshold_shear: t, threshold_angle: t, ..Params::default() }
}

#[test]
fn hole_is_the_central_polygon_and_its_area_is_the_initial_fluid_area() {
    let tess = lattice(9, 9, 4.8, 4);
    let sim = sim(column(10e6), tess.clone());
    let hole = sim.region.hole.unwrap();
    let centre = dem_core::geometry::Vec2::new(21.6, 21.6);
    let nearest = (0..tess.n_cells())
        .min_by(|&a, &b| {
            let da = (mass_properties(&tess.cell_polygon(a)).centroid - centre).norm();
            let db = (mass_properties(&tess.cell_polygon(b)).centroid - centre).norm();
            da.total_cmp(&db)
        })
        .unwrap();
    assert_eq!(hole, nearest);
    let area = mass_properties(&tess.cell_polygon(hole)).area;
    assert!((sim.region.area - area).abs() < 1e-9 * area, "{} vs {area}", sim.region.area);
    assert!((sim.region.initial_area - area).abs() < 1e-9 * area);
    let perimeter: f64 = {
        let p = tess.cell_polygon(hole);
        (0..p.len()).map(|k| (p[(k + 1) % p.len()] - p[k]).norm()).sum()
    };
    assert!((sim.region.perimeter - perimeter).abs() < 1e-9 * perimeter);
    assert!(!sim.model.bodies.active[hole]);
}

#[test]
fn column_law_holds_and_fluid_spreads_only_through_broken_sides() {
    let params = column(60e6);
    let mut sim = sim(params.clone(), lattice(12, 12, 4.8, 9));
    let k = params.fluid_density * params.gravity / params.column_section;
    for _ in 0..30 {
        sim.step(100).unwrap();
        let s = &sim.state;
        if s.pressure > 0.0 {
            assert!((s.pressure + k * s.fracture_volume - params.p0).abs() < 1e-6 * params.p0);
        }
    }
    assert!(sim.model.beams.n_broken() > 0, "60 MPa should break the rock");
    let (t, b) = (&sim.model.topology, &sim.model.bodies);
    let hole = sim.region.hole.unwrap();
    for h in 0..sim.region.wet.len() {
        if !sim.region.wet[h] || t.owner[h] == hole {
            continue;
        }
        let beam = t.beam[h].expect("a wet side is shared");
        let touches_hole = t.twin[h].map(|g| t.owner[g] == hole).unwrap_or(false);
        assert!(touches_hole || !sim.model.beams.intact[beam], "wet side {h} has an intact beam");
    }
    // The walk is closed and its area grew with the cracks.
    assert!(sim.region.area > sim.region.initial_area);
    assert!(b.active.iter().filter(|&&a| !a).count() == 1);
}

#[test]
fn injection_pressure_ramps_linearly_before_the_first_break() {
    let params = Params { fluid_model: FluidModel::Injection, injection_rate: 0.0069, ..Params::default() };
    let mut sim = sim(params.clone(), lattice(8, 8, 4.8, 3));
    let (mut t, mut p) = (Vec::new(), Vec::new());
    for _ in 0..40 {
        sim.step(250).unwrap();
        if sim.model.beams.n_broken() > 0 {
            break;
        }
        t.push(sim.state.time);
        p.push(sim.state.pressure);
    }
    assert!(t.len() > 10);
    let n = t.len() as f64;
    let (mt, mp) = (t.iter().sum::<f64>() / n, p.iter().sum::<f64>() / n);
    let sxy: f64 = t.iter().zip(&p).map(|(a, b)| (a - mt) * (b - mp)).sum();
    let sxx: f64 = t.iter().map(|a| (a - mt) * (a - mt)).sum();
    let syy: f64 = p.iter().map(|b| (b - mp) * (b - mp)).sum();
    let slope = sxy / sxx;
    let r2 = sxy * sxy / (sxx * syy);
    let expected = params.fluid_density * params.gravity * params.injection_rate / params.column_section;
    assert!(r2 > 0.999, "r2 = {r2}");
    assert!((slope - expected).abs() < 0.05 * expected, "slope {slope} vs {expected}");
}

#[test]
fn breakthrough_stops_the_run_with_that_reason() {
    let params = Params { fluid_model: FluidModel::Constant, p0: 300e6, threshold_tensile: 2e-3, threshold_shear: 2e-3, threshold_angle: 2e-3, ..Params::default() };
    let mut sim = sim(params, lattice(5, 5, 4.8, 1));
    sim.step(200_000).unwrap();
    assert_eq!(sim.state.phase, Phase::Stopped);
    assert_eq!(sim.state.stop_reason, Some(StopReason::Breakthrough));
    assert!(sim.region.breakthrough);
}

#[test]
fn end_time_and_target_volume_stop_rules() {
    let mut sim1 = sim(Params { fluid_model: FluidModel::Constant, p0: 1e6, t_end: 0.05, ..Params::default() }, lattice(6, 6, 4.8, 1));
    let done = sim1.step(10_000).unwrap();
    assert_eq!(sim1.state.stop_reason, Some(StopReason::EndTime));
    assert_eq!(done, 500);
    let mut sim2 = sim(Params { target_volume: 0.05, ..column(60e6) }, lattice(12, 12, 4.8, 9));
    sim2.step(100_000).unwrap();
    assert_eq!(sim2.state.stop_reason, Some(StopReason::TargetVolume));
    assert!(sim2.state.fracture_volume >= 0.05);
}

#[test]
fn settling_precedes_the_fluid_and_borders_carry_the_stress() {
    let params = Params { sigma_x: 30e6, sigma_y: 10e6, fluid_model: FluidModel::Column, p0: 5e6, ..Params::default() };
    let mut sim = Simulation::new(params.clone(), lattice(8, 8, 4.8, 2)).unwrap();
    assert_eq!(sim.state.phase, Phase::Settling);
    assert!(sim.region.hole.is_none());
    while sim.state.phase == Phase::Settling {
        sim.step(100).unwrap();
    }
    assert!(sim.region.hole.is_some());
    assert_eq!(sim.state.time, 0.0);
    // At rest the contact reaction balances the applied load on every border element.
    let br = &sim.model.borders;
    for s in 0..4 {
        let load = br.load(s, 1.0, params.thickness);
        assert!(br.force[s].abs() < 1e-2 * load, "side {s}: net force {} of load {load}", br.force[s]);
    }
}

#[test]
fn a_cut_along_a_line_opens_a_connected_wet_crack() {
    let mut sim = sim(Params { fluid_model: FluidModel::Constant, p0: 1e6, ..Params::default() }, lattice(15, 15, 4.8, 3));
    let wet_before = sim.region.boundary_half_edges(&sim.model.topology, &sim.model.bodies).count();
    let (a, b) = (dem_core::geometry::Vec2::new(15.0, 36.0), dem_core::geometry::Vec2::new(57.0, 36.0));
    let n = sim.cut(a, b);
    assert!(n >= 6, "a 42 m cut across 4.8 m cells must cut several beams, cut {n}");
    assert_eq!(sim.model.beams.n_broken(), 0, "cut beams are removed, not broken");
    let wet_after = sim.region.boundary_half_edges(&sim.model.topology, &sim.model.bodies).count();
    // Every cut beam whose side touches the fluid becomes wet (two faces each), and the cut
    // passes the hole, so the whole line is reachable.
    assert!(wet_after >= wet_before + 2 * (n - 2), "wet sides {wet_before} -> {wet_after} for {n} cut beams");
    sim.step(2000).unwrap();
    assert!(sim.region.area > sim.region.initial_area, "the pressurised cut opens");
}

#[test]
fn a_crack_cut_before_t0_takes_the_fluid_when_it_starts() {
    let params = Params { sigma_x: 10e6, sigma_y: 10e6, stress_ramp_time: 0.05, settle_max_time: 0.05, ..column(5e6) };
    let (a, b) = (dem_core::geometry::Vec2::new(15.0, 36.0), dem_core::geometry::Vec2::new(57.0, 36.0));
    let wet_sides = |sim: &Simulation| sim.region.boundary_half_edges(&sim.model.topology, &sim.model.bodies).count();
    let settle = |sim: &mut Simulation| {
        while sim.state.phase == Phase::Settling {
            sim.step(100).unwrap();
        }
    };
    // Cut while settling, then start the fluid ...
    let mut early = sim(params.clone(), lattice(15, 15, 4.8, 3));
    assert_eq!(early.state.phase, Phase::Settling);
    assert!(early.cut(a, b) >= 6);
    settle(&mut early);
    // ... or start the fluid, then cut: the same sides are wet.
    let mut late = sim(params, lattice(15, 15, 4.8, 3));
    settle(&mut late);
    late.cut(a, b);
    let hole_sides = early.model.bodies.n_vertices(early.region.hole.unwrap());
    assert!(wet_sides(&early) > hole_sides + 10, "the early cut stayed dry: {} wet sides", wet_sides(&early));
    assert_eq!(wet_sides(&early), wet_sides(&late));
}

#[test]
fn column_law_counts_the_lost_volume_when_leakoff_is_on() {
    let p = Params { leakoff: true, ..column(20e6) };
    let k = p.fluid_density * p.gravity / p.column_section;
    let got = dem_core::fluid::pressure::pressure(&p, 1.0, 0.5, 0.25, 0.0);
    assert!((got - (20e6 - k * 0.75)).abs() < 1e-6 * 20e6);
}

/// A column whose p0 this rock keeps, stopped at equilibrium (a short window: the test's rock
/// settles in hundredths of a second), with the column pump at `rate`.
fn pumped_column(rate: f64) -> Params {
    Params {
        stop_at_equilibrium: true,
        equilibrium_window: 0.02,
        t_end: 3.0,
        column_pump_rate: rate,
        ..column(10e6)
    }
}

/// Runs to the stop in chunks; calls `each` after every chunk.
fn run_to_stop(sim: &mut Simulation, mut each: impl FnMut(&Simulation)) {
    while sim.state.phase != Phase::Stopped {
        sim.step(50).unwrap();
        each(sim);
    }
}

#[test]
fn the_column_pump_starts_at_rest_raises_the_column_at_rho_g_q_over_s_and_shuts_in_at_the_breakdown() {
    let rate = 20.0;
    let params = pumped_column(rate);
    let k = params.fluid_density * params.gravity / params.column_section;
    // Unpumped, this rock keeps p0 = 10 MPa: the equilibrium rule stops it with no beam broken.
    let mut still = sim(pumped_column(0.0), lattice(12, 12, 4.8, 9));
    run_to_stop(&mut still, |_| {});
    assert_eq!(still.state.stop_reason, Some(StopReason::Equilibrium));
    assert_eq!(still.model.beams.n_broken(), 0);
    assert!(still.state.pump_start.is_none() && still.state.breakdown.is_none());
    assert_eq!(still.injected_volume(), 0.0);

    // The run goes on past the fluid reaching the edge, so that the shut-in column is seen too.
    let params = Params { stop_at_breakthrough: false, ..params };
    let mut pumped = sim(params.clone(), lattice(12, 12, 4.8, 9));
    let (mut checked_pumping, mut checked_shut) = (0, 0);
    run_to_stop(&mut pumped, |s| {
        let st = &s.state;
        let expected = match (st.pump_start, st.breakdown) {
            (None, None) => params.p0 - k * st.fracture_volume,
            (Some(t0), None) => {
                checked_pumping += 1;
                params.p0 + k * (rate * (st.time - t0) - st.fracture_volume)
            }
            (Some(t0), Some(e)) => {
                checked_shut += 1;
                params.p0 + k * (rate * (e.time - t0) - st.fracture_volume)
            }
            (None, Some(_)) => panic!("breakdown at p0: this rock was to keep it"),
        };
        assert!((st.pressure - expected.max(0.0)).abs() < 1e-9 * params.p0, "{} vs {expected}", st.pressure);
    });
    // The pump started where the unpumped run stopped: the same step, bit for bit up to there.
    let (t0, entry) = (pumped.state.pump_start.unwrap(), pumped.state.breakdown.unwrap());
    assert_eq!(t0.to_bits(), still.state.time.to_bits());
    assert!(checked_pumping >= 5, "only {checked_pumping} chunks while pumping");
    assert!(checked_shut >= 5, "only {checked_shut} chunks after the shut-in");
    // It pumped until the breakdown (the fracture holding as much as the hole), at a pressure above
    // p0; then the column was shut in: it holds q (t_breakdown - t0), whatever happened after.
    assert!(entry.time > t0 && entry.pressure > 1.2 * params.p0, "{entry:?}");
    assert!(pumped.model.beams.n_broken() > 0);
    assert_eq!(pumped.injected_volume(), rate * (entry.time - t0));
}

#[test]
fn a_pumping_column_restored_from_its_checkpoint_continues_bitwise() {
    let mut straight = sim(pumped_column(20.0), lattice(12, 12, 4.8, 9));
    while straight.state.pump_start.is_none() {
        straight.step(50).unwrap();
        assert_ne!(straight.state.phase, Phase::Stopped, "stopped before the pump started");
    }
    straight.step(200).unwrap();
    assert!(straight.state.pumping(), "the breakdown came within 200 steps of the pump's start");
    let mut restored = Simulation::restore(&straight.checkpoint()).unwrap();
    assert_eq!(restored.state.pump_start, straight.state.pump_start);
    for _ in 0..40 {
        straight.step(50).unwrap();
        restored.step(50).unwrap();
    }
    assert_eq!(state_bits(&straight), state_bits(&restored));
    assert_eq!(straight.state.pressure.to_bits(), restored.state.pressure.to_bits());
    assert_eq!(straight.state.breakdown, restored.state.breakdown);
    assert_eq!(straight.injected_volume().to_bits(), restored.injected_volume().to_bits());
}
