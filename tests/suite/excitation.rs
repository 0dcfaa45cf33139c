//! Tests of the excitation module: conventions, ORE B176, rational shaping filters,
//! Kanai–Tajimi, speed profiles and the two moving-input models.
//!
//! References: closed forms derived in the module docs, independent quadratures written
//! here, an RK4 integration of the covariance ODE written here, and the reference number of
//! `MODEL.md` (std u = 7.745393895949e-3 m, two-sided, low level).

use faer::Mat;
use randvib::excitation::{
    ConstantSpeed, Convention, Factor, FnSpeed, FrequencyUnit, IrregularityLevel, KanaiTajimi,
    MovingInput, OreB176, PiecewiseLinearSpeed, ProfileInput, RationalSpectrum, ShapingFilter,
    Sidedness, SinusoidalSpeed, SpectralLevel, Spectrum, SpeedProfile, TrackComponent,
};
use randvib::{Error, LinearSystem, OutputMap};
use std::f64::consts::PI;

const V_PAPER: f64 = 100.0 / 3.6;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

fn all_ore() -> Vec<OreB176> {
    let mut v = Vec::new();
    for c in [
        TrackComponent::VerticalLevel,
        TrackComponent::LateralAlignment,
    ] {
        for l in [IrregularityLevel::Low, IrregularityLevel::High] {
            for s in [Sidedness::OneSided, Sidedness::TwoSided] {
                v.push(OreB176::new(c, l, s));
            }
        }
    }
    v
}

/// Log-spaced grid.
fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64))
        .collect()
}

/// Composite 5-point Gauss–Legendre of `f` over `[a, b]` with `panels` equal panels.
fn gauss_legendre(f: &dyn Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let x = [
        0.0,
        0.538_469_310_105_683_1,
        -0.538_469_310_105_683_1,
        0.906_179_845_938_664,
        -0.906_179_845_938_664,
    ];
    let w = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    let h = (b - a) / panels as f64;
    let mut s = 0.0;
    for p in 0..panels {
        let mid = a + h * (p as f64 + 0.5);
        for k in 0..5 {
            s += 0.5 * h * w[k] * f(mid + 0.5 * h * x[k]);
        }
    }
    s
}

/// `∫_0^X f` on geometrically growing sub-intervals (resolves the low corner near 0.02 rad/m).
fn integrate_0_to(f: &dyn Fn(f64) -> f64, x_max: f64) -> f64 {
    let mut s = gauss_legendre(f, 0.0, 1e-4, 4);
    let mut a = 1e-4;
    while a < x_max {
        let b = (a * 1.5).min(x_max);
        s += gauss_legendre(f, a, b, 4);
        a = b;
    }
    s
}

// ---------------------------------------------------------------------------------------
// Conventions
// ---------------------------------------------------------------------------------------

#[test]
fn conventions_round_trip_and_white_noise_link() {
    let all = [
        Convention::ONE_SIDED_ANGULAR,
        Convention::TWO_SIDED_ANGULAR,
        Convention::ONE_SIDED_CYCLIC,
        Convention::TWO_SIDED_CYCLIC,
    ];
    for &a in &all {
        for &b in &all {
            let d = 3.7e-5;
            let back = b.convert_density(a.convert_density(d, b), a);
            assert!(rel(back, d) < 1e-15);
            let f = 0.42;
            let back = b.convert_frequency(a.convert_frequency(f, b), a);
            assert!(rel(back, f) < 1e-15);
            // The white-noise intensity does not depend on the convention it is read in.
            let lvl = SpectralLevel::new(d, a).unwrap();
            assert!(rel(lvl.to(b).intensity(), lvl.intensity()) < 1e-14);
        }
    }
    // Explicit factors.
    let s0 = 1.25;
    assert!(
        rel(
            Convention::TWO_SIDED_ANGULAR.white_noise_intensity(s0),
            2.0 * PI * s0
        ) < 1e-15
    );
    assert!(
        rel(
            Convention::ONE_SIDED_ANGULAR.white_noise_intensity(s0),
            PI * s0
        ) < 1e-15
    );
    assert!(rel(Convention::TWO_SIDED_CYCLIC.white_noise_intensity(s0), s0) < 1e-15);
    assert!(
        rel(
            Convention::ONE_SIDED_CYCLIC.white_noise_intensity(s0),
            0.5 * s0
        ) < 1e-15
    );
    assert!(
        rel(
            Convention::TWO_SIDED_ANGULAR.convert_density(s0, Convention::ONE_SIDED_ANGULAR),
            2.0 * s0
        ) < 1e-15
    );
    // rad/m → cycle/m scales the density by 2π and the frequency by 1/2π.
    assert!(
        rel(
            Convention::ONE_SIDED_ANGULAR.convert_density(s0, Convention::ONE_SIDED_CYCLIC),
            2.0 * PI * s0
        ) < 1e-15
    );
    assert!(
        rel(
            Convention::ONE_SIDED_ANGULAR.convert_frequency(2.0 * PI, Convention::ONE_SIDED_CYCLIC),
            1.0
        ) < 1e-15
    );
    let from_w = SpectralLevel::from_intensity(2.0 * PI, Convention::TWO_SIDED_ANGULAR).unwrap();
    assert!(rel(from_w.value(), 1.0) < 1e-15);
}

#[test]
fn density_in_other_conventions_preserves_variance() {
    let ore = OreB176::vertical(IrregularityLevel::Low, Sidedness::OneSided);
    let sigma2 = ore.closed_form_variance();
    // One-sided cyclic: ∫_0^∞ G_f df.
    let g = |f: f64| ore.density_in(f, Convention::ONE_SIDED_CYCLIC);
    let fmax = 1e3;
    // The tail beyond 1e3 cycle/m is below 1e-13 of the variance.
    let v = integrate_0_to(&g, fmax);
    assert!(rel(v, sigma2) < 1e-9, "{v} vs {sigma2}");
    // Two-sided angular reading of the one-sided spectrum is half as large pointwise.
    let w = 0.3;
    assert!(
        rel(
            ore.density_in(w, Convention::TWO_SIDED_ANGULAR),
            0.5 * ore.density(w)
        ) < 1e-15
    );
    // A cyclic density at f equals 2π times the angular one at ω = 2π f.
    let f = 0.05;
    assert!(
        rel(
            ore.density_in(f, Convention::ONE_SIDED_CYCLIC),
            2.0 * PI * ore.density(2.0 * PI * f)
        ) < 1e-14
    );
}

// ---------------------------------------------------------------------------------------
// ORE B176
// ---------------------------------------------------------------------------------------

#[test]
fn ore_levels_and_corners() {
    assert_eq!(OreB176::OMEGA_R, 0.0206);
    assert_eq!(OreB176::OMEGA_C, 0.8246);
    let c = |comp, lvl| OreB176::new(comp, lvl, Sidedness::OneSided).coefficient();
    assert_eq!(
        c(TrackComponent::VerticalLevel, IrregularityLevel::Low),
        4.032e-7
    );
    assert_eq!(
        c(TrackComponent::VerticalLevel, IrregularityLevel::High),
        1.080e-6
    );
    assert_eq!(
        c(TrackComponent::LateralAlignment, IrregularityLevel::Low),
        2.119e-7
    );
    assert_eq!(
        c(TrackComponent::LateralAlignment, IrregularityLevel::High),
        6.125e-7
    );
    // The "bad" track is rougher than the good one (the paper's 1.08e-8 would not be).
    assert!(
        c(TrackComponent::VerticalLevel, IrregularityLevel::High)
            > c(TrackComponent::VerticalLevel, IrregularityLevel::Low)
    );
    // σ = 5.48 mm one-sided, low vertical level.
    let s = OreB176::vertical(IrregularityLevel::Low, Sidedness::OneSided)
        .closed_form_variance()
        .sqrt();
    assert!((s - 5.48e-3).abs() < 0.005e-3, "{s}");
    let u = OreB176::with_coefficient(2.5e-7, Sidedness::TwoSided).unwrap();
    assert_eq!(u.coefficient(), 2.5e-7);
    assert_eq!(u.sidedness(), Sidedness::TwoSided);
}

#[test]
fn ore_closed_form_variance_matches_quadrature() {
    for ore in all_ore() {
        let (a, b, k) = (
            ore.omega_r(),
            ore.omega_c(),
            ore.coefficient() * ore.omega_c().powi(2),
        );
        let x = 200.0;
        let body = integrate_0_to(&|w| ore.density(w), x);
        // Exact tail from partial fractions: S = κ/(b²−a²) [1/(Ω²+a²) − 1/(Ω²+b²)].
        let t = |c: f64| (PI / 2.0 - (x / c).atan()) / c;
        let tail = k / (b * b - a * a) * (t(a) - t(b));
        let one_sided = body + tail;
        let expected = match ore.sidedness() {
            Sidedness::OneSided => one_sided,
            Sidedness::TwoSided => 2.0 * one_sided,
        };
        let cf = ore.closed_form_variance();
        assert!(rel(cf, expected) < 1e-11, "{cf} vs {expected}");
        assert_eq!(ore.variance(), Some(cf));
    }
}

#[test]
fn model_md_reference_std_u() {
    // MODEL.md: std u = 7.745393895949e-3 m at v = 100/3.6, two-sided (paper), low level.
    let ore = OreB176::paper(IrregularityLevel::Low);
    let expected = 7.745393895949e-3;
    assert!(rel(ore.closed_form_variance().sqrt(), expected) < 1e-12);
    for model in [MovingInput::Frozen, MovingInput::Exact] {
        let input = ProfileInput::new(&ore, ConstantSpeed::new(V_PAPER).unwrap(), model).unwrap();
        let k = input.stationary_covariance(0.0).unwrap();
        let c = output_rows(&input, 0.0);
        let var_u = quad_form(&c, 0, &k);
        assert!(
            rel(var_u.sqrt(), expected) < 1e-12,
            "{model:?}: {}",
            var_u.sqrt()
        );
    }
    let kt = KanaiTajimi::matching_ore(&ore, V_PAPER).unwrap();
    assert!(rel(kt.variance().unwrap().sqrt(), expected) < 1e-12);
    // The paper's noise intensity: W = 2π S₀, S₀ = A Ω_c².
    let input = ProfileInput::new(
        &ore,
        ConstantSpeed::new(V_PAPER).unwrap(),
        MovingInput::Frozen,
    )
    .unwrap();
    let mut w = Mat::<f64>::zeros(1, 1);
    input.noise_intensity_into(w.as_mut());
    assert!(rel(w[(0, 0)], 2.0 * PI * 4.032e-7 * 0.8246 * 0.8246) < 1e-15);
}

// ---------------------------------------------------------------------------------------
// Shaping filters
// ---------------------------------------------------------------------------------------

fn cross_level_like() -> RationalSpectrum {
    // κ Ω² / ((Ω²+Ωr²)(Ω²+Ωc²)(Ω²+Ωs²)): the shape of the ERRI cross-level spectrum.
    RationalSpectrum::from_factors(
        4.032e-7 * 0.8246f64.powi(2) / 0.75f64.powi(2),
        &[Factor::Derivative],
        &[
            Factor::FirstOrder { corner: 0.0206 },
            Factor::FirstOrder { corner: 0.8246 },
            Factor::FirstOrder { corner: 0.438 },
        ],
        Convention::ONE_SIDED_ANGULAR,
    )
    .unwrap()
}

fn resonant() -> RationalSpectrum {
    // κ (Ω² + z²) / (|second order|² (Ω² + c²)²), given per cycle/m, two-sided.
    RationalSpectrum::from_factors(
        2.0e-6,
        &[Factor::FirstOrder { corner: 0.3 }],
        &[
            Factor::SecondOrder {
                natural: 0.5,
                damping: 0.2,
            },
            Factor::FirstOrder { corner: 0.05 },
            Factor::FirstOrder { corner: 0.05 },
        ],
        Convention::TWO_SIDED_CYCLIC,
    )
    .unwrap()
}

#[test]
fn filter_psd_equals_target_spectrum() {
    for ore in all_ore() {
        let filter = ore.shaping_filter();
        assert_eq!(filter.order(), 2);
        for w in grid(1e-4, 1e3, 400) {
            let got = filter.output_psd_in(w, ore.convention());
            let want = ore.density(w);
            assert!(rel(got, want) < 1e-12, "Ω = {w}: {got} vs {want}");
        }
    }
    for spec in [cross_level_like(), resonant()] {
        let filter = spec.shaping_filter();
        let conv = spec.convention();
        for f in grid(1e-4, 1e2, 400) {
            let got = filter.output_psd_in(f, conv);
            let want = spec.density(f);
            // Direct evaluation of the factored form, independent of the polynomial path.
            assert!(rel(got, want) < 1e-12, "f = {f}: {got} vs {want}");
        }
    }
    // The factored cross-level-like density against its formula.
    let s = cross_level_like();
    for w in grid(1e-3, 10.0, 50) {
        let o2 = w * w;
        let k = 4.032e-7 * 0.8246f64.powi(2) / 0.75f64.powi(2);
        let direct = k * o2
            / ((o2 + 0.0206f64.powi(2)) * (o2 + 0.8246f64.powi(2)) * (o2 + 0.438f64.powi(2)));
        assert!(rel(s.density(w), direct) < 1e-13);
    }
    // The resonant spectrum against its formula in cycle/m (two-sided).
    let s = resonant();
    for f in grid(1e-3, 10.0, 50) {
        let o2 = f * f;
        let (wn, z) = (0.5f64, 0.2f64);
        let d2 = (wn * wn - o2).powi(2) + (2.0 * z * wn * f).powi(2);
        let direct = 2.0e-6 * (o2 + 0.09) / (d2 * (o2 + 0.0025).powi(2));
        assert!(rel(s.density(f), direct) < 1e-13);
    }
}

#[test]
fn filter_stationary_variance_equals_closed_form() {
    for ore in all_ore() {
        let v = ore.shaping_filter().stationary_variance().unwrap();
        assert!(rel(v, ore.closed_form_variance()) < 1e-12);
        // The general rational path agrees too.
        assert!(
            rel(
                ore.rational().variance().unwrap(),
                ore.closed_form_variance()
            ) < 1e-12
        );
    }
    // Higher-order spectra: Lyapunov against quadrature (with an O(X⁻³)/O(X⁻⁵) tail bound).
    let s = cross_level_like();
    let lyap = s.variance().unwrap();
    let quad = integrate_0_to(&|w| s.density(w), 1e4);
    assert!(rel(lyap, quad) < 1e-9, "{lyap} vs {quad}");
    let s = resonant();
    let lyap = s.variance().unwrap();
    let quad = 2.0 * integrate_0_to(&|f| s.density(f), 1e3);
    assert!(rel(lyap, quad) < 1e-9, "{lyap} vs {quad}");
}

#[test]
fn shaping_filter_from_matrices() {
    let ore = OreB176::vertical(IrregularityLevel::High, Sidedness::TwoSided);
    let a = ore.omega_r();
    let b = ore.omega_c();
    let mut f = Mat::<f64>::zeros(2, 2);
    f[(0, 1)] = 1.0;
    f[(1, 0)] = -a * b;
    f[(1, 1)] = -(a + b);
    let w = 2.0 * PI * ore.coefficient() * b * b;
    let filt = ShapingFilter::new(f, vec![0.0, 1.0], vec![1.0, 0.0], w).unwrap();
    let own = ore.shaping_filter();
    assert_eq!((filt.f(), filt.g(), filt.h()), (own.f(), own.g(), own.h()));
    assert!(rel(filt.intensity(), own.intensity()) < 1e-15);
    assert_eq!(filt.slope_row(), vec![0.0, 1.0]);
}

// ---------------------------------------------------------------------------------------
// Kanai–Tajimi
// ---------------------------------------------------------------------------------------

#[test]
fn kanai_tajimi_psd_matches_moving_spectrum() {
    for ore in all_ore() {
        for v in [1.0, 5.0, V_PAPER, 60.0, 120.0] {
            let kt = KanaiTajimi::matching_ore(&ore, v).unwrap();
            for w in grid(1e-3, 1e4, 200) {
                let want = ore.density(w / v) / v;
                assert!(rel(kt.output_psd(w), want) < 1e-12);
                assert!(rel(kt.density(w), want) < 1e-12);
            }
            // Speed-independent variance, equal to the spatial closed form.
            assert!(rel(kt.variance().unwrap(), ore.closed_form_variance()) < 1e-12);
        }
    }
}

#[test]
fn kanai_tajimi_parameters_follow_corrected_formulas() {
    let ore = OreB176::paper(IrregularityLevel::Low);
    let (a, b, aa) = (0.0206, 0.8246, 4.032e-7);
    for v in [5.0, V_PAPER, 50.0] {
        let kt = KanaiTajimi::matching_ore(&ore, v).unwrap();
        assert!(rel(kt.m_e(), v.powf(-1.5)) < 1e-15);
        assert!(rel(kt.b_e(), (a + b) / v.sqrt()) < 1e-15);
        assert!(rel(kt.k_e(), a * b * v.sqrt()) < 1e-15);
        assert!(rel(kt.level().value(), aa * b * b) < 1e-15);
        assert_eq!(kt.level().convention(), Convention::TWO_SIDED_ANGULAR);
        // The paper's misprint (a+b)²/v is not what matches.
        assert!(rel(kt.b_e(), (a + b).powi(2) / v) > 0.1);
        // As a LinearSystem: A = [[0,1],[−k/m, −b/m]] = [[0,1],[−ab v², −(a+b) v]].
        let mut am = Mat::<f64>::zeros(2, 2);
        kt.drift_into(0.0, am.as_mut());
        assert!(rel(am[(1, 0)], -a * b * v * v) < 1e-14);
        assert!(rel(am[(1, 1)], -(a + b) * v) < 1e-14);
        let mut bm = Mat::<f64>::zeros(2, 1);
        kt.diffusion_into(0.0, bm.as_mut());
        assert!(rel(bm[(1, 0)], v.powf(1.5)) < 1e-14);
    }
    // Frequency response at ω = 0 is 1/k_e.
    let kt = KanaiTajimi::matching_ore(&ore, 10.0).unwrap();
    let (re, im) = kt.frequency_response(0.0);
    assert!(rel(re, 1.0 / kt.k_e()) < 1e-15 && im == 0.0);
}

// ---------------------------------------------------------------------------------------
// Speed profiles
// ---------------------------------------------------------------------------------------

#[test]
fn speed_profiles_give_speed_distance_acceleration() {
    let c = ConstantSpeed::new(20.0).unwrap();
    assert_eq!(
        (c.speed(3.0), c.distance(3.0), c.acceleration(3.0)),
        (20.0, 60.0, 0.0)
    );

    let p = SinusoidalSpeed::paper();
    assert!(rel(p.speed(60.0), V_PAPER * 1.4) < 1e-15);
    assert_eq!(p.distance(0.0), 0.0);
    for t in [0.0f64, 17.0, 60.0, 120.0] {
        let num = if t > 0.0 {
            gauss_legendre(&|s| p.speed(s), 0.0, t, 64)
        } else {
            0.0
        };
        assert!((p.distance(t) - num).abs() < 1e-9 * (1.0 + num));
        let h = 1e-4;
        let fd = (p.speed(t + h) - p.speed(t - h)) / (2.0 * h);
        assert!((p.acceleration(t) - fd).abs() < 1e-7);
    }

    let table = PiecewiseLinearSpeed::new(vec![1.0, 3.0, 4.0], vec![10.0, 20.0, 14.0]).unwrap();
    assert_eq!(table.speed(0.0), 10.0);
    assert_eq!(table.speed(2.0), 15.0);
    assert_eq!(table.speed(3.5), 17.0);
    assert_eq!(table.speed(9.0), 14.0);
    assert_eq!(table.acceleration(2.0), 5.0);
    assert_eq!(table.acceleration(3.5), -6.0);
    assert_eq!(table.acceleration(5.0), 0.0);
    // ∫_0^2: 10 on [0,1], then (10+15)/2 on [1,2].
    assert!((table.distance(2.0) - 22.5).abs() < 1e-13);
    // ∫_0^5: 10 + 30 + 17 + 14.
    assert!((table.distance(5.0) - 71.0).abs() < 1e-13);
    assert_eq!(table.distance(0.0), 0.0);

    let f = FnSpeed::new(|t| p.speed(t), 0.0, 120.0, 121).unwrap();
    for t in [0.0, 33.3, 120.0] {
        assert!((f.distance(t) - p.distance(t)).abs() < 1e-8);
        assert!((f.acceleration(t) - p.acceleration(t)).abs() < 1e-6);
    }
    let g = FnSpeed::new(|t| 10.0 + t, 0.0, 5.0, 6)
        .unwrap()
        .with_distance(|t| 10.0 * t + 0.5 * t * t)
        .with_acceleration(|_| 1.0);
    assert_eq!((g.distance(2.0), g.acceleration(2.0)), (22.0, 1.0));
}

// ---------------------------------------------------------------------------------------
// Moving inputs: F and X
// ---------------------------------------------------------------------------------------

type M = Vec<Vec<f64>>;

fn to_rows(m: &Mat<f64>) -> M {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn output_rows<S: OutputMap + LinearSystem>(s: &S, t: f64) -> M {
    let mut c = Mat::<f64>::zeros(s.output_dim(), s.state_dim());
    s.output_into(t, c.as_mut());
    to_rows(&c)
}

fn quad_form(c: &M, row: usize, k: &Mat<f64>) -> f64 {
    let n = k.nrows();
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += c[row][i] * k[(i, j)] * c[row][j];
        }
    }
    s
}

/// `K' = A K + K Aᵀ + B W Bᵀ` for the system at time `t`.
fn cov_rhs<S: LinearSystem>(s: &S, t: f64, k: &M) -> M {
    let n = s.state_dim();
    let mut a = Mat::<f64>::zeros(n, n);
    s.drift_into(t, a.as_mut());
    let mut b = Mat::<f64>::zeros(n, 1);
    s.diffusion_into(t, b.as_mut());
    let mut w = Mat::<f64>::zeros(1, 1);
    s.noise_intensity_into(w.as_mut());
    let mut out = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            let mut v = b[(i, 0)] * w[(0, 0)] * b[(j, 0)];
            for l in 0..n {
                v += a[(i, l)] * k[l][j] + k[i][l] * a[(j, l)];
            }
            out[i][j] = v;
        }
    }
    out
}

fn axpy(k: &M, h: f64, d: &M) -> M {
    k.iter()
        .zip(d)
        .map(|(r, dr)| r.iter().zip(dr).map(|(x, y)| x + h * y).collect())
        .collect()
}

/// Classical RK4 on the covariance ODE; returns `(t, c K cᵀ)` for outputs 0 and 1 at every
/// step.
fn rk4<S: LinearSystem + OutputMap>(s: &S, k0: M, t_end: f64, steps: usize) -> Vec<[f64; 3]> {
    let h = t_end / steps as f64;
    let mut k = k0;
    let mut out = Vec::with_capacity(steps + 1);
    let record = |t: f64, k: &M| {
        let c = output_rows(s, t);
        let n = k.len();
        let mut q = [t, 0.0, 0.0];
        for r in 0..2 {
            for i in 0..n {
                for j in 0..n {
                    q[r + 1] += c[r][i] * k[i][j] * c[r][j];
                }
            }
        }
        q
    };
    out.push(record(0.0, &k));
    for step in 0..steps {
        let t = h * step as f64;
        let k1 = cov_rhs(s, t, &k);
        let k2 = cov_rhs(s, t + h / 2.0, &axpy(&k, h / 2.0, &k1));
        let k3 = cov_rhs(s, t + h / 2.0, &axpy(&k, h / 2.0, &k2));
        let k4 = cov_rhs(s, t + h, &axpy(&k, h, &k3));
        let n = k.len();
        for i in 0..n {
            for j in 0..n {
                k[i][j] += h / 6.0 * (k1[i][j] + 2.0 * k2[i][j] + 2.0 * k3[i][j] + k4[i][j]);
            }
        }
        out.push(record(t + h, &k));
    }
    out
}

fn max_rel_drift(hist: &[[f64; 3]], col: usize) -> f64 {
    let v0 = hist[0][col];
    hist.iter().map(|q| rel(q[col], v0)).fold(0.0, f64::max)
}

#[test]
fn model_x_keeps_track_variance_stationary_and_f_does_not() {
    let ore = OreB176::paper(IrregularityLevel::Low);
    let var0 = ore.closed_form_variance();
    let paper = SinusoidalSpeed::paper();
    let fast = SinusoidalSpeed::new(V_PAPER, 0.4, 2.5).unwrap(); // a 5 s speed cycle
    // Hard braking from a table, and a closure (a speed ramp).
    let table =
        PiecewiseLinearSpeed::new(vec![0.0, 2.0, 4.0, 6.0], vec![10.0, 40.0, 40.0, 5.0]).unwrap();
    let ramp = FnSpeed::new(|t: f64| 5.0 + 3.0 * t, 0.0, 8.0, 81).unwrap();
    let cases: [(&dyn SpeedProfile, f64, usize, f64); 4] = [
        (&paper, 120.0, 24_000, 1e-4),
        (&fast, 10.0, 20_000, 1e-2),
        (&table, 8.0, 16_000, 1e-2),
        (&ramp, 8.0, 16_000, 1e-2),
    ];
    // Independent reference (scipy DOP853, rtol 1e-12): tests/reference/excitation_model_f_drift.py
    let f_reference = [Some(4.375450672895e-4), Some(1.986732196179e-2), None, None];
    for ((speed, t_end, steps, f_min_drift), f_ref) in cases.into_iter().zip(f_reference) {
        let x = ProfileInput::new(&ore, speed, MovingInput::Exact).unwrap();
        let f = ProfileInput::new(&ore, speed, MovingInput::Frozen).unwrap();
        let hx = rk4(
            &x,
            to_rows(&x.stationary_covariance(0.0).unwrap()),
            t_end,
            steps,
        );
        let hf = rk4(
            &f,
            to_rows(&f.stationary_covariance(0.0).unwrap()),
            t_end,
            steps,
        );
        assert!(rel(hx[0][1], var0) < 1e-12 && rel(hf[0][1], var0) < 1e-12);
        let dx = max_rel_drift(&hx, 1);
        let df = max_rel_drift(&hf, 1);
        eprintln!("t_end = {t_end}: max relative drift of Var(u): X {dx:e}, F {df:e}");
        assert!(dx < 1e-12, "model X drifts by {dx:e}");
        assert!(
            df > f_min_drift,
            "model F drift {df:e} should exceed {f_min_drift:e}"
        );
        assert!(df > 1e6 * dx.max(1e-16));
        if let Some(r) = f_ref {
            assert!(rel(df, r) < 1e-6, "model F drift {df:e} vs reference {r:e}");
        }
        // u̇ of model X follows v(t)² Var(du/dx) exactly.
        let slope_var =
            PI * ore.coefficient() * ore.omega_c().powi(2) / (ore.omega_r() + ore.omega_c());
        for q in hx.iter().step_by(997) {
            let v = speed.speed(q[0]);
            assert!(rel(q[2], v * v * slope_var) < 1e-11);
        }
    }
}

#[test]
fn constant_speed_models_f_and_x_coincide() {
    let v = ConstantSpeed::new(V_PAPER).unwrap();
    // ORE (order 2) and a cross-level-like spectrum of order 3 (tests the general O(v)).
    let spectra: Vec<RationalSpectrum> = vec![
        OreB176::paper(IrregularityLevel::High).rational(),
        cross_level_like(),
    ];
    for spec in &spectra {
        let x = ProfileInput::new(spec, v, MovingInput::Exact).unwrap();
        let f = ProfileInput::new(spec, v, MovingInput::Frozen).unwrap();
        assert!(x.is_time_invariant() && f.is_time_invariant());
        let n = x.state_dim();
        let zero = vec![vec![0.0; n]; n];
        let hx = rk4(&x, zero.clone(), 2.0, 4000);
        let hf = rk4(&f, zero, 2.0, 4000);
        for (a, b) in hx.iter().zip(&hf).skip(1) {
            assert!(rel(a[1], b[1]) < 1e-9, "Var(u): {} vs {}", a[1], b[1]);
            assert!(rel(a[2], b[2]) < 1e-9, "Var(u'): {} vs {}", a[2], b[2]);
        }
        // Stationary states agree and equal the spectrum's variance.
        let kx = x.stationary_covariance(0.0).unwrap();
        let kf = f.stationary_covariance(0.0).unwrap();
        let (cx, cf) = (output_rows(&x, 0.0), output_rows(&f, 0.0));
        for r in 0..2 {
            assert!(rel(quad_form(&cx, r, &kx), quad_form(&cf, r, &kf)) < 1e-12);
        }
        assert!(rel(quad_form(&cx, 0, &kx), spec.variance().unwrap()) < 1e-12);
        // Stationary covariances really are stationary: the RHS vanishes.
        for (k, sys) in [(&kf, &f), (&kx, &x)] {
            let r = cov_rhs(sys, 0.0, &to_rows(k));
            let scale = k.norm_max();
            for row in &r {
                for &e in row {
                    assert!(e.abs() < 1e-12 * scale, "{e}");
                }
            }
        }
    }
}

#[test]
fn frozen_model_is_the_corrected_paper_filter() {
    let ore = OreB176::paper(IrregularityLevel::Low);
    let (a, b) = (ore.omega_r(), ore.omega_c());
    let speed = SinusoidalSpeed::paper();
    let f = ProfileInput::new(&ore, speed, MovingInput::Frozen).unwrap();
    let x = ProfileInput::new(&ore, speed, MovingInput::Exact).unwrap();
    let mut am = Mat::<f64>::zeros(2, 2);
    let mut bm = Mat::<f64>::zeros(2, 1);
    for t in [0.0, 30.0, 60.0, 100.0] {
        let v = speed.speed(t);
        f.drift_into(t, am.as_mut());
        f.diffusion_into(t, bm.as_mut());
        let want = [[0.0, 1.0], [-a * b * v * v, -(a + b) * v]];
        for i in 0..2 {
            for j in 0..2 {
                assert!((am[(i, j)] - want[i][j]).abs() < 1e-14 * (1.0 + want[i][j].abs()));
            }
        }
        assert_eq!(bm[(0, 0)], 0.0);
        assert!(rel(bm[(1, 0)], v.powf(1.5)) < 1e-14);
        // Model X: A = v F, B = √v G, output row of u̇ = v [0, 1].
        x.drift_into(t, am.as_mut());
        x.diffusion_into(t, bm.as_mut());
        assert!(rel(am[(1, 0)], -a * b * v) < 1e-14 && rel(am[(0, 1)], v) < 1e-14);
        assert!(rel(bm[(1, 0)], v.sqrt()) < 1e-14);
        let c = output_rows(&x, t);
        assert_eq!(c[0], vec![1.0, 0.0]);
        assert!(c[1][0] == 0.0 && rel(c[1][1], v) < 1e-15);
    }
    assert!(f.is_output_constant() && !x.is_output_constant());
    assert_eq!(ProfileInput::<SinusoidalSpeed>::U, 0);
    assert_eq!(ProfileInput::<SinusoidalSpeed>::U_DOT, 1);
}

// ---------------------------------------------------------------------------------------
// Bad input → typed errors
// ---------------------------------------------------------------------------------------

#[test]
fn every_bad_input_gets_its_typed_error() {
    use Error::*;
    // Speeds.
    assert!(matches!(ConstantSpeed::new(0.0), Err(NonPositive { .. })));
    assert!(matches!(ConstantSpeed::new(-3.0), Err(NonPositive { .. })));
    assert!(matches!(
        ConstantSpeed::new(f64::NAN),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        ConstantSpeed::new(f64::INFINITY),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        SinusoidalSpeed::new(-1.0, 0.4, 120.0),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        SinusoidalSpeed::new(10.0, 0.4, 0.0),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        SinusoidalSpeed::new(10.0, 1.0, 120.0),
        Err(OutOfRange { .. })
    ));
    assert!(matches!(
        SinusoidalSpeed::new(10.0, f64::NAN, 120.0),
        Err(OutOfRange { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![], vec![]),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![0.0], vec![1.0]),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![0.0, 2.0, 1.0], vec![1.0, 1.0, 1.0]),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![0.0, 1.0, 1.0], vec![1.0, 1.0, 1.0]),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![0.0, 1.0], vec![1.0]),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![0.0, 1.0], vec![1.0, 0.0]),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        PiecewiseLinearSpeed::new(vec![0.0, f64::NAN], vec![1.0, 1.0]),
        Err(NonFinite { .. })
    ));
    assert!(matches!(
        FnSpeed::new(|t| 5.0 - t, 0.0, 10.0, 11),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        FnSpeed::new(|_| f64::NAN, 0.0, 1.0, 3),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        FnSpeed::new(|_| 1.0, 1.0, 1.0, 3),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        FnSpeed::new(|_| 1.0, 0.0, 1.0, 1),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        FnSpeed::new(|_| 1.0, f64::NAN, 1.0, 3),
        Err(NonFinite { .. })
    ));
    // Spectra.
    assert!(matches!(
        OreB176::with_coefficient(f64::NAN, Sidedness::OneSided),
        Err(NonFinite { .. })
    ));
    assert!(matches!(
        OreB176::with_coefficient(-1e-7, Sidedness::OneSided),
        Err(Negative { .. })
    ));
    assert!(matches!(
        OreB176::with_corners(1e-7, 0.0, 0.8, Sidedness::OneSided),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        SpectralLevel::new(-1.0, Convention::TWO_SIDED_ANGULAR),
        Err(Negative { .. })
    ));
    assert!(matches!(
        SpectralLevel::new(f64::NAN, Convention::TWO_SIDED_ANGULAR),
        Err(NonFinite { .. })
    ));
    let c = Convention::ONE_SIDED_ANGULAR;
    // Unstable spectral factor s² − s + 1.
    assert!(matches!(
        RationalSpectrum::new(1.0, &[1.0], &[1.0, -1.0, 1.0], c),
        Err(Unstable { .. })
    ));
    assert!(matches!(
        RationalSpectrum::new(1.0, &[1.0, 1.0], &[1.0, 1.0], c),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        RationalSpectrum::new(1.0, &[0.0], &[1.0, 1.0], c),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        RationalSpectrum::new(1.0, &[1.0], &[1.0], c),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        RationalSpectrum::new(-1.0, &[1.0], &[1.0, 1.0], c),
        Err(Negative { .. })
    ));
    assert!(matches!(
        RationalSpectrum::new(1.0, &[f64::NAN], &[1.0, 1.0], c),
        Err(NonFinite { .. })
    ));
    assert!(matches!(
        RationalSpectrum::from_factors(1.0, &[], &[Factor::FirstOrder { corner: 0.0 }], c),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        RationalSpectrum::from_factors(1.0, &[], &[Factor::Derivative], c),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        RationalSpectrum::from_factors(1.0, &[], &[], c),
        Err(InvalidModel { .. })
    ));
    assert!(matches!(
        RationalSpectrum::from_factors(
            1.0,
            &[],
            &[Factor::SecondOrder {
                natural: 1.0,
                damping: 0.0
            }],
            c
        ),
        Err(NonPositive { .. })
    ));
    // Shaping filters.
    let mut unstable = Mat::<f64>::zeros(2, 2);
    unstable[(0, 1)] = 1.0;
    unstable[(1, 0)] = -1.0;
    assert!(matches!(
        ShapingFilter::new(unstable.clone(), vec![0.0, 1.0], vec![1.0, 0.0], 1.0),
        Err(Unstable { .. })
    ));
    unstable[(1, 1)] = -1.0;
    assert!(matches!(
        ShapingFilter::new(unstable.clone(), vec![0.0, 1.0], vec![1.0], 1.0),
        Err(DimensionMismatch { .. })
    ));
    assert!(matches!(
        ShapingFilter::new(unstable.clone(), vec![0.0, 1.0], vec![1.0, 0.0], -1.0),
        Err(Negative { .. })
    ));
    assert!(matches!(
        ShapingFilter::new(unstable, vec![0.0, f64::INFINITY], vec![1.0, 0.0], 1.0),
        Err(NonFinite { .. })
    ));
    // Kanai–Tajimi.
    let lvl = SpectralLevel::new(1.0, Convention::TWO_SIDED_ANGULAR).unwrap();
    assert!(matches!(
        KanaiTajimi::new(0.0, 1.0, 1.0, lvl),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        KanaiTajimi::new(1.0, -1.0, 1.0, lvl),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        KanaiTajimi::new(1.0, 1.0, f64::NAN, lvl),
        Err(NonPositive { .. })
    ));
    let ore = OreB176::paper(IrregularityLevel::Low);
    assert!(matches!(
        KanaiTajimi::matching_ore(&ore, 0.0),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        KanaiTajimi::matching_ore(&ore, f64::NAN),
        Err(NonPositive { .. })
    ));
    assert!(matches!(
        KanaiTajimi::matching(&cross_level_like(), 10.0),
        Err(InvalidModel { .. })
    ));
    // Moving inputs: first-order filter, and a slope carrying white noise (H G ≠ 0).
    let v = ConstantSpeed::new(10.0).unwrap();
    let first = RationalSpectrum::new(1.0, &[1.0], &[1.0, 1.0], c).unwrap();
    assert!(matches!(
        ProfileInput::new(&first, v, MovingInput::Exact),
        Err(InvalidModel { .. })
    ));
    let rel_deg_one = RationalSpectrum::new(1.0, &[0.0, 1.0], &[1.0, 2.0, 1.0], c).unwrap();
    assert!(matches!(
        ProfileInput::new(&rel_deg_one, v, MovingInput::Frozen),
        Err(InvalidModel { .. })
    ));
    // Unobservable from u: a pole-zero cancellation (s+1)/((s+1)(s+2)(s+3)).
    let cancel = RationalSpectrum::from_factors(
        1.0,
        &[Factor::FirstOrder { corner: 1.0 }],
        &[
            Factor::FirstOrder { corner: 1.0 },
            Factor::FirstOrder { corner: 2.0 },
            Factor::FirstOrder { corner: 3.0 },
        ],
        c,
    )
    .unwrap();
    assert!(matches!(
        ProfileInput::new(&cancel, v, MovingInput::Frozen),
        Err(Singular { .. })
    ));
    // Messages name the problem.
    let msg = ConstantSpeed::new(-2.0).unwrap_err().to_string();
    assert!(msg.contains("speed") && msg.contains("-2"), "{msg}");
    let _ = FrequencyUnit::Cyclic;
}

// ---------------------------------------------------------------------------------------
// Spectral factorization of a ratio of polynomials in Ω²
// ---------------------------------------------------------------------------------------

#[test]
fn even_polynomial_spectra_are_factorized_exactly() {
    // ORE B176: N = A b², D = (Ω² + a²)(Ω² + b²).
    let ore = OreB176::vertical(IrregularityLevel::Low, Sidedness::OneSided);
    let (a, b, aa) = (ore.omega_r(), ore.omega_c(), ore.coefficient());
    let s = RationalSpectrum::from_even_polynomials(
        &[aa * b * b],
        &[a * a * b * b, a * a + b * b, 1.0],
        Convention::ONE_SIDED_ANGULAR,
    )
    .unwrap();
    assert_eq!(s.order(), 2);
    for w in grid(1e-4, 1e3, 200) {
        assert!(rel(s.density(w), ore.density(w)) < 1e-12);
        assert!(
            rel(
                s.shaping_filter().output_psd_in(w, s.convention()),
                ore.density(w)
            ) < 1e-12
        );
    }
    assert!(rel(s.variance().unwrap(), ore.closed_form_variance()) < 1e-11);
    let d = s.angular_denominator();
    assert!(rel(d[1], a + b) < 1e-12 && rel(d[0], a * b) < 1e-12);

    // The cross-level-like shape: N = κ Ω², D = Π(Ω² + c²), with a root of N at Ω² = 0.
    let cl = cross_level_like();
    let k = 4.032e-7 * 0.8246f64.powi(2) / 0.75f64.powi(2);
    let (c1, c2, c3) = (0.0206f64.powi(2), 0.8246f64.powi(2), 0.438f64.powi(2));
    let den = [c1 * c2 * c3, c1 * c2 + c1 * c3 + c2 * c3, c1 + c2 + c3, 1.0];
    let s = RationalSpectrum::from_even_polynomials(&[0.0, k], &den, Convention::ONE_SIDED_ANGULAR)
        .unwrap();
    for w in grid(1e-4, 1e3, 200) {
        assert!(rel(s.density(w), cl.density(w)) < 1e-11);
    }
    assert!(ProfileInput::new(&s, ConstantSpeed::new(10.0).unwrap(), MovingInput::Frozen).is_ok());

    // Complex roots in Ω²: S = 1 / (Ω⁴ − Ω² + 1) (two-sided, per cycle/m).
    let s = RationalSpectrum::from_even_polynomials(
        &[1.0],
        &[1.0, -1.0, 1.0],
        Convention::TWO_SIDED_CYCLIC,
    )
    .unwrap();
    for f in grid(1e-3, 1e2, 200) {
        let f2 = f * f;
        let want = 1.0 / (f2 * f2 - f2 + 1.0);
        assert!(rel(s.density(f), want) < 1e-12, "{f}");
        assert!(rel(s.shaping_filter().output_psd_in(f, s.convention()), want) < 1e-12);
    }
    // ∫_{−∞}^{∞} df / (f⁴ − f² + 1) = π (residues at e^{iπ/6}, e^{i5π/6}).
    assert!(rel(s.variance().unwrap(), PI) < 1e-12);

    // Bad even polynomials.
    let c = Convention::ONE_SIDED_ANGULAR;
    let bad = |n: &[f64], d: &[f64]| RationalSpectrum::from_even_polynomials(n, d, c);
    assert!(matches!(
        bad(&[1.0], &[-1.0, 1.0]),
        Err(Error::InvalidModel { .. })
    )); // pole at Ω = 1
    assert!(matches!(
        bad(&[-1.0, 1.0], &[1.0, 1.0, 1.0]),
        Err(Error::InvalidModel { .. })
    )); // zero at Ω = 1
    assert!(matches!(
        bad(&[-1.0], &[1.0, 1.0]),
        Err(Error::InvalidModel { .. })
    )); // negative
    assert!(matches!(
        bad(&[1.0, 1.0], &[1.0, 1.0]),
        Err(Error::InvalidModel { .. })
    )); // no decay
    assert!(matches!(
        bad(&[1.0], &[0.0, 1.0]),
        Err(Error::InvalidModel { .. })
    )); // pole at 0
    assert!(matches!(
        bad(&[0.0], &[1.0, 1.0]),
        Err(Error::InvalidModel { .. })
    )); // zero
    assert!(matches!(
        bad(&[f64::NAN], &[1.0, 1.0]),
        Err(Error::NonFinite { .. })
    ));
}
