//! The stop rules of a run and the equilibrium detector (docs/MODEL.md §9).

use crate::model::{Loading, Params};

/// Which stop rule ended the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    EndTime,
    Equilibrium,
    TargetVolume,
    Breakthrough,
}

impl StopReason {
    pub fn name(self) -> &'static str {
        match self {
            StopReason::EndTime => "t_end",
            StopReason::Equilibrium => "equilibrium",
            StopReason::TargetVolume => "target_volume",
            StopReason::Breakthrough => "breakthrough",
        }
    }
}

/// What the stop rules look at after a step.
#[derive(Clone, Copy, Debug)]
pub struct StopInputs {
    pub fluid_active: bool,
    pub breakthrough: bool,
    pub fracture_volume: f64,
    pub time: f64,
    pub pressure: f64,
    pub n_broken: usize,
    /// The column pump is running (docs/MODEL.md §9a): the pressure is being raised on purpose,
    /// so the rock is not at an equilibrium of the fluid.
    pub pumping: bool,
}

/// One sample of the equilibrium detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumSample {
    pub time: f64,
    pub pressure: f64,
    pub n_broken: usize,
    /// The largest criticality of an intact beam (quasi-static loading; 0 in dynamic loading,
    /// where the rule does not look at it). Infinite for a sample restored from a checkpoint
    /// written before it was kept: such a sample never counts as steady.
    pub criticality: f64,
}

/// The first rule that fires, in the order breakthrough, target volume, end time, equilibrium.
/// `samples` is the equilibrium detector's memory, oldest first; `criticality` gives the rock's
/// largest beam criticality, asked for only when a quasi-static sample is taken;
/// `fatigue_break_due` whether a static-fatigue break falls due before `t_end` at the current
/// strains, asked for only when the window is otherwise steady: such a rock still creeps and is
/// not at equilibrium (docs/MODEL.md §3a).
pub fn check(
    params: &Params,
    s: &StopInputs,
    samples: &mut Vec<EquilibriumSample>,
    criticality: impl FnOnce() -> f64,
    fatigue_break_due: impl FnOnce() -> bool,
) -> Option<StopReason> {
    if s.fluid_active && params.stop_at_breakthrough && s.breakthrough {
        Some(StopReason::Breakthrough)
    } else if s.fluid_active && s.fracture_volume >= params.target_volume {
        Some(StopReason::TargetVolume)
    } else if s.time >= params.t_end - 0.5 * params.dt {
        Some(StopReason::EndTime)
    } else if params.stop_at_equilibrium && !s.pumping && at_equilibrium(params, s, samples, criticality) && !fatigue_break_due() {
        Some(StopReason::Equilibrium)
    } else {
        None
    }
}

/// Pressure within `equilibrium_tolerance` of its current value and no new break over the last
/// `equilibrium_window`, sampled 20 times a window; in quasi-static loading also the largest
/// beam criticality within `equilibrium_tolerance` of its current value. Why: there the window
/// is fluid time, which the clock runs up to `quasi_static_max_speedup` times faster than the
/// mechanics, so it may end before the rock's slowest relaxation does (a creep of the strains
/// that the pressure hardly shows; docs/MODEL.md §11). In dynamic loading the window is
/// mechanical time and the rule is the paper's.
fn at_equilibrium(
    p: &Params,
    s: &StopInputs,
    samples: &mut Vec<EquilibriumSample>,
    criticality: impl FnOnce() -> f64,
) -> bool {
    let sample_every = p.equilibrium_window / 20.0;
    let t = s.time;
    if !samples.last().is_none_or(|last| t - last.time >= sample_every * (1.0 - 1e-9)) {
        return false;
    }
    let quasi_static = p.loading == Loading::QuasiStatic;
    let now = EquilibriumSample {
        time: t,
        pressure: s.pressure,
        n_broken: s.n_broken,
        criticality: if quasi_static { criticality() } else { 0.0 },
    };
    samples.push(now);
    while samples.len() > 1 && t - samples[1].time >= p.equilibrium_window {
        samples.remove(0);
    }
    if t - samples[0].time < p.equilibrium_window * (1.0 - 1e-9) {
        return false;
    }
    let scale = s.pressure.abs().max(1.0);
    samples.iter().all(|k| {
        (k.pressure - now.pressure).abs() <= p.equilibrium_tolerance * scale
            && k.n_broken == now.n_broken
            && (!quasi_static || (k.criticality - now.criticality).abs() <= p.equilibrium_tolerance)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(time: f64, pressure: f64, n_broken: usize) -> StopInputs {
        StopInputs { fluid_active: true, breakthrough: false, fracture_volume: 0.0, time, pressure, n_broken, pumping: false }
    }

    #[test]
    fn equilibrium_needs_a_full_steady_window() {
        let p = Params { stop_at_equilibrium: true, equilibrium_window: 10.0, ..Params::default() };
        let mut samples = Vec::new();
        let mut fired = None;
        for k in 0..400 {
            let t = k as f64 * 0.1;
            // A break at t = 5 s restarts the window: equilibrium no earlier than t = 15 s.
            let n = if t < 5.0 { 0 } else { 1 };
            if check(&p, &inputs(t, 13e6, n), &mut samples, || 0.5, || false) == Some(StopReason::Equilibrium) {
                fired = Some(t);
                break;
            }
        }
        let t = fired.expect("equilibrium never detected");
        assert!((15.0..16.0).contains(&t), "fired at {t}");
    }

    /// The first time the rule fires over 40 s of samples every 0.1 s at a steady pressure, with
    /// the largest criticality `c(t)`.
    fn fires_at(loading: Loading, c: impl Fn(f64) -> f64) -> Option<f64> {
        let p = Params { stop_at_equilibrium: true, equilibrium_window: 10.0, loading, ..Params::default() };
        let mut samples = Vec::new();
        (0..400).map(|k| k as f64 * 0.1).find(|&t| {
            check(&p, &inputs(t, 13e6, 0), &mut samples, || c(t), || false) == Some(StopReason::Equilibrium)
        })
    }

    #[test]
    fn quasi_static_equilibrium_waits_for_the_strains_to_stop_creeping() {
        // Creeping by 2e-3 per second until t = 20 s, then steady: one full window after.
        let creep = |t: f64| 0.9 + 2e-3 * t.min(20.0);
        let t = fires_at(Loading::QuasiStatic, creep).expect("never fired");
        assert!((30.0..31.0).contains(&t), "fired at {t}");
        // A creep within the tolerance over the window (1e-3 over 10 s) does not hold it.
        let slow = |t: f64| 0.9 + 0.9e-4 * t;
        assert!(fires_at(Loading::QuasiStatic, slow).is_some_and(|t| t < 11.0));
        // Dynamic loading: the window is mechanical time, the paper's rule (pressure and breaks).
        assert!(fires_at(Loading::Dynamic, creep).is_some_and(|t| t < 11.0));
    }

    #[test]
    fn a_restored_sample_without_criticality_is_never_steady() {
        let p = Params { stop_at_equilibrium: true, equilibrium_window: 10.0, loading: Loading::QuasiStatic, ..Params::default() };
        let old = EquilibriumSample { time: 0.0, pressure: 13e6, n_broken: 0, criticality: f64::INFINITY };
        let mut samples = vec![old];
        let fired = (1..400).map(|k| k as f64 * 0.1).find(|&t| {
            check(&p, &inputs(t, 13e6, 0), &mut samples, || 0.5, || false) == Some(StopReason::Equilibrium)
        });
        // Once the old sample has left the window (t >= 10.5 s, the next sample after 10 s).
        assert!(fired.is_some_and(|t| (10.5..11.0).contains(&t)), "fired at {fired:?}");
    }

    #[test]
    fn equilibrium_waits_while_a_fatigue_break_falls_due() {
        let p = Params { stop_at_equilibrium: true, equilibrium_window: 10.0, ..Params::default() };
        let mut samples = Vec::new();
        // A steady window from t = 10 s on, but a fatigue break is due until t = 25 s.
        let fired = (0..400).map(|k| k as f64 * 0.1).find(|&t| {
            check(&p, &inputs(t, 13e6, 0), &mut samples, || 0.5, || t < 25.0) == Some(StopReason::Equilibrium)
        });
        assert!(fired.is_some_and(|t| (25.0..25.6).contains(&t)), "fired at {fired:?}");
    }

    #[test]
    fn order_of_the_rules() {
        let p = Params { t_end: 1.0, target_volume: 2.0, ..Params::default() };
        let mut s = inputs(2.0, 1e6, 0);
        s.breakthrough = true;
        s.fracture_volume = 3.0;
        assert_eq!(check(&p, &s, &mut Vec::new(), || 0.0, || false), Some(StopReason::Breakthrough));
        s.breakthrough = false;
        assert_eq!(check(&p, &s, &mut Vec::new(), || 0.0, || false), Some(StopReason::TargetVolume));
        s.fracture_volume = 0.0;
        assert_eq!(check(&p, &s, &mut Vec::new(), || 0.0, || false), Some(StopReason::EndTime));
    }
}
