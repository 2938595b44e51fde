//! Pressure laws of the fracturing fluid, Eqs. (9) and (14), and the force of Eq. (8).

use crate::model::{FluidModel, Params};

/// Pressure for the fluid model at time `t` with fracture volume `volume = h (A - A0)`, lost
/// volume `lost` (0 without leak-off) and, for the column, the volume `pumped` into it so far
/// ([`pumped_volume`]; 0 unless `column_pump_rate > 0`). Both laws are clamped at zero: a column
/// cannot pull.
pub fn pressure(params: &Params, t: f64, volume: f64, lost: f64, pumped: f64) -> f64 {
    let rho_g_over_s = params.fluid_density * params.gravity / params.column_section;
    match params.fluid_model {
        FluidModel::None => 0.0,
        FluidModel::Constant => params.p0,
        // Eq. (9); with leak-off on, the column also loses what the rock takes (V_lost = 0
        // otherwise). `x - 0.0 == x` exactly, so an unpumped column is Eq. (9) to the bit.
        FluidModel::Column => (params.p0 - rho_g_over_s * (volume + lost - pumped)).max(0.0),
        FluidModel::Injection => (rho_g_over_s * (params.injection_rate * t - volume - lost)).max(0.0),
    }
}

/// Volume pumped into the column by fluid time `t` (docs/MODEL.md §9a): the pump runs at `rate`
/// from `started` (None: it never started) until `shut` (the breakdown: the fracture holding as much as the hole;
/// None: still running), then the column is shut in.
pub fn pumped_volume(rate: f64, started: Option<f64>, shut: Option<f64>, t: f64) -> f64 {
    match started {
        None => 0.0,
        Some(t0) => rate * (shut.unwrap_or(t) - t0).max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pump_raises_the_column_by_rho_g_over_s_per_unit_volume_and_stops_when_shut() {
        let p = Params { fluid_model: FluidModel::Column, p0: 100e6, column_pump_rate: 0.01, ..Params::default() };
        let k = p.fluid_density * p.gravity / p.column_section;
        assert_eq!(pumped_volume(0.01, None, None, 50.0), 0.0);
        assert_eq!(pumped_volume(0.01, Some(10.0), None, 50.0), 0.01 * 40.0);
        assert_eq!(pumped_volume(0.01, Some(10.0), Some(30.0), 50.0), 0.01 * 20.0);
        let pumped = pumped_volume(0.01, Some(10.0), None, 50.0);
        let expected = 100e6 + k * (0.4 - 0.1 - 0.05);
        assert!((pressure(&p, 50.0, 0.1, 0.05, pumped) - expected).abs() < 1e-9 * expected);
        // Unpumped, the law is Eq. (9) to the bit.
        for (v, lost) in [(0.3, 0.0), (1.7, 0.25), (1e-9, 3.0)] {
            let eq9 = (p.p0 - k * (v + lost)).max(0.0);
            assert_eq!(pressure(&p, 50.0, v, lost, 0.0).to_bits(), eq9.to_bits());
        }
    }

    #[test]
    fn column_and_injection_laws() {
        let p = Params { fluid_model: FluidModel::Column, p0: 47e6, ..Params::default() };
        let k = p.fluid_density * p.gravity / p.column_section;
        assert_eq!(pressure(&p, 3.0, 0.0, 0.0, 0.0), 47e6);
        assert!((pressure(&p, 3.0, 2.0, 0.0, 0.0) + k * 2.0 - 47e6).abs() < 1e-6);
        let p = Params { fluid_model: FluidModel::Injection, ..p };
        let expected = k * (p.injection_rate * 100.0 - 0.1 - 0.05);
        assert!((pressure(&p, 100.0, 0.1, 0.05, 0.0) - expected).abs() < 1e-6 * expected);
        assert_eq!(pressure(&p, 0.0, 1.0, 0.0, 0.0), 0.0);
    }
}
