//! How far the rock is from rest: what the quasi-static clock judges (docs/MODEL.md §11).

use super::Simulation;
use crate::pipeline::loading::{strain_lag, RestMeasures};

/// Smallest stress (Pa) the quasi-static rest test scales the net forces by.
const MIN_LOAD_SCALE: f64 = 1e5;

impl Simulation {
    /// How far the rock is from rest (docs/MODEL.md §11): the net force (or torque over the
    /// polygon's radius) on each free polygon, and the net force on each free border element,
    /// over the load scale (pressure or tectonic stress times a mean polygon size times h; at
    /// least `MIN_LOAD_SCALE`: below it nothing in the rock happens, and at the start of an
    /// injection, p = 0, the ratio needs a scale). The clock's lag weights the imbalance by the
    /// rock's criticality, or with `quasi_static_local_lag` a polygon's by that of the beams
    /// it and its neighbours hold. Read-only: a user can see what a run waits on.
    pub fn rest_measures(&self) -> RestMeasures {
        let (b, p, br, beams) = (&self.model.bodies, &self.model.params, &self.model.borders, &self.model.beams);
        let stress = self.state.pressure.abs().max(p.sigma_x).max(p.sigma_y).max(MIN_LOAD_SCALE);
        let force_scale = stress * self.mean_size * p.thickness;
        let imbalance_of = |i: usize| {
            if b.active[i] && !b.fixed[i] {
                b.force[i].norm().max(b.torque[i].abs() / b.equal_radius[i]) / force_scale
            } else {
                0.0
            }
        };
        let mut m = RestMeasures {
            imbalance: 0.0,
            polygon_imbalance: 0.0,
            worst_polygon: None,
            border_imbalance: 0.0,
            worst_border: None,
            criticality: 0.0,
            strain_lag: 0.0,
            lagging_polygon: None,
        };
        let weights = p.quasi_static_local_lag.then(|| self.local_criticality());
        m.criticality = match &weights {
            // Every intact beam's criticality is some polygon's weight, and no weight exceeds it.
            Some(w) => w.iter().copied().fold(0.0, f64::max),
            None => crate::physics::breaking::criticality(beams, p),
        };
        for i in 0..b.len() {
            let r = imbalance_of(i);
            if r > m.polygon_imbalance {
                (m.polygon_imbalance, m.worst_polygon) = (r, Some(i));
            }
            if let Some(w) = &weights {
                let lag = strain_lag(r, w[i]);
                if lag > m.strain_lag {
                    (m.strain_lag, m.lagging_polygon) = (lag, Some(i));
                }
            }
        }
        if weights.is_none() {
            // Every polygon weighted by the rock's largest criticality.
            (m.strain_lag, m.lagging_polygon) = (strain_lag(m.polygon_imbalance, m.criticality), m.worst_polygon);
        }
        for s in 0..4 {
            if br.active[s] && !br.fixed[s] {
                // An element without stress (on the elastic far field) carries only what the
                // rock pushes: held to the polygons' scale.
                let load = if br.stress[s] > 0.0 { br.load(s, 1.0, p.thickness) } else { force_scale };
                let r = br.force[s].abs() / load;
                if r > m.border_imbalance {
                    (m.border_imbalance, m.worst_border) = (r, Some(s));
                }
            }
        }
        let border_lag = strain_lag(m.border_imbalance, m.criticality);
        if border_lag > m.strain_lag {
            (m.strain_lag, m.lagging_polygon) = (border_lag, None);
        }
        m.imbalance = m.polygon_imbalance.max(m.border_imbalance);
        m
    }

    /// The weight of each polygon's lag under `quasi_static_local_lag`: the largest criticality
    /// of the intact beams it and its neighbours (across any beam, intact or broken: broken ones
    /// still touch) hold — a lag next to a beam near its threshold loads that beam directly.
    fn local_criticality(&self) -> Vec<f64> {
        let beams = &self.model.beams;
        let scale = crate::physics::breaking::Criticality::new(&self.model.params);
        let mut own = vec![0.0f64; self.model.bodies.len()];
        for beam in (0..beams.len()).filter(|&k| beams.intact[k]) {
            let criticality = scale.of(beams, beam);
            for end in [beams.body_i[beam], beams.body_j[beam]] {
                own[end] = own[end].max(criticality);
            }
        }
        let mut weight = own.clone();
        for beam in 0..beams.len() {
            let (i, j) = (beams.body_i[beam], beams.body_j[beam]);
            let both = own[i].max(own[j]);
            weight[i] = weight[i].max(both);
            weight[j] = weight[j].max(both);
        }
        weight
    }
}
