//! Writing one lane of a batch value from another: how a lane is refilled with a new
//! configuration (its parameters and discrete state) while the other lanes go on.
//!
//! [`LaneSplice::splice`] copies lane `l` of `from` into `self`. It is defined for the lane
//! values (`f64` and [`Lanes`], `bool` and [`LaneMask`]), for arrays of them, for per-lane
//! vectors (element `l` is lane `l`) and, through [`lane_splice!`](crate::lane_splice), for a
//! model's structs field by field (the fields a lockstep shares, such as a switching function,
//! are left out of the list: they are equal in every lane).

use super::lanes::{LaneMask, Lanes};

/// A value with a part per lane.
pub trait LaneSplice {
    /// Lane `l` of `from` into `self`; the other lanes untouched.
    fn splice(&mut self, l: usize, from: &Self);
}

impl LaneSplice for f64 {
    #[inline(always)]
    fn splice(&mut self, _: usize, from: &Self) {
        *self = *from;
    }
}

impl LaneSplice for bool {
    #[inline(always)]
    fn splice(&mut self, _: usize, from: &Self) {
        *self = *from;
    }
}

impl<const N: usize> LaneSplice for Lanes<N> {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        self.0[l] = from.0[l];
    }
}

impl<const N: usize> LaneSplice for LaneMask<N> {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        self.0[l] = from.0[l];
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

/// A per-lane vector: element `l` is lane `l`'s.
impl<T: Clone> LaneSplice for Vec<T> {
    #[inline(always)]
    fn splice(&mut self, l: usize, from: &Self) {
        self[l] = from[l].clone();
    }
}

/// [`LaneSplice`] for a struct generic over `F: Real`, field by field: the listed fields are
/// per lane (each a [`LaneSplice`]), the others shared by the lockstep.
///
/// ```ignore
/// lane_splice!(Torques { cylinder, winch, gantry });
/// ```
#[macro_export]
macro_rules! lane_splice {
    ($ty:ident<$lt:lifetime> { $($field:ident),* $(,)? }) => {
        impl<F: $crate::core::Real> $crate::core::LaneSplice for $ty<$lt, F> {
            #[inline(always)]
            fn splice(&mut self, l: usize, from: &Self) {
                $( $crate::core::LaneSplice::splice(&mut self.$field, l, &from.$field); )*
            }
        }
    };
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl<F: $crate::core::Real> $crate::core::LaneSplice for $ty<F> {
            #[inline(always)]
            fn splice(&mut self, l: usize, from: &Self) {
                $( $crate::core::LaneSplice::splice(&mut self.$field, l, &from.$field); )*
            }
        }
    };
}
