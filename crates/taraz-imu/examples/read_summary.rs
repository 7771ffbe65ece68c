//! Peak-memory check of the reading step (docs/performance.md "Memory"):
//! `read_summary FILE.csv summary` streams the log into a `StreamSummary` (blocks of
//! 0.5 s at 200 Hz); `read_summary FILE.csv collect` collects it into an `ImuLog` as
//! `taraz align` does today. Run under `/usr/bin/time -v`. `detect` and `collect-detect`
//! add the at-rest checks and the static detector (first pass of a bounded-memory align)
//! on the summary and on the collected log, printing the quiet spans of both.
use std::io::BufReader;

use taraz_imu::detect::{detect_static, detect_static_summary, DetectorOptions};
use taraz_imu::io::{ImuReader, ReadOptions};
use taraz_imu::streaming::StreamSummary;
use taraz_imu::validate::{check_static, check_static_summary};
use taraz_imu::{DataForm, StaticChecks};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(mode)) = (args.get(1), args.get(2)) else {
        return Err("usage: read_summary FILE.csv summary|collect".into());
    };
    let src = BufReader::new(std::fs::File::open(path)?);
    let reader = ImuReader::csv(src, ReadOptions::default())?;
    match mode.as_str() {
        "summary" => {
            let s = StreamSummary::from_samples(100, reader)?;
            let t = s.total().ok_or("empty log")?;
            println!(
                "{} samples, {} blocks, mean f = {:?}",
                s.len(),
                s.blocks().len(),
                t.mean_accel.as_slice()
            );
        }
        "collect" => {
            let log = reader.collect_log(path)?;
            let f = log.mean_accel().ok_or("empty log")?;
            println!("{} samples, mean f = {:?}", log.len(), f.as_slice());
        }
        "detect" => {
            // 200 Hz: blocks of the 0.5-s hop
            let s = StreamSummary::from_samples(100, reader)?;
            let dt = 0.005;
            let checks = StaticChecks::default();
            println!(
                "at rest: {:?}",
                check_static_summary(&s, dt, DataForm::Rate, &checks).is_ok()
            );
            let r = detect_static_summary(&s, dt, &DetectorOptions::default())?;
            println!("{} samples, quiet {:?}", s.len(), spans(&r));
        }
        "collect-detect" => {
            let log = reader.collect_log(path)?;
            let checks = StaticChecks::default();
            println!("at rest: {:?}", check_static(&log, &checks).is_ok());
            let r = detect_static(&log, &DetectorOptions::default())?;
            println!("{} samples, quiet {:?}", log.len(), spans(&r));
        }
        _ => return Err("mode must be summary, collect, detect or collect-detect".into()),
    }
    Ok(())
}

fn spans(r: &taraz_imu::detect::StaticReport) -> Vec<(f64, f64)> {
    r.quiet.iter().map(|q| (q.start, q.stop)).collect()
}
