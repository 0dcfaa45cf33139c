//! The four-axle railway vehicle and the half car on one profile, validated independently of
//! the Padé delay model:
//! (a) at constant speed, the frequency-domain integral `∫ |H(iω)|² S dω` with the exact
//!     delays `e^{−iω d_j / v}` against the stationary covariance of the Padé model;
//! (b) at variable speed, Monte Carlo with one realized spatial profile per path (no delay
//!     approximation anywhere) against covariance propagation.
//!
//! The vehicle on two rails (level and cross-level, roll) is the module `two_rails`.

use faer::Mat;
use randvib::covariance::{AdaptiveOptions, Schedule, propagate_adaptive};
use randvib::excitation::{
    ConstantSpeed, Convention, DelayOptions, IrregularityLevel, OreB176, SinusoidalSpeed, Spectrum,
    SpeedProfile,
};
use randvib::monte_carlo::ProfileMonteCarlo;
use randvib::vehicles::{HalfCar, MultiAxleModel, RailVehicle, RailVehicleParameters};
use randvib::{LinearSystem, OutputMap};

use crate::common;
mod two_rails;

/// `σ²` of every catalogue output at constant speed `v`, from the frequency domain with the
/// exact delays: `2 ∫_0^∞ |c_x (iωI − A)⁻¹ E ρ + c_r ρ|² S(ω/v)/v dω`,
/// `ρ = [e^{−iωd_j/v}; iω e^{−iωd_j/v}]`, on a log grid (trapezoid in ln ω).
fn frequency_domain(
    a: &Mat<f64>,
    e: &Mat<f64>,
    rows: &[(String, Vec<f64>)],
    offsets: &[f64],
    track: &OreB176,
    v: f64,
) -> Vec<f64> {
    let density = |w: f64| track.density_in(w, Convention::TWO_SIDED_ANGULAR);
    common::freq::output_variances(a, e, rows, offsets, &[vec![1.0]], &[&density], v, 150_000)
}

fn stationary_std<P: SpeedProfile, I: randvib::excitation::ContactInput<Speed = P>>(
    model: &MultiAxleModel<P, I>,
) -> Vec<f64> {
    let k = model.stationary_covariance_at(0.0).unwrap();
    model.output_std(0.0, k.as_ref()).unwrap()
}

#[test]
fn rail_vehicle_constant_speed_matches_the_frequency_domain() {
    let track = OreB176::paper(IrregularityLevel::High);
    let vehicle = RailVehicle::passenger();
    let offsets = vehicle.parameters().offsets();
    let s = vehicle.structure();
    let (a, e) = (s.a().to_owned(), s.e().to_owned());
    for v in [20.0, 40.0] {
        let model = vehicle
            .on_track(&track, ConstantSpeed::new(v).unwrap(), DelayOptions::new())
            .unwrap();
        let acc = model.input().accuracy();
        let fd = frequency_domain(&a, &e, vehicle.catalogue(), &offsets, &track, v);
        let ss = stationary_std(&model);
        for (i, label) in model.labels().iter().enumerate() {
            let rel = (ss[i] - fd[i].sqrt()).abs() / fd[i].sqrt();
            eprintln!(
                "v = {v}: {label}: σ = {:.6e} (Padé, {} states), {:.6e} (frequency domain), rel {rel:.1e}",
                ss[i],
                acc.states,
                fd[i].sqrt()
            );
            // Forces see the wheelset mode (44 Hz), whose wavenumbers at these speeds lie
            // beyond the band in which the default delays are accurate (Ωℓ ≤ 1.3·m): their
            // cross-spectra between the wheelsets of one bogie carry the Padé phase error
            // (measured ≤ 1.4e-3). Everything else agrees to ≤ 1e-5.
            let bound = if label.starts_with("force") {
                3e-3
            } else {
                5e-5
            };
            assert!(rel < bound, "{label} at v = {v}: {rel}");
        }
    }
}

#[test]
fn half_car_constant_speed_matches_the_frequency_domain() {
    let track = OreB176::paper(IrregularityLevel::Low);
    let car = HalfCar::sedan();
    let s = car.structure();
    let (a, e) = (s.a().to_owned(), s.e().to_owned());
    let v = 25.0;
    let model = car
        .on_road(&track, ConstantSpeed::new(v).unwrap(), DelayOptions::new())
        .unwrap();
    let fd = frequency_domain(
        &a,
        &e,
        model.catalogue(),
        &[0.0, car.wheelbase()],
        &track,
        v,
    );
    let ss = stationary_std(&model);
    for (i, label) in model.labels().iter().enumerate() {
        let rel = (ss[i] - fd[i].sqrt()).abs() / fd[i].sqrt();
        eprintln!(
            "half car: {label}: {:.6e} vs {:.6e}, rel {rel:.1e}",
            ss[i],
            fd[i].sqrt()
        );
        assert!(rel < 1e-4, "{label}: {rel}");
    }
}

/// Monte Carlo with one profile per path against covariance propagation, at a speed that
/// changes by ±40 % within 10 s.
#[test]
fn rail_vehicle_variable_speed_matches_profile_monte_carlo() {
    let track = OreB176::paper(IrregularityLevel::High);
    let vehicle = RailVehicle::passenger();
    let speed = SinusoidalSpeed::new(25.0, 0.4, 5.0).unwrap();
    let model = vehicle
        .on_track(&track, speed, DelayOptions::new())
        .unwrap();
    let (t_end, h, every) = (10.0, 1e-3, 2500);
    // Covariance propagation of the Padé model.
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
    // Monte Carlo on realized profiles.
    let s = vehicle.structure();
    let c = model.catalogue_rows();
    let filter = model.input().filter().clone();
    let mc = ProfileMonteCarlo::new(
        &filter,
        &speed,
        &vehicle.parameters().offsets(),
        s.a(),
        s.e(),
        c.as_ref(),
        h,
        (t_end / h).round() as usize,
        every,
    )
    .unwrap();
    let paths = 2000;
    let run = mc.run(paths, 7).unwrap();
    assert_eq!(run.times().len(), times.len());
    let ci = run.relative_std_ci95();
    let mut worst = 0.0f64;
    // Skip t = 0 (the structure starts at rest in both).
    for i in 1..times.len() {
        for (j, label) in model.labels().iter().enumerate() {
            let (m, r) = (run.std(i, j), cov_std[i][j]);
            let z = (m / r - 1.0) / (ci / 1.96);
            worst = worst.max(z.abs());
            eprintln!(
                "t = {}: {label}: MC {m:.5e}, covariance {r:.5e}, z = {z:+.2}",
                times[i]
            );
            assert!(z.abs() < 3.5, "{label} at t = {}: z = {z}", times[i]);
        }
    }
    eprintln!(
        "worst |z| = {worst:.2} over {} comparisons ({paths} paths)",
        4 * model.labels().len()
    );
}

#[test]
fn vehicle_parameters_are_checked() {
    let mut p = RailVehicleParameters::PASSENGER;
    p.wheelbase = 0.0;
    let e = RailVehicle::new(p).unwrap_err();
    assert!(e.to_string().contains("wheelbase"), "{e}");
    let mut p = RailVehicleParameters::PASSENGER;
    p.wheelbase = 20.0;
    assert!(
        RailVehicle::new(p)
            .unwrap_err()
            .to_string()
            .contains("overlap")
    );
    let mut p = RailVehicleParameters::PASSENGER;
    p.primary_damping = -1.0;
    assert!(matches!(
        RailVehicle::new(p),
        Err(randvib::Error::InvalidElement { .. })
    ));
    let v = RailVehicle::passenger();
    let model = v
        .on_track(
            &OreB176::paper(IrregularityLevel::Low),
            ConstantSpeed::new(30.0).unwrap(),
            DelayOptions::new(),
        )
        .unwrap();
    assert_eq!(model.output_dim(), 9);
    assert!(
        model.state_dim() >= 30 && model.state_dim() <= 80,
        "{}",
        model.state_dim()
    );
    let e = model.with_outputs(&["nope"]).unwrap_err();
    assert!(matches!(e, randvib::Error::UnknownName { .. }));
    let track = OreB176::paper(IrregularityLevel::Low);
    assert!(track.variance().is_some());
}

#[test]
#[ignore = "exploration"]
fn explore_delay_tolerance() {
    let track = OreB176::paper(IrregularityLevel::High);
    let vehicle = RailVehicle::passenger();
    let offsets = vehicle.parameters().offsets();
    let s = vehicle.structure();
    let (a, e) = (s.a().to_owned(), s.e().to_owned());
    let v = 20.0;
    let fd = frequency_domain(&a, &e, vehicle.catalogue(), &offsets, &track, v);
    for tol in [1e-6, 1e-8, 1e-10] {
        let model = vehicle
            .on_track(
                &track,
                ConstantSpeed::new(v).unwrap(),
                DelayOptions::new().tolerance(tol),
            )
            .unwrap();
        let ss = stationary_std(&model);
        let acc = model.input().accuracy();
        for (i, label) in model.labels().iter().enumerate() {
            eprintln!(
                "tol {tol:.0e} ({} st, slope {:.1e}): {label}: rel {:.2e}",
                acc.states,
                acc.slope_covariance_error,
                (ss[i] - fd[i].sqrt()) / fd[i].sqrt()
            );
        }
    }
    // Single axle: no delay involved at all.
    let model = vehicle
        .on_track(&track, ConstantSpeed::new(v).unwrap(), DelayOptions::new())
        .unwrap();
    let _ = model;
}
