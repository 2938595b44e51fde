//! Wall-clock time spent in each named stage of the step.

use std::time::Instant;

macro_rules! stages {
    ($($variant:ident => $name:literal),* $(,)?) => {
        /// The stages of one step, in the order `Simulation::step_once` runs them
        /// (docs/ARCHITECTURE.md, "The step").
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Stage { $($variant),* }

        impl Stage {
            /// Every stage, in step order.
            pub const ALL: &'static [Stage] = &[$(Stage::$variant),*];
            /// How many stages there are.
            pub const COUNT: usize = Stage::ALL.len();
            /// The stage's name in `stage_times()` and `hydrofrac run --profile`.
            pub fn name(self) -> &'static str {
                match self { $(Stage::$variant => $name),* }
            }
        }
    };
}

stages! {
    Drift => "drift",
    Neighbors => "neighbors",
    // The registered force stages (pipeline::forces::ForceStages), each timed under its own name.
    Forces => "forces",
    Kick => "kick",
    Breaking => "breaking",
    FluidRegion => "fluid_region",
    FluidClock => "fluid_clock",
    Leakoff => "leakoff",
    PressureLaw => "pressure_law",
    StopRules => "stop_rules",
}

/// Accumulated seconds per stage.
#[derive(Clone, Debug, Default)]
pub struct StageTimers {
    pub seconds: [f64; Stage::COUNT],
}

impl StageTimers {
    /// Runs `f`, adding its wall time to `stage`.
    #[inline]
    pub fn time<T>(&mut self, stage: Stage, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let out = f();
        self.seconds[stage as usize] += start.elapsed().as_secs_f64();
        out
    }

    /// (name, seconds) of every stage, in step order, with the force stages' own entries in
    /// place of `Stage::Forces`.
    pub fn named(&self, force_stages: &[(&'static str, f64)]) -> Vec<(&'static str, f64)> {
        let mut out = Vec::with_capacity(Stage::COUNT + force_stages.len());
        for &s in Stage::ALL {
            if s == Stage::Forces {
                out.extend_from_slice(force_stages);
            } else {
                out.push((s.name(), self.seconds[s as usize]));
            }
        }
        out
    }
}
