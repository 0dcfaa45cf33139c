//! Rail spectra: ORE B176 cross-level and gauge, US FRA track classes and the FRA geometry
//! spectrum, each against its formula and its variance (closed form, numerical integral and
//! the shaping filter's Lyapunov equation).

use randvib::Error;
use randvib::excitation::{
    FraComponent, FraGeometry, FraTrack, IrregularityLevel, OreB176, OreB176Rails, RailDifference,
    Sidedness, Spectrum,
};
use std::f64::consts::PI;

/// `∫₀^∞ S dΩ` by Simpson's rule in `ln Ω` over 1e-7 … 1e4 rad/m, plus `S(1e-7) · 1e-7` for
/// `[0, 1e-7]` (the densities are flat or vanish there; the tail above 1e4 is below 1e-12).
fn integral(s: &dyn Fn(f64) -> f64) -> f64 {
    let (a, b) = (1e-7f64.ln(), 1e4f64.ln());
    let n = 400_000;
    let h = (b - a) / n as f64;
    let g = |u: f64| s(u.exp()) * u.exp();
    let mut acc = g(a) + g(b);
    for i in 1..n {
        acc += if i % 2 == 1 { 4.0 } else { 2.0 } * g(a + i as f64 * h);
    }
    acc * h / 3.0 + s(1e-7) * 1e-7
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn ore_cross_level_and_gauge_formula_and_variance() {
    let (wr, wc, ws, b) = (0.0206, 0.8246, 0.4380, 0.75);
    for level in [IrregularityLevel::Low, IrregularityLevel::High] {
        let av = OreB176::vertical(level, Sidedness::OneSided).coefficient();
        let ag = match level {
            IrregularityLevel::Low => 0.532e-7,
            IrregularityLevel::High => 1.032e-7,
        };
        for (comp, kappa) in [
            (RailDifference::CrossLevel, av / (b * b)),
            (RailDifference::Gauge, ag),
        ] {
            let s = OreB176Rails::new(comp, level, Sidedness::OneSided);
            assert!(rel(s.coefficient(), kappa) < 1e-15);
            let formula = |o: f64| {
                let o2 = o * o;
                kappa * wc * wc * o2 / ((o2 + wr * wr) * (o2 + wc * wc) * (o2 + ws * ws))
            };
            for o in [1e-3, 0.02, 0.3, 1.0, 7.0] {
                assert!(rel(s.density(o), formula(o)) < 1e-14);
            }
            let v = s.variance().unwrap();
            assert!(rel(v, integral(&formula)) < 1e-8, "{comp:?}: {v}");
            let lyap = s.shaping_filter().stationary_variance().unwrap();
            assert!(rel(v, lyap) < 1e-9);
            // Two-sided reading: twice the variance.
            let two = OreB176Rails::new(comp, level, Sidedness::TwoSided);
            assert!(rel(two.variance().unwrap(), 2.0 * v) < 1e-15);
            assert!(rel(two.shaping_filter().stationary_variance().unwrap(), 2.0 * v) < 1e-9);
        }
    }
    assert!(OreB176Rails::with_parameters(1.0, 0.0, 0.8, 0.4, Sidedness::OneSided).is_err());
}

#[test]
fn fra_classes_formula_and_variance() {
    let (k, wc) = (0.25, 0.8245);
    let av = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
    let aa = [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339];
    let ws = [0.6046, 0.9308, 0.8520, 1.1312, 0.8209, 0.4380];
    let w0 = FraTrack::DEFAULT_CUT_ON;
    let mut previous = f64::INFINITY;
    for class in 1..=6u8 {
        let i = usize::from(class - 1);
        for comp in [
            FraComponent::VerticalProfile,
            FraComponent::Alignment,
            FraComponent::CrossLevel,
            FraComponent::Gauge,
        ] {
            let s = FraTrack::new(class, comp, Sidedness::OneSided).unwrap();
            let formula = |o: f64| {
                let o2 = o * o;
                match comp {
                    FraComponent::VerticalProfile => {
                        k * av[i] * 1e-4 * wc * wc / ((o2 + w0 * w0) * (o2 + wc * wc))
                    }
                    FraComponent::Alignment => {
                        k * aa[i] * 1e-4 * wc * wc / ((o2 + w0 * w0) * (o2 + wc * wc))
                    }
                    _ => 4.0 * k * av[i] * 1e-4 * wc * wc / ((o2 + wc * wc) * (o2 + ws[i] * ws[i])),
                }
            };
            for o in [1e-3, 0.02, 0.3, 1.0, 7.0] {
                assert!(rel(s.density(o), formula(o)) < 1e-14);
            }
            let v = s.variance().unwrap();
            assert!(rel(v, integral(&formula)) < 1e-8, "class {class} {comp:?}");
            assert!(rel(v, s.shaping_filter().stationary_variance().unwrap()) < 1e-9);
            if comp == FraComponent::VerticalProfile {
                // The regularized profile is the 1/Ω² form to 1 % a decade above the cut-on.
                let o = 10.0 * w0;
                let raw = k * av[i] * 1e-4 * wc * wc / (o * o * (o * o + wc * wc));
                assert!(rel(s.density(o), raw) < 0.0101);
                // Better classes are smoother.
                assert!(v < previous);
                previous = v;
            }
        }
    }
    assert!(matches!(
        FraTrack::new(7, FraComponent::Gauge, Sidedness::OneSided),
        Err(Error::OutOfRange { .. })
    ));
    let s = FraTrack::new(4, FraComponent::Alignment, Sidedness::OneSided).unwrap();
    assert!(s.with_cut_on(0.0).is_err());
    // A lower cut-on raises the displacement variance (long waves are kept).
    let lower = s.with_cut_on(0.005).unwrap();
    assert!(lower.variance().unwrap() > 3.0 * s.variance().unwrap());
}

#[test]
fn fra_geometry_formula_and_variance() {
    // The profile corners, 23.3e-3 and 13.1e-2 cycle/m, in rad/m.
    let (w1, w2) = (2.0 * PI * 23.3e-3, 2.0 * PI * 13.1e-2);
    let a = 1e-6;
    for w0 in [0.0206, 0.005] {
        let s = FraGeometry::new(a, w0, Sidedness::OneSided).unwrap();
        let formula = |o: f64| {
            let o2 = o * o;
            a * w2 * w2 * (o2 + w1 * w1) / ((o2 + w0 * w0).powi(2) * (o2 + w2 * w2))
        };
        for o in [1e-3, 0.02, 0.3, 1.0, 7.0] {
            assert!(rel(s.density(o), formula(o)) < 1e-14);
            // The regularization: S / S_raw = (Ω²/(Ω² + Ω₀²))².
            let ratio = (o * o / (o * o + w0 * w0)).powi(2);
            assert!(rel(s.density(o), ratio * s.unregularized_density(o)) < 1e-13);
        }
        let v = s.variance().unwrap();
        assert!(rel(v, integral(&formula)) < 1e-8, "cut-on {w0}: {v}");
    }
    assert!(FraGeometry::new(-1.0, 0.02, Sidedness::OneSided).is_err());
    assert!(FraGeometry::new(1.0, 0.0, Sidedness::OneSided).is_err());
}

/// Frýba's table (Dynamics of Railway Bridges, 1996, p. 125), written out again here from the
/// source: `A` (10⁻⁸ m) of classes 1–6 and the corners (cycle/m) of each component.
const FRYBA: [(FraComponent, [f64; 6], f64, f64); 4] = [
    (
        FraComponent::VerticalProfile,
        [15.53, 8.85, 4.92, 2.75, 1.57, 0.98],
        23.3e-3,
        13.1e-2,
    ),
    (
        FraComponent::Alignment,
        [9.83, 5.51, 3.15, 1.77, 0.98, 0.59],
        32.8e-3,
        18.4e-2,
    ),
    (
        FraComponent::CrossLevel,
        [4.52, 3.15, 2.16, 1.38, 0.98, 0.59],
        23.3e-3,
        13.1e-2,
    ),
    (
        FraComponent::Gauge,
        [9.83, 5.51, 3.15, 1.77, 0.98, 0.59],
        29.2e-3,
        23.3e-2,
    ),
];

#[test]
fn fra_geometry_classes_against_the_source_in_cycles_per_metre() {
    let w0 = FraTrack::DEFAULT_CUT_ON;
    // The cut-on in the source's variable (cycle/m).
    let n0 = w0 / (2.0 * PI);
    for (comp, a_table, n1, n2) in FRYBA {
        let bounded = matches!(comp, FraComponent::CrossLevel | FraComponent::Gauge);
        let mut previous = f64::INFINITY;
        for class in 1..=6u8 {
            let a = a_table[usize::from(class - 1)] * 1e-8;
            // The source's density in m²/(cycle/m) of n = 1/λ, regularized as documented.
            let g = |n: f64| {
                let n2s = n * n;
                if bounded {
                    a * n2 * n2 / ((n2s + n1 * n1) * (n2s + n2 * n2))
                } else {
                    a * n2 * n2 * (n2s + n1 * n1) / ((n2s + n0 * n0).powi(2) * (n2s + n2 * n2))
                }
            };
            for sidedness in [Sidedness::OneSided, Sidedness::TwoSided] {
                let s = FraGeometry::class(class, comp, sidedness).unwrap();
                assert_eq!(s.component(), comp);
                // S(Ω) = G(Ω/2π)/(2π) at several Ω across the rail band and beyond.
                for o in [1e-3, 0.02, 0.15, 0.8, 3.0, 20.0] {
                    let want = g(o / (2.0 * PI)) / (2.0 * PI);
                    assert!(
                        rel(s.density(o), want) < 1e-13,
                        "class {class} {comp:?} at {o}"
                    );
                }
                // The variance against the source's density integrated over n: an independent
                // check of the conversion (∫ S dΩ = ∫ G dn).
                let factor = match sidedness {
                    Sidedness::OneSided => 1.0,
                    Sidedness::TwoSided => 2.0,
                };
                let v = s.variance().unwrap();
                let reference = factor * integral(&g);
                assert!(
                    rel(v, reference) < 1e-8,
                    "class {class} {comp:?}: {v} {reference}"
                );
                assert!(rel(v, s.shaping_filter().stationary_variance().unwrap()) < 1e-9);
                if sidedness == Sidedness::OneSided {
                    // Better classes are smoother.
                    assert!(v < previous, "class {class} {comp:?}");
                    previous = v;
                }
            }
            if !bounded {
                // A decade above the cut-on the regularized density is the source's to 2 %.
                let s = FraGeometry::class(class, comp, Sidedness::OneSided).unwrap();
                let o = 10.0 * w0;
                assert!(rel(s.density(o), s.unregularized_density(o)) < 0.0201);
            }
        }
    }
    // The profile's n₂ is the class spectra's Ω_c = 0.8245 rad/m to the digits given.
    assert!(rel(FraGeometry::OMEGA_2, FraTrack::OMEGA_C) < 2e-3);
    for class in [0u8, 7] {
        assert!(matches!(
            FraGeometry::class(class, FraComponent::Alignment, Sidedness::OneSided),
            Err(Error::OutOfRange { .. })
        ));
    }
    let s = FraGeometry::class(4, FraComponent::VerticalProfile, Sidedness::OneSided).unwrap();
    assert!(s.with_cut_on(-1.0).is_err());
    // A lower cut-on keeps longer waves: a larger profile variance; the gauge ignores it.
    let lower = s.with_cut_on(0.005).unwrap();
    assert!(lower.variance().unwrap() > 10.0 * s.variance().unwrap());
    let gauge = FraGeometry::class(4, FraComponent::Gauge, Sidedness::OneSided).unwrap();
    let v = gauge.variance().unwrap();
    assert_eq!(gauge.with_cut_on(0.005).unwrap().variance().unwrap(), v);
}
