//! A growable bitset of row ids: the vertex–facet incidence of the double description.

/// A set of row ids as 64-bit words.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Bits(Vec<u64>);

impl Bits {
    /// The empty set with room for `len` ids.
    pub(crate) fn new(len: usize) -> Self {
        Bits(vec![0; len.div_ceil(64)])
    }
    /// Adds `i`, growing the set when `i` is past its room.
    pub(crate) fn set(&mut self, i: usize) {
        if i / 64 >= self.0.len() {
            self.0.resize(i / 64 + 1, 0);
        }
        self.0[i / 64] |= 1 << (i % 64);
    }
    /// Whether `i` is in the set.
    pub(crate) fn get(&self, i: usize) -> bool {
        self.0.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
    }
    /// The intersection.
    pub(crate) fn and(&self, o: &Bits) -> Bits {
        Bits(self.0.iter().zip(&o.0).map(|(a, b)| a & b).collect())
    }
    /// `|self ∩ o|`, without building the intersection.
    pub(crate) fn and_count(&self, o: &Bits) -> u32 {
        self.0
            .iter()
            .zip(&o.0)
            .map(|(a, b)| (a & b).count_ones())
            .sum()
    }
    /// Whether `self ⊇ a ∩ b`, without building the intersection.
    pub(crate) fn contains_and(&self, a: &Bits, b: &Bits) -> bool {
        a.0.iter()
            .zip(&b.0)
            .enumerate()
            .all(|(k, (x, y))| self.0.get(k).copied().unwrap_or(0) & x & y == x & y)
    }
    /// The number of ids in the set.
    #[cfg(test)]
    pub(crate) fn count(&self) -> u32 {
        self.0.iter().map(|w| w.count_ones()).sum()
    }
    /// Whether `self ⊇ o`.
    #[cfg(test)]
    pub(crate) fn contains(&self, o: &Bits) -> bool {
        o.0.iter()
            .enumerate()
            .all(|(k, b)| self.0.get(k).copied().unwrap_or(0) & b == *b)
    }
    /// The ids in increasing order.
    pub(crate) fn ones(&self) -> impl Iterator<Item = usize> + '_ {
        self.0.iter().enumerate().flat_map(|(k, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                (w != 0).then(|| {
                    let t = w.trailing_zeros() as usize;
                    w &= w - 1;
                    64 * k + t
                })
            })
        })
    }
    /// Calls `f` with each id of `self ∩ o`, in increasing order, without building the
    /// intersection.
    pub(crate) fn for_each_common(&self, o: &Bits, mut f: impl FnMut(usize)) {
        for (k, (&a, &b)) in self.0.iter().zip(&o.0).enumerate() {
            let mut w = a & b;
            while w != 0 {
                f(64 * k + w.trailing_zeros() as usize);
                w &= w - 1;
            }
        }
    }
    /// The set with every id mapped through `map` (`None` drops it).
    pub(crate) fn remapped(&self, map: &[Option<usize>], len: usize) -> Bits {
        let mut out = Bits::new(len);
        for i in self.ones() {
            if let Some(Some(j)) = map.get(i) {
                out.set(*j);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::Bits;

    #[test]
    fn set_get_count_contains_and_ones() {
        let mut a = Bits::new(10);
        for i in [1, 63, 64, 130] {
            a.set(i);
        }
        assert!(a.get(130) && a.get(63) && !a.get(2) && !a.get(1000));
        assert_eq!(a.count(), 4);
        assert_eq!(a.ones().collect::<Vec<_>>(), vec![1, 63, 64, 130]);
        let mut b = Bits::new(10);
        b.set(64);
        b.set(1);
        assert!(a.contains(&b) && !b.contains(&a));
        assert_eq!(a.and(&b).count(), 2);
        let mut common = Vec::new();
        a.for_each_common(&b, |i| common.push(i));
        assert_eq!(common, vec![1, 64]);
        let map: Vec<Option<usize>> = (0..131).map(|i| (i != 63).then_some(i / 2)).collect();
        assert_eq!(
            a.remapped(&map, 66).ones().collect::<Vec<_>>(),
            vec![0, 32, 65]
        );
    }
}
