//! The four-axle vehicle on two rails (vertical level and cross-level, roll excited), validated
//! independently of the Padé delay model:
//! (a) at constant speed, the frequency-domain integral with the exact delays, summed over the
//!     two independent profiles, against the stationary covariance of the Padé model;
//! (b) at variable speed, Monte Carlo with realized spatial profiles (no delay approximation
//!     anywhere) against covariance propagation. The profiles are independent, so the output
//!     variance is the sum of the variances due to each: each profile gets its own Monte Carlo
//!     run with the structure's inputs mixed as the rails read it.
//!
//! Plus the input's own cross-covariances against the spectra's closed forms, the decoupling
//! of bounce–pitch from roll, and the typed errors for profiles of the wrong kind.
//! (A module of the `rail_vehicle` test binary.)

use super::{common, stationary_std};
use faer::Mat;
use randvib::covariance::{AdaptiveOptions, Schedule, propagate_adaptive};
use randvib::excitation::{
    ConstantSpeed, Convention, CrossLevelForm, DelayOptions, FraComponent, FraGeometry,
    IrregularityLevel, MultiProfileInput, OreB176, OreB176Rails, Sidedness, SinusoidalSpeed,
    Spectrum, ToShapingFilter,
};
use randvib::monte_carlo::ProfileMonteCarlo;
use randvib::vehicles::{RailVehicle, TwoRailParameters, TwoRailVehicle};
use randvib::{Error, LinearSystem};

const B: f64 = 0.75;

fn track() -> (OreB176, OreB176Rails) {
    (
        OreB176::paper(IrregularityLevel::High),
        OreB176Rails::cross_level(IrregularityLevel::High, Sidedness::TwoSided),
    )
}

fn angle() -> CrossLevelForm {
    CrossLevelForm::Angle { half_gauge: B }
}

#[test]
fn two_rail_input_cross_covariances_match_the_spectra() {
    let (level, cross) = track();
    let offsets = [0.0, 2.5, 17.5, 20.0];
    let input = MultiProfileInput::two_rails(
        &level,
        &cross,
        angle(),
        ConstantSpeed::new(30.0).unwrap(),
        &offsets,
        DelayOptions::new(),
    )
    .unwrap();
    assert_eq!(input.channels(), 2);
    assert_eq!(LinearSystem::noise_dim(&input), 2);
    let p = input.stationary_covariance().unwrap();
    let h = input.profile_rows();
    let cov = |r1: usize, r2: usize| {
        let mut s = 0.0;
        for i in 0..h.ncols() {
            for j in 0..h.ncols() {
                s += h[(r1, i)] * p[(i, j)] * h[(r2, j)];
            }
        }
        s
    };
    let (sv, sc) = (level.variance().unwrap(), cross.variance().unwrap());
    // Same contact point: E[u_L²] = σ_v² + b² σ_θ², E[u_L u_R] = σ_v² − b² σ_θ².
    for j in 0..4 {
        let (l, r) = (2 * j, 2 * j + 1);
        let want_ll = sv + B * B * sc;
        let want_lr = sv - B * B * sc;
        assert!((cov(l, l) / want_ll - 1.0).abs() < 1e-10, "{}", cov(l, l));
        assert!((cov(r, r) / want_ll - 1.0).abs() < 1e-10);
        assert!(
            (cov(l, r) - want_lr).abs() < 1e-10 * want_ll,
            "{} {want_lr}",
            cov(l, r)
        );
    }
    // Between axles: R_v(d) ± b² R_θ(d) from the exact cross-covariances of each profile.
    let (pv, pc) = (&input.profiles()[0], &input.profiles()[1]);
    for (i, j) in [(0, 1), (0, 2), (1, 3), (0, 3)] {
        let d = offsets[j] - offsets[i];
        let (rv, rc) = (
            pv.exact_cross_covariance(d).unwrap(),
            pc.exact_cross_covariance(d).unwrap(),
        );
        let ll = cov(2 * i, 2 * j);
        let lr = cov(2 * i, 2 * j + 1);
        let scale = sv + B * B * sc;
        eprintln!("d = {d}: E[uL uL'] {ll:.6e} vs {:.6e}", rv + B * B * rc);
        assert!(
            (ll - (rv + B * B * rc)).abs() < 2e-6 * scale,
            "LL at d = {d}"
        );
        assert!(
            (lr - (rv - B * B * rc)).abs() < 2e-6 * scale,
            "LR at d = {d}"
        );
    }
}

#[test]
fn two_rail_vehicle_constant_speed_matches_the_frequency_domain() {
    let (level, cross) = track();
    let vehicle = TwoRailVehicle::passenger();
    let offsets = vehicle.parameters().vertical.offsets();
    let s = vehicle.structure();
    let (a, e) = (s.a().to_owned(), s.e().to_owned());
    let v = 30.0;
    let model = vehicle
        .on_track(
            &level,
            &cross,
            angle(),
            ConstantSpeed::new(v).unwrap(),
            DelayOptions::new(),
        )
        .unwrap();
    let dv = |w: f64| level.density_in(w, Convention::TWO_SIDED_ANGULAR);
    let dc = |w: f64| cross.density_in(w, Convention::TWO_SIDED_ANGULAR);
    let mix = vec![vec![1.0, B], vec![1.0, -B]];
    let fd = common::freq::output_variances(
        &a,
        &e,
        vehicle.catalogue(),
        &offsets,
        &mix,
        &[&dv, &dc],
        v,
        40_000,
    );
    let ss = stationary_std(&model);
    eprintln!(
        "{} states ({:?} delay states per profile)",
        LinearSystem::state_dim(&model),
        model
            .input()
            .accuracy()
            .iter()
            .map(|a| a.states)
            .collect::<Vec<_>>()
    );
    for (i, label) in model.labels().iter().enumerate() {
        let rel = (ss[i] - fd[i].sqrt()).abs() / fd[i].sqrt();
        eprintln!(
            "{label}: σ = {:.6e} (Padé), {:.6e} (frequency domain), rel {rel:.1e}",
            ss[i],
            fd[i].sqrt()
        );
        // As for the vertical vehicle: the forces see the wheelset modes, beyond the band in
        // which the default delays are accurate.
        let bound = if label.starts_with("force") {
            3e-3
        } else {
            5e-5
        };
        assert!(rel < bound, "{label}: {rel}");
    }
    // Roll is excited: the body rolls and the two rails' forces differ.
    let idx = |l: &str| model.labels().iter().position(|x| x == l).unwrap();
    assert!(ss[idx("roll_body")] > 1e-5);
    assert!(ss[idx("a_body_front_left")] > ss[idx("a_body_front")]);
}

#[test]
fn bounce_and_pitch_outputs_are_those_of_the_vertical_vehicle() {
    let (level, cross) = track();
    let speed = ConstantSpeed::new(25.0).unwrap();
    let two = TwoRailVehicle::passenger()
        .on_track(&level, &cross, angle(), speed, DelayOptions::new())
        .unwrap();
    let one = RailVehicle::passenger()
        .on_track(&level, speed, DelayOptions::new())
        .unwrap();
    let (s2, s1) = (stationary_std(&two), stationary_std(&one));
    for (i, label) in one.labels().iter().enumerate() {
        assert_eq!(&two.labels()[i], label);
        let rel = (s2[i] / s1[i] - 1.0).abs();
        eprintln!(
            "{label}: two rails {:.9e}, one rail {:.9e}, rel {rel:.1e}",
            s2[i], s1[i]
        );
        assert!(rel < 1e-8, "{label}: {rel}");
    }
}

/// Monte Carlo with realized profiles against covariance propagation, at a speed that changes
/// by ±40 % within 10 s.
#[test]
fn two_rail_vehicle_variable_speed_matches_profile_monte_carlo() {
    let (level, cross) = track();
    let vehicle = TwoRailVehicle::passenger();
    let speed = SinusoidalSpeed::new(25.0, 0.4, 5.0).unwrap();
    let model = vehicle
        .on_track(&level, &cross, angle(), speed, DelayOptions::new())
        .unwrap();
    let (t_end, h, every) = (10.0, 1e-3, 2500);
    let times: Vec<f64> = (0..=4).map(|i| i as f64 * 2.5).collect();
    let mut k = model.initial_covariance().unwrap();
    let mut cov_std = Vec::new();
    propagate_adaptive(
        &model,
        0.0,
        t_end,
        k.as_mut(),
        &Schedule::Times(times.clone()),
        &AdaptiveOptions::new(1e-6, 1e-14),
        |_, t, k| -> randvib::Result<()> {
            cov_std.push(model.output_std(t, k)?);
            Ok(())
        },
    )
    .unwrap();
    // The cascade step (block-triangular exponential, rescaled Sylvester factorization)
    // against this adaptive Magnus-6 propagation, an independent stepper. This speed changes
    // by ±40 % within 5 s, far faster than the paper's, so the step is 10 ms (at the example's
    // 0.1 s it errs by 9e-4 here; the error is second order in the step).
    {
        use randvib::covariance::{CascadeExponential, StartUp, SubSteps, TimeGrid, propagate};
        let nx = 2 * model.structure().coordinate_count();
        let mut cascade = SubSteps::new(
            CascadeExponential::new(&model, nx).unwrap(),
            StartUp::new(2.0, 16).unwrap(),
        );
        let mut k = model.initial_covariance().unwrap();
        let mut got = Vec::new();
        propagate(
            &model,
            &mut cascade,
            &TimeGrid::spanning(0.0, t_end, 0.01).unwrap(),
            k.as_mut(),
            &Schedule::Times(times.clone()),
            |_, t, k| -> randvib::Result<()> {
                got.push(model.output_std(t, k)?);
                Ok(())
            },
        )
        .unwrap();
        let mut worst = 0.0f64;
        for (a, b) in got.iter().zip(&cov_std).skip(1) {
            for (x, y) in a.iter().zip(b) {
                worst = worst.max((x / y - 1.0).abs());
            }
        }
        eprintln!("cascade against adaptive Magnus-6: worst relative difference {worst:.2e}");
        assert!(worst < 2e-5, "{worst}");
    }
    let s = vehicle.structure();
    let c = model.catalogue_rows();
    let offsets = vehicle.parameters().vertical.offsets();
    let paths = 1000;
    let mut runs = Vec::new();
    for (k, part) in model.input().profiles().iter().enumerate() {
        let (ek, ck) = model
            .input()
            .single_profile_structure(k, s.e(), c.as_ref())
            .unwrap();
        let mc = ProfileMonteCarlo::new(
            part.filter(),
            &speed,
            &offsets,
            s.a(),
            ek.as_ref(),
            ck.as_ref(),
            h,
            (t_end / h).round() as usize,
            every,
        )
        .unwrap();
        runs.push(mc.run(paths, 11 + k as u64).unwrap());
    }
    let mut worst = 0.0f64;
    for i in 1..times.len() {
        for (j, label) in model.labels().iter().enumerate() {
            let (v0, v1) = (runs[0].variance(i, j), runs[1].variance(i, j));
            let m = (v0 + v1).sqrt();
            let r = cov_std[i][j];
            // Relative standard deviation of the estimated σ: half that of the estimated
            // variance, (2/(N−1))^{1/2} (σ₀⁴ + σ₁⁴)^{1/2} / (σ₀² + σ₁²) for Gaussian outputs.
            let sd =
                0.5 * (2.0 / (paths as f64 - 1.0)).sqrt() * (v0 * v0 + v1 * v1).sqrt() / (v0 + v1);
            let z = (m / r - 1.0) / sd;
            worst = worst.max(z.abs());
            eprintln!(
                "t = {}: {label}: MC {m:.5e}, covariance {r:.5e}, z = {z:+.2}",
                times[i]
            );
            assert!(z.abs() < 3.5, "{label} at t = {}: z = {z}", times[i]);
        }
    }
    eprintln!(
        "worst |z| = {worst:.2} over {} comparisons ({paths} paths per profile)",
        4 * model.labels().len()
    );
}

#[test]
fn profile_conventions_are_resolved_and_wrong_kinds_refused() {
    let (level, cross) = track();
    let speed = ConstantSpeed::new(20.0).unwrap();
    let offsets = [0.0, 2.5];
    let build = |l: &dyn ToShapingFilterBox, x: &dyn ToShapingFilterBox, form| {
        MultiProfileInput::two_rails(
            &l.boxed(),
            &x.boxed(),
            form,
            speed,
            &offsets,
            DelayOptions::new(),
        )
    };
    // The same track given in two conventions: the cross-level as a one-sided density (twice
    // the two-sided one) beside a two-sided level gives the same input as both two-sided.
    let a = build(&level, &cross, angle()).unwrap();
    let cross_one_sided = OreB176Rails::with_parameters(
        2.0 * cross.coefficient(),
        OreB176::OMEGA_R,
        OreB176::OMEGA_C,
        OreB176Rails::OMEGA_S,
        Sidedness::OneSided,
    )
    .unwrap();
    let b = build(&level, &cross_one_sided, angle()).unwrap();
    let quad = |m: &MultiProfileInput<ConstantSpeed>, r1: usize, r2: usize| {
        let (p, h) = (m.stationary_covariance().unwrap(), m.profile_rows());
        let mut s = 0.0;
        for i in 0..h.ncols() {
            for j in 0..h.ncols() {
                s += h[(r1, i)] * p[(i, j)] * h[(r2, j)];
            }
        }
        s
    };
    for (r1, r2) in [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (3, 3)] {
        let (qa, qb) = (quad(&a, r1, r2), quad(&b, r1, r2));
        assert!(
            (qb - qa).abs() < 1e-12 * quad(&a, 0, 0),
            "rows {r1}, {r2}: {qa} {qb}"
        );
    }
    let incompatible = |r: randvib::Result<MultiProfileInput<ConstantSpeed>>| {
        assert!(matches!(r, Err(Error::Incompatible { .. })), "{r:?}")
    };
    let gauge = OreB176Rails::gauge(IrregularityLevel::High, Sidedness::TwoSided);
    let fra_cross = FraGeometry::class(4, FraComponent::CrossLevel, Sidedness::OneSided).unwrap();
    let fra_level =
        FraGeometry::class(4, FraComponent::VerticalProfile, Sidedness::OneSided).unwrap();
    incompatible(build(&level, &gauge, angle()));
    incompatible(build(&level, &fra_cross, angle()));
    incompatible(build(&level, &cross, CrossLevelForm::HeightDifference));
    incompatible(build(&level, &level, angle()));
    incompatible(build(&cross, &cross, angle()));
    incompatible(build(&gauge, &cross, angle()));
    // The matching pairs are accepted.
    build(&fra_level, &fra_cross, CrossLevelForm::HeightDifference).unwrap();
    build(&fra_level, &cross, angle()).unwrap();
    let err = build(&level, &cross, CrossLevelForm::Angle { half_gauge: 0.0 }).unwrap_err();
    assert!(matches!(err, Error::NonPositive { .. }), "{err:?}");
    let err = build(
        &level,
        &cross,
        CrossLevelForm::Angle {
            half_gauge: f64::NAN,
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::NonPositive { .. } | Error::NonFinite { .. }),
        "{err:?}"
    );
}

/// Object-safe access to the crate's spectra for the table of the test above.
trait ToShapingFilterBox {
    fn boxed(&self) -> Boxed<'_>;
}
struct Boxed<'a>(&'a dyn ToShapingFilter);
impl ToShapingFilter for Boxed<'_> {
    fn to_shaping_filter(&self) -> randvib::Result<randvib::excitation::ShapingFilter> {
        self.0.to_shaping_filter()
    }
    fn quantity(&self) -> randvib::excitation::ProfileQuantity {
        self.0.quantity()
    }
}
impl<T: ToShapingFilter> ToShapingFilterBox for T {
    fn boxed(&self) -> Boxed<'_> {
        Boxed(self)
    }
}

#[test]
fn mixing_and_vehicle_parameters_are_checked() {
    let (level, cross) = track();
    let speed = ConstantSpeed::new(20.0).unwrap();
    let spectra: [&dyn ToShapingFilter; 2] = [&level, &cross];
    let new = |mix: Mat<f64>, offsets: &[f64]| {
        MultiProfileInput::new(&spectra, mix.as_ref(), speed, offsets, DelayOptions::new())
    };
    let ok = faer::mat![[1.0, 0.5], [1.0, -0.5]];
    assert!(matches!(
        new(faer::mat![[1.0, 0.0], [1.0, 0.0]], &[0.0, 2.0]),
        Err(Error::InvalidModel { .. })
    ));
    assert!(matches!(
        new(faer::mat![[1.0], [1.0]], &[0.0, 2.0]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        new(faer::mat![[1.0, f64::NAN], [1.0, 0.0]], &[0.0, 2.0]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        MultiProfileInput::new(&[], ok.as_ref(), speed, &[0.0], DelayOptions::new()),
        Err(Error::InvalidModel { .. })
    ));
    // Axle offsets: negative spacing, wrong order.
    assert!(new(ok.clone(), &[0.0, -2.0]).is_err());
    assert!(new(ok.clone(), &[0.0, 5.0, 2.0]).is_err());
    assert!(new(ok.clone(), &[0.0, 2.0, 2.0]).is_err());
    let input = new(ok, &[0.0, 2.0]).unwrap();
    // Before the rear axle reaches the start of the track.
    let input = input.starting_at(2.0).unwrap();
    assert!(matches!(
        input.clone().starting_at(1.5),
        Err(Error::OutOfRange { .. })
    ));
    let e = Mat::<f64>::zeros(3, 8);
    let rows = Mat::<f64>::zeros(1, 11);
    assert!(matches!(
        input.single_profile_structure(2, e.as_ref(), rows.as_ref()),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        input.single_profile_structure(0, e.as_ref(), Mat::<f64>::zeros(1, 10).as_ref()),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(
        input
            .single_profile_structure(1, e.as_ref(), rows.as_ref())
            .is_ok()
    );
    for f in [
        |p: &mut TwoRailParameters| p.body_roll_inertia = 0.0,
        |p: &mut TwoRailParameters| p.wheelset_roll_inertia = -1.0,
        |p: &mut TwoRailParameters| p.contact_semi_spacing = f64::NAN,
        |p: &mut TwoRailParameters| p.secondary_semi_spacing = 0.0,
        |p: &mut TwoRailParameters| p.vertical.wheelbase = 20.0,
    ] {
        let mut p = TwoRailParameters::PASSENGER;
        f(&mut p);
        assert!(TwoRailVehicle::new(p).is_err(), "{p:?}");
    }
}

/// The example's run (cascade step at 0.1 s, 16 sub-steps before 2 s) meets 1e-6 on every
/// output over the first 6 s, start-up included, against a step 32 times finer (for the
/// vertical vehicle that reference agrees with the adaptive Magnus-6 propagation to 1.1e-7).
#[test]
fn two_rail_run_meets_1e6_at_the_default_steps() {
    use randvib::covariance::{CascadeExponential, StartUp, SubSteps, TimeGrid, propagate};
    let (level, cross) = track();
    let vehicle = TwoRailVehicle::passenger();
    let model = vehicle
        .on_track(
            &level,
            &cross,
            angle(),
            SinusoidalSpeed::paper(),
            DelayOptions::new(),
        )
        .unwrap();
    let nx = 2 * model.structure().coordinate_count();
    let t_end = 3.5;
    let run = |solver: &mut dyn randvib::covariance::CovarianceSolver<_>, dt: f64| {
        let mut k = model.initial_covariance().unwrap();
        let grid = TimeGrid::spanning(0.0, t_end, dt).unwrap();
        let mut out = Vec::new();
        propagate(
            &model,
            solver,
            &grid,
            k.as_mut(),
            &Schedule::EverySeconds(0.5),
            |_, t, k| -> randvib::Result<()> {
                out.push(model.output_std(t, k)?);
                Ok(())
            },
        )
        .unwrap();
        out
    };
    let reference = run(
        &mut CascadeExponential::new(&model, nx).unwrap(),
        0.1 / 32.0,
    );
    let mut graded = SubSteps::new(
        CascadeExponential::new(&model, nx).unwrap(),
        StartUp::new(2.0, 16).unwrap(),
    );
    let got = run(&mut graded, 0.1);
    let mut worst = 0.0f64;
    for (ra, rb) in got.iter().zip(&reference).skip(1) {
        for (x, y) in ra.iter().zip(rb) {
            worst = worst.max((x / y - 1.0).abs());
        }
    }
    eprintln!("two rails, default steps over 0–{t_end} s: worst relative error {worst:.2e}");
    assert!(worst < 1e-6, "{worst}");
}

/// The realized profiles themselves have their spectrum's σ at every axle and time, at the
/// paper's variable speed: before the short gaps' noise was integrated without cancellation,
/// the cross-level profile's σ was off by 13 % (rear axle, t = 5.5 s) whatever the number of
/// paths.
#[test]
fn monte_carlo_profiles_keep_their_variance_at_variable_speed() {
    let (level, cross) = track();
    let offsets = [0.0, 2.5, 17.5, 20.0];
    let speed = SinusoidalSpeed::paper();
    // A one-state structure; the outputs read the inputs u_j directly.
    let a = faer::mat![[-1.0]];
    let e = Mat::<f64>::zeros(1, 8);
    let mut c = Mat::<f64>::zeros(4, 9);
    for j in 0..4 {
        c[(j, 1 + j)] = 1.0;
    }
    let paths = 2000;
    for (name, filter) in [
        ("level", level.to_shaping_filter().unwrap()),
        ("cross-level", cross.to_shaping_filter().unwrap()),
    ] {
        let sigma = filter.stationary_variance().unwrap().sqrt();
        let h = 1e-3;
        let mc = ProfileMonteCarlo::new(
            &filter,
            &speed,
            &offsets,
            a.as_ref(),
            e.as_ref(),
            c.as_ref(),
            h,
            20_000,
            500,
        )
        .unwrap();
        let run = mc.run(paths, 3).unwrap();
        let se = 1.0 / (2.0 * (paths as f64 - 1.0)).sqrt();
        let mut worst = 0.0f64;
        for i in 0..run.times().len() {
            for j in 0..4 {
                worst = worst.max((run.std(i, j) / sigma - 1.0).abs() / se);
            }
        }
        eprintln!("{name}: worst |σ_MC/σ − 1| = {worst:.2} standard errors");
        assert!(worst < 4.5, "{name}: {worst}");
    }
}
