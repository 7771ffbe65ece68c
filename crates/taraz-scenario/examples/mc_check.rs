//! Known-attitude Monte Carlo of the paper scenario (both aligners): bias std against the
//! white-noise bound and mean NEES against its 95 % band.
//! `cargo run -p taraz-align --release --example mc_check -- RUNS`
use taraz_scenario::{method_stats, MethodOutcome, RunOutcome, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: u64 = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(100);
    let s = Scenario::paper();
    let threads = 2u64;
    let outs: Vec<RunOutcome> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..threads)
            .map(|k| {
                let s = &s;
                sc.spawn(move || {
                    (1..=runs)
                        .filter(|r| r % threads == k)
                        .map(|seed| s.run(seed))
                        .collect::<Result<Vec<_>, _>>()
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| h.join().expect("worker"))
            .collect::<Result<Vec<Vec<_>>, _>>()
            .map(|v| v.into_iter().flatten().collect())
    })?;
    let (ba, bg) = s.bounds();
    for (name, pick) in [
        (
            "traditional",
            (|o: &RunOutcome| &o.traditional) as fn(&RunOutcome) -> &MethodOutcome,
        ),
        ("proposed", |o: &RunOutcome| &o.proposed),
    ] {
        let v: Vec<&MethodOutcome> = outs.iter().map(pick).collect();
        let m = method_stats(&v);
        let att: Vec<f64> = v
            .iter()
            .filter_map(|o| o.attitude_nees.map(|x| x.0))
            .collect();
        println!(
            "{name}: accel std/bound {:.3} {:.3} {:.3}, gyro std/bound {:.3} {:.3} {:.3}, NEES {:.3} in [{:.3}, {:.3}], attitude NEES {:.3}",
            m.accel_bias.std[0] / ba, m.accel_bias.std[1] / ba, m.accel_bias.std[2] / ba,
            m.gyro_bias.std[0] / bg, m.gyro_bias.std[1] / bg, m.gyro_bias.std[2] / bg,
            m.nees_mean, m.nees_band.0, m.nees_band.1,
            att.iter().sum::<f64>() / att.len().max(1) as f64,
        );
        println!(
            "  accel mean {:?} µg, gyro mean {:?} °/h, σ {:?}",
            m.accel_bias
                .mean
                .map(|x| x / taraz_imu::units::MICRO_G)
                .as_slice(),
            m.gyro_bias
                .mean
                .map(|x| x / taraz_imu::units::DEG_PER_H)
                .as_slice(),
            m.mean_sigma
        );
    }
    Ok(())
}
