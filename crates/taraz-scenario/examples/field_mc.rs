//! Field-mode (unknown-attitude) Monte-Carlo grid: biases drawn from the prior per run,
//! NEES of what each static method calls observable against its 95 % χ² band.
//! `cargo run -p taraz-scenario --release --example field_mc -- RUNS RATE_HZ [DURATIONS]`
//! (defaults 50 runs, 20 Hz, durations 120,600). Prints one Markdown table row per
//! cell and method.
use taraz_imu::units::DEG;
use taraz_imu::Grade;
use taraz_scenario::field::{FieldCell, NeesStat, PriorLevel};

fn cell_text(s: &Option<NeesStat>) -> String {
    match s {
        None => "—".into(),
        Some(s) => format!(
            "{:.2} [{:.2}, {:.2}]{}",
            s.mean,
            s.band.0,
            s.band.1,
            if s.inside() { "" } else { " **out**" }
        ),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut a = std::env::args().skip(1);
    let runs: usize = a.next().map(|x| x.parse()).transpose()?.unwrap_or(50);
    let rate: f64 = a.next().map(|x| x.parse()).transpose()?.unwrap_or(20.0);
    let durations: Vec<f64> = a
        .next()
        .unwrap_or_else(|| "120,600".into())
        .split(',')
        .map(|x| x.parse())
        .collect::<Result<_, _>>()?;
    println!("| grade | prior | T s | method | attitude NEES (dim) [95 %] | level NEES [95 %] | heading NEES [95 %] | bias NEES (dim) [95 %] | σ_ψ min / floor | σ_ψ mean ° | ψ err RMS ° | failed |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for grade in [Grade::Navigation, Grade::Tactical, Grade::IndustrialMems] {
        for prior in PriorLevel::ALL {
            for &duration in &durations {
                let cell = FieldCell {
                    grade,
                    prior,
                    duration,
                    rate_hz: rate,
                };
                let threads = 2u64;
                let per = runs.div_ceil(threads as usize);
                // two workers, seeds 1.. split in halves; statistics over all runs
                let st = std::thread::scope(|sc| {
                    let hs: Vec<_> = (0..threads)
                        .map(|k| {
                            sc.spawn(move || {
                                let s = cell.scenario()?;
                                (0..per as u64)
                                    .map(|i| 1 + k * per as u64 + i)
                                    .filter(|&seed| seed <= runs as u64)
                                    .map(|seed| taraz_scenario::field::field_run(&s, seed))
                                    .collect::<Result<Vec<_>, _>>()
                            })
                        })
                        .collect();
                    hs.into_iter()
                        .map(|h| h.join().expect("worker"))
                        .collect::<Result<Vec<Vec<_>>, _>>()
                        .map(|v| v.into_iter().flatten().collect::<Vec<_>>())
                })?;
                let s = cell.scenario()?;
                let stats = taraz_scenario::field::field_stats(cell, &s, &st, 0.95);
                for m in &stats.methods {
                    println!(
                        "| {} | {} | {:.0} | {} | {} | {} | {} | {} | {:.2} | {:.3} | {:.3} | {} |",
                        grade.name(),
                        prior.name(),
                        duration,
                        m.method.name(),
                        cell_text(&m.attitude).replace(
                            " [",
                            &format!(" ({:.0}) [", m.attitude.map_or(0.0, |x| x.dim))
                        ),
                        cell_text(&m.level),
                        cell_text(&m.heading),
                        cell_text(&m.bias)
                            .replace(" [", &format!(" ({:.1}) [", m.bias.map_or(0.0, |x| x.dim))),
                        m.heading_sigma_min / stats.heading_floor,
                        m.heading_sigma_mean / DEG,
                        m.heading_error_rms / DEG,
                        m.failures,
                    );
                }
            }
        }
    }
    Ok(())
}
