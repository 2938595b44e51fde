//! Checkpoint section of the tessellation (the model is rebuilt from it on restore).

use super::{Side, SideLabel, Tessellation};
use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::clip::MAX_VERTICES;

impl Tessellation {
    pub(crate) const SECTION: &'static [u8; 8] = b"tessella";
    pub(crate) const SECTION_VERSION: u64 = 1;

    pub(crate) fn write_checkpoint(&self, w: &mut Writer) {
        self.domain.iter().for_each(|&x| w.f64(x));
        w.vec2s(&self.sites);
        w.vec2s(&self.vertices);
        w.u64(self.n_cells() as u64);
        for c in 0..self.n_cells() {
            w.u64(self.cell_vertices[c].len() as u64);
            for k in 0..self.cell_vertices[c].len() {
                w.u64(self.cell_vertices[c][k] as u64);
                w.u64(label_code(self.edge_labels[c][k]));
            }
        }
    }

    /// Reads what [`Tessellation::write_checkpoint`] wrote: a finite domain, convex-sized cells
    /// over existing vertices and neighbours.
    pub(crate) fn read_checkpoint(r: &mut Reader) -> Result<Tessellation> {
        let mut domain = [0.0; 4];
        for x in domain.iter_mut() {
            *x = r.f64()?;
        }
        let sites = r.vec2s()?;
        let vertices = r.vec2s()?;
        let n_cells = r.len()?;
        let (mut cell_vertices, mut edge_labels) = (Vec::with_capacity(n_cells), Vec::with_capacity(n_cells));
        for c in 0..n_cells {
            let k = r.len()?;
            let (mut ids, mut labels) = (Vec::with_capacity(k), Vec::with_capacity(k));
            for _ in 0..k {
                ids.push(r.index(vertices.len(), "vertex id")?);
                labels.push(label_from(r.u64()?, n_cells, c)?);
            }
            cell_vertices.push(ids);
            edge_labels.push(labels);
        }
        let t = Tessellation { domain, sites, vertices, cell_vertices, edge_labels };
        let [x0, y0, x1, y1] = t.domain;
        if !t.domain.iter().all(|v| v.is_finite()) || x1 <= x0 || y1 <= y0 {
            return Err(corrupt("domain is not a finite rectangle"));
        }
        if t.n_cells() == 0 || t.sites.len() != t.n_cells() {
            return Err(corrupt(format!("{} sites for {} cells", t.sites.len(), t.n_cells())));
        }
        for c in 0..t.n_cells() {
            let k = t.cell_vertices[c].len();
            if !(3..=MAX_VERTICES).contains(&k) {
                return Err(corrupt(format!("cell {c} has {k} vertices (allowed 3..={MAX_VERTICES})")));
            }
        }
        Ok(t)
    }
}

fn label_code(l: SideLabel) -> u64 {
    match l {
        SideLabel::Cell(c) => 8 + c as u64,
        SideLabel::Border(s) => s as u64,
        SideLabel::Free => 4,
    }
}

/// The label of a stored code; a neighbour out of range, the cell itself or an unknown code is
/// refused.
fn label_from(code: u64, n_cells: usize, own: usize) -> Result<SideLabel> {
    if code >= 8 && (code - 8 >= n_cells as u64 || code - 8 == own as u64) {
        return Err(corrupt(format!("side label of cell {own}: neighbour {} out of range", code - 8)));
    }
    Ok(match code {
        0 => SideLabel::Border(Side::Left),
        1 => SideLabel::Border(Side::Right),
        2 => SideLabel::Border(Side::Bottom),
        3 => SideLabel::Border(Side::Top),
        4 => SideLabel::Free,
        c if c >= 8 => SideLabel::Cell((c - 8) as usize),
        _ => return Err(corrupt(format!("unknown side label code {code}"))),
    })
}
