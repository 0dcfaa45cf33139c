//! From the covariance history to the engineer's answer: output second moments, spectral
//! moments, crossing rates, first passage, extremes and fatigue damage of Gaussian outputs,
//! with sample-path accumulators to check them by simulation.
//!
//! Throughout, `x = c(t) y` is an output of `ẏ = A y + B w + f`,
//! `E[w(t) w(s)ᵀ] = W δ(t − s)`, with state mean `m_y` and covariance `K`, and `Q = B W Bᵀ`.
//!
//! ```
//! use randvib::faer::mat;
//! use randvib::response::*;
//! use randvib::StateSpace;
//! // SDOF x'' + 2ζω x' + ω² x = w, ω = 2, ζ = 0.05, W = 2π S₀ with S₀ = 1.
//! let w = mat![[2.0 * std::f64::consts::PI]];
//! let sys = StateSpace::new(mat![[0.0, 1.0], [-4.0, -0.2]], mat![[0.0], [1.0]], w)?;
//! let sm = spectral_moments(&sys, 0.0, &[1.0, 0.0])?;
//! let sigma = sm.l0.sqrt();
//! // Stationary crossings of 2σ and the first-passage probability of |x| > 3σ over 100 s.
//! let cm = CrossingMoments::new(0.0, 0.0, sigma, sm.l2.sqrt(), 0.0)?;
//! let nu = up_crossing_rate(&cm, 2.0 * sigma)?;
//! assert!((nu - sm.zero_upcrossing_rate() * (-2.0f64).exp()).abs() < 1e-12);
//! let history: Vec<_> = (0..=100)
//!     .map(|i| ResponsePoint::new(i as f64, cm, sm.q()))
//!     .collect::<Result<_, _>>()?;
//! let barrier = Barrier::Double(3.0 * sigma);
//! let pf = first_passage(&history, barrier, Method::Vanmarcke, Start::Stationary)?;
//! assert!(pf[100] > 0.0 && pf[100] < 1.0);
//! # Ok::<(), randvib::Error>(())
//! ```
//!
//! ## Output moments ([`OutputRows`])
//! $$ \dot x = d_1 y + c f + c B w, \qquad d_1 = c A + \dot c, $$
//! so `ẋ` is a process with finite variance only when `c B = 0`, tested scale-aware as
//! $$ \frac{\sqrt{c Q c^\mathsf T}}{\sqrt{\sum_j \big(\sum_i |c_i B_{ij}|\big)^2 W_{jj}}} \le 10^{-8}. $$
//! Otherwise [`Error::NoDerivative`](crate::Error::NoDerivative) (append a filter state). Then
//! $$ \sigma_x^2 = c K c^\mathsf T, \quad \sigma_{\dot x}^2 = d_1 K d_1^\mathsf T, \quad
//!    \rho = \frac{c K d_1^\mathsf T}{\sigma_x \sigma_{\dot x}}, \quad
//!    m = c\\, m_y, \quad \dot m = d_1 m_y + c f, $$
//! and, when also `d₁ B = 0`, `d₂ = d₁ A + ḋ₁`, `σ_ẍ² = d₂ K d₂ᵀ`. For a constant `c`,
//! `ḋ₁ = c Ȧ` with the system's own
//! [`drift_rate_into`](crate::LinearSystem::drift_rate_into) where it provides one (the
//! crate's moving inputs and vehicles do); otherwise derivatives of a time-dependent `c(t)` or
//! `A(t)` are central differences. For constant ones the rows are exact.
//!
//! ## Stationary spectral moments ([`spectral_moments`], [`output_psd`])
//! Frozen at `t`, with `H_c(ω) = c (iωI − A)^{-1} B`, the two-sided PSD (per rad/s) is
//! $$ S(\omega) = \frac{1}{2\pi} H_c(\omega)\\, W\\, H_c(\omega)^*, \qquad
//!    \sigma_x^2 = \int_{-\infty}^{\infty} S\\, d\omega, $$
//! (a white noise of two-sided PSD `S₀` has `W = 2π S₀`) and the one-sided `G = 2S`. The
//! spectral moments are `λ_j = ∫₀^∞ ω^j G(ω) dω`; with the stationary covariance `K∞`
//! (`A K∞ + K∞ Aᵀ + Q = 0`),
//! $$ \lambda_0 = c K_\infty c^\mathsf T, \quad \lambda_2 = (cA) K_\infty (cA)^\mathsf T, \quad
//!    \lambda_4 = (cA^2) K_\infty (cA^2)^\mathsf T \ (cAB = 0). $$
//! `λ₁` is not a covariance (it is `E[x \dot{\hat x}]`, `x̂` the Hilbert transform). With
//! `A = V Λ V⁻¹`, `u = cV`, `M = V⁻¹ Q V⁻*`, partial fractions of
//! `ω/((iω − a)(−iω − b̄))` integrated to `Ω → ∞` give (the `log Ω` terms cancel because
//! `Σ u_j M_{jk} ū_k = c Q cᵀ = 0`)
//! $$ \lambda_1 = \frac{1}{\pi}\\,\mathrm{Re} \sum_{j,k} u_j M_{jk} \bar u_k\\,
//!    \frac{-\big[a \operatorname{Log}(i a) + \bar b \operatorname{Log}(-i \bar b)\big]}{a + \bar b},
//!    \qquad a = \lambda_j,\ b = \lambda_k. $$
//! For the oscillator `ẍ + 2ζω_n ẋ + ω_n² x = w` it reduces to
//! $$ \lambda_1 = \lambda_0\\, \frac{\omega_n}{\sqrt{1 - \zeta^2}}
//!    \Big[1 - \frac{2}{\pi} \arctan \frac{\zeta}{\sqrt{1 - \zeta^2}}\Big]. $$
//! A defective (critically damped) `A` gives
//! [`Error::IllConditioned`](crate::Error::IllConditioned).
//!
//! ## Non-stationary λ₁(t) ([`envelope_moments`]; Di Paola & Petrucci 1990)
//! For a time-invariant system from rest the pre-envelope covariance `C = E[y ỹᵀ]`
//! (`ỹ` driven by the Hilbert transform of the noise) obeys
//! $$ \dot C = A C + C A^\mathsf T + D(t), \qquad
//!    D(t) = \frac{1}{\pi}\int_0^t \frac{e^{A\tau} Q - Q e^{A^\mathsf T \tau}}{\tau}\\, d\tau,
//!    \qquad \lambda_1(t) = c\\, C(t)\\, d_1^\mathsf T, $$
//! with `1/τ ≈ Σ_l a_l e^{−b_l τ}`, `b_l = e^{x_l}`, `a_l = Δx b_l` (trapezoidal rule in
//! `x = ln u` of `∫₀^∞ e^{−uτ} du`) turning the memory into auxiliary matrix states.
//!
//! ## Crossing rates ([`up_crossing_rate`]; Rice 1944)
//! $$ \nu^+(b, t) = \frac{\varphi(u)}{\sigma_x}\big[s\\,\varphi(\eta) + \mu\\,\Phi(\eta)\big],\quad
//!    u = \frac{b - m}{\sigma_x},\ s = \sigma_{\dot x}\sqrt{1 - \rho^2},
//!    \ \mu = \dot m + \rho \sigma_{\dot x} u,\ \eta = \mu / s. $$
//! Down-crossings of `b` are the up-crossings of `−b` by `−x`; the double barrier `±b` has
//! `ν_b = ν⁺(b) + ν⁻(−b)`. For `σ_x = 0` (a deterministic output) `ν⁺ = 0` (exact for
//! `b ≠ m`), for `s = 0` `ν⁺ = φ(u) max(μ, 0)/σ_x`; never NaN.
//!
//! ## First passage ([`first_passage`]; Vanmarcke 1975)
//! $$ P_f(T) = 1 - L_0 \exp\Big(-\int_0^T h(t)\\, dt\Big) \quad\text{(trapezoidal rule)}. $$
//! Poisson: `h = ν` (`ν⁺` single, `ν_b` double barrier). Vanmarcke, made non-stationary:
//! $$ h(t) = \nu\\, \frac{1 - \exp\big(-c\\, q(t)^{1.2}\\, r(t)\big)}{1 - e^{-r(t)^2/2}}, \qquad
//!    c = \sqrt{\pi/2}\ \text{(double)},\ \sqrt{2\pi}\ \text{(single)}, $$
//! `r = (b − m)/σ_x` (single), `(b − |m|)/σ_x` (double), `h = ∞` for `r ≤ 0`, `h = 0` for
//! `σ_x = 0`. `L₀ = 1` from rest; from a stationary start `L₀ = 1 − e^{−r₀²/2}` (Vanmarcke) or
//! the Gaussian probability of starting inside (Poisson). Here `q = √(1 − λ₁²/(λ₀λ₂))` is the
//! stationary or quasi-stationary bandwidth supplied per point.
//!
//! ## Extremes ([`max_abs_stats`]; Davenport 1964, Der Kiureghian 1980)
//! $$ F(b) = P\big(\max_{0 \le t \le T} |x| \le b\big) = L_0 \exp\Big(-\int_0^T h(b, t)\\, dt\Big), \quad
//!    \mathbb E[\max] = \int_0^\infty [1 - F]\\, db, \quad
//!    \mathbb E[\max^2] = \int_0^\infty 2b\\, [1 - F]\\, db. $$
//! Stationary peak factors `p = E[max]/σ_x` with `ν = 2ν₀⁺ = √(λ₂/λ₀)/π`:
//! $$ \text{Davenport: } p = \sqrt{2 \ln \nu T} + \frac{\gamma}{\sqrt{2 \ln \nu T}}, \quad
//!    \sigma_p = \frac{\pi}{\sqrt 6 \sqrt{2 \ln \nu T}}; $$
//! $$ \text{Der Kiureghian: } \nu_e = \begin{cases} (1.63 q^{0.45} - 0.38)\\,\nu & q < 0.69 \\\\ \nu & q \ge 0.69 \end{cases},\quad
//!    p = \sqrt{2 \ln \nu_e T} + \frac{0.5772}{\sqrt{2 \ln \nu_e T}},\quad
//!    \sigma_p = \frac{1.2}{\sqrt{2 \ln \nu_e T}} - \frac{5.4}{13 + (2 \ln \nu_e T)^{3.2}}. $$
//!
//! ## Fatigue ([`damage_rate`]; Dirlik 1985, Benasciutti & Tovo 2005)
//! S–N curve `N sᵏ = C`, `s` the amplitude. Damage per unit time:
//! $$ d_{NB} = \nu_0^+ \frac{(\sqrt{2\lambda_0})^k\\, \Gamma(1 + k/2)}{C}, \qquad
//!    \nu_0^+ = \frac{1}{2\pi}\sqrt{\frac{\lambda_2}{\lambda_0}}. $$
//! Dirlik, with `ν_p = √(λ₄/λ₂)/(2π)`, `x_m = (λ₁/λ₀)√(λ₂/λ₄)`, `α₂ = λ₂/√(λ₀λ₄)`:
//! $$ D_1 = \frac{2(x_m - \alpha_2^2)}{1 + \alpha_2^2},\ R = \frac{\alpha_2 - x_m - D_1^2}{1 - \alpha_2 - D_1 + D_1^2},
//!    \ D_2 = \frac{1 - \alpha_2 - D_1 + D_1^2}{1 - R},\ D_3 = 1 - D_1 - D_2,
//!    \ Q = \frac{1.25(\alpha_2 - D_3 - D_2 R)}{D_1}, $$
//! $$ d_{DK} = \frac{\nu_p \lambda_0^{k/2}}{C}\Big[D_1 Q^k \Gamma(1 + k) + (\sqrt 2)^k \Gamma(1 + k/2)\big(D_2 |R|^k + D_3\big)\Big]. $$
//! Tovo–Benasciutti, with `α₁ = λ₁/√(λ₀λ₂)`:
//! $$ b = \frac{(\alpha_1 - \alpha_2)\big[1.112\\,(1 + \alpha_1\alpha_2 - (\alpha_1 + \alpha_2))\\, e^{2.11\alpha_2} + (\alpha_1 - \alpha_2)\big]}{(\alpha_2 - 1)^2},\qquad
//!    d_{TB} = \big[b + (1 - b)\\,\alpha_2^{k-1}\big]\\, d_{NB}. $$
//! Over a run, `D = ∫ d(t) dt` of the quasi-stationary moments ([`damage_history`]). Dirlik
//! and Tovo–Benasciutti need `λ₄`; where it is infinite,
//! [`Error::InfiniteSpectralMoment`](crate::Error::InfiniteSpectralMoment).
//!
//! ## Sample paths ([`paths`], [`rainflow()`]; ASTM E1049-85)
//! Rainflow counting by the four-point rule on the turning points: for the last four
//! `a, b, c, d`, if `|c − b| ≤ |b − a|` and `|c − b| ≤ |d − c|` then `(b, c)` is a closed cycle
//! and is removed; the residue counts as half cycles. Miner: `D = Σ nᵢ sᵢᵏ / C`, `sᵢ = range/2`.
//!
//! ## Reliability table ([`ReliabilityRecorder`])
//! An observer of the covariance propagation: per recorded time `σ_x`, `ν⁺(b)` and the
//! cumulative `P_f` (Poisson and Vanmarcke, hazards integrated on the fly), at the end
//! `E[max |x|]` and the damage over the run; `K(t)` is not stored. The Monte Carlo engine
//! computes the matching sample statistics in its single pass
//! ([`MonteCarlo::with_path_statistics`](crate::monte_carlo::MonteCarlo::with_path_statistics)).
//!
//! ## Sources
//! S. O. Rice, *Mathematical analysis of random noise*, Bell Syst. Tech. J. 23–24 (1944–45);
//! M. Di Paola, G. Petrucci, J. Appl. Mech. 57 (1990) 218 (pre-envelope covariance);
//! E. H. Vanmarcke, *On the distribution of the first-passage time for normal stationary random
//! processes*, J. Appl. Mech. 42 (1975) 215–220; A. G. Davenport, *Note on the distribution of
//! the largest value of a random function*, Proc. ICE 28 (1964) 187–196; A. Der Kiureghian,
//! *Structural response to stationary excitation*, J. Eng. Mech. Div. 106 (1980) 1195–1213;
//! T. Dirlik, *Application of computers in fatigue analysis*, PhD thesis, Univ. of Warwick
//! (1985); D. Benasciutti, R. Tovo, *Spectral methods for lifetime prediction under wide-band
//! stationary random processes*, Int. J. Fatigue 27 (2005) 867–877; ASTM E1049-85, *Standard
//! practices for cycle counting in fatigue analysis*.

mod crossing;
mod envelope;
mod extremes;
mod fatigue;
mod first_passage;
mod frozen_bandwidth;
mod hazard_levels;
mod hazard_passes;
mod moments;
pub mod paths;
mod pre_envelope;
mod rainflow;
mod recorder;
mod special;
mod spectral;

pub use crossing::{CrossingMoments, down_crossing_rate, out_crossing_rate, up_crossing_rate};
pub use envelope::{ENVELOPE_RATIO_ALLOWANCE, EnvelopeMoments, envelope_moments};
pub use extremes::{
    EXTREMES_QUADRATURE_TOLERANCE, ExtremeStats, davenport, der_kiureghian, max_abs_cdf,
    max_abs_stats, max_abs_stats_panels,
};
pub use fatigue::{
    FatigueMethod, SnCurve, damage_history, damage_rate, dirlik, narrow_band, tovo_benasciutti,
};
pub use first_passage::{Barrier, Method, ResponsePoint, Start, first_passage, hazard};
pub use moments::{FEEDTHROUGH_RTOL, OutputMoments, OutputRows};
pub use paths::{
    CrossingCounter, FirstPassageCounter, MaxAbsRecorder, PathAccumulator, RainflowDamage, TimeBins,
};
pub use pre_envelope::{EnvelopeStart, PreEnvelope};
pub use rainflow::{Cycle, Rainflow, miner_damage, rainflow};
pub use recorder::{
    Bandwidth, ENVELOPE_VARIANCE_TOLERANCE, FROZEN_BANDWIDTH_TOLERANCE, ReliabilityRecorder,
    ReliabilityRequest, ReliabilityResult, ReliabilitySeries, ReliabilityTable,
};
pub use spectral::{SpectralMoments, frequency_response, output_psd, spectral_moments};
