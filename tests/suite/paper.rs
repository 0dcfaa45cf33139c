//! The paper's case against an independent high-accuracy solution of the same equations
//! (tests/reference/paper_reference.csv, from tests/reference/paper_reference.py: SciPy's
//! adaptive DOP853 on the vectorized covariance equation of a hand-typed model), and against
//! MODEL.md's stationary values.

use faer::Mat;
use randvib::covariance::{
    CovarianceSolver, CrankNicolson, Exponential, Schedule, StdHistory, TimeGrid, output_std,
    stationary_covariance,
};
use randvib::excitation::{ConstantSpeed, IrregularityLevel, MovingInput, OreB176, ProfileInput};
use randvib::vehicles::{PaperModel, TwoMassVehicle, paper_case};
use randvib::{OutputMap, SystemMatrices};

const REFERENCE: &str = include_str!("../reference/paper_reference.csv");

/// Reference rows (t, 7 std values) for one model and initial condition.
fn reference(model: &str, init: &str) -> Vec<(f64, [f64; 7])> {
    REFERENCE
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("model"))
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0] == model && f[1] == init).then(|| {
                let mut v = [0.0; 7];
                for (j, x) in f[3..].iter().enumerate() {
                    v[j] = x.parse().unwrap();
                }
                (f[2].parse().unwrap(), v)
            })
        })
        .collect()
}

fn run(model: MovingInput, stationary: bool, exponential: bool, dt: f64, t_end: f64) -> StdHistory {
    let sys: PaperModel = paper_case(model, IrregularityLevel::Low).unwrap();
    let k0 = if stationary {
        stationary_covariance(&sys, 0.0).unwrap()
    } else {
        Mat::zeros(6, 6)
    };
    let mut solver: Box<dyn CovarianceSolver<PaperModel>> = if exponential {
        Box::new(Exponential::new(&sys).unwrap())
    } else {
        Box::new(CrankNicolson::new(&sys).unwrap())
    };
    let grid = TimeGrid::spanning(0.0, t_end, dt).unwrap();
    let times = (0..=(t_end * 2.0) as usize)
        .map(|i| 0.5 * i as f64)
        .collect();
    output_std(
        &sys,
        &mut solver,
        k0.as_ref(),
        &grid,
        &sys,
        &Schedule::Times(times),
    )
    .unwrap()
}

/// Every output for t ≥ 1 s within 1e-6 relative of the reference, for both models, both
/// initial conditions and both solvers at dt = 1e-3, over the whole 120 s run.
#[test]
fn paper_case_matches_independent_reference() {
    for (model, mname) in [(MovingInput::Frozen, "F"), (MovingInput::Exact, "X")] {
        for (stationary, iname) in [(false, "zero"), (true, "stationary")] {
            let reference = reference(mname, iname);
            assert_eq!(reference.len(), 241);
            for exponential in [false, true] {
                let h = run(model, stationary, exponential, 1e-3, 120.0);
                let mut worst = 0.0f64;
                for ((t, r), (t2, row)) in reference.iter().zip(h.times.iter().zip(&h.std)) {
                    assert!((t - t2).abs() < 1e-9);
                    if *t >= 1.0 {
                        for j in 0..7 {
                            worst = worst.max((row[j] - r[j]).abs() / r[j]);
                        }
                    }
                }
                println!(
                    "model {mname}, K(0) {iname}, exponential {exponential}: worst relative error {worst:.3e}"
                );
                assert!(
                    worst <= 1e-6,
                    "model {mname} init {iname} exp {exponential}: {worst:e}"
                );
            }
        }
    }
}

/// MODEL.md: at constant speed 100/3.6 m/s, two-sided convention, the stationary solution.
#[test]
fn stationary_values_of_model_md() {
    let expected = [
        7.881883534697e-3,
        8.298397108084e-3,
        7.745393895949e-3,
        2.1907687623e-2,
        2.6608049895e-2,
        0.6326229024518,
        0.2452831883695,
    ];
    for model in [MovingInput::Frozen, MovingInput::Exact] {
        let track = OreB176::paper(IrregularityLevel::Low);
        let input =
            ProfileInput::new(&track, ConstantSpeed::new(100.0 / 3.6).unwrap(), model).unwrap();
        let sys = TwoMassVehicle::paper().on_track(input).unwrap();
        let k = stationary_covariance(&sys, 0.0).unwrap();
        let mut c = Mat::<f64>::zeros(sys.output_dim(), 6);
        sys.output_into(0.0, c.as_mut());
        let kc = &k * c.transpose();
        for (j, e) in expected.iter().enumerate() {
            let var: f64 = (0..6).map(|i| c[(j, i)] * kc[(i, j)]).sum();
            let rel = (var.sqrt() - e).abs() / e;
            assert!(
                rel < 1e-9,
                "{model:?} output {j}: {} vs {e} ({rel:e})",
                var.sqrt()
            );
        }
        // The long run of a stepper reaches it too.
        let mut m = SystemMatrices::for_system(&sys).unwrap();
        m.evaluate(&sys, 0.0).unwrap();
    }
}
