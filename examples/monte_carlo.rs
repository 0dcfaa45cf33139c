//! Monte Carlo against covariance propagation on the paper's case (the paper's Figs. 2–3):
//! sample paths of the two-mass vehicle at variable speed over ORE B176 track, their sample
//! standard deviations every 0.5 s in `DIR/mc.csv` (same columns as the paper example's
//! `std.csv`), and `DIR/compare.png` with the covariance solution and the Monte Carlo 95 %
//! confidence band.
//!
//! ```sh
//! cargo run --release --example monte_carlo -- [--model frozen|exact] [--paths N]
//!     [--dt SECONDS] [--seed S] [--duration SECONDS] [--out DIR] [--scheme exact|euler]
//! ```
//!
//! Prints the worst deviation from the covariance solution in standard errors, the wall times
//! of both methods and their ratio; the last stdout line is `elapsed_s: X`, the Monte Carlo
//! wall time alone.

mod common;

use common::cli::{half_second_times, model_name, moving_input, positive_seconds, write_std_csv};
use faer::Mat;
use randvib::covariance::{CrankNicolson, Schedule, StdHistory, TimeGrid, output_std};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::monte_carlo::{Ensemble, MonteCarlo, Scheme};
use randvib::vehicles::{TwoMassVehicle, paper_case};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "usage: monte_carlo [--model frozen|exact] [--paths N] [--dt SECONDS] \
[--seed S] [--duration SECONDS] [--out DIR] [--scheme exact|euler]";

/// Step of the covariance reference run (Crank–Nicolson at 1 ms is within 1e-6 of an
/// independent high-accuracy solution: tests/suite/paper.rs).
const COVARIANCE_DT: f64 = 1e-3;

struct Options {
    model: MovingInput,
    paths: usize,
    dt: f64,
    seed: u64,
    duration: f64,
    out: PathBuf,
    scheme: Scheme,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        model: MovingInput::Exact,
        paths: 4000,
        dt: 0.002,
        seed: 1,
        duration: 120.0,
        out: PathBuf::from("target/monte_carlo"),
        scheme: Scheme::Exact,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        if flag == "--help" || flag == "-h" {
            return Err(String::new());
        }
        let value = it
            .next()
            .ok_or_else(|| format!("flag {flag} needs a value"))?;
        match flag.as_str() {
            "--model" => o.model = moving_input(value)?,
            "--scheme" => {
                o.scheme = match value.as_str() {
                    "exact" => Scheme::Exact,
                    "euler" => Scheme::EulerMaruyama,
                    v => return Err(format!("--scheme must be exact or euler, not `{v}`")),
                }
            }
            "--paths" => {
                o.paths = match value.parse::<usize>() {
                    Ok(n) if n > 1 => n,
                    _ => {
                        return Err(format!(
                            "--paths must be an integer of at least 2, not `{value}`"
                        ));
                    }
                }
            }
            "--seed" => {
                o.seed = value
                    .parse::<u64>()
                    .map_err(|_| format!("--seed must be a non-negative integer, not `{value}`"))?
            }
            "--dt" => o.dt = positive_seconds("--dt", value)?,
            "--duration" => o.duration = positive_seconds("--duration", value)?,
            "--out" => o.out = PathBuf::from(value),
            f => return Err(format!("unknown flag `{f}`")),
        }
    }
    if o.dt > o.duration {
        return Err(format!(
            "--dt {} is longer than --duration {}",
            o.dt, o.duration
        ));
    }
    Ok(o)
}

fn run(o: &Options) -> Result<(Ensemble, f64, StdHistory, f64), randvib::Error> {
    let system = paper_case(o.model, IrregularityLevel::Low)?;
    let mc_grid = TimeGrid::spanning(0.0, o.duration, o.dt)?;
    let times = half_second_times(mc_grid.t_end());
    let mc = MonteCarlo::new(0.0, mc_grid.t_end(), mc_grid.h(), o.paths)?
        .with_seed(o.seed)
        .with_scheme(o.scheme)
        .with_observation_times(&times)?;
    let start = Instant::now();
    let ensemble = mc.run(&system, &system)?;
    let mc_elapsed = start.elapsed().as_secs_f64();

    let grid = TimeGrid::spanning(0.0, mc_grid.t_end(), COVARIANCE_DT)?;
    let start = Instant::now();
    let history = output_std(
        &system,
        &mut CrankNicolson::new(&system)?,
        Mat::<f64>::zeros(6, 6).as_ref(),
        &grid,
        &system,
        &Schedule::Times(times),
    )?;
    let cov_elapsed = start.elapsed().as_secs_f64();
    Ok((ensemble, mc_elapsed, history, cov_elapsed))
}

fn write_figure(
    path: &std::path::Path,
    ens: &Ensemble,
    cov: &StdHistory,
) -> Result<(), Box<dyn std::error::Error>> {
    use common::plot::{Band, Line, Panel, panels};
    let t: Vec<f64> = ens.snapshots().iter().map(|s| s.time()).collect();
    let series = |j: usize, scale: f64| {
        let mut mc = Vec::new();
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        for s in ens.snapshots() {
            let m = &s.outputs()[j];
            mc.push(m.std_dev() * scale);
            let (a, b) = m.std_dev_ci(0.95).unwrap_or((m.std_dev(), m.std_dev()));
            lo.push(a * scale);
            hi.push(b * scale);
        }
        let c: Vec<f64> = cov.output(j).iter().map(|x| x * scale).collect();
        (mc, lo, hi, c)
    };
    let (m1, l1, h1, c1) = series(0, 1e3);
    let (m2, l2, h2, c2) = series(1, 1e3);
    let (m5, l5, h5, c5) = series(5, 1.0);
    let (m6, l6, h6, c6) = series(6, 1.0);
    panels(
        path,
        &format!(
            "Monte Carlo ({} paths) against covariance propagation",
            ens.paths()
        ),
        &[
            Panel::new(
                "Standard deviation of bogie displacement x1",
                "t [s]",
                "σ [mm]",
            )
            .band(Band::new("MC 95 % band", &t, &l1, &h1))
            .line(Line::solid("Monte Carlo", &t, &m1))
            .line(Line::dotted("covariance", &t, &c1)),
            Panel::new(
                "Standard deviation of body displacement x2",
                "t [s]",
                "σ [mm]",
            )
            .band(Band::new("MC 95 % band", &t, &l2, &h2))
            .line(Line::solid("Monte Carlo", &t, &m2))
            .line(Line::dotted("covariance", &t, &c2)),
            Panel::new("Bogie acceleration a1", "t [s]", "σ [m/s²]")
                .band(Band::new("MC 95 % band", &t, &l5, &h5))
                .line(Line::solid("Monte Carlo", &t, &m5))
                .line(Line::dotted("covariance", &t, &c5)),
            Panel::new("Body acceleration a2", "t [s]", "σ [m/s²]")
                .band(Band::new("MC 95 % band", &t, &l6, &h6))
                .line(Line::solid("Monte Carlo", &t, &m6))
                .line(Line::dotted("covariance", &t, &c6)),
        ],
        2,
    )
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let o = match parse(&args) {
        Ok(o) => o,
        Err(msg) if msg.is_empty() => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(msg) => {
            eprintln!("error: {msg}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let (ens, mc_elapsed, cov, cov_elapsed) = match run(&o) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = std::fs::create_dir_all(&o.out) {
        eprintln!("error: cannot create {}: {e}", o.out.display());
        return ExitCode::FAILURE;
    }
    let csv = o.out.join("mc.csv");
    let png = o.out.join("compare.png");
    let stds: Vec<(f64, Vec<f64>)> = ens
        .snapshots()
        .iter()
        .map(|s| (s.time(), s.outputs().iter().map(|m| m.std_dev()).collect()))
        .collect();
    if let Err(e) = write_std_csv(&csv, stds.iter().map(|(t, r)| (*t, r.as_slice()))) {
        eprintln!("error: cannot write {}: {e}", csv.display());
        return ExitCode::FAILURE;
    }
    if let Err(e) = write_figure(&png, &ens, &cov) {
        eprintln!("error: cannot draw {}: {e}", png.display());
        return ExitCode::FAILURE;
    }
    // Deviation of the sample std from the covariance solution, in standard errors of the
    // sample std, over every (output, time) pair with t > 0.
    let labels = TwoMassVehicle::PAPER_OUTPUT_LABELS;
    let mut worst = (0.0f64, 0usize, 0.0f64);
    let (mut inside, mut total) = (0usize, 0usize);
    for (snap, row) in ens.snapshots().iter().zip(&cov.std).skip(1) {
        for (j, m) in snap.outputs().iter().enumerate() {
            let z = (m.std_dev() - row[j]) / m.std_dev_std_error();
            total += 1;
            if let Ok((lo, hi)) = m.std_dev_ci(0.95)
                && (lo..=hi).contains(&row[j])
            {
                inside += 1;
            }
            if z.abs() > worst.0.abs() {
                worst = (z, j, snap.time());
            }
        }
    }
    let steps = (o.duration / o.dt).round() as usize;
    println!(
        "Monte Carlo: {} paths × {} steps (dt = {} s, {} scheme, seed {}), {} model",
        o.paths,
        steps,
        o.dt,
        if o.scheme == Scheme::Exact {
            "exact"
        } else {
            "Euler–Maruyama"
        },
        o.seed,
        model_name(o.model),
    );
    println!("wrote {} and {}", csv.display(), png.display());
    println!(
        "covariance solution inside the 95 % confidence interval of the sample std: {inside} of {total} (output, time) pairs ({:.1} %)",
        100.0 * inside as f64 / total.max(1) as f64
    );
    println!(
        "worst deviation: {:+.2} standard errors ({} at t = {} s)",
        worst.0, labels[worst.1], worst.2
    );
    println!(
        "wall time: Monte Carlo {mc_elapsed:.3} s ({:.2} ns per path-step), covariance propagation {cov_elapsed:.3} s (dt = {COVARIANCE_DT} s); ratio {:.1}",
        mc_elapsed * 1e9 / (o.paths as f64 * steps as f64),
        mc_elapsed / cov_elapsed
    );
    println!("elapsed_s: {mc_elapsed:.6}");
    ExitCode::SUCCESS
}
