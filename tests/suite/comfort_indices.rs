//! Comfort indices: the weighted r.m.s. from the covariance against frequency-domain
//! integrals, VDV and Sperling's index in closed form, and the path statistics (window r.m.s.,
//! sample VDV, EN 12299 P95) against the covariance within Monte Carlo confidence.

use faer::{Mat, mat};
use randvib::comfort::{
    Weighting, WindowedPaths, n_mv, percentile, sperling_history, sperling_index, vdv_gaussian,
    weigh, window_rms,
};
use randvib::covariance::{Exponential, Schedule, TimeGrid, output_std, stationary_covariance};
use randvib::{OutputMap, StateSpace};
use std::f64::consts::PI;

const F0: f64 = 1.5;
const ZETA: f64 = 0.1;

/// A stand-in acceleration: a 1.5 Hz oscillator's displacement driven by unit white noise.
fn source() -> StateSpace {
    let w0 = 2.0 * PI * F0;
    StateSpace::new(
        mat![[0.0, 1.0], [-w0 * w0, -2.0 * ZETA * w0]],
        mat![[0.0], [1.0]],
        mat![[1.0]],
    )
    .unwrap()
    .with_outputs(mat![[1.0, 0.0]])
    .unwrap()
}

/// Two-sided density (per rad/s) of the source output: `|1/(ω₀² − ω² + 2iζω₀ω)|² W/2π`.
fn source_psd(omega: f64) -> f64 {
    let w0 = 2.0 * PI * F0;
    let re = w0 * w0 - omega * omega;
    let im = 2.0 * ZETA * w0 * omega;
    1.0 / (re * re + im * im) / (2.0 * PI)
}

/// `∫_{−∞}^{∞} |H(ω)|² S(ω) dω` by Simpson's rule in `ln ω` over 1e-4 … 1e5 rad/s.
fn weighted_variance(w: &Weighting) -> f64 {
    let (a, b) = (1e-4f64.ln(), 1e5f64.ln());
    let n = 200_000;
    let h = (b - a) / n as f64;
    let g = |u: f64| {
        let om = u.exp();
        let hw = w.response(om / (2.0 * PI)).norm_sqr();
        hw * source_psd(om) * om
    };
    let mut s = g(a) + g(b);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * g(a + i as f64 * h);
    }
    2.0 * s * h / 3.0
}

fn output_variances(sys: &impl OutputMap, k: &Mat<f64>) -> Vec<f64> {
    let n = k.nrows();
    let mut c = Mat::zeros(sys.output_dim(), n);
    sys.output_into(0.0, c.as_mut());
    (0..c.nrows())
        .map(|i| {
            let mut v = 0.0;
            for a in 0..n {
                for b in 0..n {
                    v += c[(i, a)] * k[(a, b)] * c[(i, b)];
                }
            }
            v
        })
        .collect()
}

#[test]
fn stationary_weighted_rms_matches_frequency_integral() {
    let filters = vec![
        Weighting::wk(),
        Weighting::wd(),
        Weighting::wb_en12299(),
        Weighting::sperling_vertical(),
    ];
    let sys = weigh(
        source(),
        filters
            .clone()
            .into_iter()
            .map(|_| Weighting::wk())
            .collect(),
    )
    .err()
    .map(|_| ());
    // One output cannot feed four weightings.
    assert!(sys.is_some());
    for w in filters {
        let sys = weigh(source(), vec![w.clone()]).unwrap();
        let k = stationary_covariance(&sys, 0.0).unwrap();
        let v = output_variances(&sys, &k);
        let reference = weighted_variance(&w);
        assert!(
            (v[0] / reference - 1.0).abs() < 1e-7,
            "{}: covariance {} vs frequency integral {reference}",
            w.name(),
            v[0]
        );
        // The unweighted output: ζ-oscillator closed form W / (4 ζ ω₀³).
        let w0 = 2.0 * PI * F0;
        assert!((v[1] / (1.0 / (4.0 * ZETA * w0.powi(3))) - 1.0).abs() < 1e-10);
    }
}

#[test]
fn propagated_weighted_rms_reaches_stationary_value_and_vdv_closed_form() {
    let sys = weigh(source(), vec![Weighting::wk()]).unwrap();
    let n = randvib::LinearSystem::state_dim(&sys);
    let k_st = stationary_covariance(&sys, 0.0).unwrap();
    let sigma = output_variances(&sys, &k_st)[0].sqrt();
    let grid = TimeGrid::spanning(0.0, 40.0, 0.01).unwrap();
    let mut solver = Exponential::new(&sys).unwrap();
    let hist = output_std(
        &sys,
        &mut solver,
        Mat::<f64>::zeros(n, n).as_ref(),
        &grid,
        &sys,
        &Schedule::EverySteps(10),
    )
    .unwrap();
    let aw = hist.output(0);
    assert!((aw.last().unwrap() / sigma - 1.0).abs() < 1e-9);
    // From the stationary state the r.m.s. stays constant and VDV(T) = (3σ⁴T)^{1/4}.
    let hist = output_std(
        &sys,
        &mut solver,
        k_st.as_ref(),
        &grid,
        &sys,
        &Schedule::EverySteps(10),
    )
    .unwrap();
    let aw = hist.output(0);
    for &a in &aw {
        assert!((a / sigma - 1.0).abs() < 1e-9);
    }
    let vdv = vdv_gaussian(&hist.times, &aw).unwrap();
    let closed = (3.0 * sigma.powi(4) * 40.0).powf(0.25);
    assert!((vdv.last().unwrap() / closed - 1.0).abs() < 1e-9);
    assert_eq!(vdv[0], 0.0);
}

#[test]
fn vdv_of_a_ramp_is_integrated_exactly_enough() {
    // σ(t) = t on [0, 1]: ∫ 3 t⁴ dt = 3/5.
    let times: Vec<f64> = (0..=1000).map(|i| i as f64 / 1000.0).collect();
    let vdv = vdv_gaussian(&times, &times).unwrap();
    assert!((vdv.last().unwrap() / 0.6f64.powf(0.25) - 1.0).abs() < 1e-6);
    assert!(vdv_gaussian(&times, &times[1..]).is_err());
    assert!(vdv_gaussian(&[0.0, 0.0], &[1.0, 1.0]).is_err());
    assert!(vdv_gaussian(&[0.0, 1.0], &[1.0, -1.0]).is_err());
}

#[test]
fn sperling_index_units_and_convention() {
    // σ_B = 0.1 m/s² = 10 cm/s²: W = (2 · 100)^0.15.
    assert!((sperling_index(0.1) - 200f64.powf(0.15)).abs() < 1e-12);
    // Doubling σ raises W by 2^0.3.
    assert!((sperling_index(0.2) / sperling_index(0.1) - 2f64.powf(0.3)).abs() < 1e-12);
    assert_eq!(sperling_history(&[0.1, 0.2]).len(), 2);
}

#[test]
fn window_rms_percentile_and_nmv() {
    let x: Vec<f64> = (0..1000).map(|i| if i < 500 { 1.0 } else { 2.0 }).collect();
    let r = window_rms(&x, 0.01, 5.0).unwrap();
    assert_eq!(r, vec![1.0, 2.0]);
    assert!(window_rms(&x, 0.01, 20.0).is_err());
    let v: Vec<f64> = (1..=21).map(f64::from).collect();
    assert!((percentile(&v, 0.95).unwrap() - 20.0).abs() < 1e-12);
    assert!((percentile(&v, 0.5).unwrap() - 11.0).abs() < 1e-12);
    assert!(percentile(&[], 0.5).is_err());
    assert!(percentile(&v, 1.5).is_err());
    assert!((n_mv(0.0, 0.0, 0.1) - 0.6).abs() < 1e-15);
    assert!((n_mv(0.03, 0.04, 0.0) - 0.3).abs() < 1e-15);
}

/// Monte Carlo: the window mean squares average to σ² and the sample `∫a⁴` to `3σ⁴T`, within
/// their confidence intervals; the P95 of the 5-s r.m.s. values lies where the window
/// distribution puts it.
#[test]
fn path_statistics_agree_with_the_covariance() {
    let sys = weigh(source(), vec![Weighting::wk()]).unwrap();
    let k_st = stationary_covariance(&sys, 0.0).unwrap();
    let var = output_variances(&sys, &k_st);
    let (duration, paths) = (300.0, 200);
    let run = WindowedPaths::new(0.0, duration, 0.005, 5.0, paths)
        .unwrap()
        .with_seed(2026)
        .with_initial_covariance(k_st.clone())
        .unwrap()
        .run(&sys, &sys)
        .unwrap();
    assert_eq!(run.windows(), 60);
    for (o, &v) in var.iter().enumerate() {
        // Mean square over all windows and paths.
        let ms: Vec<f64> = (0..paths)
            .map(|p| run.rms(p, o).iter().map(|r| r * r).sum::<f64>() / 60.0)
            .collect();
        let (m, se) = mean_se(&ms);
        assert!(
            (m - v).abs() < 4.0 * se,
            "output {o}: mean square {m} ± {se} vs σ² {v}"
        );
        // Sample fourth-power integrals: E[∫a⁴] = 3σ⁴T.
        let f4: Vec<f64> = (0..paths)
            .map(|p| run.fourth_power_integral(p, o))
            .collect();
        let (m4, se4) = mean_se(&f4);
        let expect = 3.0 * v * v * duration;
        assert!(
            (m4 - expect).abs() < 4.0 * se4,
            "output {o}: ∫a⁴ {m4} ± {se4} vs {expect}"
        );
    }
    // P95 of the 60 window r.m.s. values of a_w: against the stationary Satterthwaite
    // reference (window mean square as a scaled χ² with the exact mean and variance from the
    // autocovariance), Wilson–Hilferty quantile.
    let p95: Vec<f64> = (0..paths).map(|p| run.p95(p, 0).unwrap()).collect();
    let (m95, se95) = mean_se(&p95);
    let reference = satterthwaite_p95(&sys, &k_st, 5.0);
    eprintln!(
        "a_w σ = {:.6e}; P95 of 5-s r.m.s.: Monte Carlo {m95:.6e} ± {se95:.1e}, stationary approximation {reference:.6e}",
        var[0].sqrt()
    );
    assert!(
        (m95 / reference - 1.0).abs() < 0.03,
        "P95 of 5-s r.m.s.: Monte Carlo {m95} ± {se95} vs stationary approximation {reference}"
    );
    assert!(m95 > var[0].sqrt());
}

/// The 95th percentile of the `window`-second r.m.s. of output 0 of a stationary system:
/// `r² ≈ Gamma` with mean `σ²` and variance `(4/T²) ∫₀ᵀ (T − τ) R(τ)² dτ`,
/// `R(τ) = c e^{Aτ} K cᵀ`.
fn satterthwaite_p95(
    sys: &(impl randvib::LinearSystem + OutputMap),
    k: &Mat<f64>,
    window: f64,
) -> f64 {
    let n = k.nrows();
    let mut a = Mat::zeros(n, n);
    sys.drift_into(0.0, a.as_mut());
    let mut c = Mat::zeros(sys.output_dim(), n);
    sys.output_into(0.0, c.as_mut());
    let steps = 5000;
    let h = window / steps as f64;
    let phi = randvib::linalg::expm::expm((&a * faer::Scale(h)).as_ref()).unwrap();
    let mut v: Vec<f64> = (0..n)
        .map(|i| (0..n).map(|j| k[(i, j)] * c[(0, j)]).sum())
        .collect();
    let mut integral = 0.0;
    let mut prev = 0.0;
    for step in 0..=steps {
        let tau = step as f64 * h;
        let r: f64 = (0..n).map(|i| c[(0, i)] * v[i]).sum();
        let g = (window - tau) * r * r;
        if step > 0 {
            integral += 0.5 * h * (prev + g);
        }
        prev = g;
        v = (0..n)
            .map(|i| (0..n).map(|j| phi[(i, j)] * v[j]).sum())
            .collect();
    }
    let mean = prev_variance(&c, k);
    let var = 4.0 * integral / (window * window);
    let nu = 2.0 * mean * mean / var;
    let z = 1.6448536269514722;
    let chi = nu * (1.0 - 2.0 / (9.0 * nu) + z * (2.0 / (9.0 * nu)).sqrt()).powi(3);
    (var / mean / 2.0 * chi).sqrt()
}

fn prev_variance(c: &Mat<f64>, k: &Mat<f64>) -> f64 {
    let n = k.nrows();
    let mut s = 0.0;
    for a in 0..n {
        for b in 0..n {
            s += c[(0, a)] * k[(a, b)] * c[(0, b)];
        }
    }
    s
}

fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}
