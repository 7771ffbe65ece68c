//! Peak-memory check of the reading step (docs/performance.md "Memory"):
//! `read_summary FILE.csv summary` streams the log into a `StreamSummary` (blocks of
//! 0.5 s at 200 Hz); `read_summary FILE.csv collect` collects it into an `ImuLog` as
//! `taraz align` does today. Run under `/usr/bin/time -v`.
use std::io::BufReader;

use taraz_imu::io::{ImuReader, ReadOptions};
use taraz_imu::streaming::StreamSummary;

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
        _ => return Err("mode must be summary or collect".into()),
    }
    Ok(())
}
