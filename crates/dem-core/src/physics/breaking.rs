//! The breaking rule, Eq. (4): a beam breaks when its tensile strain, shear strain or end
//! rotation exceeds its threshold (the nominal threshold times the beam's threshold factor,
//! docs/MODEL.md §3). Checked in that order; the first that fires is the mode.

use crate::geometry::Vec2;
use crate::model::{Beams, Bodies, BreakMode, Params};

/// One broken beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BreakEvent {
    /// Fluid time (s; 0 while settling) and step of the break.
    pub time: f64,
    pub step: u64,
    pub beam: usize,
    pub mode: BreakMode,
    /// Midpoint of the shared side.
    pub position: Vec2,
    /// Strain energy the beam held (J).
    pub energy: f64,
}

/// The mode in which a beam with these strains breaks, if it does.
#[inline]
pub fn break_mode(tensile: f64, shear: f64, rotation: f64, params: &Params, factor: f64) -> Option<BreakMode> {
    if tensile > params.threshold_tensile * factor {
        Some(BreakMode::Tension)
    } else if shear > params.threshold_shear * factor {
        Some(BreakMode::Shear)
    } else if rotation > params.threshold_angle * factor {
        Some(BreakMode::Bending)
    } else {
        None
    }
}

/// The strains of Eq. (4) of one beam over their thresholds: the largest of tensile strain,
/// shear strain and end rotation, each over its threshold (1: the beam breaks).
#[derive(Clone, Copy, Debug)]
pub struct Criticality {
    // Reciprocal nominal thresholds: one division per beam (by its factor), as this runs every
    // quasi-static step.
    to_tensile: f64,
    to_shear: f64,
    to_angle: f64,
}

impl Criticality {
    pub fn new(params: &Params) -> Self {
        Criticality {
            to_tensile: 1.0 / params.threshold_tensile,
            to_shear: 1.0 / params.threshold_shear,
            to_angle: 1.0 / params.threshold_angle,
        }
    }

    /// Of beam `b` (intact or not).
    #[inline]
    pub fn of(&self, beams: &Beams, b: usize) -> f64 {
        let nominal = (beams.strain_tensile[b] * self.to_tensile)
            .max(beams.strain_shear[b] * self.to_shear)
            .max(beams.end_rotation[b] * self.to_angle);
        nominal / beams.threshold_factor[b]
    }
}

/// How close the rock is to a break: the largest `Criticality` over the intact beams. 0 when no
/// beam is intact. Used by the quasi-static fluid clock (pipeline::loading).
pub fn criticality(beams: &Beams, params: &Params) -> f64 {
    let scale = Criticality::new(params);
    (0..beams.len()).filter(|&b| beams.intact[b]).map(|b| scale.of(beams, b)).fold(0.0, f64::max)
}

/// Applies Eq. (4) to every intact beam with the strains of the last force evaluation, marks
/// the broken ones and logs them into `events`. Returns how many broke.
pub fn break_beams(beams: &mut Beams, bodies: &Bodies, params: &Params, time: f64, step: u64, events: &mut Vec<BreakEvent>) -> usize {
    let mut broken = 0;
    for b in 0..beams.len() {
        if !beams.intact[b] {
            continue;
        }
        let factor = beams.threshold_factor[b];
        let Some(mode) = break_mode(beams.strain_tensile[b], beams.strain_shear[b], beams.end_rotation[b], params, factor)
        else {
            continue;
        };
        beams.intact[b] = false;
        broken += 1;
        let (i, k) = (beams.body_i[b], beams.side_i[b]);
        let a = bodies.vertex(i, k);
        let c = bodies.vertex(i, (k + 1) % bodies.n_vertices(i));
        events.push(BreakEvent { time, step, beam: b, mode, position: (a + c) * 0.5, energy: beams.energy[b] });
    }
    broken
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_in_order_and_factor_scales_every_threshold() {
        let p = Params { threshold_tensile: 0.01, threshold_shear: 0.02, threshold_angle: 0.03, ..Params::default() };
        assert_eq!(break_mode(0.011, 0.5, 0.5, &p, 1.0), Some(BreakMode::Tension));
        assert_eq!(break_mode(0.009, 0.021, 0.5, &p, 1.0), Some(BreakMode::Shear));
        assert_eq!(break_mode(0.009, 0.019, 0.031, &p, 1.0), Some(BreakMode::Bending));
        assert_eq!(break_mode(0.009, 0.019, 0.029, &p, 1.0), None);
        // Half the factor: half of each threshold.
        assert_eq!(break_mode(0.0051, 0.0, 0.0, &p, 0.5), Some(BreakMode::Tension));
        assert_eq!(break_mode(0.0, 0.0101, 0.0, &p, 0.5), Some(BreakMode::Shear));
        assert_eq!(break_mode(0.0, 0.0, 0.0149, &p, 0.5), None);
    }

    #[test]
    fn criticality_is_the_largest_strain_over_threshold_of_an_intact_beam() {
        let p = Params { threshold_tensile: 0.01, threshold_shear: 0.02, threshold_angle: 0.03, ..Params::default() };
        let mut b = Beams {
            body_i: vec![0; 3],
            intact: vec![true, true, false],
            threshold_factor: vec![1.0, 0.5, 1.0],
            strain_tensile: vec![0.002, -0.5, 0.9],
            strain_shear: vec![0.0, 0.004, 0.0],
            end_rotation: vec![0.015, 0.0, 0.0],
            ..Beams::default()
        };
        // Beam 0: rotation 0.015 / 0.03; beam 1: shear 0.004 / (0.5 x 0.02); beam 2 is broken.
        assert!((criticality(&b, &p) - 0.5).abs() < 1e-12);
        b.strain_shear[1] = 0.006;
        assert!((criticality(&b, &p) - 0.6).abs() < 1e-12);
        b.intact = vec![false; 3];
        assert_eq!(criticality(&b, &p), 0.0);
    }
}
