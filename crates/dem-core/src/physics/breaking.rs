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

/// Applies Eq. (4) to every intact beam with the strains of the last force evaluation, and
/// breaks every intact beam whose static-fatigue damage has reached 1 (docs/MODEL.md §3a; in
/// the mode of its largest strain ratio). Marks the broken ones and logs them into `events`.
/// Returns how many broke.
pub fn break_beams(beams: &mut Beams, bodies: &Bodies, params: &Params, time: f64, step: u64, events: &mut Vec<BreakEvent>) -> usize {
    let scale = Criticality::new(params);
    let mut broken = 0;
    for b in 0..beams.len() {
        if !beams.intact[b] {
            continue;
        }
        let factor = beams.threshold_factor[b];
        let mode = match break_mode(beams.strain_tensile[b], beams.strain_shear[b], beams.end_rotation[b], params, factor) {
            Some(mode) => mode,
            None if beams.fatigue_damage[b] >= 1.0 => dominant_mode(beams, b, &scale),
            None => continue,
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

/// Damage rate (1/s) of static fatigue at criticality `c`: `c^n / fatigue_time` from
/// `fatigue_onset` on, 0 below it and without fatigue (docs/MODEL.md §3a).
#[inline]
fn fatigue_rate(c: f64, params: &Params) -> f64 {
    if params.fatigue_time > 0.0 && c >= params.fatigue_onset {
        c.powf(params.fatigue_exponent) / params.fatigue_time
    } else {
        0.0
    }
}

/// Adds the static-fatigue damage of `fluid_dt` seconds of fluid time at the current strains to
/// every intact beam, up to 1 (a beam held at constant criticality c breaks after
/// `fatigue_time c^-n`, Charles' law). Nothing without fatigue.
pub fn accumulate_fatigue(beams: &mut Beams, params: &Params, fluid_dt: f64) {
    if params.fatigue_time <= 0.0 || fluid_dt <= 0.0 {
        return;
    }
    let scale = Criticality::new(params);
    for b in 0..beams.len() {
        if beams.intact[b] {
            // Capped at 1 (due): a rate that overflows (tiny fatigue_time, huge exponent) gives
            // a due beam, never an infinite damage.
            let damage = beams.fatigue_damage[b] + fatigue_rate(scale.of(beams, b), params) * fluid_dt;
            beams.fatigue_damage[b] = damage.min(1.0);
        }
    }
}

/// Fluid time (s) until the first intact beam's damage reaches 1 at the current strains;
/// infinite without fatigue or when no beam accumulates damage. The quasi-static clock does
/// not step past it, so fatigue breaks are timed to one step of dt.
pub fn fatigue_horizon(beams: &Beams, params: &Params) -> f64 {
    if params.fatigue_time <= 0.0 {
        return f64::INFINITY;
    }
    let scale = Criticality::new(params);
    (0..beams.len())
        .filter(|&b| beams.intact[b])
        .map(|b| {
            let rate = fatigue_rate(scale.of(beams, b), params);
            if rate > 0.0 { (1.0 - beams.fatigue_damage[b]).max(0.0) / rate } else { f64::INFINITY }
        })
        .fold(f64::INFINITY, f64::min)
}

/// The mode of a beam's largest strain ratio (the mode a fatigue break is logged in).
fn dominant_mode(beams: &Beams, b: usize, scale: &Criticality) -> BreakMode {
    let (t, s, r) = (
        beams.strain_tensile[b] * scale.to_tensile,
        beams.strain_shear[b] * scale.to_shear,
        beams.end_rotation[b] * scale.to_angle,
    );
    if t >= s && t >= r {
        BreakMode::Tension
    } else if s >= r {
        BreakMode::Shear
    } else {
        BreakMode::Bending
    }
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

    /// One beam between two unit squares, at tensile strain `strain` (threshold 0.01).
    fn one_beam(strain: f64) -> (Beams, Bodies) {
        let sq = |x: f64| vec![Vec2::new(x, 0.0), Vec2::new(x + 1.0, 0.0), Vec2::new(x + 1.0, 1.0), Vec2::new(x, 1.0)];
        let bodies = Bodies::from_polygons(&[sq(0.0), sq(1.0)], 1.0, 1.0);
        let beams = Beams {
            body_i: vec![0],
            body_j: vec![1],
            side_i: vec![1],
            side_j: vec![3],
            intact: vec![true],
            threshold_factor: vec![1.0],
            strain_tensile: vec![strain],
            strain_shear: vec![0.0],
            end_rotation: vec![0.0],
            energy: vec![0.0],
            fatigue_damage: vec![0.0],
            ..Beams::default()
        };
        (beams, bodies)
    }

    /// Steps of `dt` (damage, then the breaking pass of the next step) until the beam breaks;
    /// the fluid time of the break.
    fn time_to_fatigue_break(params: &Params, strain: f64, dt: f64) -> Option<f64> {
        let (mut beams, bodies) = one_beam(strain);
        let mut events = Vec::new();
        for k in 1..=1_000_000u64 {
            accumulate_fatigue(&mut beams, params, dt);
            if break_beams(&mut beams, &bodies, params, k as f64 * dt, k, &mut events) > 0 {
                assert_eq!(events[0].mode, BreakMode::Tension);
                return Some(k as f64 * dt);
            }
        }
        None
    }

    #[test]
    fn fatigue_breaks_after_the_charles_time_and_not_below_onset() {
        let p = Params {
            threshold_tensile: 0.01,
            threshold_shear: 0.01,
            threshold_angle: 0.01,
            fatigue_time: 2.0,
            fatigue_exponent: 20.0,
            fatigue_onset: 0.6,
            ..Params::default()
        };
        // Held at c: breaks after t_f = fatigue_time c^-n (to one step).
        for c in [0.7, 0.8, 0.95] {
            let expected = 2.0 * f64::powf(c, -20.0);
            let dt = expected / 1000.0;
            let t = time_to_fatigue_break(&p, c * 0.01, dt).expect("broke");
            assert!((t - expected).abs() <= 1.01 * dt, "c {c}: broke at {t}, Charles time {expected}");
        }
        // Below the onset no damage: never breaks.
        let (mut beams, bodies) = one_beam(0.59 * 0.01);
        accumulate_fatigue(&mut beams, &p, 1e9);
        assert_eq!(break_beams(&mut beams, &bodies, &p, 1.0, 1, &mut Vec::new()), 0);
        assert_eq!((beams.fatigue_damage[0], fatigue_horizon(&beams, &p)), (0.0, f64::INFINITY));
        // The horizon is the time left at the current rate.
        let (mut beams, _) = one_beam(0.8 * 0.01);
        accumulate_fatigue(&mut beams, &p, 1.0);
        let rate = f64::powf(0.8, 20.0) / 2.0;
        let horizon = fatigue_horizon(&beams, &p);
        assert!((horizon - (1.0 - rate) / rate).abs() < 1e-9 * horizon, "{horizon}");
        // A rate that overflows makes the beam due, with a damage of 1, not infinity.
        let tiny = Params { fatigue_time: 1e-320, fatigue_exponent: 1.0, ..p };
        let (mut beams, bodies) = one_beam(0.8 * 0.01);
        accumulate_fatigue(&mut beams, &tiny, 1.0);
        assert_eq!(beams.fatigue_damage[0], 1.0);
        assert_eq!(break_beams(&mut beams, &bodies, &tiny, 1.0, 1, &mut Vec::new()), 1);
        // Without fatigue nothing accumulates.
        let p0 = Params { fatigue_time: 0.0, ..p };
        let (mut beams, bodies) = one_beam(0.99 * 0.01);
        accumulate_fatigue(&mut beams, &p0, 1e12);
        assert_eq!(break_beams(&mut beams, &bodies, &p0, 1.0, 1, &mut Vec::new()), 0);
        assert_eq!((beams.fatigue_damage[0], fatigue_horizon(&beams, &p0)), (0.0, f64::INFINITY));
    }
}
