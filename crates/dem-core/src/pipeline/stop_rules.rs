//! The stop rules of a run and the equilibrium detector (docs/MODEL.md §9).

use crate::model::Params;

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
}

/// The first rule that fires, in the order breakthrough, target volume, end time, equilibrium.
/// `samples` is the equilibrium detector's memory (t, p, n_broken), oldest first.
pub fn check(params: &Params, s: &StopInputs, samples: &mut Vec<(f64, f64, usize)>) -> Option<StopReason> {
    if s.fluid_active && params.stop_at_breakthrough && s.breakthrough {
        Some(StopReason::Breakthrough)
    } else if s.fluid_active && s.fracture_volume >= params.target_volume {
        Some(StopReason::TargetVolume)
    } else if s.time >= params.t_end - 0.5 * params.dt {
        Some(StopReason::EndTime)
    } else if params.stop_at_equilibrium && at_equilibrium(params, s, samples) {
        Some(StopReason::Equilibrium)
    } else {
        None
    }
}

/// Pressure within `equilibrium_tolerance` of its current value and no new break over the last
/// `equilibrium_window`, sampled 20 times a window.
fn at_equilibrium(p: &Params, s: &StopInputs, samples: &mut Vec<(f64, f64, usize)>) -> bool {
    let sample_every = p.equilibrium_window / 20.0;
    let t = s.time;
    if samples.last().is_none_or(|&(last, _, _)| t - last >= sample_every * (1.0 - 1e-9)) {
        samples.push((t, s.pressure, s.n_broken));
    } else {
        return false;
    }
    while samples.len() > 1 && t - samples[1].0 >= p.equilibrium_window {
        samples.remove(0);
    }
    if t - samples[0].0 < p.equilibrium_window * (1.0 - 1e-9) {
        return false;
    }
    let scale = s.pressure.abs().max(1.0);
    samples.iter().all(|&(_, q, n)| (q - s.pressure).abs() <= p.equilibrium_tolerance * scale && n == s.n_broken)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(time: f64, pressure: f64, n_broken: usize) -> StopInputs {
        StopInputs { fluid_active: true, breakthrough: false, fracture_volume: 0.0, time, pressure, n_broken }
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
            if check(&p, &inputs(t, 13e6, n), &mut samples) == Some(StopReason::Equilibrium) {
                fired = Some(t);
                break;
            }
        }
        let t = fired.expect("equilibrium never detected");
        assert!((15.0..16.0).contains(&t), "fired at {t}");
    }

    #[test]
    fn order_of_the_rules() {
        let p = Params { t_end: 1.0, target_volume: 2.0, ..Params::default() };
        let mut s = inputs(2.0, 1e6, 0);
        s.breakthrough = true;
        s.fracture_volume = 3.0;
        assert_eq!(check(&p, &s, &mut Vec::new()), Some(StopReason::Breakthrough));
        s.breakthrough = false;
        assert_eq!(check(&p, &s, &mut Vec::new()), Some(StopReason::TargetVolume));
        s.fracture_volume = 0.0;
        assert_eq!(check(&p, &s, &mut Vec::new()), Some(StopReason::EndTime));
    }
}
