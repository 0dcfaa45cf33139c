//! The four-axle railway vehicle at the source paper's variable speed over ORE B176 high-level
//! track: its four wheelsets read one profile through Padé wheelbase delays, the covariance is
//! propagated over the 120 s run, standard deviations written to `DIR/std.csv` and drawn in
//! `DIR/std.png`. With `--two-rails` the vehicle rolls: it is the `TwoRailVehicle` on the
//! vertical level and the ORE B176 cross-level (high irregularity) of the two rails, each a
//! profile with its own delays, and the figure adds the body roll and the left/right outputs.
//!
//! ```sh
//! cargo run --release --example rail_vehicle -- [--two-rails] [--solver cascade|adaptive|crank-nicolson]
//!     [--dt SECONDS] [--start-until SECONDS] [--start-substeps N] [--rtol R] [--tol DELAY_TOL]
//!     [--duration SECONDS] [--paths N] [--mc-dt SECONDS] [--out DIR]
//! ```
//!
//! The default solver is the cascade exponential step (`CascadeExponential`: the profile
//! block stays at its stationary covariance for any speed, only the vehicle and cross blocks
//! are propagated) at `--dt` (default 0.1 s for it, 2 ms for Crank–Nicolson). The steps that
//! begin before `--start-until` (default 2 s for the cascade step, 0 for Crank–Nicolson) are
//! taken as `--start-substeps` sub-steps (default 16, `SubSteps` with a `StartUp` rule): the
//! vehicle starts at rest, and its start-up transient needs shorter steps than the rest of the
//! run for 1e-6 (docs/benchmarks.md).
//!
//! `--paths N` also runs the Monte Carlo check with one realized profile per path (no delay
//! model) and writes `DIR/mc.csv` and the Monte Carlo curves into the figure. On two rails
//! each profile gets its own run (the profiles are independent, so the variances add). The last stdout
//! line is `elapsed_s: X`, the wall time of the covariance propagation alone.

mod common;

use common::plot::{Line, Panel, panels};
use faer::Mat;
use randvib::covariance::{
    AdaptiveOptions, CascadeExponential, CrankNicolson, Schedule, StartUp, SubSteps, TimeGrid,
    propagate, propagate_adaptive,
};
use randvib::excitation::{
    ContactInput, CrossLevelForm, DelayAccuracy, DelayOptions, IrregularityLevel, OreB176,
    OreB176Rails, ShapingFilter, Sidedness, SinusoidalSpeed,
};
use randvib::monte_carlo::ProfileMonteCarlo;
use randvib::vehicles::{MultiAxleModel, RailVehicle, TwoRailVehicle};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

const USAGE: &str = "usage: rail_vehicle [--two-rails] [--solver cascade|adaptive|crank-nicolson] [--dt SECONDS] \
[--start-until SECONDS] [--start-substeps N] [--rtol R] [--tol DELAY_TOL] [--duration SECONDS] [--paths N] [--mc-dt SECONDS] [--out DIR]";

/// Monte Carlo curves: observation times, σ per time and output, wall time (s).
type McCurves = (Vec<f64>, Vec<Vec<f64>>, f64);

#[derive(Clone, Copy, PartialEq)]
enum Solver {
    Cascade,
    Adaptive,
    CrankNicolson,
}

struct Options {
    two_rails: bool,
    solver: Solver,
    dt: Option<f64>,
    start_until: Option<f64>,
    start_substeps: usize,
    rtol: f64,
    tol: f64,
    duration: f64,
    paths: usize,
    mc_dt: f64,
    out: PathBuf,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        two_rails: false,
        solver: Solver::Cascade,
        dt: None,
        start_until: None,
        start_substeps: 16,
        rtol: 1e-6,
        tol: 1e-6,
        duration: 120.0,
        paths: 0,
        mc_dt: 1e-3,
        out: PathBuf::from("target/rail_vehicle"),
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value\n{USAGE}"));
        let num = |v: String| {
            v.parse::<f64>()
                .map_err(|_| format!("{flag}: not a number: {v}"))
        };
        match flag.as_str() {
            "--two-rails" => o.two_rails = true,
            "--solver" => {
                o.solver = match value()?.as_str() {
                    "cascade" => Solver::Cascade,
                    "adaptive" => Solver::Adaptive,
                    "crank-nicolson" => Solver::CrankNicolson,
                    v => {
                        return Err(format!(
                            "--solver must be cascade, adaptive or crank-nicolson, not `{v}`"
                        ));
                    }
                }
            }
            "--dt" => o.dt = Some(num(value()?)?),
            "--start-until" => o.start_until = Some(num(value()?)?),
            "--start-substeps" => {
                let v = value()?;
                o.start_substeps = v
                    .parse()
                    .map_err(|_| format!("--start-substeps: not a count: {v}"))?;
            }
            "--rtol" => o.rtol = num(value()?)?,
            "--tol" => o.tol = num(value()?)?,
            "--duration" => o.duration = num(value()?)?,
            "--mc-dt" => o.mc_dt = num(value()?)?,
            "--paths" => {
                let v = value()?;
                o.paths = v
                    .parse()
                    .map_err(|_| format!("--paths: not a count: {v}"))?;
            }
            "--out" => o.out = PathBuf::from(value()?),
            "-h" | "--help" => return Err(USAGE.to_owned()),
            _ => return Err(format!("unknown argument `{flag}`\n{USAGE}")),
        }
    }
    for (name, x) in [
        ("--dt", o.dt.unwrap_or(1.0)),
        ("--rtol", o.rtol),
        ("--tol", o.tol),
        ("--duration", o.duration),
        ("--mc-dt", o.mc_dt),
    ] {
        if !(x.is_finite() && x > 0.0) {
            return Err(format!("{name} must be positive and finite, got {x}"));
        }
    }
    Ok(o)
}

fn main() -> ExitCode {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    match run(&o) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// One profile's share of the vehicle for the Monte Carlo check: its shaping filter, the
/// structure's input matrix and output rows as that profile alone drives them.
type ProfilePart = (ShapingFilter, Mat<f64>, Mat<f64>);

/// A plot panel: title, axis label, output indices.
type Group = (&'static str, &'static str, Vec<usize>);

fn print_delays(what: &str, acc: &DelayAccuracy) {
    println!(
        "delays ({what}): [{}/{}] sections {:?}, {} delay states; cross-covariance error {:.2e} (u), {:.2e} (slope)",
        acc.order,
        acc.order,
        acc.sections,
        acc.states,
        acc.covariance_error,
        acc.slope_covariance_error
    );
}

fn run(o: &Options) -> Result<(), Box<dyn std::error::Error>> {
    let track = OreB176::paper(IrregularityLevel::High);
    let speed = SinusoidalSpeed::paper();
    let delays = DelayOptions::new().tolerance(o.tol);
    if o.two_rails {
        let cross = OreB176Rails::cross_level(IrregularityLevel::High, Sidedness::TwoSided);
        let vehicle = TwoRailVehicle::passenger();
        let form = CrossLevelForm::Angle {
            half_gauge: OreB176Rails::HALF_GAUGE,
        };
        let model = vehicle.on_track(&track, &cross, form, speed, delays)?;
        for (what, acc) in ["level", "cross-level"]
            .iter()
            .zip(model.input().accuracy())
        {
            print_delays(what, acc);
        }
        let s = vehicle.structure();
        let c = model.catalogue_rows();
        let mut parts = Vec::new();
        for (k, p) in model.input().profiles().iter().enumerate() {
            let (e, ck) = model
                .input()
                .single_profile_structure(k, s.e(), c.as_ref())?;
            parts.push((p.filter().clone(), e, ck));
        }
        let groups: Vec<Group> = vec![
            ("car-body acceleration", "σ (m/s²)", vec![0, 1, 2, 9, 10]),
            ("secondary suspension travel", "σ (m)", vec![3, 4, 13, 14]),
            (
                "dynamic wheel–rail force",
                "σ (N)",
                vec![5, 6, 7, 8, 15, 16, 17, 18],
            ),
            ("car-body roll", "σ (rad)", vec![11]),
        ];
        let title = "Four-axle vehicle on two rails, ORE B176 high level and cross-level, paper's speed profile";
        drive(
            o,
            &model,
            s.a(),
            &parts,
            &vehicle.parameters().vertical.offsets(),
            &groups,
            title,
        )
    } else {
        let vehicle = RailVehicle::passenger();
        let model = vehicle.on_track(&track, speed, delays)?;
        print_delays("profile", model.input().accuracy());
        let s = vehicle.structure();
        let parts = vec![(
            model.input().filter().clone(),
            s.e().to_owned(),
            model.catalogue_rows(),
        )];
        let groups: Vec<Group> = vec![
            ("car-body acceleration", "σ (m/s²)", vec![0, 1, 2]),
            ("secondary suspension travel", "σ (m)", vec![3, 4]),
            ("dynamic wheel–rail force", "σ (N)", vec![5, 6, 7, 8]),
        ];
        let title = "Four-axle vehicle, ORE B176 high level, paper's speed profile";
        drive(
            o,
            &model,
            s.a(),
            &parts,
            &vehicle.parameters().offsets(),
            &groups,
            title,
        )
    }
}

/// Propagates the covariance of `model`, writes and draws it, and runs the Monte Carlo check
/// (one run per profile in `parts`, variances summed) when asked.
fn drive<I: ContactInput<Speed = SinusoidalSpeed>>(
    o: &Options,
    model: &MultiAxleModel<SinusoidalSpeed, I>,
    a_s: faer::MatRef<'_, f64>,
    parts: &[ProfilePart],
    offsets: &[f64],
    groups: &[Group],
    title: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let speed = *model.input().speed_profile();
    println!("{} states in all", randvib::LinearSystem::state_dim(model));
    let times: Vec<f64> = (0..)
        .map(|i| 0.5 * i as f64)
        .take_while(|&t| t <= o.duration + 1e-9)
        .collect();
    let mut k = model.initial_covariance()?;
    let mut sigma: Vec<Vec<f64>> = Vec::with_capacity(times.len());
    let start = Instant::now();
    if o.solver == Solver::Adaptive {
        let stats = propagate_adaptive(
            model,
            0.0,
            o.duration,
            k.as_mut(),
            &Schedule::Times(times.clone()),
            &AdaptiveOptions::new(o.rtol, 1e-14),
            |_, t, k| -> randvib::Result<()> {
                sigma.push(model.output_std(t, k)?);
                Ok(())
            },
        )?;
        println!("adaptive Magnus-6: {stats:?}");
    } else {
        let cascade = o.solver == Solver::Cascade;
        let dt = o.dt.unwrap_or(if cascade { 0.1 } else { 2e-3 });
        let grid = TimeGrid::spanning(0.0, o.duration, dt)?;
        let start_until = o.start_until.unwrap_or(if cascade { 2.0 } else { 0.0 });
        let start_up = StartUp::new(start_until, o.start_substeps)?;
        let mut solver: Box<dyn randvib::covariance::CovarianceSolver<_>> = if cascade {
            let split = 2 * model.structure().coordinate_count();
            Box::new(SubSteps::new(
                CascadeExponential::new(model, split)?,
                start_up,
            ))
        } else {
            Box::new(SubSteps::new(CrankNicolson::new(model)?, start_up))
        };
        println!(
            "{} at dt = {dt} s ({} sub-steps before t = {start_until} s)",
            if cascade {
                "cascade exponential"
            } else {
                "Crank–Nicolson"
            },
            o.start_substeps
        );
        propagate(
            model,
            &mut solver,
            &grid,
            k.as_mut(),
            &Schedule::Times(times.clone()),
            |_, t, k| -> randvib::Result<()> {
                sigma.push(model.output_std(t, k)?);
                Ok(())
            },
        )?;
    }
    let elapsed = start.elapsed().as_secs_f64();
    std::fs::create_dir_all(&o.out)?;
    let labels = model.labels().to_vec();
    write_csv(&o.out.join("std.csv"), &labels, &times, &sigma)?;
    let last = sigma.last().ok_or("no observation")?;
    for (l, s) in labels.iter().zip(last) {
        println!("σ {l} at t = {}: {s:.6e}", times[times.len() - 1]);
    }
    let mut mc_sigma: Option<McCurves> = None;
    if o.paths > 0 {
        let steps = (o.duration / o.mc_dt).round() as usize;
        let every = ((0.5 / o.mc_dt).round() as usize).max(1);
        let t0 = Instant::now();
        let mut runs = Vec::new();
        for (seed, (filter, e, c)) in parts.iter().enumerate() {
            let mc = ProfileMonteCarlo::new(
                filter,
                &speed,
                offsets,
                a_s,
                e.as_ref(),
                c.as_ref(),
                o.mc_dt,
                steps,
                every,
            )?;
            runs.push(mc.run(o.paths, 1 + seed as u64)?);
        }
        let mc_s = t0.elapsed().as_secs_f64();
        let mc_times = runs[0].times().to_vec();
        // Variances add over independent profiles; the 95 % half-width of σ relative to it is
        // 1.96 (2/(N−1))^{1/2} (Σ v_k²)^{1/2} / (2 Σ v_k) for Gaussian outputs.
        let n = o.paths as f64;
        let var = |i: usize, j: usize| -> (f64, f64) {
            let v: Vec<f64> = runs.iter().map(|r| r.variance(i, j)).collect();
            let sum: f64 = v.iter().sum();
            let sq: f64 = v.iter().map(|x| x * x).sum();
            (
                sum,
                1.96 * (2.0 / (n - 1.0)).sqrt() * sq.sqrt() / (2.0 * sum),
            )
        };
        let st: Vec<Vec<f64>> = (0..mc_times.len())
            .map(|i| (0..labels.len()).map(|j| var(i, j).0.sqrt()).collect())
            .collect();
        write_csv(&o.out.join("mc.csv"), &labels, &mc_times, &st)?;
        // Worst deviation from the covariance result over t ≥ 5 s, in units of the 95 % CI.
        let mut worst = 0.0f64;
        for (i, &t) in mc_times.iter().enumerate() {
            if t < 5.0 {
                continue;
            }
            if let Some(ic) = times.iter().position(|&x| (x - t).abs() < 1e-9) {
                for j in 0..labels.len() {
                    let ci = var(i, j).1;
                    worst = worst.max((st[i][j] / sigma[ic][j] - 1.0).abs() / ci);
                }
            }
        }
        println!(
            "monte carlo: {} paths per profile, {} profile(s), dt {} s, {mc_s:.2} s; worst |σ_MC/σ − 1| = {worst:.2} × the 95 % half-width ({:.2} % for one profile)",
            o.paths,
            runs.len(),
            o.mc_dt,
            100.0 * runs[0].relative_std_ci95()
        );
        mc_sigma = Some((mc_times, st, mc_s));
    }
    plot(
        &o.out.join("std.png"),
        &labels,
        &times,
        &sigma,
        mc_sigma.as_ref(),
        groups,
        title,
    )?;
    println!("wrote {}", o.out.display());
    println!("elapsed_s: {elapsed:.4}");
    Ok(())
}

fn write_csv(
    path: &std::path::Path,
    labels: &[String],
    t: &[f64],
    s: &[Vec<f64>],
) -> std::io::Result<()> {
    let mut out = String::from("t,");
    out.push_str(&labels.join(","));
    out.push('\n');
    for (ti, row) in t.iter().zip(s) {
        out.push_str(&format!("{ti}"));
        for v in row {
            out.push_str(&format!(",{v:.9e}"));
        }
        out.push('\n');
    }
    std::fs::write(path, out)
}

fn plot(
    path: &std::path::Path,
    labels: &[String],
    t: &[f64],
    s: &[Vec<f64>],
    mc: Option<&McCurves>,
    groups: &[Group],
    title: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let col = |v: &[Vec<f64>], j: usize| v.iter().map(|r| r[j]).collect::<Vec<f64>>();
    let ys: Vec<Vec<f64>> = (0..labels.len()).map(|j| col(s, j)).collect();
    let mys: Vec<Vec<f64>> = mc
        .map(|m| (0..labels.len()).map(|j| col(&m.1, j)).collect())
        .unwrap_or_default();
    let mc_labels: Vec<String> = labels.iter().map(|l| format!("{l} (MC)")).collect();
    let mut ps = Vec::new();
    for (name, ylab, idx) in groups {
        let mut p = Panel::new(name, "t (s)", ylab);
        for &j in idx {
            p = p.line(Line::solid(&labels[j], t, &ys[j]));
            if let Some(m) = mc {
                p = p.line(Line::dotted(&mc_labels[j], &m.0, &mys[j]));
            }
        }
        ps.push(p);
    }
    panels(path, title, &ps, 1)
}
