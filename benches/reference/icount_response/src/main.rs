// Instruction-count probe: a covariance propagation and a Monte Carlo run of the paper's
// vehicle (model X, high irregularity) with and without the response statistics.
use faer::Mat;
use randvib::covariance::{CrankNicolson, Schedule, TimeGrid, propagate};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::monte_carlo::{MonteCarlo, PathStatistics};
use randvib::response::{Bandwidth, Barrier, ReliabilityRecorder, ReliabilityRequest, SnCurve};
use randvib::vehicles::{PaperModel, paper_case};
use randvib::{LinearSystem, OutputMap};

/// Rows `a₂` and `x₂ − x₁` (a constant map).
fn rows(sys: &PaperModel) -> Mat<f64> {
    let n = sys.state_dim();
    let mut all = Mat::<f64>::zeros(sys.output_dim(), n);
    sys.output_into(0.0, all.as_mut());
    let mut c = Mat::<f64>::zeros(2, n);
    for j in 0..n {
        c[(0, j)] = all[(6, j)];
    }
    c[(1, 0)] = -1.0;
    c[(1, 1)] = 1.0;
    c
}

fn main() {
    let what = std::env::args().nth(1).unwrap();
    if what == "wall" {
        let rounds: usize = std::env::args().nth(2).unwrap().parse().unwrap();
        let t_end: f64 = std::env::args().nth(3).unwrap().parse().unwrap();
        wall(rounds, t_end);
        return;
    }
    if what == "repeat" {
        // `repeat WORK ROUNDS T`: one workload ROUNDS times in this process (for a sampling
        // profiler: no process start-up in the samples).
        let work = std::env::args().nth(2).unwrap();
        let rounds: usize = std::env::args().nth(3).unwrap().parse().unwrap();
        let t_end: f64 = std::env::args().nth(4).unwrap().parse().unwrap();
        for _ in 0..rounds {
            run(&work, t_end);
        }
        return;
    }
    let t_end: f64 = std::env::args().nth(2).unwrap().parse().unwrap();
    run(&what, t_end);
}

/// Wall time, paired: every round times the plain propagation and each recorder once (the
/// order rotated from round to round), so each ratio compares runs made under the same load;
/// prints the median time of each workload and the median and quartiles of the ratios.
fn wall(rounds: usize, t_end: f64) {
    // `WORKS=cov,rec_fixed,…` picks the workloads (the plain propagation first).
    let list = std::env::var("WORKS")
        .unwrap_or_else(|_| "cov,rec_fixed,rec_frozen,rec_frozen_every".to_string());
    let works: Vec<&str> = list.split(',').collect();
    let mut times = vec![Vec::new(); works.len()];
    for r in 0..rounds {
        for j in 0..works.len() {
            let w = (r + j) % works.len();
            let start = std::time::Instant::now();
            run(works[w], t_end);
            times[w].push(start.elapsed().as_secs_f64());
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 4], v[v.len() / 2], v[(3 * v.len()) / 4])
    };
    for (w, name) in works.iter().enumerate() {
        let (_, m, _) = median(&mut times[w].clone());
        let line = if w == 0 {
            String::new()
        } else {
            let mut ratios: Vec<f64> = times[w]
                .iter()
                .zip(&times[0])
                .map(|(a, b)| a / b - 1.0)
                .collect();
            let (lo, mid, hi) = median(&mut ratios);
            format!(
                "  added: median {:+.1} % (quartiles {:+.1} %, {:+.1} %)",
                100.0 * mid,
                100.0 * lo,
                100.0 * hi
            )
        };
        eprintln!("{name:>10} {t_end} s: median {:.2} ms over {rounds} rounds{line}", 1e3 * m);
    }
}

/// Runs one workload (prints its result, so that nothing is optimized away).
fn run(what: &str, t_end: f64) {
    let sys = paper_case(MovingInput::Exact, IrregularityLevel::High).unwrap();
    let out = rows(&sys);
    let n = sys.state_dim();
    let grid = TimeGrid::spanning(0.0, t_end, 1e-3).unwrap();
    // `EVERY=K` records every K steps (default 10: every 10 ms).
    let every = std::env::var("EVERY").map_or(10, |v| v.parse().unwrap());
    let schedule = Schedule::EverySteps(every);
    let sn = SnCurve::new(5.0, 1e24).unwrap();
    let bandwidth = match what {
        "rec_fixed" => Some(Bandwidth::Fixed(0.5)),
        "rec_frozen" => Some(Bandwidth::Frozen),
        "rec_frozen_every" => Some(Bandwidth::FrozenWithin(0.0)),
        "rec_envelope" => Some(Bandwidth::Envelope {
            max_step: 1e-3,
            horizon: t_end,
        }),
        "rec_envelope10" => Some(Bandwidth::Envelope {
            max_step: 1e-2,
            horizon: t_end,
        }),
        _ => None,
    };
    let mut k = Mat::<f64>::zeros(n, n);
    match (what, bandwidth) {
        ("cov", _) => {
            let mut acc = 0.0;
            propagate(
                &sys,
                &mut CrankNicolson::new(&sys).unwrap(),
                &grid,
                k.as_mut(),
                &schedule,
                |_, _, k| acc += k[(0, 0)],
            )
            .unwrap();
            println!("{acc}");
        }
        (_, Some(bw)) => {
            let reqs = vec![
                ReliabilityRequest::new(0, 0.9, Barrier::Double(0.9)).with_bandwidth(bw),
                ReliabilityRequest::new(1, 0.01, Barrier::Double(0.01))
                    .with_bandwidth(bw)
                    .with_fatigue(sn),
            ];
            let mut rec = ReliabilityRecorder::new(&sys, &out, reqs).unwrap();
            propagate(
                &sys,
                &mut CrankNicolson::new(&sys).unwrap(),
                &grid,
                k.as_mut(),
                &schedule,
                rec.observer(),
            )
            .unwrap();
            if std::env::var_os("NOFINISH").is_some() {
                // Recording only: without the end-of-run extremes and damage quadratures.
                return;
            }
            let started = std::time::Instant::now();
            let table = rec.finish().unwrap();
            if std::env::var_os("TIMEFIN").is_some() {
                eprintln!("finish {:.3} ms", 1e3 * started.elapsed().as_secs_f64());
            }
            let r = &table.results;
            println!(
                "E[max] Vanmarcke {:.15e} {:.15e}, P_f Vanmarcke {:.15e} {:.15e}, damage TB {:.15e}, frozen analyses {}",
                r[0].max_vanmarcke.mean,
                r[1].max_vanmarcke.mean,
                r[0].series.pf_vanmarcke.last().unwrap(),
                r[1].series.pf_vanmarcke.last().unwrap(),
                r[1].damage[2].unwrap(),
                table.frozen_analyses
            );
        }
        ("mc" | "mc_stats", _) => {
            let mut mc = MonteCarlo::new(0.0, t_end, 2e-3, 256).unwrap().with_seed(1);
            if what == "mc_stats" {
                mc = mc
                    .with_path_statistics(
                        PathStatistics::new()
                            .crossings(0, 0.9, 10)
                            .first_passage(1, 0.01, true)
                            .maximum(0)
                            .rainflow(1, 5.0, 1.0),
                    )
                    .unwrap();
            }
            let e = mc.run(&sys, &out).unwrap();
            println!("{}", e.snapshots().len());
        }
        _ => panic!("unknown workload {what}"),
    }
}
