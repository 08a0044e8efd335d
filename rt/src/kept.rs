//! The last `N` of a stream of records, kept in a fixed array (recording allocates nothing):
//! the sidecar's rejections, corrections and grasp changes, for its statistics.

/// The last `N` records pushed, oldest overwritten first.
#[derive(Debug, Clone)]
pub struct Kept<T: Copy, const N: usize> {
    slots: [Option<T>; N],
    pushed: usize,
}

impl<T: Copy, const N: usize> Default for Kept<T, N> {
    fn default() -> Self {
        Self {
            slots: [None; N],
            pushed: 0,
        }
    }
}

impl<T: Copy, const N: usize> Kept<T, N> {
    /// Keeps `record`, overwriting the oldest once `N` are kept. Allocation-free.
    pub fn push(&mut self, record: T) {
        if let Some(slot) = self.slots.get_mut(self.pushed % N.max(1)) {
            *slot = Some(record);
        }
        self.pushed += 1;
    }

    /// The kept records, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &T> {
        let start = self.pushed % N.max(1);
        let (new, old) = self.slots.split_at(start.min(N));
        old.iter().chain(new).flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::Kept;

    #[test]
    fn keeps_the_last_n_oldest_first() {
        let mut k: Kept<u32, 3> = Kept::default();
        assert_eq!(k.iter().count(), 0);
        k.push(1);
        k.push(2);
        assert_eq!(k.iter().copied().collect::<Vec<_>>(), [1, 2]);
        for x in 3..=5 {
            k.push(x);
        }
        assert_eq!(k.iter().copied().collect::<Vec<_>>(), [3, 4, 5]);
    }
}
