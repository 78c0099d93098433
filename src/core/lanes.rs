//! The lane values: [`Lanes<N>`], N configurations' `f64`s in lockstep, and [`LaneMask<N>`], N
//! per-lane booleans. They import nothing of the rest of the core: the elementary functions
//! ([`super::exp`], [`super::sincos`]) compute on them directly, and the [`super::real`] traits
//! that the models are written over are implemented for them.
//!
//! An operation on `Lanes<N>` is *defined* as the `f64` operation on each lane (a loop over
//! `[f64; N]` that the compiler turns into SIMD instructions), so a lane's bits equal the scalar
//! run's by construction: IEEE add, sub, mul, div and the fused multiply-add are correctly
//! rounded in SIMD as in scalar code, and Rust never contracts a·b + c into a fused
//! multiply-add unasked.

use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// N per-lane booleans, each lane all ones (true) or all zeros (false) like a SIMD comparison's
/// result: a comparison, a select and `any` then compile to one vector instruction each
/// (`vcmppd`, a bitwise blend, `vmovmskpd`), where per-lane `bool` bytes would be packed and
/// unpacked around every use. The lanes are private so that the invariant holds: a mask is
/// made by [`LaneMask::splat`], [`LaneMask::from_fn`], a comparison of [`Lanes`] or the
/// operators `&`, `|`, `!` of masks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct LaneMask<const N: usize>([u64; N]);

/// A lane of a [`LaneMask`].
#[inline(always)]
const fn lane_bits(b: bool) -> u64 {
    if b {
        u64::MAX
    } else {
        0
    }
}

impl<const N: usize> LaneMask<N> {
    /// Every lane `b`.
    #[inline(always)]
    pub const fn splat(b: bool) -> Self {
        LaneMask([lane_bits(b); N])
    }
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        LaneMask(std::array::from_fn(|i| lane_bits(f(i))))
    }
    /// Lane `i`.
    #[inline(always)]
    pub fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
    /// Set lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, b: bool) {
        self.0[i] = lane_bits(b);
    }
    /// Is any lane set?
    #[inline(always)]
    pub fn any(self) -> bool {
        let mut m = 0;
        for i in 0..N {
            m |= self.0[i];
        }
        m != 0
    }
    /// Are all lanes set?
    #[inline(always)]
    pub fn all(self) -> bool {
        let mut m = u64::MAX;
        for i in 0..N {
            m &= self.0[i];
        }
        m != 0
    }
}

impl<const N: usize> BitAnd for LaneMask<N> {
    type Output = Self;
    /// Lane-wise and.
    #[inline(always)]
    fn bitand(mut self, o: Self) -> Self {
        for i in 0..N {
            self.0[i] &= o.0[i];
        }
        self
    }
}

impl<const N: usize> BitOr for LaneMask<N> {
    type Output = Self;
    /// Lane-wise or.
    #[inline(always)]
    fn bitor(mut self, o: Self) -> Self {
        for i in 0..N {
            self.0[i] |= o.0[i];
        }
        self
    }
}

impl<const N: usize> Not for LaneMask<N> {
    type Output = Self;
    /// Lane-wise not.
    #[inline(always)]
    fn not(mut self) -> Self {
        for i in 0..N {
            self.0[i] = !self.0[i];
        }
        self
    }
}

/// N configurations' values, one per lane; every operation is the `f64` one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct Lanes<const N: usize>(pub [f64; N]);

macro_rules! lane_binop {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            #[allow(clippy::assign_op_pattern)]
            fn $f(mut self, o: Self) -> Self {
                for i in 0..N {
                    self.0[i] = self.0[i] $op o.0[i];
                }
                self
            }
        }
        impl<const N: usize> $tr<f64> for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            #[allow(clippy::assign_op_pattern)]
            fn $f(mut self, o: f64) -> Self {
                for i in 0..N {
                    self.0[i] = self.0[i] $op o;
                }
                self
            }
        }
        impl<const N: usize> $tra for Lanes<N> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

lane_binop!(Add, add, AddAssign, add_assign, +);
lane_binop!(Sub, sub, SubAssign, sub_assign, -);
lane_binop!(Mul, mul, MulAssign, mul_assign, *);
lane_binop!(Div, div, DivAssign, div_assign, /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        for i in 0..N {
            self.0[i] = -self.0[i];
        }
        self
    }
}

/// Lane-wise comparison.
macro_rules! lane_cmp {
    ($($(#[$doc:meta])* $f:ident $op:tt),*) => {$(
        $(#[$doc])*
        #[inline(always)]
        pub fn $f(self, o: Self) -> LaneMask<N> {
            let mut m = [0; N];
            for i in 0..N {
                m[i] = lane_bits(self.0[i] $op o.0[i]);
            }
            LaneMask(m)
        }
    )*};
}

impl<const N: usize> Lanes<N> {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Lanes([v; N])
    }
    /// `a` where `m` is set, `b` elsewhere: a bitwise blend, each lane a's or b's bits whole.
    #[inline(always)]
    pub fn select(m: LaneMask<N>, mut a: Self, b: Self) -> Self {
        for i in 0..N {
            a.0[i] = f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]));
        }
        a
    }
    lane_cmp!(
        /// Lane-wise `<`.
        lt <,
        /// Lane-wise `<=`.
        le <=,
        /// Lane-wise `==`.
        eq_lanes ==
    );
    /// Lane-wise [`f64::is_finite`].
    #[inline(always)]
    pub fn is_finite(self) -> LaneMask<N> {
        // finite ⇔ |x| < ∞ (false for NaN)
        LaneMask(std::array::from_fn(|i| {
            lane_bits(self.0[i].abs() < f64::INFINITY)
        }))
    }
    /// Lane-wise [`f64::is_nan`].
    #[inline(always)]
    pub fn is_nan(self) -> LaneMask<N> {
        LaneMask(std::array::from_fn(|i| lane_bits(self.0[i].is_nan())))
    }
    /// |self| per lane ([`f64::abs`]).
    #[inline(always)]
    pub fn abs(mut self) -> Self {
        for i in 0..N {
            self.0[i] = self.0[i].abs();
        }
        self
    }
    /// self · b + c per lane, one rounding ([`f64::mul_add`]).
    #[inline(always)]
    pub fn mul_add(mut self, b: Self, c: Self) -> Self {
        for i in 0..N {
            self.0[i] = self.0[i].mul_add(b.0[i], c.0[i]);
        }
        self
    }
    /// |self| with the sign of `sign` per lane ([`f64::copysign`]).
    #[inline(always)]
    pub fn copysign(mut self, sign: Self) -> Self {
        for i in 0..N {
            self.0[i] = self.0[i].copysign(sign.0[i]);
        }
        self
    }
}
