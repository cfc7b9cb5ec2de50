//! Factorized effective matrices kept per regime, for systems whose tangents depend on the
//! regime alone (piecewise-linear: linear springs, backlash meshes).

use crate::linear::Factor;
use crate::residual::same_regime;

/// Coefficients of an effective matrix `c0 M + c1 K_t + c2 C_t` that differ by less than this,
/// relatively, share a factorization: grid steps differ in their last bits, and Newton with a
/// matrix exact to 1e-12 converges as with the exact one.
const SAME: f64 = 1e-12;

/// A bounded set of factorizations keyed by (regime, coefficients), all storage allocated at
/// construction; once full, the oldest entry is replaced. The two entries found last are tried
/// first: on a uniform grid the step `t_{k+1} - t_k` takes values about `ulp(t) / dt` apart
/// relatively (1e-11 at dt = 1e-5 s and t ~ 1 s), more than [`SAME`], so that consecutive
/// steps use two or three entries of one regime in turn.
pub(crate) struct TangentCache {
    entries: Vec<Entry>,
    filled: usize,
    next: usize,
    /// The entries found or committed last, the latest first.
    recent: [usize; 2],
}

struct Entry {
    regime: Vec<bool>,
    coeffs: [f64; 3],
    /// The coefficients last found to match, bit for bit: grid steps `t_{k+1} - t_k` take a
    /// few values that differ in their last bits, and an exact comparison settles the usual
    /// lookup before the relative one.
    seen: [f64; 3],
    factor: Factor,
    /// What the stepper noted of the matrix (its stiffness against the inertia).
    note: f64,
}

#[inline]
fn same(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a == b
        || a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= SAME * x.abs().max(y.abs()))
}

impl TangentCache {
    /// Room for `capacity` factorizations, each made by `factor`, over `events` event functions.
    pub(crate) fn new(events: usize, capacity: usize, factor: impl Fn() -> Factor) -> Self {
        Self {
            entries: (0..capacity.max(1))
                .map(|_| Entry {
                    regime: vec![false; events],
                    coeffs: [f64::NAN; 3],
                    seen: [f64::NAN; 3],
                    factor: factor(),
                    note: f64::INFINITY,
                })
                .collect(),
            filled: 0,
            next: 0,
            recent: [0; 2],
        }
    }

    /// The entry factorized for this regime and these coefficients, if any.
    pub(crate) fn find(&mut self, regime: &[bool], coeffs: &[f64; 3]) -> Option<usize> {
        let seen = |e: &Entry| e.seen == *coeffs && same_regime(&e.regime, regime);
        for (k, &i) in self.recent.iter().enumerate() {
            if i < self.filled && seen(&self.entries[i]) {
                if k > 0 {
                    self.recent.swap(0, k);
                }
                return Some(i);
            }
        }
        // The first entry that matches, as the relative comparison alone would find it; the
        // regime, cheaper to compare, first.
        let hit = |e: &Entry| {
            same_regime(&e.regime, regime) && (e.seen == *coeffs || same(&e.coeffs, coeffs))
        };
        let i = self.entries[..self.filled].iter().position(hit)?;
        self.entries[i].seen = *coeffs;
        self.touch(i);
        Some(i)
    }

    /// Makes entry `i` the latest found.
    fn touch(&mut self, i: usize) {
        if self.recent[0] != i {
            self.recent = [i, self.recent[0]];
        }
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
        e.seen = [f64::NAN; 3];
        i
    }

    /// Marks entry `i` as holding the factorization for `coeffs`.
    pub(crate) fn commit(&mut self, i: usize, coeffs: [f64; 3]) {
        self.entries[i].coeffs = coeffs;
        self.entries[i].seen = coeffs;
        self.touch(i);
    }

    /// The factorization of entry `i` and its note.
    pub(crate) fn entry(&mut self, i: usize) -> (&mut Factor, &mut f64) {
        let e = &mut self.entries[i];
        (&mut e.factor, &mut e.note)
    }
}

/// What a [`TangentCache`] holds besides its factorizations: the keys of its filled entries in
/// slot order and its replacement order. The factorizations themselves are made again from
/// the keys ([`TangentCache::restore`]), bit for bit the same as the matrices they factor.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CacheKeys {
    entries: Vec<CacheKey>,
    next: usize,
    recent: [usize; 2],
}

/// One filled entry's key.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct CacheKey {
    regime: Vec<bool>,
    coeffs: [f64; 3],
    seen: [f64; 3],
}

impl TangentCache {
    /// The keys of the filled entries and the replacement order.
    pub(crate) fn keys(&self) -> CacheKeys {
        CacheKeys {
            entries: self.entries[..self.filled]
                .iter()
                .map(|e| CacheKey {
                    regime: e.regime.clone(),
                    coeffs: e.coeffs,
                    seen: e.seen,
                })
                .collect(),
            next: self.next,
            recent: self.recent,
        }
    }

    /// Drops every entry.
    pub(crate) fn clear(&mut self) {
        self.filled = 0;
        self.next = 0;
        self.recent = [0; 2];
    }

    /// Fills the cache again from `keys`, factorizing each entry's matrix with `factor(regime,
    /// coeffs, factor)`, which returns the note of the matrix or `None` when it cannot be
    /// factorized. Returns whether the keys fit this cache (as many entries at most, regimes
    /// of its length) and every entry was factorized; on `false` the cache is left empty.
    pub(crate) fn restore(
        &mut self,
        keys: &CacheKeys,
        mut factor: impl FnMut(&[bool], &[f64; 3], &mut Factor) -> Option<f64>,
    ) -> bool {
        self.clear();
        let events = self.entries[0].regime.len();
        let fits = keys.entries.len() <= self.entries.len()
            && keys.entries.iter().all(|k| k.regime.len() == events)
            && keys.next < self.entries.len()
            && keys.recent.iter().all(|&i| i < self.entries.len());
        if !fits {
            return false;
        }
        for (e, k) in self.entries.iter_mut().zip(&keys.entries) {
            e.regime.copy_from_slice(&k.regime);
            e.coeffs = k.coeffs;
            e.seen = k.seen;
            match factor(&k.regime, &k.coeffs, &mut e.factor) {
                Some(note) => e.note = note,
                None => return false,
            }
        }
        self.filled = keys.entries.len();
        self.next = keys.next;
        self.recent = keys.recent;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lu::DenseLu;

    #[test]
    fn finds_what_was_committed_and_replaces_the_oldest() {
        let mut cache = TangentCache::new(2, 2, || Factor::Dense(DenseLu::new(1)));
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
