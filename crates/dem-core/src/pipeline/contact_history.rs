//! The state contact friction keeps between steps: the anchors of every engaged polygon pair
//! (physics::friction), aligned with the neighbour list's candidate pairs and carried over
//! when the list is rebuilt. Empty while `contact_friction` is 0.

use super::neighbors::NeighborList;
use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::physics::friction::Anchors;

/// Anchors per candidate pair; `None` for a pair not in contact.
#[derive(Clone, Debug, Default)]
pub struct ContactHistory {
    /// The pairs `anchors` belongs to (sorted, i < j).
    pairs: Vec<(usize, usize)>,
    /// One entry per pair of `pairs`.
    anchors: Vec<Option<Anchors>>,
    /// The neighbour-list build `pairs` is (0: not aligned with any).
    generation: u64,
}

impl ContactHistory {
    /// Checkpoint section tag and format version.
    pub const SECTION: &'static [u8; 8] = b"contacts";
    pub const SECTION_VERSION: u64 = 1;

    /// Lays the anchors out along the neighbour list's pairs: a pair kept by a rebuild keeps
    /// its anchors, a new pair starts out of contact. (A pair dropped by a rebuild was farther
    /// apart than the skin, so out of contact.)
    pub fn align(&mut self, neighbors: &NeighborList) {
        if self.generation == neighbors.generation && self.pairs.len() == neighbors.pairs.len() {
            return;
        }
        let mut anchors = Vec::with_capacity(neighbors.pairs.len());
        let mut old = self.pairs.iter().zip(&self.anchors).peekable();
        for pair in &neighbors.pairs {
            while old.next_if(|(p, _)| *p < pair).is_some() {}
            anchors.push(old.next_if(|(p, _)| *p == pair).and_then(|(_, a)| *a));
        }
        self.pairs.clone_from(&neighbors.pairs);
        self.anchors = anchors;
        self.generation = neighbors.generation;
    }

    /// The anchors along the neighbour list's pairs, as laid out by [`ContactHistory::align`].
    pub fn anchors_mut(&mut self) -> &mut [Option<Anchors>] {
        &mut self.anchors
    }

    /// Forgets every contact (friction off); nothing to do when there are none.
    pub fn clear(&mut self) {
        if !self.pairs.is_empty() {
            *self = ContactHistory::default();
        }
    }

    /// Number of engaged contacts.
    pub fn engaged(&self) -> usize {
        self.anchors.iter().filter(|a| a.is_some()).count()
    }

    /// The engaged contacts: their count, then `i, j` and the two anchors of each, by pair.
    pub(crate) fn write_checkpoint(&self, w: &mut Writer) {
        w.u64(self.engaged() as u64);
        for (&(i, j), a) in self.pairs.iter().zip(&self.anchors) {
            if let Some(a) = a {
                w.u64(i as u64);
                w.u64(j as u64);
                w.vec2(a.on_first);
                w.vec2(a.on_second);
            }
        }
    }

    /// Reads [`ContactHistory::write_checkpoint`] for a model of `n_bodies` polygons; the
    /// anchors are aligned with the neighbour list at the next force evaluation.
    pub(crate) fn read_checkpoint(r: &mut Reader, n_bodies: usize) -> Result<ContactHistory> {
        let n = r.len()?;
        let mut history = ContactHistory::default();
        for _ in 0..n {
            let (i, j) = (r.index(n_bodies, "contact polygon")?, r.index(n_bodies, "contact polygon")?);
            if history.pairs.last().is_some_and(|&last| last >= (i, j)) || i >= j {
                return Err(corrupt(format!("contact pair ({i}, {j}) out of order")));
            }
            let a = Anchors { on_first: r.vec2()?, on_second: r.vec2()? };
            if !(a.on_first.is_finite() && a.on_second.is_finite()) {
                return Err(corrupt("contact anchor not finite"));
            }
            history.pairs.push((i, j));
            history.anchors.push(Some(a));
        }
        Ok(history)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;

    fn anchored(x: f64) -> Option<Anchors> {
        Some(Anchors { on_first: Vec2::new(x, 0.0), on_second: Vec2::new(0.0, x) })
    }

    #[test]
    fn a_rebuild_keeps_the_anchors_of_the_pairs_it_keeps() {
        let mut list = NeighborList::new(0.1);
        list.pairs = vec![(0, 1), (0, 2), (1, 3), (2, 3)];
        list.generation = 7;
        let mut history = ContactHistory::default();
        history.align(&list);
        history.anchors_mut().copy_from_slice(&[anchored(1.0), None, anchored(3.0), anchored(4.0)]);
        list.pairs = vec![(0, 1), (0, 3), (1, 3), (3, 4)];
        list.generation = 8;
        history.align(&list);
        assert_eq!(history.anchors, vec![anchored(1.0), None, anchored(3.0), None]);
        let mut w = Writer::default();
        history.write_checkpoint(&mut w);
        let mut r = Reader::new(&w.0, 0);
        let mut back = ContactHistory::read_checkpoint(&mut r, 5).unwrap();
        assert!(r.is_done());
        back.align(&list);
        assert_eq!(back.anchors, history.anchors);
        let mut r = Reader::new(&w.0, 0);
        assert!(ContactHistory::read_checkpoint(&mut r, 3).is_err(), "polygon 3 of a model of 3");
    }
}
