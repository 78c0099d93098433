//! Lanes: one model code for one configuration or a batch of them in lockstep.
//!
//! The models are written once over a [`Real`]: `f64` is the one-lane case (the scalar run),
//! [`Lanes<N>`] holds N independent configurations, one per lane, and every operation acts on
//! each lane alone. An operation on `Lanes<N>` is *defined* as the `f64` operation on each lane
//! (a loop over `[f64; N]` that the compiler turns into SIMD instructions), so a lane's bits
//! equal the scalar run's by construction: IEEE add, sub, mul, div, sqrt and the fused
//! multiply-add are correctly rounded in SIMD as in scalar code, Rust never contracts a·b + c
//! into a fused multiply-add unasked, exp and sin_cos are one code for both ([`super::exp`],
//! [`super::sincos`]: glibc's algorithms, evaluated in the lanes), min and max fix the sign of
//! a zero tie, and sin, cos and atan2 alone are the same libm call made once per lane
//! ([`Real::map`]).
//!
//! Branches become selects: both sides are computed and [`Real::select`] keeps one per lane;
//! a side that no lane needs is skipped by a [`Mask::any`] or [`Mask::all`] test. Discrete
//! per-lane events (an e-stop, the end of a gait cycle, divergence) are found with a
//! [`Real::Mask`] and handled lane by lane.
//!
//! The lane width is chosen at run time by [`lane_width`] (4 where the CPU has AVX2, 2 with
//! SSE2 or NEON) and the batch kernel is compiled for it by [`dispatch`]: the AVX2 instance
//! is a `#[target_feature(enable = "avx2,fma")]` function into which the models' per-step code
//! is inlined (`#[inline(always)]`), and the narrower ones enable FMA where the CPU has it (the
//! fused multiply-adds of exp and sin_cos are then one instruction, not a libm call; the bits
//! are the same either way), so the binary stays portable to any x86-64 and aarch64.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A per-lane boolean: `bool` for one lane, [`LaneMask<N>`] for a batch.
pub trait Mask: Copy + Debug + Send + Sync + 'static + super::splice::LaneSplice {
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
    /// Lane-wise and.
    fn and(self, o: Self) -> Self;
    /// Lane-wise or.
    fn or(self, o: Self) -> Self;
    /// Lane-wise not.
    fn not(self) -> Self;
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
    fn and(self, o: Self) -> Self {
        self & o
    }
    #[inline(always)]
    fn or(self, o: Self) -> Self {
        self | o
    }
    #[inline(always)]
    fn not(self) -> Self {
        !self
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

/// N per-lane booleans, each lane all ones (true) or all zeros (false) like a SIMD comparison's
/// result: a comparison, a select and `any` then compile to one vector instruction each
/// (`vcmppd`, a bitwise blend, `vmovmskpd`), where per-lane `bool` bytes would be packed and
/// unpacked around every use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct LaneMask<const N: usize>(pub [u64; N]);

/// A lane of a [`LaneMask`].
#[inline(always)]
const fn lane_bits(b: bool) -> u64 {
    if b {
        u64::MAX
    } else {
        0
    }
}

impl<const N: usize> Mask for LaneMask<N> {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(b: bool) -> Self {
        LaneMask([lane_bits(b); N])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i] != 0
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, b: bool) {
        self.0[i] = lane_bits(b);
    }
    #[inline(always)]
    fn and(mut self, o: Self) -> Self {
        for i in 0..N {
            self.0[i] &= o.0[i];
        }
        self
    }
    #[inline(always)]
    fn or(mut self, o: Self) -> Self {
        for i in 0..N {
            self.0[i] |= o.0[i];
        }
        self
    }
    #[inline(always)]
    fn not(mut self) -> Self {
        for i in 0..N {
            self.0[i] = !self.0[i];
        }
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        let mut m = 0;
        for i in 0..N {
            m |= self.0[i];
        }
        m != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        let mut m = u64::MAX;
        for i in 0..N {
            m &= self.0[i];
        }
        m != 0
    }
}

/// A floating-point value per lane; `f64` is the one-lane case. Every method is the `f64`
/// method of the same name applied to each lane (same bits).
pub trait Real:
    Copy
    + super::splice::LaneSplice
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
    /// [`f64::max`] (NaN-ignoring, as `f64::max`), `self` where the two compare equal: for +0
    /// and −0 `f64::max` leaves the zero's sign open (x86-64 code returns `self`, LLVM's
    /// constant folding may not), so it is fixed here ([`max_f64`]).
    fn max(self, o: Self) -> Self;
    /// [`f64::min`] (NaN-ignoring, as `f64::min`), `self` where the two compare equal
    /// ([`min_f64`]).
    fn min(self, o: Self) -> Self;
    /// [`f64::clamp`] (NaN stays NaN).
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// [`f64::signum`].
    fn signum(self) -> Self;
    /// [`f64::floor`].
    fn floor(self) -> Self;
    /// e^x: [`super::exp::exp`] per lane (glibc's bits on an FMA CPU, the same bits on every
    /// CPU); `Lanes` evaluate it in SIMD ([`super::exp::exp_lanes`]).
    #[inline(always)]
    fn exp(self) -> Self {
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
    /// (sin, cos): [`super::sincos::sin_cos`] per lane (glibc's `sincos` bits on an FMA CPU,
    /// the same bits on every CPU); `Lanes` evaluate it in SIMD
    /// ([`super::sincos::sin_cos_lanes`]).
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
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
    fn max(self, o: Self) -> Self {
        max_f64(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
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
    fn sin_cos(self) -> (Self, Self) {
        super::sincos::sin_cos(self)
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

/// Lane-wise comparison.
macro_rules! lane_cmp {
    ($($f:ident $op:tt),*) => {$(
        #[inline(always)]
        fn $f(self, o: Self) -> LaneMask<N> {
            let mut m = [0; N];
            for i in 0..N {
                m[i] = lane_bits(self.0[i] $op o.0[i]);
            }
            LaneMask(m)
        }
    )*};
}

impl<const N: usize> Lanes<N> {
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

impl<const N: usize> Real for Lanes<N> {
    const LANES: usize = N;
    type Mask = LaneMask<N>;

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; N])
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
    fn select(m: LaneMask<N>, mut a: Self, b: Self) -> Self {
        // A bitwise blend: each lane is a's or b's bits whole.
        for i in 0..N {
            a.0[i] = f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]));
        }
        a
    }
    lane_cmp!(lt <, le <=, eq_lanes ==);
    #[inline(always)]
    fn is_finite(self) -> LaneMask<N> {
        // finite ⇔ |x| < ∞ (false for NaN)
        LaneMask(std::array::from_fn(|i| {
            lane_bits(self.0[i].abs() < f64::INFINITY)
        }))
    }
    #[inline(always)]
    fn is_nan(self) -> LaneMask<N> {
        LaneMask(std::array::from_fn(|i| lane_bits(self.0[i].is_nan())))
    }
    lane_unary!(sqrt, abs, signum, floor);
    lane_binary!(max max_f64, min min_f64);
    #[inline(always)]
    fn exp(self) -> Self {
        Lanes(super::exp::exp_lanes(self.0))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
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

/// The widest lane count this CPU runs in SIMD registers: 4 with AVX2, 2 with SSE2 (every
/// x86-64) or NEON (every aarch64), else 1.
pub fn lane_width() -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") {
            return 4;
        }
        2
    }
    #[cfg(target_arch = "aarch64")]
    {
        2
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        1
    }
}

/// The lane counts [`dispatch`] runs: `--lanes` takes one of them.
pub const LANE_WIDTHS: [usize; 3] = [1, 2, 4];

/// The width to run `n` configurations at when up to `width` lanes are allowed: the narrowest
/// of [`LANE_WIDTHS`] that holds them, at most `width` (one configuration runs on the scalar
/// path: a 4-lane batch with one live lane costs nearly four scalar runs).
pub fn width_for(n: usize, width: usize) -> usize {
    LANE_WIDTHS
        .iter()
        .copied()
        .filter(|&w| w <= width.max(1))
        .find(|&w| w >= n)
        .unwrap_or(width.max(1))
}

/// The indices of `keyed` (index, key, kind, steps) in lockstep order: grouped by equal `key`
/// (what the lanes of a batch must share), groups in order of first appearance; within a group
/// the indices of one kind (what lets lanes share work, e.g. one scenario) and step count
/// together, these sets in order of decreasing steps (stable). A group's batches, cut in this
/// order, mix kinds and run lengths only where one set ends and the next begins, and then lanes
/// of the nearest lengths (a lane that ends first idles until the batch's longest ends).
pub fn lockstep_order<K: PartialEq, S: PartialEq>(
    keyed: impl IntoIterator<Item = (usize, K, S, usize)>,
) -> Vec<(K, Vec<usize>)> {
    type Sets<S> = Vec<(S, usize, Vec<usize>)>;
    let mut groups: Vec<(K, Sets<S>)> = Vec::new();
    for (i, key, kind, steps) in keyed {
        let p = match groups.iter().position(|(k, _)| *k == key) {
            Some(p) => p,
            None => {
                groups.push((key, Vec::new()));
                groups.len() - 1
            }
        };
        let sets = &mut groups[p].1;
        match sets.iter_mut().find(|(s, n, _)| *s == kind && *n == steps) {
            Some((_, _, v)) => v.push(i),
            None => sets.push((kind, steps, vec![i])),
        }
    }
    groups
        .into_iter()
        .map(|(key, mut sets)| {
            sets.sort_by_key(|s| std::cmp::Reverse(s.1));
            (key, sets.into_iter().flat_map(|(_, _, v)| v).collect())
        })
        .collect()
}

/// A batch computation written once over the lane type.
pub trait LaneKernel {
    /// What it returns.
    type Output;
    /// Run it with lane type `F` (`F::LANES` configurations at a time).
    fn run<F: Real>(self) -> Self::Output;
}

/// Run `kernel` at `width` lanes (1, 2 or 4; anything else runs at 1): the 4-lane instance in
/// AVX2 registers where the CPU has them, the others in the baseline instruction set; each with
/// FMA where the CPU has it (the same bits, [`super::exp`]).
pub fn dispatch<K: LaneKernel>(width: usize, kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::is_x86_feature_detected!("fma");
        let avx2 = std::is_x86_feature_detected!("avx2");
        // SAFETY: each instance runs only where the CPU has its features, checked just above.
        unsafe {
            match width {
                4 if avx2 && fma => return run_avx2_fma(kernel),
                4 if avx2 => return run_avx2(kernel),
                2 if fma => return run_fma::<K, Lanes<2>>(kernel),
                1 if fma => return run_fma::<K, f64>(kernel),
                _ => {}
            }
        }
    }
    match width {
        4 => kernel.run::<Lanes<4>>(),
        2 => kernel.run::<Lanes<2>>(),
        _ => kernel.run::<f64>(),
    }
}

/// The 4-lane instance compiled for AVX2 and FMA: what the kernel inlines runs in 256-bit
/// registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2_fma<K: LaneKernel>(kernel: K) -> K::Output {
    kernel.run::<Lanes<4>>()
}

/// The 4-lane instance compiled for AVX2 (a CPU without FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2<K: LaneKernel>(kernel: K) -> K::Output {
    kernel.run::<Lanes<4>>()
}

/// An instance compiled with FMA: the fused multiply-adds inline.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn run_fma<K: LaneKernel, F: Real>(kernel: K) -> K::Output {
    kernel.run::<F>()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane of every operation is the f64 operation's bits, NaN and signed zeros included.
    #[test]
    fn lanes_are_the_scalar_operations_bit_for_bit() {
        let xs = [
            0.0,
            -0.0,
            1.5,
            -2.25,
            1e-300,
            -7e300,
            f64::NAN,
            f64::INFINITY,
            3.0f64.sqrt(),
            -0.1,
            60.0,
            1.0 / 3.0,
        ];
        let bits = |v: f64| v.to_bits();
        for &a in &xs {
            for &b in &xs {
                let la = Lanes::<4>([a, b, a, b]);
                let lb = Lanes::<4>([b, a, a, b]);
                let (sa, sb) = ([a, b, a, b], [b, a, a, b]);
                for i in 0..4 {
                    let (x, y) = (sa[i], sb[i]);
                    assert_eq!(bits((la + lb).0[i]), bits(x + y));
                    assert_eq!(bits((la - lb).0[i]), bits(x - y));
                    assert_eq!(bits((la * lb).0[i]), bits(x * y));
                    assert_eq!(bits((la / lb).0[i]), bits(x / y));
                    assert_eq!(bits(Real::max(la, lb).0[i]), bits(Real::max(x, y)));
                    assert_eq!(bits(Real::min(la, lb).0[i]), bits(Real::min(x, y)));
                    if x != y || x.is_nan() || y.is_nan() {
                        // f64::max's value (its only freedom is the zero's sign in a tie)
                        assert_eq!(bits(Real::max(x, y)), bits(x.max(y)));
                        assert_eq!(bits(Real::min(x, y)), bits(x.min(y)));
                    } else {
                        assert_eq!(bits(Real::max(x, y)), bits(x));
                        assert_eq!(bits(Real::min(x, y)), bits(x));
                    }
                    assert_eq!(bits(Real::sqrt(la).0[i]), bits(x.sqrt()));
                    assert_eq!(bits(Real::exp(la).0[i]), bits(super::super::exp::exp(x)));
                    assert_eq!(bits(Real::atan2(la, lb).0[i]), bits(x.atan2(y)));
                    let (ls, lc) = Real::sin_cos(la);
                    let (s, c) = super::super::sincos::sin_cos(x);
                    assert_eq!((bits(ls.0[i]), bits(lc.0[i])), (bits(s), bits(c)));
                    assert_eq!(bits(Real::signum(la).0[i]), bits(x.signum()));
                    assert_eq!(la.lt(lb).lane(i), x < y);
                    assert_eq!(la.ge(lb).lane(i), x >= y);
                    assert_eq!(la.is_finite().lane(i), x.is_finite());
                    assert_eq!(la.is_nan().lane(i), x.is_nan());
                    let sel = Lanes::select(la.lt(lb), la, lb);
                    assert_eq!(bits(sel.0[i]), bits(if x < y { x } else { y }));
                }
            }
        }
    }

    /// What [`Elementwise`] computes of each value.
    #[derive(Clone, Copy)]
    enum Op {
        /// √(x² + x).
        SumOfSquares,
        /// e^x.
        Exp,
    }

    /// `op` of every value, `F::LANES` at a time (a short last chunk padded with zeros).
    struct Elementwise(Op, Vec<f64>);
    impl LaneKernel for Elementwise {
        type Output = Vec<f64>;
        fn run<F: Real>(self) -> Vec<f64> {
            let mut out = Vec::new();
            for chunk in self.1.chunks(F::LANES) {
                let x = F::from_fn(|i| chunk.get(i).copied().unwrap_or(0.0));
                let y = match self.0 {
                    Op::SumOfSquares => (x * x + x).sqrt(),
                    Op::Exp => x.exp(),
                };
                out.extend((0..chunk.len()).map(|i| y.lane(i)));
            }
            out
        }
    }

    #[test]
    fn a_short_batch_runs_at_the_narrowest_width_that_holds_it() {
        assert_eq!(width_for(1, 4), 1);
        assert_eq!(width_for(2, 4), 2);
        assert_eq!(width_for(3, 4), 4);
        assert_eq!(width_for(9, 4), 4);
        assert_eq!(width_for(3, 2), 2);
        assert_eq!(width_for(5, 1), 1);
    }

    /// exp gives the same bits in every instance [`dispatch`] runs (with FMA instructions or
    /// without, in SIMD or scalar), equal to [`super::super::exp::exp`] outside any kernel.
    #[test]
    fn exp_has_the_same_bits_at_every_width() {
        let xs: Vec<f64> = (0..20_001)
            .map(|i| -60.0 + i as f64 * 0.003 + 1e-7 * ((i * 7919) % 1000) as f64)
            .chain([0.0, -0.0, 1e-20, 600.0, -800.0, f64::NAN, f64::INFINITY])
            .collect();
        let one: Vec<u64> = xs
            .iter()
            .map(|&x| super::super::exp::exp(x).to_bits())
            .collect();
        for w in LANE_WIDTHS {
            let got: Vec<u64> = dispatch(w, Elementwise(Op::Exp, xs.clone()))
                .into_iter()
                .map(f64::to_bits)
                .collect();
            assert!(got == one, "width {w}");
        }
    }

    /// Every width gives the one-lane results.
    #[test]
    fn dispatch_at_every_width_gives_the_one_lane_bits() {
        let xs: Vec<f64> = (0..13).map(|i| i as f64 * 0.37).collect();
        let one = dispatch(1, Elementwise(Op::SumOfSquares, xs.clone()));
        for w in LANE_WIDTHS {
            assert_eq!(
                dispatch(w, Elementwise(Op::SumOfSquares, xs.clone())),
                one,
                "width {w}"
            );
        }
        assert!(LANE_WIDTHS.contains(&lane_width()));
    }

    /// Grouped by key in order of first appearance; within a group the sets of one kind and
    /// length kept together, longest first, ties in order of first appearance.
    #[test]
    fn lockstep_order_keeps_kinds_together_longest_first() {
        let keyed = [
            (0, 'a', "walk", 100),
            (1, 'a', "squat", 60),
            (2, 'b', "walk", 100),
            (3, 'a', "walk", 100),
            (4, 'a', "squat", 60),
            (5, 'a', "step", 100),
            (6, 'a', "walk", 80),
            (7, 'b', "walk", 100),
        ];
        let got = lockstep_order(keyed);
        assert_eq!(got, vec![('a', vec![0, 3, 5, 6, 1, 4]), ('b', vec![2, 7])]);
    }
}
