// Instruction-count probe: the same loops against two checkouts of the crate.
use faer::Mat;
use randvib::covariance::{CovarianceSolver, CrankNicolson, Exponential};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::vehicles::paper_case;
use randvib::LinearSystem;

fn main() {
    let what = std::env::args().nth(1).unwrap();
    let n: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let model = paper_case(MovingInput::Exact, IrregularityLevel::Low).unwrap();
    let h = 1e-3;
    let mut k = Mat::<f64>::zeros(6, 6);
    match what.as_str() {
        "cn" | "exp" => {
            let mut s: Box<dyn CovarianceSolver<_>> = if what == "cn" {
                Box::new(CrankNicolson::new(&model).unwrap())
            } else {
                Box::new(Exponential::new(&model).unwrap())
            };
            for i in 0..n {
                s.step(&model, i as f64 * h, h, k.as_mut()).unwrap();
            }
            println!("{}", k[(0, 0)]);
        }
        "mc" => {
            let mc = randvib::monte_carlo::MonteCarlo::new(0.0, n as f64 * 2e-3, 2e-3, 256)
                .unwrap()
                .with_seed(1)
                .with_observation_times(&[n as f64 * 2e-3])
                .unwrap();
            let e = mc.run(&model, &model).unwrap();
            println!("{}", e.snapshots()[0].std_dev(0));
        }
        _ => panic!(),
    }
    let _ = model.state_dim();
}
