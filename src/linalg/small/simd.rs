//! The one safe SIMD dispatch: [`dispatch`] runs a kernel compiled with `avx2,fma` enabled
//! when the CPU has both, and the baseline build otherwise. Call sites carry no `unsafe`.
//!
//! The kernel is passed as a closure marked `#[inline(always)]`, so its body (and the
//! `#[inline(always)]` kernels it calls) is inlined into the feature-enabled function and
//! compiled there with the wider vectors. By the floating-point policy of [`super`] (no
//! `mul_add`, no reassociation) both builds give the same bits.

/// Runs `kernel` under `#[target_feature(enable = "avx2,fma")]` if the CPU supports it.
#[inline(always)]
pub(crate) fn dispatch<R>(kernel: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if has_avx2_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked just above).
        return unsafe { run_avx2_fma(kernel) };
    }
    kernel()
}

/// Runs `kernel` in the baseline build (for tests that compare the two paths).
#[cfg(test)]
pub(crate) fn baseline<R>(kernel: impl FnOnce() -> R) -> R {
    kernel()
}

/// Whether the running CPU has AVX2 and FMA (detected once, then a cached load).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx2_fma() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2_fma<R>(kernel: impl FnOnce() -> R) -> R {
    kernel()
}

#[cfg(test)]
mod tests {
    use super::super::{Acc, Op, by_size, gemm, lu_factor, lu_solve};
    use super::*;

    /// A product, an accumulation and an LU solve of size `n` on fixed data.
    #[inline(always)]
    fn work<const N: usize>(n: usize) -> Vec<f64> {
        let n = if N == 0 { n } else { N };
        let a: Vec<f64> = (0..n * n)
            .map(|v| ((v * 7 + 3) as f64 * 0.37).sin())
            .collect();
        let b: Vec<f64> = (0..n * n)
            .map(|v| ((v * 5 + 1) as f64 * 0.91).cos())
            .collect();
        let mut c = vec![0.0; n * n];
        gemm::<N>(n, &mut c, &a, Op::N, &b, Op::N, Acc::Replace);
        gemm::<N>(n, &mut c, &b, Op::T, &a, Op::T, Acc::Add(0.3));
        let mut lu = c.clone();
        let mut piv = vec![0; n];
        lu_factor::<N>(n, &mut lu, &mut piv);
        let mut x = a.clone();
        lu_solve::<N>(n, &lu, &piv, &mut x, n);
        c.extend_from_slice(&x);
        c
    }

    #[test]
    fn the_avx2_and_baseline_paths_agree_bitwise() {
        for n in 1..=14 {
            let fast = dispatch(
                #[inline(always)]
                || by_size!(n, N => work::<N>(n)),
            );
            let base = baseline(|| by_size!(n, N => work::<N>(n)));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&base), "n = {n}");
        }
    }

    #[test]
    fn by_size_specializes_up_to_its_limit() {
        for n in 0..=super::super::BY_SIZE_MAX + 2 {
            let got = by_size!(n, N => N);
            let want = if (1..=super::super::BY_SIZE_MAX).contains(&n) {
                n
            } else {
                0
            };
            assert_eq!(got, want);
        }
    }
}
