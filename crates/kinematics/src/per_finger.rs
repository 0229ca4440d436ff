//! One value for each finger, indexed by [`Finger`]: the crate's one way of naming the two
//! fingers, instead of 0-based indices.

use rollgrasp_geometry::Finger;
use std::ops::{Index, IndexMut};

/// A value for the first finger and one for the second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PerFinger<T> {
    /// Finger 1's (`u`, `s`, `omega`).
    pub first: T,
    /// Finger 2's (`u_bar`, `s_bar`, `omega_bar`).
    pub second: T,
}

impl<T> PerFinger<T> {
    /// The values of `value` for the first finger, then the second.
    #[inline]
    pub fn from_fn(mut value: impl FnMut(Finger) -> T) -> PerFinger<T> {
        let first = value(Finger::First);
        let second = value(Finger::Second);
        PerFinger { first, second }
    }

    /// Both values as an array, the first finger's first (the order of [`Finger::BOTH`]).
    #[inline]
    pub fn into_array(self) -> [T; 2] {
        [self.first, self.second]
    }
}

impl<T> Index<Finger> for PerFinger<T> {
    type Output = T;

    #[inline]
    fn index(&self, finger: Finger) -> &T {
        match finger {
            Finger::First => &self.first,
            Finger::Second => &self.second,
        }
    }
}

impl<T> IndexMut<Finger> for PerFinger<T> {
    #[inline]
    fn index_mut(&mut self, finger: Finger) -> &mut T {
        match finger {
            Finger::First => &mut self.first,
            Finger::Second => &mut self.second,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexing_follows_the_finger() {
        let mut pair = PerFinger::from_fn(|f| f.number());
        assert_eq!(pair[Finger::First], 1);
        assert_eq!(pair[Finger::Second], 2);
        pair[Finger::Second] = 7;
        assert_eq!(pair.into_array(), [1, 7]);
    }
}
