use super::*;
use crate::pipeline::Phase;
use crate::geometry::rng::SplitMix64;
use crate::model::{FluidModel, Loading};

fn stressed(fluid: bool) -> Simulation {
    let mut p = Params::default();
    p.sigma_x = 20e6;
    p.sigma_y = 10e6;
    p.stress_ramp_time = 0.01;
    p.settle_max_time = 0.01;
    if fluid {
        p.fluid_model = FluidModel::Column;
        p.p0 = 30e6;
    }
    Simulation::from_lattice(p, 5, 5, 4.8, 1.0, 3).unwrap()
}

fn same_state(a: &Simulation, b: &Simulation) {
    assert_eq!(a.state.step, b.state.step);
    assert_eq!(a.state.phase, b.state.phase);
    let bits = |s: &Simulation| s.model.bodies.position.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect::<Vec<_>>();
    assert_eq!(bits(a), bits(b));
}

#[test]
fn a_checkpoint_taken_while_settling_resumes_bitwise() {
    let mut sim = stressed(true);
    sim.step(20).unwrap();
    assert_eq!(sim.state.phase, Phase::Settling);
    let mut back = Simulation::restore(&sim.checkpoint()).expect("restore while settling");
    // Continue both past t = 0 and compare.
    while sim.state.phase == Phase::Settling {
        sim.step(50).unwrap();
    }
    sim.step(30).unwrap();
    back.step(sim.state.step - back.state.step).unwrap();
    same_state(&sim, &back);
    assert_eq!(sim.region.area.to_bits(), back.region.area.to_bits());
}

/// The sections of format-04 bytes: (tag, version, payload).
fn sections(bytes: &[u8]) -> Vec<([u8; 8], u64, Vec<u8>)> {
    let body = &bytes[MAGIC.len()..bytes.len() - 8];
    let (mut out, mut at) = (Vec::new(), 0);
    while at < body.len() {
        let tag: [u8; 8] = body[at..at + 8].try_into().unwrap();
        let version = u64::from_le_bytes(body[at + 8..at + 16].try_into().unwrap());
        let n = u64::from_le_bytes(body[at + 16..at + 24].try_into().unwrap()) as usize;
        out.push((tag, version, body[at + 24..at + 24 + n].to_vec()));
        at += 24 + n;
    }
    out
}

/// Format-04 bytes from sections, with a valid checksum.
fn assemble(sections: &[([u8; 8], u64, Vec<u8>)]) -> Vec<u8> {
    let mut w = Writer::default();
    w.0.extend_from_slice(MAGIC);
    for (tag, version, payload) in sections {
        w.section(tag, *version, |w| w.0.extend_from_slice(payload));
    }
    let sum = checksum(&w.0);
    w.u64(sum);
    w.0
}

#[test]
fn the_checkpoint_is_one_section_per_owner_in_order() {
    let tags: Vec<[u8; 8]> = sections(&stressed(true).checkpoint()).into_iter().map(|(t, v, _)| {
        // The border elements' section is at version 2 (the far field), the run state's at 3
        // (the transient pore pressure, then the cement step); the others at 1.
        let current = match &t {
            t if t == Borders::SECTION => Borders::SECTION_VERSION,
            t if t == RunState::SECTION => RunState::SECTION_VERSION,
            _ => 1,
        };
        assert_eq!(v, current);
        t
    }).collect();
    let expected = [Params::SECTION, Tessellation::SECTION, Bodies::SECTION, Beams::SECTION, Borders::SECTION,
        FluidRegion::SECTION, RunState::SECTION, NEIGHBORS_SECTION, ContactHistory::SECTION];
    assert_eq!(tags, expected.map(|t| *t));
}

#[test]
fn a_checkpoint_written_before_contact_friction_restores_without_anchors() {
    let sim = stressed(true);
    let mut parts = sections(&sim.checkpoint());
    assert_eq!(&parts.pop().unwrap().0, ContactHistory::SECTION);
    let back = Simulation::restore(&assemble(&parts)).expect("no contacts section restores");
    assert_eq!(back.contacts.engaged(), 0);
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn a_frictional_rock_resumes_bitwise_with_its_anchors() {
    let mut p = Params::default();
    (p.sigma_x, p.sigma_y) = (30e6, 10e6);
    (p.stress_ramp_time, p.settle_max_time) = (0.01, 0.02);
    p.bond_rest_state = crate::model::BondRestState::Settled;
    p.contact_friction = 0.6;
    let mut sim = Simulation::from_lattice(p, 5, 5, 4.8, 1.0, 3).unwrap();
    sim.step(120).unwrap();
    assert!(sim.contacts.engaged() > 10, "{} engaged contacts", sim.contacts.engaged());
    let mut back = Simulation::restore(&sim.checkpoint()).expect("restore with anchors");
    assert_eq!(back.contacts.engaged(), sim.contacts.engaged());
    sim.step(300).unwrap();
    back.step(300).unwrap();
    same_state(&sim, &back);
}

#[test]
fn mean_stress_cements_between_two_settling_stages_and_a_checkpoint_between_them_resumes_bitwise() {
    let mut p = Params::default();
    (p.sigma_x, p.sigma_y) = (30e6, 10e6);
    (p.stress_ramp_time, p.settle_max_time) = (0.01, 0.01);
    p.bond_rest_state = crate::model::BondRestState::MeanStress;
    let mut sim = Simulation::from_lattice(p, 5, 5, 4.8, 1.0, 3).unwrap();
    // Stage 1: no bonds, every stressed element ramps to the mean stress (20 MPa).
    sim.step(50).unwrap();
    assert!(!sim.bonds_formed() && sim.state.cement_steps.is_none());
    let half = sim.stress_ramp();
    assert!((half[0] * 30e6 - half[2] * 10e6).abs() < 1e-6 * 30e6, "{half:?}");
    while sim.state.cement_steps.is_none() {
        sim.step(10).unwrap();
    }
    // Stage 2: cemented (the beams stress-free at that step), the deviator ramps from the mean.
    assert_eq!(sim.state.phase, Phase::Settling);
    assert!(sim.bonds_formed());
    let ramp = sim.stress_ramp();
    assert!(ramp[0] * 30e6 >= 20e6 * (1.0 - 1e-12) && ramp[2] * 10e6 <= 20e6 * (1.0 + 1e-12), "{ramp:?}");
    let mut back = Simulation::restore(&sim.checkpoint()).expect("restore between the stages");
    assert_eq!(back.state.cement_steps, sim.state.cement_steps);
    while sim.state.phase == Phase::Settling {
        sim.step(50).unwrap();
    }
    assert_eq!(sim.stress_ramp(), [1.0; 4]);
    back.step(sim.state.step - back.state.step).unwrap();
    same_state(&sim, &back);
}

/// Bytes of the run state's version-5 tail (`write_pump`): three flags and four f64.
const PUMP_BYTES: usize = 3 + 4 * 8;

/// Removes the version-5 tail (breakdown, pump, peak pressure) of a run state that never
/// pumped and has no breakdown.
fn strip_pump(run: &mut Vec<u8>) {
    let tail = &run[run.len() - PUMP_BYTES..];
    assert!(tail[..PUMP_BYTES - 8].iter().all(|&b| b == 0), "the run pumped or broke down: {tail:?}");
    run.truncate(run.len() - PUMP_BYTES);
}

/// The column of `stressed(true)` past its settling, in the fluid phase.
fn stressed_running() -> Simulation {
    let mut sim = stressed(true);
    while sim.state.phase == Phase::Settling {
        sim.step(50).unwrap();
    }
    sim
}

/// Drops the fatigue field (`write_fatigue`: one damage per beam), which must hold no damage.
fn strip_fatigue(run: &mut Vec<u8>, n_beams: usize) {
    let bytes = 8 + 8 * n_beams;
    let tail = &run[run.len() - bytes..];
    assert_eq!(u64::from_le_bytes(tail[..8].try_into().unwrap()), n_beams as u64);
    assert!(tail[8..].iter().all(|&b| b == 0), "the run has fatigue damage");
    run.truncate(run.len() - bytes);
}

/// Drops the near-rest flag of the quasi-static clock (`write_near_rest`: one byte), which must
/// be unset.
fn strip_near_rest(run: &mut Vec<u8>) {
    assert_eq!(run.pop(), Some(0), "the clock was near rest");
}

/// `sim`'s checkpoint as version `version` (4, 5 or 6) of the run state wrote it: 6 before the
/// near-rest flag, 5 before static fatigue too, 4 before the column pump too.
fn as_version(sim: &Simulation, version: u64) -> Vec<u8> {
    let mut parts = sections(&sim.checkpoint());
    let run = parts.iter_mut().find(|(t, _, _)| t == RunState::SECTION).unwrap();
    strip_near_rest(&mut run.2);
    if version <= 5 {
        strip_fatigue(&mut run.2, sim.model.beams.len());
    }
    if version <= 4 {
        strip_pump(&mut run.2);
    }
    run.1 = version;
    assemble(&parts)
}

fn as_version_4(sim: &Simulation) -> Vec<u8> {
    as_version(sim, 4)
}

/// `stressed_running` 40 steps on, and its checkpoint restored as run-state version `version`
/// wrote it: (the run, the restored run).
fn running_and_restored_as_version(version: u64) -> (Simulation, Simulation) {
    let mut sim = stressed_running();
    sim.step(40).unwrap();
    let back = Simulation::restore(&as_version(&sim, version))
        .unwrap_or_else(|e| panic!("version {version} does not restore: {e:?}"));
    (sim, back)
}

/// `stressed_running` with static fatigue strong enough to damage its beams within steps.
fn fatigued_running() -> Simulation {
    let mut sim = stressed_running();
    let p = &mut sim.model.params;
    (p.fatigue_time, p.fatigue_exponent, p.fatigue_onset) = (1e-3, 2.0, 1e-3);
    sim
}

#[test]
fn a_checkpoint_with_fatigue_damage_resumes_bitwise() {
    let mut sim = fatigued_running();
    sim.step(30).unwrap();
    let damaged = sim.model.beams.fatigue_damage.iter().filter(|&&d| d > 0.0).count();
    assert!(damaged > 0, "no beam took fatigue damage");
    let mut back = Simulation::restore(&sim.checkpoint()).expect("restore with fatigue");
    assert_eq!(back.model.beams.fatigue_damage, sim.model.beams.fatigue_damage);
    sim.step(30).unwrap();
    back.step(30).unwrap();
    same_state(&sim, &back);
    assert_eq!(back.model.beams.fatigue_damage, sim.model.beams.fatigue_damage);
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn a_checkpoint_taken_near_rest_resumes_bitwise_with_the_reduced_damping() {
    let mut sim = stressed(true);
    (sim.model.params.loading, sim.model.params.quasi_static_damping_factor) = (Loading::QuasiStatic, 0.1);
    let mut steps = 0;
    while !(sim.state.phase == Phase::Running && sim.state.clock.near_rest) {
        sim.step(10).unwrap();
        steps += 10;
        assert!(steps < 100_000, "the rock never came near rest");
    }
    let mut back = Simulation::restore(&sim.checkpoint()).expect("restore near rest");
    assert!(back.state.clock.near_rest, "the near-rest flag was lost");
    // A restored flag that were false would damp the next step by C instead of 0.1 C.
    sim.step(30).unwrap();
    back.step(30).unwrap();
    same_state(&sim, &back);
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn a_version_6_run_state_restores_with_the_clock_not_near_rest() {
    let (sim, back) = running_and_restored_as_version(6);
    assert!(!back.state.clock.near_rest);
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn a_version_5_run_state_restores_without_fatigue_damage() {
    let (sim, back) = running_and_restored_as_version(5);
    assert!(back.model.beams.fatigue_damage.iter().all(|&d| d == 0.0));
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn corrupt_fatigue_damage_is_refused() {
    let mut sim = fatigued_running();
    sim.step(5).unwrap();
    for bad in [f64::NAN, -0.5, 1.5, f64::INFINITY] {
        sim.model.beams.fatigue_damage[0] = bad;
        let err = Simulation::restore(&sim.checkpoint()).err().expect("refused").to_string();
        assert!(err.contains("fatigue damage"), "{err}");
    }
}

#[test]
fn a_version_4_run_state_restores_as_never_pumped() {
    let (sim, back) = running_and_restored_as_version(4);
    assert_eq!((back.state.pump_start, back.state.breakdown), (None, None));
    // Version 4 kept no peak pressure: a column's is its p0, where it starts.
    assert!(sim.state.peak_pressure > sim.state.pressure);
    assert_eq!(back.state.peak_pressure, sim.model.params.p0);
    assert!(!back.state.breakdown_unknown);
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn a_version_4_run_past_its_breakdown_restores_it_as_unknown_and_records_none() {
    let mut sim = stressed_running();
    // A cut from the hole to beyond the domain's edge: the fluid reaches the edge (breakthrough)
    // when the next step walks it, which records the breakdown.
    let hole = sim.region.hole.unwrap();
    let centre = sim.model.bodies.position[hole];
    assert!(sim.cut(centre, centre + crate::geometry::Vec2::new(100.0, 0.3)) > 0);
    let mut back = Simulation::restore(&as_version_4(&sim)).expect("version 4 restores");
    sim.step(1).unwrap();
    back.step(1).unwrap();
    assert!(sim.region.breakthrough && back.region.breakthrough);
    assert!(sim.state.breakdown.is_some(), "the version-5 run records its breakdown");
    assert!(back.state.breakdown_unknown && back.state.breakdown.is_none(), "{:?}", back.state.breakdown);
    let again = Simulation::restore(&back.checkpoint()).unwrap();
    assert!(again.state.breakdown_unknown && again.state.breakdown.is_none());
}

#[test]
fn a_pump_that_started_after_the_breakdown_is_refused() {
    let mut sim = stressed_running();
    sim.step(40).unwrap();
    let t = sim.state.time;
    sim.state.breakdown = Some(crate::pipeline::simulation::Breakdown { time: 0.5 * t, pressure: 1e6 });
    sim.state.pump_start = Some(0.25 * t);
    Simulation::restore(&sim.checkpoint()).expect("a pump that started before the breakdown restores");
    sim.state.pump_start = Some(0.75 * t);
    let err = Simulation::restore(&sim.checkpoint()).err().expect("refused").to_string();
    assert!(err.contains("pump started after the breakdown"), "{err}");
    sim.state.pump_start = Some(2.0 * t + 1.0);
    let err = Simulation::restore(&sim.checkpoint()).err().expect("refused").to_string();
    assert!(err.contains("outside the fluid time"), "{err}");
}

#[test]
fn a_version_1_run_state_without_pore_pressure_still_restores() {
    let sim = stressed(true);
    let mut parts = sections(&sim.checkpoint());
    let run = parts.iter_mut().find(|(t, _, _)| t == RunState::SECTION).unwrap();
    strip_near_rest(&mut run.2);
    strip_fatigue(&mut run.2, sim.model.beams.len());
    strip_pump(&mut run.2);
    // Version 4 appended the equilibrium samples' criticalities (none while settling: a count
    // of 0), version 3 before it the cement step (none: u64::MAX), version 2 before that the
    // pending pore ticks and the (here empty) pore field: four u64.
    let tail = &run.2[run.2.len() - 32..];
    assert_eq!(
        (&tail[..8], &tail[8..16], &tail[16..24], &tail[24..]),
        (&[0u8; 8][..], &[0u8; 8][..], &[0xffu8; 8][..], &[0u8; 8][..])
    );
    run.2.truncate(run.2.len() - 32);
    run.1 = 1;
    let back = Simulation::restore(&assemble(&parts)).expect("version 1 restores");
    assert_eq!(back.checkpoint(), sim.checkpoint());
}

#[test]
fn a_version_3_run_state_restores_its_equilibrium_samples_as_unknown() {
    let mut sim = stressed(true);
    sim.model.params.stop_at_equilibrium = true;
    sim.model.params.equilibrium_window = 0.01;
    while sim.state.phase == Phase::Settling {
        sim.step(50).unwrap();
    }
    sim.step(40).unwrap();
    let n = sim.state.equilibrium_samples.len();
    assert!(n > 0, "no equilibrium samples");
    let mut parts = sections(&sim.checkpoint());
    let run = parts.iter_mut().find(|(t, _, _)| t == RunState::SECTION).unwrap();
    strip_near_rest(&mut run.2);
    strip_fatigue(&mut run.2, sim.model.beams.len());
    strip_pump(&mut run.2);
    run.2.truncate(run.2.len() - 8 * (n + 1));
    run.1 = 3;
    let back = Simulation::restore(&assemble(&parts)).expect("version 3 restores");
    let (old, new) = (&back.state.equilibrium_samples, &sim.state.equilibrium_samples);
    assert_eq!(old.len(), n);
    for (a, b) in old.iter().zip(new) {
        assert_eq!((a.time, a.pressure, a.n_broken), (b.time, b.pressure, b.n_broken));
        assert_eq!(a.criticality, f64::INFINITY);
    }
}

#[test]
fn a_section_of_an_unknown_version_missing_or_with_trailing_bytes_is_refused() {
    let good = sections(&stressed(true).checkpoint());
    assert!(Simulation::restore(&assemble(&good)).is_ok());
    let mut newer = good.clone();
    newer[2].1 = 2;
    let err = Simulation::restore(&assemble(&newer)).err().expect("refused").to_string();
    assert!(err.contains("section bodies has format version 2"), "{err}");
    let mut missing = good.clone();
    missing.remove(4);
    let err = Simulation::restore(&assemble(&missing)).err().expect("refused").to_string();
    assert!(err.contains("expected section borders"), "{err}");
    let mut longer = good.clone();
    longer[4].2.push(0);
    let err = Simulation::restore(&assemble(&longer)).err().expect("refused").to_string();
    assert!(err.contains("section borders: 1 bytes of unexpected trailing data"), "{err}");
}

#[test]
fn a_region_claimed_before_t0_with_wet_sides_is_refused() {
    let sim = stressed(true);
    assert_eq!(sim.state.phase, Phase::Settling);
    let mut parts = sections(&sim.checkpoint());
    let region = parts.iter_mut().find(|(t, _, _)| t == FluidRegion::SECTION).unwrap();
    // Before t = 0: no wet flags and no hole. Claim one wet side.
    let mut w = Writer::default();
    w.bools(&[true]);
    w.u64(u64::MAX);
    w.f64(0.0);
    w.bool(false);
    region.2 = w.0;
    let err = Simulation::restore(&assemble(&parts)).err().expect("refused");
    assert!(err.to_string().contains("fluid region"), "{err}");
}

/// A format-03 checkpoint written by the build before the sections (a 5x5 fig8c-cal rock at
/// t = 0) restores, and 200 steps from it land bitwise where that build's 200 steps did.
#[test]
fn a_format_03_checkpoint_still_restores_and_continues_bitwise() {
    let data = include_bytes!("../../../tests/data/format03_fig8c-cal_5x5.ckpt");
    assert_eq!(&data[..8], MAGIC_V3);
    let mut sim = Simulation::restore(data).expect("format 03 restores");
    assert_eq!((sim.state.step, sim.state.phase), (300, Phase::Running));
    sim.step(200).unwrap();
    let after: Vec<f64> = include_bytes!("../../../tests/data/format03_fig8c-cal_5x5.after200.f64")
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let b = &sim.model.bodies;
    let ours: Vec<f64> = (0..b.len()).flat_map(|i| [b.position[i].x, b.position[i].y, b.angle[i]]).collect();
    assert_eq!(ours.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), after.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
    // And it writes the sectioned format, which restores to the same state.
    let again = Simulation::restore(&sim.checkpoint()).unwrap();
    same_state(&sim, &again);
}

#[test]
fn every_damaged_byte_and_cut_is_refused() {
    let mut sim = stressed_running();
    sim.step(20).unwrap();
    let good = sim.checkpoint();
    let mut rng = SplitMix64::new(7);
    for _ in 0..300 {
        let mut bad = good.clone();
        let at = (rng.next_u64() % bad.len() as u64) as usize;
        bad[at] ^= 1 << (rng.next_u64() % 8);
        assert!(Simulation::restore(&bad).is_err(), "flip at {at} accepted");
    }
    for cut in [0, 1, 7, 8, 9, 100, good.len() / 2, good.len() - 9, good.len() - 1] {
        assert!(Simulation::restore(&good[..cut]).is_err(), "cut at {cut} accepted");
    }
}

/// Structural damage behind a valid checksum (what a buggy writer could produce): every
/// length, index and code is checked, so the result is an error or a usable simulation,
/// never a panic.
#[test]
fn damaged_fields_behind_a_valid_checksum_never_panic() {
    let sim = stressed(true);
    let good = sim.checkpoint();
    let body = &good[..good.len() - 8];
    let mut rng = SplitMix64::new(11);
    let mut refused = 0;
    for case in 0..1000 {
        let mut bad = body.to_vec();
        let at = MAGIC.len() + (rng.next_u64() % (bad.len() - MAGIC.len()) as u64) as usize;
        if case % 2 == 0 {
            bad[at] ^= 1 << (rng.next_u64() % 8);
        } else {
            bad[at] = (rng.next_u64() & 0xff) as u8;
        }
        let sum = checksum(&bad);
        bad.extend_from_slice(&sum.to_le_bytes());
        let out = std::panic::catch_unwind(|| Simulation::restore(&bad).map(|mut s| s.step(3)));
        match out {
            Err(_) => panic!("case {case}: restore panicked (byte {at})"),
            Ok(Err(_)) | Ok(Ok(Err(_))) => refused += 1,
            Ok(Ok(Ok(_))) => {}
        }
    }
    assert!(refused > 100, "only {refused} of 1000 damaged checkpoints refused");
}
