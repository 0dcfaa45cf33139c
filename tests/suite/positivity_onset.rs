//! Where Crank–Nicolson leaves the positive semidefinite cone on a lightly damped oscillator
//! (the measurement `docs/theory.md` quotes): the smallest step `h` at which a run of 400
//! steps meets [`Error::LostPositivity`], from a full-rank and from a rank-deficient `K₀`.
//! The exponential stepper never does. `cargo test --test suite positivity_onset:: -- --nocapture`
//! prints the table.

use faer::{Mat, mat};
use randvib::covariance::{CovarianceSolver, CrankNicolson, Exponential, stationary_covariance};
use randvib::{Error, StateSpace};

fn oscillator(omega: f64, zeta: f64) -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]],
        mat![[0.0], [1.0]],
        mat![[1.0]],
    )
    .unwrap()
}

/// Smallest `h·ω` on a log grid (20 points per decade from 10⁻³ to 10⁴) at which `make`'s
/// stepper fails with `LostPositivity` within 400 steps from `k0`.
fn onset(
    sys: &StateSpace,
    omega: f64,
    k0: &Mat<f64>,
    make: &dyn Fn() -> Box<dyn CovarianceSolver<StateSpace>>,
) -> Option<f64> {
    for i in 0..=140 {
        let hw = 10f64.powf(-3.0 + i as f64 / 20.0);
        let h = hw / omega;
        let mut s = make();
        let mut k = k0.clone();
        for j in 0..400 {
            match s.step(sys, j as f64 * h, h, k.as_mut()) {
                Ok(()) => {}
                Err(Error::LostPositivity { .. }) => return Some(hw),
                Err(e) => panic!("{e}"),
            }
        }
    }
    None
}

#[test]
fn crank_nicolson_positivity_onset_on_a_lightly_damped_oscillator() {
    let omega = 10.0;
    let mut rows = Vec::new();
    for zeta in [0.001, 0.01, 0.1] {
        let sys = oscillator(omega, zeta);
        let stat = stationary_covariance(&sys, 0.0).unwrap();
        let starts = [
            ("stationary K0", stat.clone()),
            ("zero K0", Mat::<f64>::zeros(2, 2)),
            (
                "rank-1 K0 (displacement)",
                mat![[stat[(0, 0)], 0.0], [0.0, 0.0]],
            ),
            (
                "rank-1 K0 (velocity)",
                mat![[0.0, 0.0], [0.0, stat[(1, 1)]]],
            ),
            (
                "rank-1 K0 (x, v/ω in phase)",
                mat![[1.0, omega], [omega, omega * omega]],
            ),
            (
                "rank-1 K0 (x, −v/ω)",
                mat![[1.0, -omega], [-omega, omega * omega]],
            ),
            (
                "rank-1 K0 (x, 0.1 v/ω)",
                mat![[1.0, 0.1 * omega], [0.1 * omega, 0.01 * omega * omega]],
            ),
        ];
        for (name, k0) in starts {
            let cn = onset(&sys, omega, &k0, &|| {
                Box::new(CrankNicolson::new(&sys).unwrap())
            });
            let ex = onset(&sys, omega, &k0, &|| {
                Box::new(Exponential::new(&sys).unwrap())
            });
            println!("ζ = {zeta:5}  {name:28} CN onset h·ω = {cn:?}, exponential {ex:?}");
            assert_eq!(ex, None, "the exponential step is positive by construction");
            rows.push((zeta, name, cn));
        }
    }
    // Recorded in docs/theory.md §3: from the stationary, zero or single-coordinate starts
    // the run stays positive up to h·ω = 10⁴; from a rank-one K₀ with correlated
    // displacement and velocity it leaves the cone between h·ω ≈ 0.03 and 0.9.
    for (zeta, name, cn) in rows {
        if name.contains("x, ") {
            let hw = cn.unwrap_or_else(|| panic!("ζ = {zeta} {name}: expected an onset"));
            assert!(
                (0.02..1.0).contains(&hw),
                "ζ = {zeta} {name}: onset at h·ω = {hw}"
            );
        } else {
            assert_eq!(cn, None, "ζ = {zeta} {name}");
        }
    }
}
