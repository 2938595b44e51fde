use super::*;
use crate::geometry::polygon::{contains_point, is_convex_ccw, signed_area};

fn check_tessellation(t: &Tessellation, tol_area: f64) {
    let [x0, y0, x1, y1] = t.domain;
    let total: f64 = (0..t.n_cells()).map(|c| signed_area(&t.cell_polygon(c))).sum();
    let dom = (x1 - x0) * (y1 - y0);
    assert!((total / dom - 1.0).abs() < tol_area, "area sum {total} vs {dom}");
    for c in 0..t.n_cells() {
        let p = t.cell_polygon(c);
        assert!(is_convex_ccw(&p), "cell {c} not convex ccw: {p:?}");
        assert_eq!(t.edge_labels[c].len(), p.len());
        let m = p.len();
        for k in 0..m {
            let (u, v) = (t.cell_vertices[c][k], t.cell_vertices[c][(k + 1) % m]);
            assert_ne!(u, v);
            match t.edge_labels[c][k] {
                SideLabel::Cell(d) => {
                    let vs = &t.cell_vertices[d];
                    let md = vs.len();
                    let kk = (0..md)
                        .find(|&j| vs[j] == v && vs[(j + 1) % md] == u)
                        .unwrap_or_else(|| panic!("cell {d} lacks reversed side of {c}"));
                    assert_eq!(t.edge_labels[d][kk], SideLabel::Cell(c));
                }
                SideLabel::Border(s) => {
                    let (a, b) = (t.vertices[u], t.vertices[v]);
                    let ok = match s {
                        Side::Left => a.x == x0 && b.x == x0,
                        Side::Right => a.x == x1 && b.x == x1,
                        Side::Bottom => a.y == y0 && b.y == y0,
                        Side::Top => a.y == y1 && b.y == y1,
                    };
                    assert!(ok, "cell {c} border side {s:?} not on the domain: {a:?} {b:?}");
                }
                SideLabel::Free => panic!("free side in a Voronoi tessellation"),
            }
        }
    }
}

#[test]
fn jittered_tessellation_is_consistent() {
    for (nx, ny, jitter, seed) in [(12, 9, 1.0, 7u64), (20, 20, 0.7, 1), (1, 1, 1.0, 3), (1, 5, 1.0, 4), (30, 2, 0.999, 9)] {
        let t = tessellate(nx, ny, 4.8, jitter, seed).unwrap();
        assert_eq!(t.n_cells(), nx * ny);
        assert_eq!(t.domain, [0.0, 0.0, nx as f64 * 4.8, ny as f64 * 4.8]);
        check_tessellation(&t, 1e-9);
        for c in 0..t.n_cells() {
            assert!(contains_point(&t.cell_polygon(c), t.sites[c]), "site {c} outside its cell");
        }
    }
}

#[test]
fn site_formula_and_order() {
    let t = tessellate(3, 2, 2.0, 0.5, 11).unwrap();
    let mut r = SplitMix64::new(11);
    for iy in 0..2 {
        for ix in 0..3 {
            let ux = r.next_f64();
            let uy = r.next_f64();
            let s = t.sites[iy * 3 + ix];
            assert_eq!(s.x, (ix as f64 + 0.5 + 0.5 * (ux - 0.5)) * 2.0);
            assert_eq!(s.y, (iy as f64 + 0.5 + 0.5 * (uy - 0.5)) * 2.0);
        }
    }
}

#[test]
fn cells_are_voronoi_regions() {
    let t = tessellate(10, 8, 3.0, 1.0, 5).unwrap();
    let mut r = SplitMix64::new(99);
    let mut tested = 0;
    for _ in 0..4000 {
        let p = Vec2::new(r.next_f64() * 30.0, r.next_f64() * 24.0);
        let owner: Vec<usize> = (0..t.n_cells()).filter(|&c| contains_point(&t.cell_polygon(c), p)).collect();
        if owner.len() != 1 {
            continue; // on a side (measure zero)
        }
        let c = owner[0];
        let dc = (p - t.sites[c]).norm();
        for (j, s) in t.sites.iter().enumerate() {
            assert!(dc <= (p - *s).norm() + 1e-9, "point {p:?} in cell {c} closer to site {j}");
        }
        tested += 1;
    }
    assert!(tested > 3900);
}

#[test]
fn shared_vertices_have_one_id() {
    let t = tessellate(15, 15, 1.0, 1.0, 42).unwrap();
    // no two distinct vertices closer than the merge tolerance
    let mut v = t.vertices.clone();
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    for w in v.windows(2) {
        assert!(w[0] != w[1]);
    }
    // interior vertices of a generic Voronoi diagram are used by 3 cells
    let mut uses = vec![0usize; t.vertices.len()];
    for vs in &t.cell_vertices {
        for &i in vs {
            uses[i] += 1;
        }
    }
    let [_, _, x1, y1] = t.domain;
    for (i, &u) in uses.iter().enumerate() {
        let p = t.vertices[i];
        let on_border = p.x == 0.0 || p.y == 0.0 || p.x == x1 || p.y == y1;
        if !on_border {
            assert_eq!(u, 3, "vertex {i} at {p:?} used {u} times");
        }
    }
}

#[test]
fn seed_reproducibility() {
    let a = tessellate(10, 10, 4.8, 1.0, 123).unwrap();
    let b = tessellate(10, 10, 4.8, 1.0, 123).unwrap();
    let c = tessellate(10, 10, 4.8, 1.0, 124).unwrap();
    let bits = |t: &Tessellation| t.vertices.iter().map(|v| (v.x.to_bits(), v.y.to_bits())).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.cell_vertices, b.cell_vertices);
    assert_eq!(a.edge_labels, b.edge_labels);
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn zero_jitter_is_the_square_lattice() {
    let t = tessellate(6, 4, 2.5, 0.0, 1).unwrap();
    check_tessellation(&t, 1e-12);
    assert_eq!(t.vertices.len(), 7 * 5);
    for c in 0..t.n_cells() {
        let p = t.cell_polygon(c);
        assert_eq!(p.len(), 4, "cell {c}: {p:?}");
        assert!((signed_area(&p) - 6.25).abs() < 1e-12);
    }
    // interior vertex shared by 4 cells
    let mut uses = vec![0usize; t.vertices.len()];
    for vs in &t.cell_vertices {
        for &i in vs {
            uses[i] += 1;
        }
    }
    assert_eq!(uses.iter().filter(|&&u| u == 4).count(), 5 * 3);
    // a cell in the middle has 4 neighbours
    let nb = t.edge_labels[8].iter().filter(|l| matches!(l, SideLabel::Cell(_))).count();
    assert_eq!(nb, 4);
    // tiny jitter: near-cocircular quadruples everywhere, still consistent
    for seed in 0..5 {
        let t = tessellate(8, 8, 1.0, 1e-12, seed).unwrap();
        check_tessellation(&t, 1e-12);
        let t = tessellate(8, 8, 1.0, 1e-7, seed).unwrap();
        check_tessellation(&t, 1e-12);
    }
}

#[test]
fn bad_inputs_are_errors() {
    let field = |r: Result<Tessellation>| match r {
        Err(DemError::InvalidParameter { field, .. }) => field,
        other => panic!("expected a parameter error, got {other:?}"),
    };
    assert_eq!(field(tessellate(0, 3, 1.0, 0.5, 0)), "nx");
    assert_eq!(field(tessellate(3, 0, 1.0, 0.5, 0)), "ny");
    assert_eq!(field(tessellate(3, 3, 0.0, 0.5, 0)), "cell");
    assert_eq!(field(tessellate(3, 3, -1.0, 0.5, 0)), "cell");
    assert_eq!(field(tessellate(3, 3, f64::NAN, 0.5, 0)), "cell");
    assert_eq!(field(tessellate(3, 3, f64::INFINITY, 0.5, 0)), "cell");
    // Outside the plausible scales a cell's area or the extent leaves floating-point range.
    assert_eq!(field(tessellate(3, 3, 1e-300, 0.5, 0)), "cell");
    assert_eq!(field(tessellate(3, 3, 1e300, 0.5, 0)), "cell");
    assert_eq!(field(tessellate(1000, 3, 1e28, 0.5, 0)), "cell");
    assert!(tessellate(3, 3, 1e-30, 0.5, 0).is_ok() && tessellate(3, 3, 3e29, 0.5, 0).is_ok());
    assert_eq!(field(tessellate(3, 3, 1.0, 1.5, 0)), "jitter");
    assert_eq!(field(tessellate(3, 3, 1.0, -0.1, 0)), "jitter");
    assert_eq!(field(tessellate(3, 3, 1.0, f64::NAN, 0)), "jitter");
    assert_eq!(field(from_polygons(&[], 0.0)), "polygons");
    let sq = vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
    assert_eq!(field(from_polygons(std::slice::from_ref(&sq), -1.0)), "tolerance");
    let mut cw = sq.clone();
    cw.reverse();
    match from_polygons(&[sq.clone(), cw], 0.0) {
        Err(DemError::Geometry(m)) => assert!(m.contains("polygon 1"), "{m}"),
        other => panic!("{other:?}"),
    }
    match from_polygons(&[sq[..2].to_vec()], 0.0) {
        Err(DemError::Geometry(m)) => assert!(m.contains("polygon 0"), "{m}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn from_polygons_rebuilds_adjacency() {
    let t = tessellate(7, 5, 2.0, 1.0, 17).unwrap();
    let polys: Vec<Vec<Vec2>> = (0..t.n_cells()).map(|c| t.cell_polygon(c)).collect();
    let u = from_polygons(&polys, 1e-9).unwrap();
    assert_eq!(u.domain, t.domain);
    assert_eq!(u.vertices.len(), t.vertices.len());
    check_tessellation(&u, 1e-12);
    for (c, p) in polys.iter().enumerate() {
        assert_eq!(u.edge_labels[c], t.edge_labels[c]);
        assert!((u.sites[c] - polygon::mass_properties(p).centroid).norm() < 1e-12);
    }
    // two squares with a gap-free shared side and a third one apart: Free sides
    let sq = |x: f64, y: f64| vec![Vec2::new(x, y), Vec2::new(x + 1.0, y), Vec2::new(x + 1.0, y + 1.0), Vec2::new(x, y + 1.0)];
    let mut b = sq(1.0, 0.0);
    b[0].x += 1e-12; // merged within tolerance
    let u = from_polygons(&[sq(0.0, 0.0), b, sq(0.5, 1.5)], 1e-9).unwrap();
    assert_eq!(u.edge_labels[0][1], SideLabel::Cell(1));
    assert_eq!(u.edge_labels[1][3], SideLabel::Cell(0));
    assert_eq!(u.edge_labels[0][0], SideLabel::Border(Side::Bottom));
    assert_eq!(u.edge_labels[0][2], SideLabel::Free);
    assert_eq!(u.edge_labels[2][2], SideLabel::Border(Side::Top));
    assert_eq!(u.vertices.len(), 6 + 4);
}

#[test]
#[ignore]
fn time_tessellate_100x100() {
    let t0 = std::time::Instant::now();
    let reps = 5;
    for s in 0..reps {
        let t = tessellate(100, 100, 4.8, 1.0, s).unwrap();
        assert_eq!(t.n_cells(), 10_000);
    }
    eprintln!("tessellate(100,100): {:.2} ms", t0.elapsed().as_secs_f64() * 1e3 / reps as f64);
}
