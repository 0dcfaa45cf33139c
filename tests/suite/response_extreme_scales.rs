//! The response statistics at extreme magnitudes: values against references computed at
//! unit scale and carried over by exact scaling laws.

use randvib::faer::mat;
use randvib::response::*;
use randvib::{Error, StateSpace};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// `ln Γ(x)` for `x ≥ 20` by Stirling's series (error below `10⁻¹⁶` there): a reference
/// independent of the crate's Lanczos approximation.
fn ln_gamma_stirling(x: f64) -> f64 {
    assert!(x >= 20.0);
    let x2 = x * x;
    (x - 0.5) * x.ln() - x + 0.5 * (2.0 * PI).ln() + 1.0 / (12.0 * x) - 1.0 / (360.0 * x * x2)
        + 1.0 / (1260.0 * x * x2 * x2)
}

/// Dirlik's rate by the textbook coefficients (Q from its quotient), in logarithms: the
/// reference for large `k` (moments with `D₁` well away from 0 and `α₂` from 1).
fn dirlik_reference(l: [f64; 4], k: f64, c: f64) -> f64 {
    let [l0, l1, l2, l4] = l;
    let nu_p = (l4 / l2).sqrt() / (2.0 * PI);
    let xm = l1 / l0 * (l2 / l4).sqrt();
    let a2 = l2 / (l0 * l4).sqrt();
    let d1 = 2.0 * (xm - a2 * a2) / (1.0 + a2 * a2);
    let r = (a2 - xm - d1 * d1) / (1.0 - a2 - d1 + d1 * d1);
    let d2 = (1.0 - a2 - d1 + d1 * d1) / (1.0 - r);
    let d3 = 1.0 - d1 - d2;
    let q = 1.25 * (a2 - d3 - d2 * r) / d1;
    let ln_pre = nu_p.ln() + 0.5 * k * l0.ln() - c.ln();
    let t1 = ln_pre + d1.ln() + k * q.ln() + ln_gamma_stirling(1.0 + k);
    let t2 = ln_pre
        + 0.5 * k * 2f64.ln()
        + ln_gamma_stirling(1.0 + k / 2.0)
        + (d2 * r.abs().powf(k) + d3).ln();
    t1.exp() + t2.exp()
}

#[test]
fn spectral_moment_ratios_hold_at_extreme_scales() {
    let unit = SpectralMoments::new(1.0, 0.5, 1.0, Some(2.0)).unwrap();
    let q = unit.q();
    assert!((q - 0.75f64.sqrt()).abs() < 1e-15);
    for s in [1e170, 1e-170, 1e300, 1e-300] {
        let m = SpectralMoments::new(s, 0.5 * s, s, Some(2.0 * s)).unwrap();
        assert!((m.q() - q).abs() < 1e-14, "{s}: {}", m.q());
        assert!(rel(m.zero_upcrossing_rate(), unit.zero_upcrossing_rate()) < 1e-15);
        let m = SpectralMoments::new(s, 0.5 * s, s, None).unwrap();
        assert!((m.q() - q).abs() < 1e-14, "{s}");
    }
    // λ₂/λ₀ beyond the double range, its root not.
    let m = SpectralMoments::new(1e-300, 0.5, 1e300, None).unwrap();
    assert!(rel(m.zero_upcrossing_rate(), 1e300 / (2.0 * PI)) < 1e-15);
    assert!((m.q() - q).abs() < 1e-14);
    // Cauchy–Schwarz is still enforced at any scale.
    for s in [1e170, 1e-170] {
        assert!(matches!(
            SpectralMoments::new(s, 1.1 * s, s, None),
            Err(Error::OutOfRange { .. })
        ));
        assert!(matches!(
            SpectralMoments::new(s, 0.5 * s, s, Some(0.9 * s)),
            Err(Error::OutOfRange { .. })
        ));
    }
}

#[test]
fn envelope_bandwidth_holds_at_extreme_scales() {
    let q = 0.75f64.sqrt();
    for s in [1.0, 1e170, 1e-170, 1e300, 1e-300] {
        let m = EnvelopeMoments {
            t: 1.0,
            l0: s,
            l1: 0.5 * s,
            l2: s,
        };
        assert!((m.q().unwrap() - q).abs() < 1e-14, "{s}");
        let bad = EnvelopeMoments { l1: 1.1 * s, ..m };
        assert!(matches!(bad.q(), Err(Error::InconsistentCovariance { .. })));
    }
    let zero = EnvelopeMoments {
        t: 0.0,
        l0: 0.0,
        l1: 0.0,
        l2: 1.0,
    };
    assert_eq!(zero.q().unwrap(), 0.0);
}

#[test]
fn envelope_moments_refuses_an_absurd_step_count() {
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-4.0, -0.2]],
        mat![[0.0], [1.0]],
        mat![[2.0 * PI]],
    )
    .unwrap();
    for steps in [usize::MAX, usize::MAX / 2, 1_000_000_001] {
        assert!(matches!(
            envelope_moments(&sys, &[1.0, 0.0], 1e-3, steps),
            Err(Error::OutOfRange { .. })
        ));
    }
    assert_eq!(
        envelope_moments(&sys, &[1.0, 0.0], 1e-2, 10).unwrap().len(),
        11
    );
}

#[test]
fn fatigue_rates_follow_the_scaling_law_at_extreme_scales() {
    // λ → sλ (all four moments): α₁, α₂ and the rates ν₀⁺, ν_p are invariant, so
    // d(sλ) = s^{k/2} d(λ) for every method.
    let sn = SnCurve::new(3.0, 1.0).unwrap();
    let at = |s: f64| SpectralMoments::new(s, 0.9 * s, s, Some(4.0 * s)).unwrap();
    let unit = at(1.0);
    let nb1 = narrow_band(&unit, &sn).unwrap();
    let tb1 = tovo_benasciutti(&unit, &sn).unwrap();
    let dk1 = dirlik(&unit, &sn).unwrap();
    assert!((tb1 / nb1 - 0.922).abs() < 1e-3 && (dk1 / nb1 - 0.952).abs() < 1e-3);
    for s in [1e160, 1e-160, 1e200, 1e-200] {
        let m = at(s);
        let law = s.powf(1.5);
        let nb = narrow_band(&m, &sn).unwrap();
        assert!(rel(nb / law, nb1) < 1e-13, "{s}");
        assert!(
            rel(tovo_benasciutti(&m, &sn).unwrap() / nb, tb1 / nb1) < 1e-13,
            "{s}"
        );
        assert!(rel(dirlik(&m, &sn).unwrap() / nb, dk1 / nb1) < 1e-13, "{s}");
    }
}

#[test]
fn dirlik_takes_its_limits_at_the_singular_points() {
    let sn = SnCurve::new(3.0, 1.0).unwrap();
    // α₂ = 1 (narrow band): R = 0/0 in the textbook form; the limit is the narrow-band rate.
    let nb_point = SpectralMoments::new(1.0, 1.0, 1.0, Some(1.0)).unwrap();
    let nb = narrow_band(&nb_point, &sn).unwrap();
    assert!((nb - 0.598).abs() < 1e-3);
    let dk = dirlik(&nb_point, &sn).unwrap();
    assert!(rel(dk, nb) < 1e-15, "{dk} {nb}");
    assert!(rel(tovo_benasciutti(&nb_point, &sn).unwrap(), nb) < 1e-15);
    // Just off it, by either moment: continuous.
    for (l1, l4) in [
        (1.0, 1.0 + 1e-8),
        (1.0 - 1e-9, 1.0 + 1e-8),
        (1.0 - 1e-7, 1.0 + 1e-6),
    ] {
        let m = SpectralMoments::new(1.0, l1, 1.0, Some(l4)).unwrap();
        let d = dirlik(&m, &sn).unwrap();
        assert!(rel(d, dk) < 1e-5, "{l1} {l4}: {d} {dk}");
    }
    // D₁ = 0 (α₁ = α₂ = 1/2): Q = 0/0 in the textbook form; the limit is α₂^{k−1} d_NB.
    let d1_point = SpectralMoments::new(0.01, 0.005, 0.01, Some(0.04)).unwrap();
    let dk = dirlik(&d1_point, &sn).unwrap();
    let want = 0.25 * narrow_band(&d1_point, &sn).unwrap();
    assert!(rel(dk, want) < 1e-14, "{dk} {want}");
    for eps in [1e-10, 1e-8, 1e-6] {
        let m = SpectralMoments::new(0.01, 0.005 * (1.0 + eps), 0.01, Some(0.04)).unwrap();
        let d = dirlik(&m, &sn).unwrap();
        assert!(rel(d, dk) < 10.0 * eps, "{eps}: {d} {dk}");
    }
    // α₂ > α₁ is not a spectrum: an error, not NaN.
    let not_spectral = SpectralMoments::new(0.01, 0.004, 0.01, Some(0.04)).unwrap();
    assert!(matches!(
        dirlik(&not_spectral, &sn),
        Err(Error::OutOfRange { .. })
    ));
}

#[test]
fn fatigue_rates_stay_finite_for_large_exponents_and_constants() {
    // Dirlik against the textbook formula in logarithms, where Γ(1 + k) is beyond the
    // range of its direct evaluation.
    let l = [0.01, 0.008, 0.01, 0.04];
    let m = SpectralMoments::new(l[0], l[1], l[2], Some(l[3])).unwrap();
    for k in [140.0, 145.0, 160.0, 300.0] {
        let sn = SnCurve::new(k, 1.0).unwrap();
        let d = dirlik(&m, &sn).unwrap();
        let want = dirlik_reference(l, k, 1.0);
        assert!(
            d.is_finite() && rel(d, want) < 1e-12,
            "k = {k}: {d:e} {want:e}"
        );
    }
    // k = 400, λ₀ = 0.005: (√λ₀)ᵏ underflows, Γ(1 + k/2) overflows; the rates are finite.
    let l = [0.005, 0.004, 0.005, 0.02];
    let m = SpectralMoments::new(l[0], l[1], l[2], Some(l[3])).unwrap();
    let sn = SnCurve::new(400.0, 1.0).unwrap();
    let nb = narrow_band(&m, &sn).unwrap();
    let nb_want = (200.0 * 0.01f64.ln() + ln_gamma_stirling(201.0)).exp() / (2.0 * PI);
    assert!(rel(nb, nb_want) < 1e-12, "{nb:e} {nb_want:e}");
    let dk = dirlik(&m, &sn).unwrap();
    assert!(rel(dk, dirlik_reference(l, 400.0, 1.0)) < 1e-12);
    let tb = tovo_benasciutti(&m, &sn).unwrap();
    assert!(tb.is_finite() && tb > 0.0 && tb < nb);
    // The same factor on d_NB as at a scale where everything is a normal number:
    // TB/NB depends on α₁, α₂ and k only.
    let sn_unit = SnCurve::new(400.0, 1e300).unwrap();
    let mu = SpectralMoments::new(1.0, 0.8, 1.0, Some(4.0)).unwrap();
    let f = tovo_benasciutti(&mu, &sn_unit).unwrap() / narrow_band(&mu, &sn_unit).unwrap();
    assert!(rel(tb / nb, f) < 1e-12);
    // C = 1e300, k = 50, λ₀ = λ₂ = 5·10¹³: d_NB = Γ(26) 10⁵⁰/(2π) = 2.47·10⁷⁴.
    let sn = SnCurve::new(50.0, 1e300).unwrap();
    let big = SpectralMoments::new(5e13, 0.8 * 5e13, 5e13, Some(4.0 * 5e13)).unwrap();
    let nb = narrow_band(&big, &sn).unwrap();
    let want = 15_511_210_043_330_985_984_000_000.0 * 1e50 / (2.0 * PI);
    assert!(rel(nb, want) < 1e-12, "{nb:e} {want:e}");
    // The other methods: their unit-scale factor on d_NB.
    let sn1 = SnCurve::new(50.0, 1.0).unwrap();
    let unit = SpectralMoments::new(1.0, 0.8, 1.0, Some(4.0)).unwrap();
    let nb1 = narrow_band(&unit, &sn1).unwrap();
    for method in [FatigueMethod::Dirlik, FatigueMethod::TovoBenasciutti] {
        let d = damage_rate(&big, &sn, method).unwrap();
        let f1 = damage_rate(&unit, &sn1, method).unwrap() / nb1;
        assert!(rel(d / nb, f1) < 1e-12, "{method:?}");
    }
    // Miner damage of one cycle: 10³⁵⁰/10³⁰⁰.
    assert!(rel(sn.cycle_damage(1e7), 1e50) < 1e-13);
    assert!(
        rel(
            SnCurve::new(50.0, 1e-300).unwrap().cycle_damage(1e-10),
            1e-200
        ) < 1e-13
    );
    // A rate beyond the largest double is an error, not ∞.
    let sn = SnCurve::new(50.0, 1e-300).unwrap();
    for method in [
        FatigueMethod::NarrowBand,
        FatigueMethod::Dirlik,
        FatigueMethod::TovoBenasciutti,
    ] {
        assert!(matches!(
            damage_rate(&big, &sn, method),
            Err(Error::OutOfRange { .. })
        ));
    }
}

/// A stationary history of `σ_x = σ_ẋ = s`, `q = 0.5` over 100 s.
fn stationary_history(s: f64) -> Vec<ResponsePoint> {
    let cm = CrossingMoments::new(0.0, 0.0, s, s, 0.0).unwrap();
    (0..=100)
        .map(|i| ResponsePoint::new(i as f64, cm, 0.5).unwrap())
        .collect()
}

#[test]
fn max_abs_stats_scale_with_the_output() {
    for method in [Method::Poisson, Method::Vanmarcke] {
        let unit = max_abs_stats(&stationary_history(1.0), method, Start::Stationary).unwrap();
        assert!(unit.std > 0.3 && unit.std < 0.6, "{}", unit.std);
        for s in [1e-300, 1e-170, 1e170, 1e300, 1e-3] {
            let st = max_abs_stats(&stationary_history(s), method, Start::Stationary).unwrap();
            assert!(rel(st.mean / s, unit.mean) < 1e-6, "{s} {method:?}: {st:?}");
            assert!(rel(st.std / s, unit.std) < 1e-6, "{s} {method:?}: {st:?}");
        }
        // A power of two: the same bits (the scaling is exact).
        let s = 2f64.powi(600);
        let st = max_abs_stats(&stationary_history(s), method, Start::Stationary).unwrap();
        assert_eq!((st.mean / s, st.std / s), (unit.mean, unit.std));
    }
}

#[test]
fn crossing_rates_at_extreme_magnitudes() {
    let phi0 = 1.0 / (2.0 * PI).sqrt();
    // η = μ/s overflows: s g(η) = μ, ν⁺ = φ(0) ṁ/σ_x.
    let m = CrossingMoments::new(0.0, 1e10, 1.0, 1e-300, 0.0).unwrap();
    assert!(rel(up_crossing_rate(&m, 0.0).unwrap(), phi0 * 1e10) < 1e-14);
    let phi1 = (-0.5f64).exp() * phi0;
    assert!(rel(up_crossing_rate(&m, 1.0).unwrap(), phi1 * 1e10) < 1e-14);
    assert_eq!(down_crossing_rate(&m, 0.0).unwrap(), 0.0);
    let down = CrossingMoments::new(0.0, -1e10, 1.0, 1e-300, 0.0).unwrap();
    assert!(rel(down_crossing_rate(&down, 0.0).unwrap(), phi0 * 1e10) < 1e-14);
    // Up-crossings of +1 and down-crossings of −1 (none: the mean rate is upward).
    assert!(rel(out_crossing_rate(&m, 1.0).unwrap(), phi1 * 1e10) < 1e-14);
    // φ(0)/σ_x overflows, the rate φ(0)²/σ_x = 1.59·10³⁰⁸ does not.
    let m = CrossingMoments::new(0.0, 0.0, 1e-309, 1.0, 0.0).unwrap();
    let want = 1.0 / (2.0 * PI) / 1e-309;
    assert!(want.is_finite());
    assert!(rel(up_crossing_rate(&m, 0.0).unwrap(), want) < 1e-13);
    assert!(rel(down_crossing_rate(&m, 0.0).unwrap(), want) < 1e-13);
    // Scale invariance (x → sx, b → sb) down to subnormal σ_x, with correlation and mean.
    let unit = CrossingMoments::new(0.3, 0.2, 1.0, 2.0, 0.4).unwrap();
    let r1 = up_crossing_rate(&unit, 1.5).unwrap();
    for s in [1e-300, 1e-310, 1e300] {
        let m = CrossingMoments::new(0.3 * s, 0.2 * s, s, 2.0 * s, 0.4).unwrap();
        let r = up_crossing_rate(&m, 1.5 * s).unwrap();
        assert!(rel(r, r1) < 1e-9, "{s}: {r} {r1}");
    }
    // A true rate beyond the largest double: an error.
    let m = CrossingMoments::new(0.0, 0.0, 1e-310, 1.0, 0.0).unwrap();
    for r in [
        up_crossing_rate(&m, 0.0),
        down_crossing_rate(&m, 0.0),
        out_crossing_rate(&m, 1e-310),
    ] {
        assert!(matches!(r, Err(Error::OutOfRange { .. })), "{r:?}");
    }
}
