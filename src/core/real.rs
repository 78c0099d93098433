//! The lane traits the models are written over: [`Real`], a floating-point value per lane
//! (`f64`: one configuration, the scalar run; [`Lanes<N>`]: N configurations in lockstep),
//! and [`Mask`], its per-lane boolean (`bool`; [`LaneMask<N>`]).
//!
//! Every operation acts on each lane alone and is the `f64` operation's bits: exp and
//! sin_cos are one code for both ([`super::exp`], [`super::sincos`]: glibc's algorithms,
//! evaluated in the lanes, hence [`Real::exp_glibc`] and [`Real::sin_cos_glibc`]), min and max
//! fix the sign of a zero tie ([`Real::min_num`], [`Real::max_num`]), and sin, cos and atan2
//! alone are the same libm call made once per lane ([`Real::map`]).
//!
//! Branches become selects: both sides are computed and [`Real::select`] keeps one per lane;
//! a side that no lane needs is skipped by a [`Mask::any`] or [`Mask::all`] test. Discrete
//! per-lane events (an e-stop, the end of a gait cycle, divergence) are found with a
//! [`Real::Mask`] and handled lane by lane; masks combine with `&`, `|` and `!`.

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

use super::lanes::{LaneMask, Lanes};
use super::splice::{Gather, Keep, LaneSplice};

/// A per-lane boolean: `bool` for one lane, [`LaneMask<N>`] for a batch; combined lane-wise
/// with `&`, `|` and `!`.
pub trait Mask:
    Copy
    + Debug
    + Send
    + Sync
    + 'static
    + LaneSplice
    + Gather<One = bool>
    + Keep<Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
{
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `b`.
    fn splat(b: bool) -> Self;
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        let mut m = Self::splat(false);
        for i in 0..Self::LANES {
            m.set_lane(i, f(i));
        }
        m
    }
    /// Lane `i`.
    fn lane(self, i: usize) -> bool;
    /// Set lane `i`.
    fn set_lane(&mut self, i: usize, b: bool);
    /// Is any lane set?
    fn any(self) -> bool;
    /// Are all lanes set?
    fn all(self) -> bool;
}

impl Mask for bool {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, b: bool) {
        *self = b;
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

impl<const N: usize> Mask for LaneMask<N> {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(b: bool) -> Self {
        LaneMask::splat(b)
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self {
        LaneMask::from_fn(f)
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        LaneMask::lane(self, i)
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, b: bool) {
        LaneMask::set_lane(self, i, b)
    }
    #[inline(always)]
    fn any(self) -> bool {
        LaneMask::any(self)
    }
    #[inline(always)]
    fn all(self) -> bool {
        LaneMask::all(self)
    }
}

/// A floating-point value per lane; `f64` is the one-lane case. Every method is the `f64`
/// method of the same name applied to each lane (same bits), but where its name says which
/// variant it is: [`Real::max_num`], [`Real::min_num`] (the zero's sign of a tie fixed),
/// [`Real::exp_glibc`], [`Real::sin_cos_glibc`] (glibc's algorithms, the same bits on every
/// CPU), so that an `f64` method of the same name is never taken for the lane one.
pub trait Real:
    Copy
    + LaneSplice
    + Gather<One = f64>
    + Keep<<Self as Real>::Mask>
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// Number of lanes.
    const LANES: usize;
    /// The per-lane boolean of comparisons.
    type Mask: Mask;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane `i` from `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> f64;
    /// Set lane `i`.
    fn set_lane(&mut self, i: usize, v: f64);

    /// `f` applied to each lane: the elementary functions (one libm call per lane).
    #[inline(always)]
    fn map(self, mut f: impl FnMut(f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.lane(i)))
    }
    /// `f(self, o)` per lane (atan2, powf).
    #[inline(always)]
    fn map2(self, o: Self, mut f: impl FnMut(f64, f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.lane(i), o.lane(i)))
    }

    /// `a` where `m` is set, `b` elsewhere: the lane-wise `if m { a } else { b }`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lane-wise `<`.
    fn lt(self, o: Self) -> Self::Mask;
    /// Lane-wise `<=`.
    fn le(self, o: Self) -> Self::Mask;
    /// Lane-wise `>`.
    #[inline(always)]
    fn gt(self, o: Self) -> Self::Mask {
        o.lt(self)
    }
    /// Lane-wise `>=`.
    #[inline(always)]
    fn ge(self, o: Self) -> Self::Mask {
        o.le(self)
    }
    /// Lane-wise `==`.
    fn eq_lanes(self, o: Self) -> Self::Mask;
    /// Lane-wise [`f64::is_finite`].
    fn is_finite(self) -> Self::Mask;
    /// Lane-wise [`f64::is_nan`].
    fn is_nan(self) -> Self::Mask;

    /// [`f64::sqrt`] (correctly rounded in SIMD too).
    fn sqrt(self) -> Self;
    /// [`f64::abs`].
    fn abs(self) -> Self;
    /// The larger number: NaN-ignoring (the other value where one is NaN, IEEE's maxNum, as
    /// [`f64::max`]), and `self` where the two compare equal: for +0 and −0 `f64::max` leaves
    /// the zero's sign open (x86-64 code returns `self`, LLVM's constant folding may not), so
    /// it is fixed here ([`max_f64`]).
    fn max_num(self, o: Self) -> Self;
    /// The smaller number: NaN-ignoring (as [`f64::min`]), `self` where the two compare equal
    /// ([`min_f64`]).
    fn min_num(self, o: Self) -> Self;
    /// [`f64::clamp`] (NaN stays NaN).
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// [`f64::signum`].
    fn signum(self) -> Self;
    /// [`f64::floor`].
    fn floor(self) -> Self;
    /// e^x by glibc's algorithm: [`super::exp::exp`] per lane (glibc's bits on an FMA CPU, the
    /// same bits on every CPU, where [`f64::exp`] is the platform's); `Lanes` evaluate it in
    /// SIMD ([`super::exp::exp_lanes`]).
    #[inline(always)]
    fn exp_glibc(self) -> Self {
        self.map(super::exp::exp)
    }
    /// [`f64::sin`], one libm call per lane.
    #[inline(always)]
    fn sin(self) -> Self {
        self.map(f64::sin)
    }
    /// [`f64::cos`], one libm call per lane.
    #[inline(always)]
    fn cos(self) -> Self {
        self.map(f64::cos)
    }
    /// (sin, cos) by glibc's algorithm: [`super::sincos::sin_cos`] per lane (glibc's `sincos`
    /// bits on an FMA CPU, the same bits on every CPU, where [`f64::sin_cos`] is the
    /// platform's); `Lanes` evaluate it in SIMD ([`super::sincos::sin_cos_lanes`]).
    #[inline(always)]
    fn sin_cos_glibc(self) -> (Self, Self) {
        let mut c = self;
        let s = Self::from_fn(|i| {
            let (s, ci) = super::sincos::sin_cos(self.lane(i));
            c.set_lane(i, ci);
            s
        });
        (s, c)
    }
    /// [`f64::atan2`], one libm call per lane.
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        self.map2(x, f64::atan2)
    }
}

impl Real for f64 {
    const LANES: usize = 1;
    type Mask = bool;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn map(self, mut f: impl FnMut(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn eq_lanes(self, o: Self) -> bool {
        self == o
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max_num(self, o: Self) -> Self {
        max_f64(self, o)
    }
    #[inline(always)]
    fn min_num(self, o: Self) -> Self {
        min_f64(self, o)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn signum(self) -> Self {
        f64::signum(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn sin_cos_glibc(self) -> (Self, Self) {
        super::sincos::sin_cos(self)
    }
}

/// Lane-wise unary method of `f64`.
macro_rules! lane_unary {
    ($($f:ident),*) => {$(
        #[inline(always)]
        fn $f(mut self) -> Self {
            for i in 0..N {
                self.0[i] = f64::$f(self.0[i]);
            }
            self
        }
    )*};
}

/// Lane-wise binary method of `f64`.
macro_rules! lane_binary {
    ($($f:ident $g:ident),*) => {$(
        #[inline(always)]
        fn $f(mut self, o: Self) -> Self {
            for i in 0..N {
                self.0[i] = $g(self.0[i], o.0[i]);
            }
            self
        }
    )*};
}

/// The larger of `x` and `o`, the other if one is NaN, and `x` if they compare equal (so +0 and
/// −0 give `x`, as x86-64's `f64::max` does at run time): [`f64::max`]'s value with its
/// signed-zero tie fixed, a comparison and a select in scalar and SIMD code alike.
#[inline(always)]
pub fn max_f64(x: f64, o: f64) -> f64 {
    if o > x || x.is_nan() {
        o
    } else {
        x
    }
}

/// The smaller of `x` and `o`, the other if one is NaN, and `x` if they compare equal:
/// [`f64::min`]'s value with its signed-zero tie fixed.
#[inline(always)]
pub fn min_f64(x: f64, o: f64) -> f64 {
    if o < x || x.is_nan() {
        o
    } else {
        x
    }
}

impl<const N: usize> Real for Lanes<N> {
    const LANES: usize = N;
    type Mask = LaneMask<N>;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes::splat(v)
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Lanes(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn select(m: LaneMask<N>, a: Self, b: Self) -> Self {
        Lanes::select(m, a, b)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<N> {
        Lanes::lt(self, o)
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<N> {
        Lanes::le(self, o)
    }
    #[inline(always)]
    fn eq_lanes(self, o: Self) -> LaneMask<N> {
        Lanes::eq_lanes(self, o)
    }
    #[inline(always)]
    fn is_finite(self) -> LaneMask<N> {
        Lanes::is_finite(self)
    }
    #[inline(always)]
    fn is_nan(self) -> LaneMask<N> {
        Lanes::is_nan(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes::abs(self)
    }
    lane_unary!(sqrt, signum, floor);
    lane_binary!(max_num max_f64, min_num min_f64);
    #[inline(always)]
    fn exp_glibc(self) -> Self {
        Lanes(super::exp::exp_lanes(self.0))
    }
    #[inline(always)]
    fn sin_cos_glibc(self) -> (Self, Self) {
        let (s, c) = super::sincos::sin_cos_lanes(self.0);
        (Lanes(s), Lanes(c))
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        // `f64::clamp`'s steps (below lo → lo, then above hi → hi; NaN stays) without its
        // lo ≤ hi assertion, whose branch per lane would keep the lanes out of one register.
        let x = Self::select(self.lt(lo), lo, self);
        Self::select(x.gt(hi), hi, x)
    }
}

#[cfg(test)]
mod tests;
