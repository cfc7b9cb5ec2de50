//! Factorized effective matrices kept per regime, for systems whose tangents depend on the
//! regime alone (piecewise-linear: linear springs, backlash meshes).

use crate::lu::DenseLu;

/// Coefficients of an effective matrix `c0 M + c1 K_t + c2 C_t` that differ by less than this,
/// relatively, share a factorization: grid steps differ in their last bits, and Newton with a
/// matrix exact to 1e-12 converges as with the exact one.
const SAME: f64 = 1e-12;

/// A bounded set of factorizations keyed by (regime, coefficients), all storage allocated at
/// construction; once full, the oldest entry is replaced.
pub(crate) struct TangentCache {
    entries: Vec<Entry>,
    filled: usize,
    next: usize,
}

struct Entry {
    regime: Vec<bool>,
    coeffs: [f64; 3],
    lu: DenseLu,
}

fn same(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= SAME * x.abs().max(y.abs()))
}

impl TangentCache {
    /// Room for `capacity` factorizations of `n x n` matrices over `events` event functions.
    pub(crate) fn new(n: usize, events: usize, capacity: usize) -> Self {
        Self {
            entries: (0..capacity.max(1))
                .map(|_| Entry {
                    regime: vec![false; events],
                    coeffs: [f64::NAN; 3],
                    lu: DenseLu::new(n),
                })
                .collect(),
            filled: 0,
            next: 0,
        }
    }

    /// The entry factorized for this regime and these coefficients, if any.
    pub(crate) fn find(&self, regime: &[bool], coeffs: &[f64; 3]) -> Option<usize> {
        self.entries[..self.filled]
            .iter()
            .position(|e| e.regime == regime && same(&e.coeffs, coeffs))
    }

    /// An entry to fill for this regime and these coefficients: a free one, or the oldest.
    /// Its matrix is to be assembled and factorized by the caller; until [`Self::commit`] it
    /// matches nothing.
    pub(crate) fn slot(&mut self, regime: &[bool]) -> usize {
        let i = if self.filled < self.entries.len() {
            self.filled += 1;
            self.filled - 1
        } else {
            let i = self.next;
            self.next = (self.next + 1) % self.entries.len();
            i
        };
        let e = &mut self.entries[i];
        e.regime.copy_from_slice(regime);
        e.coeffs = [f64::NAN; 3];
        i
    }

    /// Marks entry `i` as holding the factorization for `coeffs`.
    pub(crate) fn commit(&mut self, i: usize, coeffs: [f64; 3]) {
        self.entries[i].coeffs = coeffs;
    }

    /// The factorization of entry `i`.
    pub(crate) fn lu(&mut self, i: usize) -> &mut DenseLu {
        &mut self.entries[i].lu
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_what_was_committed_and_replaces_the_oldest() {
        let mut cache = TangentCache::new(1, 2, 2);
        let c = [1.0, 2.0, 3.0];
        assert_eq!(cache.find(&[true, false], &c), None);
        let i = cache.slot(&[true, false]);
        // Uncommitted: matches nothing.
        assert_eq!(cache.find(&[true, false], &c), None);
        cache.commit(i, c);
        assert_eq!(cache.find(&[true, false], &c), Some(i));
        // Coefficients equal to 1e-12 relative share the entry; 1e-9 apart do not.
        assert_eq!(
            cache.find(&[true, false], &[1.0, 2.0 * (1.0 + 1e-13), 3.0]),
            Some(i)
        );
        assert_eq!(
            cache.find(&[true, false], &[1.0, 2.0 * (1.0 + 1e-9), 3.0]),
            None
        );
        assert_eq!(cache.find(&[false, false], &c), None);
        let j = cache.slot(&[false, false]);
        cache.commit(j, c);
        // Full: the next slot replaces the oldest entry, the first.
        let k = cache.slot(&[false, true]);
        assert_eq!(k, i);
        cache.commit(k, c);
        assert_eq!(cache.find(&[true, false], &c), None);
        assert_eq!(cache.find(&[false, true], &c), Some(k));
        assert_eq!(cache.find(&[false, false], &c), Some(j));
    }
}
