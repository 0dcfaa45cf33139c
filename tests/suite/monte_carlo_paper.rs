//! Monte Carlo on the paper's actual case (variable speed, from rest, both moving-input
//! models) against the crate's covariance propagation: the sample standard deviations cover
//! the covariance solution as often as their confidence intervals promise.

use faer::Mat;
use randvib::covariance::{CrankNicolson, Schedule, TimeGrid, output_std};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::monte_carlo::{MonteCarlo, Scheme};
use randvib::vehicles::paper_case;

fn coverage(
    model: MovingInput,
    scheme: Scheme,
    h: f64,
    paths: usize,
    seed: u64,
) -> (usize, usize, f64, f64) {
    let system = paper_case(model, IrregularityLevel::Low).unwrap();
    let times: Vec<f64> = (1..=12).map(|i| i as f64).collect();
    let ens = MonteCarlo::new(0.0, 12.0, h, paths)
        .unwrap()
        .with_seed(seed)
        .with_scheme(scheme)
        .with_observation_times(&times)
        .unwrap()
        .run(&system, &system)
        .unwrap();
    let grid = TimeGrid::spanning(0.0, 12.0, 1e-3).unwrap();
    let cov = output_std(
        &system,
        &mut CrankNicolson::new(&system).unwrap(),
        Mat::<f64>::zeros(6, 6).as_ref(),
        &grid,
        &system,
        &Schedule::Times(times),
    )
    .unwrap();
    let (mut inside, mut total, mut worst, mut mean_rel) = (0, 0, 0.0f64, 0.0f64);
    for (snap, row) in ens.snapshots().iter().zip(&cov.std) {
        for (j, m) in snap.outputs().iter().enumerate() {
            let (lo, hi) = m.std_dev_ci(0.95).unwrap();
            total += 1;
            if (lo..=hi).contains(&row[j]) {
                inside += 1;
            }
            worst = worst.max(((m.std_dev() - row[j]) / m.std_dev_std_error()).abs());
            mean_rel +=
                (m.std_dev() / row[j] - 1.0) / (snap.outputs().len() * cov.std.len()) as f64;
        }
    }
    (inside, total, worst, mean_rel)
}

#[test]
fn exact_scheme_covers_the_covariance_solution() {
    for (model, seed) in [(MovingInput::Exact, 7u64), (MovingInput::Frozen, 8)] {
        let (inside, total, worst, _) = coverage(model, Scheme::Exact, 2e-3, 600, seed);
        println!(
            "{model:?}: {inside}/{total} inside the 95 % CI, worst {worst:.2} standard errors"
        );
        assert!(
            inside as f64 >= 0.9 * total as f64,
            "{model:?}: {inside}/{total}"
        );
        assert!(worst <= 4.5, "{model:?}: {worst}");
    }
}

/// Euler–Maruyama at a coarse step is visibly biased on the bogie acceleration where the exact
/// scheme is not.
#[test]
fn euler_maruyama_is_biased_exact_is_not() {
    let (_, _, worst_exact, _) = coverage(MovingInput::Exact, Scheme::Exact, 5e-3, 600, 3);
    let (_, _, worst_euler, bias) =
        coverage(MovingInput::Exact, Scheme::EulerMaruyama, 5e-3, 1500, 3);
    println!(
        "exact worst {worst_exact:.2} SE; Euler–Maruyama worst {worst_euler:.2} SE, mean relative bias {bias:+.3}"
    );
    assert!(worst_exact <= 4.5);
    assert!(worst_euler > 6.0, "{worst_euler}");
    assert!(bias > 0.02, "{bias}");
}
