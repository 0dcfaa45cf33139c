//! The per-step functions allocate nothing after construction: the suite's counting global
//! allocator (`counting`) measures every heap allocation made by this thread while steps run.

use faer::{Col, Mat};
use randvib::covariance::{
    CovarianceSolver, CrankNicolson, Exponential, Magnus4, Magnus6, ThetaMethod,
};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::mean::{ExponentialMean, MeanSolver, Trapezoidal};
use randvib::system::series::Series;
use randvib::vehicles::{TwoMassVehicle, paper_case};
use randvib::{LinearSystem, SystemMatrices};

use crate::counting::thread_allocations as allocations_during;

fn covariance_steps<S: LinearSystem>(sys: &S, solver: &mut dyn CovarianceSolver<S>) -> usize {
    let n = sys.state_dim();
    let mut k = Mat::<f64>::zeros(n, n);
    let h = 1e-3;
    // Warm-up: first evaluations may grow per-thread scratch buffers.
    for i in 0..3 {
        solver.step(sys, i as f64 * h, h, k.as_mut()).unwrap();
    }
    allocations_during(|| {
        for i in 3..203 {
            solver.step(sys, i as f64 * h, h, k.as_mut()).unwrap();
        }
    })
}

fn mean_steps<S: LinearSystem>(sys: &S, solver: &mut dyn MeanSolver<S>) -> usize {
    let mut m = Col::<f64>::zeros(sys.state_dim());
    let h = 1e-3;
    for i in 0..3 {
        solver.step(sys, i as f64 * h, h, m.as_mut()).unwrap();
    }
    allocations_during(|| {
        for i in 3..203 {
            solver.step(sys, i as f64 * h, h, m.as_mut()).unwrap();
        }
    })
}

#[test]
fn steps_allocate_nothing_after_construction() {
    for model in [MovingInput::Exact, MovingInput::Frozen] {
        let sys = paper_case(model, IrregularityLevel::Low).unwrap();
        assert_eq!(
            covariance_steps(&sys, &mut CrankNicolson::new(&sys).unwrap()),
            0,
            "CN {model:?}"
        );
        assert_eq!(
            covariance_steps(&sys, &mut ThetaMethod::backward_euler(&sys).unwrap()),
            0
        );
        assert_eq!(
            covariance_steps(&sys, &mut Exponential::new(&sys).unwrap()),
            0
        );
        assert_eq!(covariance_steps(&sys, &mut Magnus4::new(&sys).unwrap()), 0);
        assert_eq!(covariance_steps(&sys, &mut Magnus6::new(&sys).unwrap()), 0);
        assert_eq!(mean_steps(&sys, &mut Trapezoidal::new(&sys).unwrap()), 0);
        assert_eq!(
            mean_steps(&sys, &mut ExponentialMean::new(&sys).unwrap()),
            0
        );
        let mut m = SystemMatrices::for_system(&sys).unwrap();
        m.evaluate(&sys, 0.0).unwrap();
        assert_eq!(allocations_during(|| m.evaluate(&sys, 1.0).unwrap()), 0);
    }
    // A series feeding a series (a second stage on the vehicle's outputs).
    let inner = paper_case(MovingInput::Exact, IrregularityLevel::Low).unwrap();
    let structure = TwoMassVehicle::paper().structure().clone();
    let inner = inner
        .with_outputs(&[
            randvib::system::Output::displacement(TwoMassVehicle::BODY),
            randvib::system::Output::velocity(TwoMassVehicle::BODY),
        ])
        .unwrap();
    let nested = Series::new(inner, structure).unwrap();
    assert_eq!(
        covariance_steps(&nested, &mut CrankNicolson::new(&nested).unwrap()),
        0
    );
    // A large system takes faer's general path.
    let big = randvib::StateSpace::new(
        Mat::from_fn(30, 30, |i, j| {
            if i == j {
                -1.0
            } else {
                0.01 / (1.0 + (i + j) as f64)
            }
        }),
        Mat::from_fn(30, 2, |i, j| ((i + j) % 3) as f64),
        Mat::identity(2, 2),
    )
    .unwrap();
    assert_eq!(
        covariance_steps(&big, &mut CrankNicolson::new(&big).unwrap()),
        0
    );
    assert_eq!(
        covariance_steps(&big, &mut Exponential::new(&big).unwrap()),
        0
    );
    assert_eq!(covariance_steps(&big, &mut Magnus4::new(&big).unwrap()), 0);
    assert_eq!(covariance_steps(&big, &mut Magnus6::new(&big).unwrap()), 0);
    // A large time-varying system: a Schur factorization every step.
    let tv = randvib::FnSystem::new(
        20,
        1,
        |t, mut a: faer::MatMut<'_, f64>| {
            for j in 0..20 {
                for i in 0..20 {
                    a[(i, j)] = if i == j {
                        -1.0 - 0.1 * t.sin()
                    } else {
                        0.02 * ((i * 7 + j * 3) % 5) as f64 - 0.04
                    };
                }
            }
        },
        |_t, mut b: faer::MatMut<'_, f64>| b.fill(1.0),
        Mat::identity(1, 1),
    )
    .unwrap();
    assert_eq!(
        covariance_steps(&tv, &mut CrankNicolson::new(&tv).unwrap()),
        0
    );
    assert_eq!(
        covariance_steps(&tv, &mut Exponential::new(&tv).unwrap()),
        0
    );
    assert_eq!(covariance_steps(&tv, &mut Magnus4::new(&tv).unwrap()), 0);
    assert_eq!(covariance_steps(&tv, &mut Magnus6::new(&tv).unwrap()), 0);
}

/// `WindowedPaths::run` allocates its buffers once: a run twice as long (the same paths,
/// outputs and window) makes exactly as many allocations, on a time-varying system (a
/// discretization and a factorization of `Q_d` every step).
#[test]
fn windowed_paths_allocate_nothing_per_step() {
    use randvib::comfort::WindowedPaths;
    let sys = paper_case(MovingInput::Exact, IrregularityLevel::Low).unwrap();
    assert!(!sys.is_time_invariant());
    let n = sys.state_dim();
    let c = Mat::from_fn(2, n, |i, j| if j == 2 * i { 1.0 } else { 0.0 });
    let run = |t_end: f64| {
        let paths = WindowedPaths::new(0.0, t_end, 0.01, 0.5, 3).unwrap();
        // Warm-up (per-thread scratch of the kernels), then the counted run.
        paths.run(&sys, &c).unwrap();
        allocations_during(|| {
            paths.run(&sys, &c).unwrap();
        })
    };
    let (short, long) = (run(1.0), run(2.0));
    assert_eq!(
        short, long,
        "allocations: {short} for 100 steps, {long} for 200"
    );
}
