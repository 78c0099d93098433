//! A lane of a batch value, read, written or kept: how a batch is built from one-lane values
//! ([`Gather`]), how a lane is refilled with a new configuration (its parameters and discrete
//! state) while the other lanes go on ([`LaneSplice`]), and how the lanes outside a mask keep
//! their old state ([`Keep`]).
//!
//! They are defined for the lane values (`f64` and [`Lanes`], `bool` and [`LaneMask`]), for
//! arrays of them and, through [`lane_fields!`](crate::lane_fields), for a model's structs
//! field by field (the fields a lockstep shares, such as a switching function, are left out of
//! the per-lane lists: they are equal in every lane). [`LaneSplice`] is also defined for
//! per-lane vectors (element `l` is lane `l`).

use super::lanes::{LaneMask, Lanes};

/// A value with a part per lane.
pub trait LaneSplice {
    /// Lane `l` of `from` into `self`; the other lanes untouched.
    fn splice(&mut self, l: usize, from: &Self);
}

/// A batch value built from one-lane values.
pub trait Gather {
    /// The one-lane value (`f64` for a lane type, `S<f64>` for a model's struct `S<F>`).
    type One;
    /// Lane `i` is `lane(i)` (the shared parts lane 0's).
    fn gather(lane: impl Fn(usize) -> Self::One) -> Self;
}

/// A batch value whose lanes outside a mask `M` can keep an old value.
pub trait Keep<M> {
    /// `old` in the lanes not in `m`, `self` in the others.
    fn keep(&mut self, m: M, old: &Self);
}

impl LaneSplice for f64 {
    #[inline(always)]
    fn splice(&mut self, _: usize, from: &Self) {
        *self = *from;
    }
}

impl Gather for f64 {
    type One = f64;
    #[inline(always)]
    fn gather(lane: impl Fn(usize) -> f64) -> Self {
        lane(0)
    }
}

impl Keep<bool> for f64 {
    #[inline(always)]
    fn keep(&mut self, m: bool, old: &Self) {
        *self = if m { *self } else { *old };
    }
}

impl LaneSplice for bool {
    #[inline(always)]
    fn splice(&mut self, _: usize, from: &Self) {
        *self = *from;
    }
}

impl Gather for bool {
    type One = bool;
    #[inline(always)]
    fn gather(lane: impl Fn(usize) -> bool) -> Self {
        lane(0)
    }
}

impl Keep<bool> for bool {
    #[inline(always)]
    fn keep(&mut self, m: bool, old: &Self) {
        *self = (m & *self) | (!m & *old);
    }
}

impl<const N: usize> LaneSplice for Lanes<N> {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        self.0[l] = from.0[l];
    }
}

impl<const N: usize> Gather for Lanes<N> {
    type One = f64;
    #[inline(always)]
    fn gather(lane: impl Fn(usize) -> f64) -> Self {
        Lanes(std::array::from_fn(lane))
    }
}

impl<const N: usize> Keep<LaneMask<N>> for Lanes<N> {
    #[inline(always)]
    fn keep(&mut self, m: LaneMask<N>, old: &Self) {
        *self = Lanes::select(m, *self, *old);
    }
}

impl<const N: usize> LaneSplice for LaneMask<N> {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        self.set_lane(l, from.lane(l));
    }
}

impl<const N: usize> Gather for LaneMask<N> {
    type One = bool;
    #[inline(always)]
    fn gather(lane: impl Fn(usize) -> bool) -> Self {
        LaneMask::from_fn(lane)
    }
}

impl<const N: usize> Keep<LaneMask<N>> for LaneMask<N> {
    #[inline(always)]
    fn keep(&mut self, m: LaneMask<N>, old: &Self) {
        *self = (m & *self) | (!m & *old);
    }
}

impl<T: LaneSplice, const K: usize> LaneSplice for [T; K] {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        for (a, b) in self.iter_mut().zip(from) {
            a.splice(l, b);
        }
    }
}

impl<T: Gather<One: Copy>, const K: usize> Gather for [T; K] {
    type One = [T::One; K];
    #[inline(always)]
    fn gather(lane: impl Fn(usize) -> Self::One) -> Self {
        std::array::from_fn(|k| T::gather(|i| lane(i)[k]))
    }
}

impl<M: Copy, T: Keep<M>, const K: usize> Keep<M> for [T; K] {
    #[inline(always)]
    fn keep(&mut self, m: M, old: &Self) {
        for (a, b) in self.iter_mut().zip(old) {
            a.keep(m, b);
        }
    }
}

/// A per-lane vector: element `l` is lane `l`'s.
impl<T: Clone> LaneSplice for Vec<T> {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        self[l] = from[l].clone();
    }
}
