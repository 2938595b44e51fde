//! A force law added from outside the crate through the force-stage interface
//! (docs/ARCHITECTURE.md, "Adding a force law"): a uniform body force (gravity).

mod common;

use common::*;
use dem_core::geometry::Vec2;
use dem_core::pipeline::forces::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, NO_BODY};
use dem_core::Params;

/// Gravity on every present polygon: `m g` downwards; energy `m g y`.
struct Gravity {
    g: f64,
}

impl ForceStage for Gravity {
    fn name(&self) -> &'static str {
        "gravity"
    }

    fn energy_kind(&self) -> EnergyKind {
        EnergyKind::None
    }

    fn compute(&mut self, world: &mut ForceWorld<'_>, loads: &mut ItemLoads) -> f64 {
        let bodies = world.bodies;
        loads.declare((0..bodies.len()).map(|i| [i, NO_BODY]));
        let mut potential = 0.0;
        for i in 0..bodies.len() {
            loads.load[i] = bodies.active[i].then(|| {
                potential += bodies.mass[i] * self.g * bodies.position[i].y;
                Load { force_on_first: Vec2::new(0.0, -bodies.mass[i] * self.g), ..Load::default() }
            });
        }
        potential
    }
}

fn free_params() -> Params {
    Params { damping: 0.0, threshold_tensile: 1.0, threshold_shear: 1.0, threshold_angle: 1.0, ..Params::default() }
}

#[test]
fn a_registered_law_adds_exactly_its_load_and_reports_its_name_and_energy() {
    let g = 9.81;
    let mut plain = sim(free_params(), lattice(6, 5, 4.8, 3));
    let mut with_gravity = sim(free_params(), lattice(6, 5, 4.8, 3));
    with_gravity.register_force_stage(Box::new(Gravity { g }));
    plain.elastic_energy().unwrap();
    with_gravity.elastic_energy().unwrap();
    let bodies = &with_gravity.model.bodies;
    let mut potential = 0.0;
    for i in 0..bodies.len() {
        let extra = bodies.force[i] - plain.model.bodies.force[i];
        let weight = bodies.mass[i] * g;
        assert!((extra.y + weight).abs() <= 1e-9 * weight && extra.x.abs() <= 1e-9 * weight, "polygon {i}: {extra:?}");
        assert_eq!(bodies.torque[i], plain.model.bodies.torque[i]);
        potential += bodies.mass[i] * g * bodies.position[i].y;
    }
    let names: Vec<&str> = with_gravity.stage_times().iter().map(|(n, _)| *n).collect();
    let at = names.iter().position(|&n| n == "gravity").expect("gravity in the stage table");
    assert_eq!(&names[at - 1..=at + 1], ["fluid_pressure", "gravity", "kick"]);
    let energies = with_gravity.stage_energies();
    assert_eq!(energies.last().unwrap(), &("gravity", potential));
}

/// A lone polygon under gravity alone falls as `y0 - g t^2 / 2`: velocity Verlet is exact for a
/// constant force, so the plug-in's load enters the integrator like the built-in ones.
#[test]
fn a_lone_polygon_falls_freely_under_a_registered_gravity() {
    let g = 9.81;
    let mut one = sim(free_params(), lattice(1, 1, 4.8, 1));
    one.register_force_stage(Box::new(Gravity { g }));
    let (y0, dt) = (one.model.bodies.position[0].y, one.params().dt);
    let n = 2000;
    one.step(n).unwrap();
    let t = n as f64 * dt;
    let expected = y0 - 0.5 * g * t * t;
    let y = one.model.bodies.position[0].y;
    assert!((y - expected).abs() <= 1e-9 * (y0 - expected).abs(), "y {y}, expected {expected}");
}
