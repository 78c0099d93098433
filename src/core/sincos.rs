//! sin and cos in lane arithmetic: glibc's `sincos` (IBM's Accurate Mathematical Library as
//! glibc ≥ 2.28 has it) written out so that a batch evaluates it in SIMD lanes and the one-lane
//! run calls the same code.
//!
//! The argument is reduced to a + da (a double-double) near zero and a quadrant:
//!
//! - |x| < 0.855469: a = x, da = 0;
//! - |x| < 2.426265: a + da = π/2 − |x| (π/2 as hp0 + hp1), and sin, cos swap;
//! - |x| < 105414350: x = n·π/2 + a + da with n = round(x·2/π) (π/2 in four parts, the last
//!   two giving da), and the quadrant n mod 4 swaps and negates.
//!
//! sin(a + da) and cos(a + da) then come from a 110-entry table of sin and cos at the multiples
//! of 1/128 nearest |a| (each as a value and a correction) and short polynomials in the
//! remainder X: sin(c + X) = sin c + [cos c · sin X + (sin c's correction + ...)], the same for
//! cos; a |a| < 0.126 takes sin's Taylor polynomial of degree 11 instead.
//!
//! The constants and the table are glibc's (`__sincostab`) bit for bit, and the fused
//! multiply-adds sit where glibc's x86-64 FMA build (`__sincos_fma`, the one its resolver picks
//! on a CPU with FMA and AVX2) puts them, so [`sin_cos`] returns glibc's bits on such a CPU
//! (the unit test compares them); `f64::mul_add` is correctly rounded on every platform, so the
//! bits are the same on every CPU. |x| < 2^-27 gives (x, 1) as glibc does; |x| ≥ 105414350, ±∞
//! and NaN are handed to the platform's `sin_cos` (no model here reaches them).

use super::lanes::{LaneMask, Lanes};
use super::sincos_table::TABLE;

/// π/2, high part.
const HP0: f64 = f64::from_bits(0x3ff921fb54442d18);
/// π/2 − HP0.
const HP1: f64 = f64::from_bits(0x3c91a62633145c07);
/// 1.5·2^45: adding it rounds |a| to a multiple of 1/128 held in the low mantissa bits.
const BIG: f64 = f64::from_bits(0x42c8000000000000);
/// sin X ≈ X + X³ (SN3 + X² SN5) for |X| ≤ 1/256.
const SN3: f64 = f64::from_bits(0xbfc5555555555515);
const SN5: f64 = f64::from_bits(0x3f811110e829872f);
/// 1 − cos X ≈ X² (CS2 + X² (CS4 + X² CS6)).
const CS2: f64 = f64::from_bits(0x3fe0000000000000);
const CS4: f64 = f64::from_bits(0xbfa5555555555535);
const CS6: f64 = f64::from_bits(0x3f56c16bedd9e239);
/// Below it sin takes the Taylor polynomial.
const TAYLOR_BOUND: f64 = f64::from_bits(0x3fc020c49ba5e354);
/// The Taylor polynomial's coefficients: sin a ≈ a + a³ (S1 + a² (S2 + … + a² S5)).
const S1: f64 = f64::from_bits(0xbfc5555555555555);
const S2: f64 = f64::from_bits(0x3f81111111110ece);
const S3: f64 = f64::from_bits(0xbf2a01a019db08b8);
const S4: f64 = f64::from_bits(0x3ec71de27b9a7ed9);
const S5: f64 = f64::from_bits(0xbe5addffc2fcdf59);
/// 2/π.
const HPINV: f64 = f64::from_bits(0x3fe45f306dc9c883);
/// 1.5·2^52: adding it rounds x·2/π to an integer held in the low mantissa bits.
const TOINT: f64 = f64::from_bits(0x4338000000000000);
/// π/2 in four parts, MP1 + MP2 + PP3 + PP4 (the first three with trailing zero bits).
const MP1: f64 = f64::from_bits(0x3ff921fb58000000);
const MP2: f64 = f64::from_bits(0xbe4dde973c000000);
const PP3: f64 = f64::from_bits(0xbc8cb3b398000000);
const PP4: f64 = f64::from_bits(0xbacd747f23e32ed7);
/// High words of |x| bounding the cases: 2^-27, 0.855469, 2.426265 and 105414350.
const K_TINY: u64 = 0x3e400000;
const K_SMALL: u64 = 0x3feb6000;
const K_MEDIUM: u64 = 0x400368fd;
const K_LARGE: u64 = 0x419921fb;

/// The high word of |x|.
#[inline(always)]
fn high_word(x: f64) -> u64 {
    (x.to_bits() >> 32) & 0x7fff_ffff
}

/// Every lane `v`.
#[inline(always)]
fn splat<const N: usize>(v: f64) -> Lanes<N> {
    Lanes([v; N])
}

/// The table rows nearest |x| (|x| < 0.855469): sin c, its correction, cos c and its
/// correction at c = i/128, and the remainder X = |x| − c.
#[inline(always)]
fn table_rows<const N: usize>(ax: Lanes<N>) -> ([Lanes<N>; 4], Lanes<N>) {
    let u = ax + BIG;
    let x = ax - (u - BIG);
    // the clamp only guards lanes whose value is discarded (an input handed to the platform)
    let i: [usize; N] =
        std::array::from_fn(|l| ((u.0[l].to_bits() & 0xffff_ffff) << 2).min(436) as usize);
    let rows =
        std::array::from_fn(|j| Lanes(std::array::from_fn(|l| f64::from_bits(TABLE[i[l] + j]))));
    (rows, x)
}

/// glibc's `TAYLOR_SIN`: sin(a + da) ≈ a + [(P(a²) a − da/2) a² + da].
#[inline(always)]
fn taylor_sin<const N: usize>(a: Lanes<N>, da: Lanes<N>) -> Lanes<N> {
    let xx = a * a;
    let p = xx
        .mul_add(splat(S5), splat(S4))
        .mul_add(xx, splat(S3))
        .mul_add(xx, splat(S2))
        .mul_add(xx, splat(S1));
    let t = xx.mul_add(p.mul_add(a, -(da * 0.5)), da);
    a + t
}

/// sin X's polynomial factor SN3 + X² SN5 and 1 − cos X's X² (CS2 + X² (CS4 + X² CS6)).
#[inline(always)]
fn polynomials<const N: usize>(xx: Lanes<N>) -> (Lanes<N>, Lanes<N>) {
    let psn = xx.mul_add(splat(SN5), splat(SN3));
    let pcs = xx.mul_add(splat(CS6), splat(CS4)).mul_add(xx, splat(CS2));
    (psn, xx * pcs)
}

/// glibc's `do_sin`: sin(x + dx) for |x| < 0.855469, with x's table rows and remainder r;
/// both of its branches evaluated and one chosen per lane.
#[inline(always)]
fn do_sin<const N: usize>(
    x: Lanes<N>,
    dx: Lanes<N>,
    [sn, ssn, cs, ccs]: [Lanes<N>; 4],
    r: Lanes<N>,
) -> Lanes<N> {
    let near_zero = x.abs().lt(splat(TAYLOR_BOUND));
    // the Taylor branch only when a lane takes it (one predictable test per call)
    let taylor = if near_zero.any() {
        taylor_sin(x, dx)
    } else {
        x
    };
    let dx = Lanes::select(x.le(splat(0.0)), -dx, dx);
    let xx = r * r;
    let (psn, c) = polynomials(xx);
    let s = r + (xx * r).mul_add(psn, dx);
    let c = dx.mul_add(r, c);
    let cor = s.mul_add(cs, (-c).mul_add(sn, s.mul_add(ccs, ssn)));
    let table = (sn + cor).copysign(x);
    Lanes::select(near_zero, taylor, table)
}

/// glibc's `do_cos`: cos(x + dx) for |x| < 0.855469, with x's table rows and remainder r.
#[inline(always)]
fn do_cos<const N: usize>(
    x: Lanes<N>,
    dx: Lanes<N>,
    [sn, ssn, cs, ccs]: [Lanes<N>; 4],
    r: Lanes<N>,
) -> Lanes<N> {
    let dx = Lanes::select(x.lt(splat(0.0)), -dx, dx);
    let r = r + dx;
    let xx = r * r;
    let (psn, c) = polynomials(xx);
    let s = (r * xx).mul_add(psn, r);
    let cor = (-s).mul_add(sn, (-c).mul_add(cs, (-s).mul_add(ssn, ccs)));
    cs + cor
}

/// glibc's `reduce_sincos`: x = n π/2 + b + db for |x| < 105414350, with n mod 4.
#[inline(always)]
fn reduce<const N: usize>(x: Lanes<N>) -> (Lanes<N>, Lanes<N>, [u64; N]) {
    let t = x.mul_add(splat(HPINV), splat(TOINT));
    let xn = t - TOINT;
    let n = std::array::from_fn(|i| t.0[i].to_bits() & 3);
    // x − xn (MP1 + MP2) exactly, then PP3 and PP4 with their rounding errors kept in db
    let m = -xn;
    let y = m.mul_add(splat(MP2), m.mul_add(splat(MP1), x));
    let t2 = m.mul_add(splat(PP3), y);
    let db = m.mul_add(splat(PP3), y - t2);
    let b = m.mul_add(splat(PP4), t2);
    let db = db + m.mul_add(splat(PP4), t2 - b);
    (b, db, n)
}

/// (sin x, cos x) for 2^-27 ≤ |x| < 105414350, branch-free: every case a lane takes is
/// evaluated and each lane's chosen (any other input gives a finite but meaningless pair).
#[inline(always)]
fn sin_cos_core<const N: usize>(x: Lanes<N>) -> (Lanes<N>, Lanes<N>) {
    let k: [u64; N] = std::array::from_fn(|i| high_word(x.0[i]));
    // 0.855469 ≤ |x| < 2.426265: π/2 − |x| as a double-double
    let y = splat::<N>(HP0) - x.abs();
    let a_mid = y + HP1;
    let da_mid = (y - a_mid) + HP1;
    // |x| ≥ 2.426265: x − n π/2, accurate to 136 bits (only when a lane needs it: joint
    // angles never do, phases do)
    let (b, db, n) = if k.iter().any(|&k| k >= K_MEDIUM) {
        reduce(x)
    } else {
        (x, splat(0.0), [0; N])
    };
    // quadrants 1 and 2: sin and cos of −(a + da) (sin is odd, cos even), so that one pair of
    // evaluations serves every quadrant
    let flip = LaneMask::from_fn(|i| n[i] == 1 || n[i] == 2);
    let small = LaneMask::from_fn(|i| k[i] < K_SMALL);
    let medium = LaneMask::from_fn(|i| k[i] < K_MEDIUM);
    let a = Lanes::select(
        small,
        x,
        Lanes::select(medium, a_mid, Lanes::select(flip, -b, b)),
    );
    let da = Lanes::select(
        small,
        splat(0.0),
        Lanes::select(medium, da_mid, Lanes::select(flip, -db, db)),
    );
    // sin and cos of a + da read the same table rows
    let (rows, r) = table_rows(a.abs());
    let s = do_sin(a, da, rows, r);
    let c = do_cos(a, da, rows, r);
    // the quadrant's sign and swap
    let c_big = Lanes::select(LaneMask::from_fn(|i| n[i] & 2 != 0), -c, c);
    let odd = LaneMask::from_fn(|i| n[i] & 1 != 0);
    let sin = Lanes::select(
        small,
        s,
        Lanes::select(medium, c.copysign(x), Lanes::select(odd, c_big, s)),
    );
    let cos = Lanes::select(
        small,
        c,
        Lanes::select(medium, s, Lanes::select(odd, s, c_big)),
    );
    (sin, cos)
}

/// (sin x, cos x), glibc's `sincos` bits on an FMA CPU (the module's doc). Scalar: one lane of
/// [`crate::core::Real::sin_cos_glibc`].
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let k = high_word(x);
    if k < K_TINY {
        (x, 1.0)
    } else if k >= K_LARGE {
        x.sin_cos()
    } else {
        let (s, c) = sin_cos_core(Lanes([x]));
        (s.0[0], c.0[0])
    }
}

/// (sin, cos) of each of `N` lanes, branch-free but for a rare input of |x| ≥ 105414350 (or
/// ±∞, NaN), which takes the platform's `sin_cos` in its lane alone: lane `i` is
/// [`sin_cos`]`(x[i])`.
#[inline(always)]
pub fn sin_cos_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let x = Lanes(x);
    let k: [u64; N] = std::array::from_fn(|i| high_word(x.0[i]));
    let (s, c) = sin_cos_core(x);
    let tiny = LaneMask::from_fn(|i| k[i] < K_TINY);
    let (mut s, mut c) = (
        Lanes::select(tiny, x, s).0,
        Lanes::select(tiny, splat(1.0), c).0,
    );
    if k.iter().any(|&k| k >= K_LARGE) {
        for i in 0..N {
            if k[i] >= K_LARGE {
                (s[i], c[i]) = x.0[i].sin_cos();
            }
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inputs over every case: uniform in [−a, a] for a from 2^-30 to 2^27 (octave by octave),
    /// the joint-angle and phase ranges [−π, 2π] densely, the cases' edges and the table's
    /// rounding ties, multiples of π/2 and the special values.
    fn inputs() -> Vec<f64> {
        let mut s = 11;
        let mut v = vec![
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e8,
            -1e8,
            105414350.0,
            1e300,
        ];
        for k in [K_TINY, K_SMALL, K_MEDIUM, K_LARGE] {
            for d in -3i64..3 {
                let b = f64::from_bits(((k as i64 + d) as u64) << 32);
                v.extend([
                    b,
                    -b,
                    f64::from_bits(b.to_bits() - 1),
                    f64::from_bits(b.to_bits() + 1),
                ]);
            }
        }
        for q in 1..64 {
            let m = q as f64 * std::f64::consts::FRAC_PI_2;
            v.extend([
                m,
                -m,
                f64::from_bits(m.to_bits() + 1),
                f64::from_bits(m.to_bits() - 1),
            ]);
        }
        for i in 0..220 {
            let tie = (i as f64 + 0.5) / 256.0;
            v.extend([tie, -tie, TAYLOR_BOUND, -TAYLOR_BOUND]);
        }
        for _ in 0..600_000 {
            let u = crate::core::test_uniform(&mut s);
            v.push(-std::f64::consts::PI + 3.0 * std::f64::consts::PI * u);
        }
        for e in -30..28 {
            let a = 2f64.powi(e);
            for _ in 0..4_000 {
                let u = crate::core::test_uniform(&mut s);
                v.push(a * (2.0 * u - 1.0));
            }
        }
        v
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn the_lanes_are_the_scalar_sin_cos_bit_for_bit() {
        let v = inputs();
        for c in v.chunks_exact(4) {
            let x = [c[0], c[1], c[2], c[3]];
            let (s, co) = sin_cos_lanes(x);
            for i in 0..4 {
                let (ss, sc) = sin_cos(x[i]);
                assert!(same(s[i], ss) && same(co[i], sc), "sin_cos({:e})", x[i]);
            }
        }
    }

    #[cfg_attr(
        not(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu")),
        ignore = "glibc's FMA build exists on x86-64 Linux with glibc only"
    )]
    #[test]
    fn it_is_glibcs_sincos_on_an_fma_cpu() {
        #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
        if !(std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2")) {
            // Written past the test harness's capture, so that a skip is seen, not a silent pass.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "skipped it_is_glibcs_sincos_on_an_fma_cpu: this CPU has no FMA and AVX2 (glibc runs its other \
                 build of sincos)"
            );
        }
        // glibc picks its FMA build of sincos on a CPU with FMA and AVX2; elsewhere its bits may
        // differ from this (correctly rounded-fma) evaluation by an ulp now and then.
        #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
        if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
            extern "C" {
                fn sincos(x: f64, s: *mut f64, c: *mut f64);
            }
            for x in inputs() {
                let (mut gs, mut gc) = (0.0, 0.0);
                // SAFETY: glibc's sincos writes one f64 through each of two valid pointers.
                unsafe { sincos(x, &mut gs, &mut gc) };
                let (s, c) = sin_cos(x);
                assert!(same(s, gs), "sin({x:e}) = {s:e}, glibc {gs:e}");
                assert!(same(c, gc), "cos({x:e}) = {c:e}, glibc {gc:e}");
            }
        }
    }

    #[test]
    fn it_is_within_an_ulp_of_sin_and_cos() {
        // On any platform: the platform's sin and cos are within about half an ulp, as is
        // this one, so the two differ by at most 1 ulp.
        for x in inputs().into_iter().filter(|x| x.is_finite()) {
            let (s, c) = sin_cos(x);
            for (a, b) in [(s, x.sin()), (c, x.cos())] {
                let ulp = (b.to_bits() as i64 - a.to_bits() as i64).abs();
                assert!(ulp <= 1, "sin_cos({x:e}): {ulp} ulp");
            }
        }
    }
}
