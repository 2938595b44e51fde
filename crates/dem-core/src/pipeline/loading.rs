//! The fluid clock of the quasi-static loading (docs/MODEL.md §11): how far a step advances
//! the fluid time, and where it must land.
//!
//! The paper's fluid processes are slow (the injection raises the pressure by ~12 kPa/s) while
//! the rock relaxes in well under a second, so in dynamic loading almost every step integrates
//! a rock at rest. In quasi-static loading one mechanical step advances the fluid time (the
//! injected volume `q t`, the leak-off, the stop-rule clocks) by `speedup * dt`, with `speedup`
//! grown while the rock is at rest and dropped back to 1 at any break or imbalance, so breaking
//! and its dynamics are resolved exactly as in dynamic loading (load-rate scaling).
//!
//! "At rest" is judged on the lag that matters for breaking (`strain_lag`): the imbalance
//! weighted by how close the rock is to a break, so a rock far from breaking (early in an
//! injection, when the load is small and grows fast relative to itself) may lag relatively more.

use crate::model::{Loading, Params};

/// What the clock judges "at rest" on, with where it sits (`Simulation::rest_measures`; a
/// diagnostic, not part of the run state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestMeasures {
    /// The larger of the polygons' and the borders' imbalance.
    pub imbalance: f64,
    /// Largest net force (or torque over the radius) on a free polygon over the load scale.
    pub polygon_imbalance: f64,
    /// The polygon it is on (None if no polygon has a net force).
    pub worst_polygon: Option<usize>,
    /// Largest net force on a free border element over its load.
    pub border_imbalance: f64,
    /// The element it is on (0 left, 1 right, 2 bottom, 3 top; None if none has a net force).
    pub worst_border: Option<usize>,
    /// Largest strain of an intact beam over its threshold (physics::breaking::criticality).
    pub criticality: f64,
    /// The lag the clock compares with its tolerance: the largest `strain_lag` of a polygon
    /// (its imbalance and the criticality of its own beams) or of a border element (its
    /// imbalance and the rock's criticality).
    pub strain_lag: f64,
    /// The polygon whose lag that is (None if it is a border element's, or nothing lags).
    pub lagging_polygon: Option<usize>,
}

/// State of the controller (part of the run state: checkpointed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FluidClock {
    /// Fluid-time step of the next mechanical step, in units of dt (>= 1).
    pub speedup: u64,
    /// Steps since the last break.
    pub quiet_steps: u64,
    /// Whether the last step found the rock near rest: `quasi_static_quiet_steps` without a
    /// break and a lag within `NEAR_REST_LAG` tolerances, so that only the slow creep to
    /// rest is left of a break's dynamics. The damping is `quasi_static_damping_factor` of
    /// `damping` then (docs/MODEL.md §11).
    pub near_rest: bool,
}

impl Default for FluidClock {
    fn default() -> Self {
        FluidClock { speedup: 1, quiet_steps: 0, near_rest: false }
    }
}

impl FluidClock {
    /// The fluid-time step (in units of dt) of this mechanical step.
    ///
    /// `broke`: a beam broke in this step; `lag`: how far the rock lags behind its load, in
    /// units of the thresholds (`RestMeasures::strain_lag`; 0 at rest); `ticks_left`: steps of
    /// dt to the next fluid-time target (the clock never steps past it).
    pub fn advance(&mut self, params: &Params, broke: bool, lag: f64, ticks_left: u64) -> u64 {
        if params.loading == Loading::Dynamic {
            return 1;
        }
        if broke {
            *self = FluidClock::default();
            return 1;
        }
        self.quiet_steps = self.quiet_steps.saturating_add(1);
        let quiet = self.quiet_steps >= params.quasi_static_quiet_steps;
        self.near_rest = quiet && lag <= NEAR_REST_LAG * params.quasi_static_force_tolerance;
        if !(lag <= params.quasi_static_force_tolerance) {
            // Too fast for the rock to follow (or NaN): halve.
            self.speedup = (self.speedup / 2).max(1);
        } else if quiet {
            // Grow by ~12 % a step: from 1 to 1000 in ~60 steps, far faster than any relaxation.
            self.speedup = (self.speedup + (self.speedup / 8).max(1)).min(params.quasi_static_max_speedup);
        }
        self.speedup.min(ticks_left.max(1))
    }
}

/// How near rest, in tolerances of the clock's lag, the rock must be for the damping of
/// `quasi_static_damping_factor` (`FluidClock::near_rest`): by then a break's ringing has
/// decayed to strains within 3x the tolerance of their thresholds, and what is left is the slow,
/// overdamped creep to rest. Measured on the 10x10 injection reference of
/// tests/test_calibrated.py (fig11-cal, factor 0.1): up to 10 tolerances it breaks the dynamic
/// run's 41 beams, from 15 on 37 (the ringing then still decides breaks); 3 keeps a margin.
pub const NEAR_REST_LAG: f64 = 3.0;

/// Lowest criticality weight of the imbalance (`strain_lag`): a rock far from breaking may lag,
/// relative to its load, at most 1 / MIN_CRITICALITY = 10 times more than one at the point of
/// breaking. It bounds the lag of the outputs that do not depend on breaking (opening, hence
/// the pressure of Eq. 14) in a rock that never comes near a threshold: measured 9 % of the
/// opening on an unbreakable rock under a ramp (3 % without the weight; tests/test_mechanisms.py),
/// while the injection's steps before breakdown fall 4x (fig11-cal, docs/PERFORMANCE.md).
pub const MIN_CRITICALITY: f64 = 0.1;

/// The lag of the rock that matters for breaking, in units of the thresholds: the imbalance
/// (net force over the load scale, i.e. the relative lag of the strains behind their
/// equilibrium) times the criticality (largest strain over its threshold) clamped to
/// [MIN_CRITICALITY, 1]. At the point of breaking (criticality 1) this is the imbalance itself,
/// so breaks are timed as before; at a tenth of the breaking load the strains may lag ten times
/// more relative to themselves, which is the same lag in units of the threshold. The load scale
/// of the imbalance is the current load, so without the weight the early, small load (growing
/// fast relative to itself) held the speed-up near 1 for the first seconds of an injection.
pub fn strain_lag(imbalance: f64, criticality: f64) -> f64 {
    imbalance * criticality.clamp(MIN_CRITICALITY, 1.0)
}

/// Steps of dt from `fluid_ticks` to the next time the quasi-static clock must land on: the
/// next multiple of `quasi_static_sync_every` (strictly after now) or `t_end`, whichever comes
/// first. Only the configuration decides it, so what a caller records cannot change a run. An
/// interval that is not a whole number of steps is rounded to the nearest one (at least one;
/// `Params::validate` refuses an interval below dt).
pub(crate) fn ticks_to_landing(fluid_ticks: u64, p: &Params) -> u64 {
    let sync = ((p.quasi_static_sync_every / p.dt).round() as u64).max(1);
    let next_sync = (fluid_ticks / sync + 1).saturating_mul(sync);
    let end = if p.t_end.is_finite() { (p.t_end / p.dt).round() as u64 } else { u64::MAX };
    next_sync.min(end).saturating_sub(fluid_ticks)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn qs() -> Params {
        Params { loading: Loading::QuasiStatic, quasi_static_quiet_steps: 10, quasi_static_max_speedup: 100, ..Params::default() }
    }

    #[test]
    fn dynamic_is_always_one() {
        let mut c = FluidClock::default();
        for _ in 0..1000 {
            assert_eq!(c.advance(&Params::default(), false, 0.0, u64::MAX), 1);
        }
    }

    #[test]
    fn grows_when_quiet_drops_on_break_and_halves_on_imbalance() {
        let p = qs();
        let mut c = FluidClock::default();
        let mut last = 0;
        for k in 0..200 {
            last = c.advance(&p, false, strain_lag(0.0, 1.0), u64::MAX);
            if k < 9 {
                assert_eq!(last, 1, "grew before the quiet steps at step {k}");
            }
        }
        assert_eq!(last, 100);
        assert_eq!(c.advance(&p, false, strain_lag(1.0, 1.0), u64::MAX), 50);
        assert_eq!(c.advance(&p, false, strain_lag(f64::NAN, 1.0), u64::MAX), 25);
        assert_eq!(c.advance(&p, true, strain_lag(0.0, 1.0), u64::MAX), 1);
        assert_eq!(c.quiet_steps, 0);
        // Never past the next target.
        for _ in 0..200 {
            c.advance(&p, false, strain_lag(0.0, 1.0), u64::MAX);
        }
        assert_eq!(c.advance(&p, false, strain_lag(0.0, 1.0), 7), 7);
    }

    #[test]
    fn near_rest_after_the_quiet_steps_within_a_few_tolerances_until_a_break() {
        let p = qs();
        let tol = p.quasi_static_force_tolerance;
        let mut c = FluidClock::default();
        for k in 0..20 {
            c.advance(&p, false, 0.5 * NEAR_REST_LAG * tol, u64::MAX);
            assert_eq!(c.near_rest, k >= 9, "step {k}: near rest only after the 10 quiet steps");
        }
        // Ringing: above NEAR_REST_LAG tolerances the paper's damping again, and halving.
        c.advance(&p, false, 2.0 * NEAR_REST_LAG * tol, u64::MAX);
        assert!(!c.near_rest);
        c.advance(&p, false, 0.0, u64::MAX);
        assert!(c.near_rest);
        c.advance(&p, false, f64::NAN, u64::MAX);
        assert!(!c.near_rest);
        c.advance(&p, true, 0.0, u64::MAX);
        assert!(!c.near_rest && c.quiet_steps == 0);
    }

    #[test]
    fn a_rock_far_from_breaking_may_lag_more() {
        let p = qs();
        let tol = p.quasi_static_force_tolerance;
        let quiet = |c: &mut FluidClock| {
            for _ in 0..200 {
                c.advance(&p, false, strain_lag(0.0, 1.0), u64::MAX);
            }
        };
        let mut c = FluidClock::default();
        quiet(&mut c);
        // Imbalance 5x the tolerance at a fifth of the breaking strains: not too fast.
        assert_eq!(c.advance(&p, false, strain_lag(5.0 * tol, 0.19), u64::MAX), 100);
        // The same imbalance near breaking: halve.
        assert_eq!(c.advance(&p, false, strain_lag(5.0 * tol, 0.9), u64::MAX), 50);
        // No weight below MIN_CRITICALITY: 11x the tolerance is too fast even with no strain.
        quiet(&mut c);
        assert_eq!(c.advance(&p, false, strain_lag(11.0 * tol, 0.0), u64::MAX), 50);
        assert_eq!(strain_lag(2.0, 3.0), 2.0);
        assert!(strain_lag(f64::NAN, 0.5).is_nan());
    }

    #[test]
    fn lands_on_every_sync_multiple_and_on_the_end() {
        let p = Params { dt: 1e-4, quasi_static_sync_every: 0.02, t_end: 0.05, ..qs() };
        assert_eq!(ticks_to_landing(0, &p), 200);
        assert_eq!(ticks_to_landing(199, &p), 1);
        // On a landing, the next one is a whole interval on.
        assert_eq!(ticks_to_landing(200, &p), 200);
        assert_eq!(ticks_to_landing(401, &p), 99);
        // t_end = 500 ticks comes before the multiple at 600.
        assert_eq!(ticks_to_landing(450, &p), 50);
        assert_eq!(ticks_to_landing(500, &p), 0);
        // An interval below dt lands on every step.
        let fine = Params { quasi_static_sync_every: 1e-6, t_end: f64::INFINITY, ..p };
        assert_eq!(ticks_to_landing(12345, &fine), 1);
        let open = Params { t_end: f64::INFINITY, ..p };
        assert_eq!(ticks_to_landing(u64::MAX / 2, &open), 200 - (u64::MAX / 2) % 200);
    }
}
