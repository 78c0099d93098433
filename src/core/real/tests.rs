//! Each lane of every [`Real`] operation on [`Lanes`] is the `f64` operation's bits.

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
                assert_eq!(bits(Real::max_num(la, lb).0[i]), bits(Real::max_num(x, y)));
                assert_eq!(bits(Real::min_num(la, lb).0[i]), bits(Real::min_num(x, y)));
                if x != y || x.is_nan() || y.is_nan() {
                    // f64::max's value (its only freedom is the zero's sign in a tie)
                    assert_eq!(bits(Real::max_num(x, y)), bits(x.max(y)));
                    assert_eq!(bits(Real::min_num(x, y)), bits(x.min(y)));
                } else {
                    assert_eq!(bits(Real::max_num(x, y)), bits(x));
                    assert_eq!(bits(Real::min_num(x, y)), bits(x));
                }
                assert_eq!(bits(Real::sqrt(la).0[i]), bits(x.sqrt()));
                assert_eq!(
                    bits(Real::exp_glibc(la).0[i]),
                    bits(crate::core::exp::exp(x))
                );
                assert_eq!(bits(Real::atan2(la, lb).0[i]), bits(x.atan2(y)));
                let (ls, lc) = Real::sin_cos_glibc(la);
                let (s, c) = crate::core::sincos::sin_cos(x);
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
