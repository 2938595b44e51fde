//! The fluid clock of the quasi-static loading (docs/MODEL.md §11).
//!
//! The paper's fluid processes are slow (the injection raises the pressure by ~12 kPa/s) while
//! the rock relaxes in well under a second, so in dynamic loading almost every step integrates
//! a rock at rest. In quasi-static loading one mechanical step advances the fluid time (the
//! injected volume `q t`, the leak-off, the stop-rule clocks) by `speedup * dt`, with `speedup`
//! grown while the rock is at rest and dropped back to 1 at any break or imbalance, so breaking
//! and its dynamics are resolved exactly as in dynamic loading (load-rate scaling).

use crate::model::{Loading, Params};

/// State of the controller (part of the run state: checkpointed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FluidClock {
    /// Fluid-time step of the next mechanical step, in units of dt (>= 1).
    pub speedup: u64,
    /// Steps since the last break.
    pub quiet_steps: u64,
}

impl Default for FluidClock {
    fn default() -> Self {
        FluidClock { speedup: 1, quiet_steps: 0 }
    }
}

impl FluidClock {
    /// The fluid-time step (in units of dt) of this mechanical step.
    ///
    /// `broke`: a beam broke in this step; `imbalance`: the largest net force on a polygon over
    /// the load scale (0 at rest); `ticks_left`: steps of dt to the next fluid-time target (the
    /// clock never steps past it).
    pub fn advance(&mut self, params: &Params, broke: bool, imbalance: f64, ticks_left: u64) -> u64 {
        if params.loading == Loading::Dynamic {
            return 1;
        }
        if broke {
            *self = FluidClock::default();
            return 1;
        }
        self.quiet_steps = self.quiet_steps.saturating_add(1);
        if !(imbalance <= params.quasi_static_force_tolerance) {
            // Too fast for the rock to follow (or NaN): halve.
            self.speedup = (self.speedup / 2).max(1);
        } else if self.quiet_steps >= params.quasi_static_quiet_steps {
            // Grow by ~12 % a step: from 1 to 1000 in ~60 steps, far faster than any relaxation.
            self.speedup = (self.speedup + (self.speedup / 8).max(1)).min(params.quasi_static_max_speedup);
        }
        self.speedup.min(ticks_left.max(1))
    }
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
            last = c.advance(&p, false, 0.0, u64::MAX);
            if k < 9 {
                assert_eq!(last, 1, "grew before the quiet steps at step {k}");
            }
        }
        assert_eq!(last, 100);
        assert_eq!(c.advance(&p, false, 1.0, u64::MAX), 50);
        assert_eq!(c.advance(&p, false, f64::NAN, u64::MAX), 25);
        assert_eq!(c.advance(&p, true, 0.0, u64::MAX), 1);
        assert_eq!(c.quiet_steps, 0);
        // Never past the next target.
        for _ in 0..200 {
            c.advance(&p, false, 0.0, u64::MAX);
        }
        assert_eq!(c.advance(&p, false, 0.0, 7), 7);
    }
}
