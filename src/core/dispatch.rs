//! Running a batch computation at a lane width: [`lane_width`] (the widest this CPU runs in
//! SIMD registers), [`width_for`] (the narrowest that holds a batch), [`lockstep_order`] (which
//! configurations share a batch) and [`dispatch`], which compiles a [`LaneKernel`] for the
//! width it runs at.
//!
//! The lane width is chosen at run time by [`lane_width`] (8 where the CPU has AVX-512, 4 with
//! AVX2, 2 with SSE2 or NEON) and the batch kernel is compiled for it by [`dispatch`]: the
//! AVX-512 instance is a `#[target_feature(enable = "avx512f,…,fma")]` function into which the
//! models' per-step code is inlined (`#[inline(always)]`), 8 lanes of `f64` to one 512-bit
//! register; the AVX2 instance likewise with 4 lanes to a 256-bit register; the narrower ones
//! enable FMA where the CPU has it (the fused multiply-adds of exp and sin_cos are then one
//! instruction, not a libm call; the bits are the same either way), so the binary stays
//! portable to any x86-64 and aarch64. Every instance computes each lane with the same IEEE
//! operations in the same order, so a lane's bits do not depend on the width it ran at.

use super::lanes::Lanes;
use super::real::Real;

/// The widest lane count this CPU runs in SIMD registers: 8 with AVX-512 (F, DQ, VL) and FMA,
/// 4 with AVX2, 2 with SSE2 (every x86-64) or NEON (every aarch64), else 1.
pub fn lane_width() -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx512() {
            return 8;
        }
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
pub const LANE_WIDTHS: [usize; 4] = [1, 2, 4, 8];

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

/// Run `kernel` at `width` lanes (1, 2, 4 or 8; anything else runs at 1): the 8-lane instance
/// in AVX-512 registers and the 4-lane one in AVX2 registers where the CPU has them, the others
/// in the baseline instruction set; each with FMA where the CPU has it (the same bits,
/// [`super::exp`]).
pub fn dispatch<K: LaneKernel>(width: usize, kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        let fma = std::is_x86_feature_detected!("fma");
        let avx2 = std::is_x86_feature_detected!("avx2");
        let avx512 = has_avx512();
        // SAFETY: each instance runs only where the CPU has its features, checked just above.
        unsafe {
            match width {
                8 if avx512 => return run_avx512_fma(kernel),
                8 if avx2 && fma => return run_avx2_fma_wide(kernel),
                4 if avx2 && fma => return run_avx2_fma(kernel),
                4 if avx2 => return run_avx2(kernel),
                2 if fma => return run_fma::<K, Lanes<2>>(kernel),
                1 if fma => return run_fma::<K, f64>(kernel),
                _ => {}
            }
        }
    }
    match width {
        8 => kernel.run::<Lanes<8>>(),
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

/// The 8-lane instance compiled for AVX-512 and FMA: what the kernel inlines runs in 512-bit
/// registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn run_avx512_fma<K: LaneKernel>(kernel: K) -> K::Output {
    kernel.run::<Lanes<8>>()
}

/// The 8-lane instance on a CPU with AVX2 but not AVX-512 (`--lanes 8` asked for): two 256-bit
/// registers per value.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2_fma_wide<K: LaneKernel>(kernel: K) -> K::Output {
    kernel.run::<Lanes<8>>()
}

/// Does the CPU run the 8-lane instance ([`run_avx512_fma`]): AVX-512 F, DQ and VL, and FMA?
#[cfg(target_arch = "x86_64")]
fn has_avx512() -> bool {
    std::is_x86_feature_detected!("avx512f")
        && std::is_x86_feature_detected!("avx512dq")
        && std::is_x86_feature_detected!("avx512vl")
        && std::is_x86_feature_detected!("fma")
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
                    Op::Exp => x.exp_glibc(),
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
        assert_eq!(width_for(5, 8), 8);
        assert_eq!(width_for(4, 8), 4);
        assert_eq!(width_for(20, 8), 8);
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
