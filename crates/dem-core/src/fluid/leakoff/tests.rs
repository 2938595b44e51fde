use super::*;
use crate::geometry::polygon::contains_point;
use std::f64::consts::PI;

const DOMAIN: [f64; 4] = [0.0, 0.0, 120.0, 120.0];
const C: Vec2 = Vec2 { x: 60.0, y: 60.0 };

fn ngon(center: Vec2, r: f64, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / n as f64;
            center + Vec2::new(r * t.cos(), r * t.sin())
        })
        .collect()
}

/// A hole of radius `a` with a thin crack of length `len`, width `w` going out along +x.
fn hole_with_crack(center: Vec2, a: f64, len: f64, w: f64, n: usize) -> Vec<Vec2> {
    let d = (0.5 * w / a).asin();
    let mut v: Vec<Vec2> = (0..=n)
        .map(|k| {
            let t = d + (2.0 * PI - 2.0 * d) * k as f64 / n as f64;
            center + Vec2::new(a * t.cos(), a * t.sin())
        })
        .collect();
    v.push(center + Vec2::new(a + len, -0.5 * w));
    v.push(center + Vec2::new(a + len, 0.5 * w));
    v
}

fn circle_outer(r: f64) -> OuterBoundary {
    OuterBoundary::Circle { center: C, radius: r }
}

fn annulus(spacing: f64) -> UnitSolution {
    unit_conductance(&ngon(C, 5.0, 256), DOMAIN, spacing, circle_outer(50.0)).unwrap()
}

#[test]
fn leakoff_annulus_matches_exact_and_converges() {
    let exact = 2.0 * PI / (50.0_f64 / 5.0).ln();
    let mut errs = Vec::new();
    for &h in &[2.0, 1.0, 0.5] {
        let s = annulus(h);
        let err = (s.conductance - exact).abs() / exact;
        eprintln!("annulus h={h}: G={:.6} exact={exact:.6} err={:.4}% res={:.2e}", s.conductance, err * 100.0, s.residual);
        assert!(s.residual < 1e-12);
        errs.push(err);
        if h == 0.5 {
            assert!(err < 0.03, "G error {err} at h=0.5");
            // field vs ln(R/r)/ln(R/a) at sample nodes on the axes and a diagonal
            let g = s.grid;
            for &(di, dj) in &[(20i64, 0i64), (0, 40), (-60, 0), (0, -80), (40, 40), (-50, 30)] {
                let i = (60.0 / h) as i64 + di;
                let j = (60.0 / h) as i64 + dj;
                let p = g.node(i as usize, j as usize);
                let r = (p - C).norm();
                let want = (50.0 / r).ln() / (50.0_f64 / 5.0).ln();
                let got = s.field[j as usize * g.nx + i as usize];
                eprintln!("  r={r:.2}: u={got:.5} exact={want:.5}");
                assert!((got - want).abs() < 0.02, "u at r={r}: {got} vs {want}");
            }
        }
    }
    assert!(errs[2] < errs[0], "error must decrease under refinement: {errs:?}");
    assert!(errs[1] < errs[0], "{errs:?}");
}

fn check_conservation(s: &UnitSolution, what: &str) {
    let rel = (s.conductance - s.outer_flux).abs() / s.conductance;
    eprintln!("{what}: G={:.9} outer={:.9} rel={rel:.2e} res={:.2e}", s.conductance, s.outer_flux, s.residual);
    assert!(s.conductance > 0.0);
    assert!(rel < 1e-8, "{what}: G {} vs outer flux {}", s.conductance, s.outer_flux);
}

#[test]
fn leakoff_conservation_rectangle_and_circle() {
    let round = ngon(C, 7.3, 64);
    let crack = hole_with_crack(Vec2::new(57.0, 61.0), 2.4, 25.0, 1e-3, 40);
    // an irregular zig-zag thin crack (zero area: out and back on itself)
    let zig = [Vec2::new(40.0, 50.0), Vec2::new(52.3, 57.1), Vec2::new(61.7, 52.2), Vec2::new(80.1, 71.9)];
    let mut zigzag: Vec<Vec2> = zig.to_vec();
    zigzag.extend(zig.iter().rev().skip(1).take(2).copied());
    for (name, outer) in [("rect", OuterBoundary::Rectangle), ("circle", circle_outer(55.0))] {
        for (fname, f) in [("round", &round), ("hole+crack", &crack), ("zigzag", &zigzag)] {
            for &h in &[1.0, 0.7] {
                let s = unit_conductance(f, DOMAIN, h, outer).unwrap();
                check_conservation(&s, &format!("{name}/{fname}/h={h}"));
            }
        }
    }
}

#[test]
fn leakoff_refactorizes_only_on_mask_change() {
    let mut s = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    let lp = ngon(Vec2::new(60.2, 59.9), 6.0, 64);
    assert!(s.update(std::slice::from_ref(&lp)).unwrap());
    assert_eq!(s.factorizations(), 1);
    let g0 = s.conductance();
    assert!(!s.update(std::slice::from_ref(&lp)).unwrap());
    assert_eq!(s.factorizations(), 1);
    // move by much less than a spacing: find a shift that keeps the mask, check it is not refactorized
    let moved: Vec<Vec2> = lp.iter().map(|&v| v + Vec2::new(1e-4, -1e-4)).collect();
    let same = {
        let mut m = rasterize_fluid(&s.grid(), std::slice::from_ref(&moved)).unwrap();
        for (m, &o) in m.iter_mut().zip(s.outer_mask()) {
            *m &= !o;
        }
        m == s.fluid_mask()
    };
    assert!(same, "a 1e-4 m shift should keep the mask of this loop");
    assert!(!s.update(&[moved]).unwrap());
    assert_eq!(s.factorizations(), 1);
    assert_eq!(s.conductance(), g0);
    // grow it
    let grown = ngon(Vec2::new(60.2, 59.9), 9.0, 64);
    assert!(s.update(&[grown]).unwrap());
    assert_eq!(s.factorizations(), 2);
    assert!(s.conductance() > g0);
    // empty region: changed, nothing to factorize, G = 0
    assert!(s.update(&[]).unwrap());
    assert_eq!(s.conductance(), 0.0);
    assert_eq!(s.factorizations(), 2);
}

#[test]
fn leakoff_thin_crack_is_felt() {
    let h = 1.0;
    // slit 20 m x 1e-3 m, between node rows (y = 60.3): no node inside, all by dual cells
    let y = 60.3;
    let slit = vec![
        Vec2::new(50.0, y - 5e-4),
        Vec2::new(70.0, y - 5e-4),
        Vec2::new(70.0, y + 5e-4),
        Vec2::new(50.0, y + 5e-4),
    ];
    let s = unit_conductance(&slit, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
    let count = s.fluid.iter().filter(|&&f| f).count();
    eprintln!("slit: {count} fluid nodes, G={:.4}", s.conductance);
    assert_eq!(count, 21); // x = 50..=70 on row y = 60
    for i in 50..=70 {
        assert!(s.fluid[60 * s.grid.nx + i]);
    }
    // at h = 0.5 ~ 20/0.5 + 1 nodes
    let s2 = unit_conductance(&slit, DOMAIN, 0.5, OuterBoundary::Rectangle).unwrap();
    let c2 = s2.fluid.iter().filter(|&&f| f).count();
    assert_eq!(c2, 41);
    // zero-area out-and-back crack marks the same nodes
    let back = vec![Vec2::new(50.0, y), Vec2::new(70.0, y)];
    let s3 = unit_conductance(&back, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
    assert_eq!(s3.fluid, s.fluid);
    // hole plus crack conducts more than the hole alone
    let hole = ngon(C, 3.0, 64);
    let hc = hole_with_crack(C, 3.0, 20.0, 1e-3, 64);
    let gh = unit_conductance(&hole, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
    let ghc = unit_conductance(&hc, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
    let nh = gh.fluid.iter().filter(|&&f| f).count();
    let nhc = ghc.fluid.iter().filter(|&&f| f).count();
    eprintln!("hole G={:.4} ({nh} nodes), hole+crack G={:.4} ({nhc} nodes)", gh.conductance, ghc.conductance);
    assert!(nhc >= nh + 18, "{nh} -> {nhc}");
    assert!(ghc.conductance > 1.2 * gh.conductance);
}

#[test]
fn leakoff_bad_inputs() {
    let field_of = |e: DemError| match e {
        DemError::InvalidParameter { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    };
    for sp in [0.0, -1.0, f64::NAN, f64::INFINITY, 61.0, 1e-4] {
        let e = LeakoffSolver::new(DOMAIN, sp, OuterBoundary::Rectangle).err().unwrap();
        assert_eq!(field_of(e.clone()), "leakoff_spacing", "{sp}");
        assert!(e.to_string().contains("leakoff_spacing"));
    }
    for d in [[0.0, 0.0, f64::NAN, 1.0], [0.0, 0.0, -1.0, 1.0], [0.0, 0.0, 1.0, f64::INFINITY]] {
        let e = LeakoffSolver::new(d, 0.1, OuterBoundary::Rectangle).err().unwrap();
        assert_eq!(field_of(e), "leakoff_domain");
    }
    for r in [0.0, f64::NAN, -3.0] {
        let e = LeakoffSolver::new(DOMAIN, 1.0, circle_outer(r)).err().unwrap();
        assert_eq!(field_of(e), "leakoff_outer");
    }
    let mut s = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    let mut lp = ngon(C, 4.0, 16);
    lp[3].x = f64::NAN;
    assert_eq!(field_of(s.update(&[lp]).err().unwrap()), "fracture");
    let e = unit_conductance(&[Vec2::new(f64::INFINITY, 1.0)], DOMAIN, 1.0, OuterBoundary::Rectangle).err().unwrap();
    assert_eq!(field_of(e), "fracture");
    // the failed update left the solver usable and unchanged
    assert_eq!(s.conductance(), 0.0);
    // degenerate but finite inputs do not panic
    assert!(s.update(&[vec![], vec![C], vec![C, C]]).unwrap());
    assert!(s.conductance() > 0.0);
    let far = vec![Vec2::new(1e300, -1e300), Vec2::new(-1e300, 1e300), Vec2::new(1e300, 1e300)];
    assert!(s.update(&[far]).is_ok());
    // a region covering the whole domain: everything fluid but the edge, G finite
    let all = vec![Vec2::new(-10.0, -10.0), Vec2::new(130.0, -10.0), Vec2::new(130.0, 130.0), Vec2::new(-10.0, 130.0)];
    let sa = unit_conductance(&all, DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    assert_eq!(sa.conductance, sa.outer_flux);
    assert_eq!(sa.conductance, 4.0 * 119.0);
}

#[test]
fn leakoff_rectangle_symmetry() {
    let h = 1.0;
    let sq = vec![Vec2::new(55.25, 55.25), Vec2::new(64.75, 55.25), Vec2::new(64.75, 64.75), Vec2::new(55.25, 64.75)];
    let s = unit_conductance(&sq, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
    let (nx, ny) = (s.grid.nx, s.grid.ny);
    assert_eq!((nx, ny), (121, 121));
    let mut dmax = 0.0_f64;
    for j in 0..ny {
        for i in 0..nx {
            let u = s.field[j * nx + i];
            dmax = dmax.max((u - s.field[j * nx + (nx - 1 - i)]).abs());
            dmax = dmax.max((u - s.field[(ny - 1 - j) * nx + i]).abs());
            dmax = dmax.max((u - s.field[i * nx + j]).abs()); // diagonal too
        }
    }
    eprintln!("symmetry: max deviation {dmax:e}, G={}", s.conductance);
    assert!(dmax < 1e-10);
    assert!(s.field.iter().all(|&u| (0.0..=1.0 + 1e-12).contains(&u)));
}

#[test]
fn leakoff_inside_matches_contains_point() {
    let g = make_grid(DOMAIN, 1.0).unwrap();
    // an irregular non-convex loop plus an inner loop (hole, even-odd)
    let outer_loop: Vec<Vec2> = (0..37)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / 37.0;
            let r = 20.0 + 7.0 * (3.0 * t).sin() + 3.0 * (7.0 * t).cos();
            C + Vec2::new(r * t.cos(), r * t.sin())
        })
        .collect();
    let inner = ngon(C + Vec2::new(1.3, -0.7), 6.1, 11);
    let loops = vec![outer_loop.clone(), inner.clone()];
    // inside part only: rasterize with the segment marking off, i.e. compare on nodes whose
    // cell no segment touches
    let mut seg = vec![false; g.len()];
    for lp in &loops {
        for s in 0..lp.len() {
            mark_segment(&g, 0.5, lp[s], lp[(s + 1) % lp.len()], &mut seg);
        }
    }
    let mask = rasterize_fluid(&g, &loops).unwrap();
    let mut n_inside = 0;
    for j in 0..g.ny {
        for i in 0..g.nx {
            let p = g.node(i, j);
            let want = contains_point(&outer_loop, p) != contains_point(&inner, p);
            let k = j * g.nx + i;
            if seg[k] {
                assert!(mask[k]);
            } else {
                assert_eq!(mask[k], want, "node {i},{j}");
                n_inside += want as usize;
            }
        }
    }
    assert!(n_inside > 500);
}

#[test]
fn large_grids_factor_supernodal_and_agree_with_the_simplicial_factor() {
    // 0.5 m on the 120 m domain: 241 x 241 nodes, ~57k unknowns, above linear::SUPERNODAL_FROM.
    let g = make_grid(DOMAIN, 0.5).unwrap();
    let outer = outer_mask(&g, OuterBoundary::Rectangle).unwrap();
    let lp = hole_with_crack(C, 3.0, 30.0, 1e-3, 64);
    let mut fluid = rasterize_fluid(&g, std::slice::from_ref(&lp)).unwrap();
    for (m, &o) in fluid.iter_mut().zip(&outer) {
        *m &= !o;
    }
    let sealed = vec![false; fluid.len()];
    let unknowns = (0..fluid.len()).filter(|&p| !fluid[p] && !outer[p]).count();
    assert!(unknowns >= linear::SUPERNODAL_FROM, "{unknowns}");
    assert_eq!(linear::factorization_for(unknowns), SupernodalThreshold::FORCE_SUPERNODAL);
    assert_eq!(linear::factorization_for(121 * 121), SupernodalThreshold::FORCE_SIMPLICIAL);
    let simplicial = solve_unit(&g, &outer, &fluid, &sealed, Some(SupernodalThreshold::FORCE_SIMPLICIAL)).unwrap();
    let mut solver = LeakoffSolver::new(DOMAIN, 0.5, OuterBoundary::Rectangle).unwrap();
    solver.update(std::slice::from_ref(&lp)).unwrap();
    let worst = solver.unit_field().iter().zip(&simplicial.field).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "fields differ by {worst:e}");
    let (g_simplicial, _) = fluxes(&g, &outer, &fluid, &sealed, &simplicial.field, 1.0);
    assert!((solver.conductance() - g_simplicial).abs() < 1e-12 * g_simplicial);
}

/// Timings (release): `cargo test -p dem-core --release leakoff_timings -- --ignored --nocapture`
#[test]
#[ignore]
fn leakoff_timings() {
    use std::time::Instant;
    let exact = 2.0 * PI / (50.0_f64 / 5.0).ln();
    for &h in &[2.0, 1.0, 0.5, 0.4, 0.25] {
        let s = annulus(h);
        let err = (s.conductance - exact) / exact;
        eprintln!(
            "| {h} | {}x{} | {:.5} | {exact:.5} | {:+.3}% | {:.1e} | {:.1e} |",
            s.grid.nx,
            s.grid.ny,
            s.conductance,
            err * 100.0,
            s.residual,
            (s.conductance - s.outer_flux).abs() / s.conductance
        );
    }
    for &h in &[1.0, 0.4, 0.25] {
        let g = make_grid(DOMAIN, h).unwrap();
        let outer = outer_mask(&g, OuterBoundary::Rectangle).unwrap();
        let lp = hole_with_crack(C, 3.0, 30.0, 1e-3, 64);
        let mut fluid = rasterize_fluid(&g, std::slice::from_ref(&lp)).unwrap();
        for (m, &o) in fluid.iter_mut().zip(&outer) {
            *m &= !o;
        }
        for (name, thr) in [
            ("simplicial", SupernodalThreshold::FORCE_SIMPLICIAL),
            ("supernodal", SupernodalThreshold::FORCE_SUPERNODAL),
            ("auto", SupernodalThreshold::AUTO),
        ] {
            let mut best = f64::INFINITY;
            let mut info = (0.0, true, 0usize);
            let mut tt = [0.0; 3];
            for _ in 0..5 {
                let t = Instant::now();
                let r = solve_unit(&g, &outer, &fluid, &vec![false; fluid.len()], Some(thr)).unwrap();
                best = best.min(t.elapsed().as_secs_f64());
                info = (r.residual, r.simplicial, r.l_nnz);
                tt = r.times;
            }
            let t = Instant::now();
            let mut sv = LeakoffSolver::new(DOMAIN, h, OuterBoundary::Rectangle).unwrap();
            let tr0 = Instant::now();
            let _ = rasterize_fluid(&g, std::slice::from_ref(&lp)).unwrap();
            let t_rast = tr0.elapsed().as_secs_f64();
            sv.update(std::slice::from_ref(&lp)).unwrap();
            let t_update = t.elapsed().as_secs_f64();
            eprintln!(
                "{}x{} {name}: factorize+solve best of 5 = {:.1} ms, residual {:.2e}, simplicial={}, L nnz={}, full update {:.1} ms (rasterize {:.2} ms); last: symbolic {:.1} ms, numeric {:.1} ms, solve {:.1} ms",
                g.nx, g.ny, best * 1e3, info.0, info.1, info.2, t_update * 1e3, t_rast * 1e3, tt[0] * 1e3, tt[1] * 1e3, tt[2] * 1e3
            );
        }
    }
}
