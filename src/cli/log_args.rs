//! How to read an IMU log (shared by `align` and `allan`): format, columns, units,
//! increments, axis remapping, gaps.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use taraz_imu::io::{
    AccelUnit, AngleUnit, ColumnNames, GyroUnit, ImuReader, ReadOptions, TimeUnit,
};
use taraz_imu::{AxisMap, DataForm, ImuLog, ImuSample};

use super::cli_error::CliError;

/// File format of an IMU log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum LogFormat {
    /// CSV (or `;`/tab/space separated) with a header naming the columns.
    #[default]
    Csv,
    /// KF-GINS text: `t dθx dθy dθz dvx dvy dvz` (s, rad, m/s), no header.
    Kfgins,
}

/// How to read an IMU log (shared by `align` and `allan`).
#[derive(Debug, Clone, Args)]
pub struct LogArgs {
    /// IMU log file (CSV with a header, or KF-GINS text with --format kfgins); `-` reads
    /// standard input.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Log format.
    #[arg(long, value_enum, default_value_t = LogFormat::Csv)]
    pub format: LogFormat,
    /// Explicit column names `TIME,GX,GY,GZ,AX,AY,AZ` (default: recognised header names).
    #[arg(long, value_name = "T,GX,GY,GZ,AX,AY,AZ")]
    pub columns: Option<String>,
    /// Unit of the gyro columns: rad/s, deg/s, deg/h (default: from the column suffix, else rad/s).
    #[arg(long, value_name = "UNIT")]
    pub gyro_units: Option<String>,
    /// Unit of the accelerometer columns: m/s2, g (default: from the suffix, else m/s2).
    #[arg(long, value_name = "UNIT")]
    pub accel_units: Option<String>,
    /// Unit of angle-increment columns: rad, deg (with --increments).
    #[arg(long, value_name = "UNIT")]
    pub angle_units: Option<String>,
    /// The gyro/accelerometer columns hold increments Δθ (rad), Δv (m/s) per sample.
    #[arg(long)]
    pub increments: bool,
    /// Unit of the time column: s, ms, us, ns (default s; a first interval above 1 s
    /// without this flag is refused as a likely ms/µs/ns column: `--time-units s` reads
    /// genuinely slow data).
    #[arg(long, value_name = "UNIT")]
    pub time_units: Option<String>,
    /// Sensor-to-body axes: frd (default), rfu, flu, or x=±a,y=±b,z=±c.
    #[arg(long, value_name = "MAP", default_value = "frd")]
    pub axes: String,
    /// Accept time gaps larger than 1.5 × the nominal interval.
    #[arg(long)]
    pub allow_gaps: bool,
    /// Apply a calibration file written by `taraz calibrate --json FILE` to every sample
    /// on read (scale factors, misalignments, biases).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<std::path::PathBuf>,
}

impl LogArgs {
    /// Reader options from the flags.
    pub fn read_options(&self) -> Result<ReadOptions, CliError> {
        let mut opts = ReadOptions {
            axis_map: self.axes.parse::<AxisMap>()?,
            ..ReadOptions::default()
        };
        if let Some(u) = &self.gyro_units {
            opts.gyro_unit = Some(u.parse::<GyroUnit>()?);
        }
        if let Some(u) = &self.accel_units {
            opts.accel_unit = Some(u.parse::<AccelUnit>()?);
        }
        if let Some(u) = &self.angle_units {
            opts.angle_unit = Some(u.parse::<AngleUnit>()?);
        }
        if self.increments {
            opts.form = Some(DataForm::Increment);
        }
        if let Some(u) = &self.time_units {
            opts.time_unit = Some(u.parse::<TimeUnit>()?);
        }
        if let Some(c) = &self.columns {
            let parts: Vec<String> = c.split(',').map(|s| s.trim().to_string()).collect();
            if parts.len() != 7 || parts.iter().any(String::is_empty) {
                return Err(CliError::usage(format!(
                    "--columns '{c}' has {} names, expected 7: TIME,GX,GY,GZ,AX,AY,AZ",
                    parts.len()
                )));
            }
            opts.columns = Some(ColumnNames {
                time: parts[0].clone(),
                gyro: [parts[1].clone(), parts[2].clone(), parts[3].clone()],
                accel: [parts[4].clone(), parts[5].clone(), parts[6].clone()],
            });
        }
        if self.format == LogFormat::Kfgins && (self.columns.is_some() || self.increments) {
            return Err(CliError::usage(
                "--columns and --increments apply to CSV logs; KF-GINS logs are always increments",
            ));
        }
        self.check_applicable()?;
        opts.timing.allow_gaps = self.allow_gaps;
        Ok(opts)
    }

    /// Refuses unit options that the chosen format ignores (they would be recorded in the
    /// JSON settings without having been applied).
    fn check_applicable(&self) -> Result<(), CliError> {
        let rate_units = [
            ("--gyro-units", self.gyro_units.is_some()),
            ("--accel-units", self.accel_units.is_some()),
        ];
        for (flag, given) in rate_units {
            if !given {
                continue;
            }
            if self.format == LogFormat::Kfgins {
                return Err(CliError::usage(format!(
                    "{flag} does not apply to --format kfgins: KF-GINS logs hold increments \
                     (Δθ rad, Δv m/s); drop {flag} (Δθ in degrees: --angle-units deg)"
                )));
            }
            if self.increments {
                return Err(CliError::usage(format!(
                    "{flag} does not apply with --increments: the columns hold Δθ and Δv \
                     (m/s), not rates; drop {flag} (Δθ in degrees: --angle-units deg)"
                )));
            }
        }
        Ok(())
    }

    /// The input files, named as on the command line (for
    /// [`super::outputs::check_distinct`]).
    pub fn inputs(&self) -> Vec<(&'static str, &std::path::Path)> {
        let mut v = vec![("the log", self.log.as_path())];
        if let Some(c) = &self.calibration {
            v.push(("--calibration", c.as_path()));
        }
        v
    }

    /// The output files of `--json` (unless `-`) and `--plot`, for
    /// [`super::outputs::check_distinct`].
    pub fn outputs<'a>(
        json: Option<&'a str>,
        plot: Option<&'a std::path::Path>,
    ) -> Vec<(&'static str, &'a std::path::Path)> {
        let mut v = Vec::new();
        if let Some(j) = json {
            v.push(("--json", std::path::Path::new(j)));
        }
        if let Some(p) = plot {
            v.push(("--plot", p));
        }
        v
    }

    /// Reads and validates the whole log.
    pub fn load(&self) -> Result<ImuLog, CliError> {
        let opts = self.read_options()?;
        let from_stdin = self.log.as_os_str() == "-";
        let name = if from_stdin {
            "stdin".to_string()
        } else {
            self.log.display().to_string()
        };
        let src: Box<dyn BufRead> = if from_stdin {
            Box::new(std::io::stdin().lock())
        } else {
            let file = std::fs::File::open(&self.log)
                .map_err(|e| CliError::usage(format!("cannot open {name}: {e}")))?;
            Box::new(BufReader::new(file))
        };
        let log = match self.format {
            LogFormat::Csv => ImuReader::csv(src, opts)?.collect_log(&name),
            LogFormat::Kfgins => ImuReader::kf_gins(src, opts)?.collect_log(&name),
        }
        .map_err(|e| CliError::from(e).context(&name))?;
        self.check_read(&name, log.meta.form, log.len())?;
        match &self.calibration {
            Some(path) => {
                let cal = self.read_calibration(path)?;
                Ok(taraz_calib::apply_log(&cal, &log))
            }
            None => Ok(log),
        }
    }

    /// The checks of what was read (`n` samples of form `form` from `name`).
    fn check_read(&self, name: &str, form: DataForm, n: usize) -> Result<(), CliError> {
        if self.angle_units.is_some() && form == DataForm::Rate {
            return Err(CliError::usage(format!(
                "--angle-units does not apply to {name}: its gyro columns hold rates, not \
                 increments Δθ; drop --angle-units (rates in degrees: --gyro-units deg/s)"
            )));
        }
        if n < 2 {
            return Err(CliError::usage(format!(
                "{name}: {n} sample(s), expected at least 2"
            )));
        }
        Ok(())
    }

    fn read_calibration(
        &self,
        path: &std::path::Path,
    ) -> Result<taraz_calib::Calibration, CliError> {
        taraz_calib::Calibration::read(path)
            .map_err(|e| CliError::usage(format!("--calibration {}: {e}", path.display())))
    }

    /// True when the log is a file that can be read more than once (not stdin).
    pub fn rereadable(&self) -> bool {
        self.log.as_os_str() != "-"
    }

    /// Opens the log (a file, or stdin for `-`: one pass only) for a pass over its
    /// validated samples (calibrated with `--calibration`), in memory bounded by one line.
    pub fn open_pass(&self) -> Result<LogPass, CliError> {
        let opts = self.read_options()?;
        let src: Box<dyn BufRead>;
        let name = if self.rereadable() {
            let name = self.log.display().to_string();
            let file = std::fs::File::open(&self.log)
                .map_err(|e| CliError::usage(format!("cannot open {name}: {e}")))?;
            src = Box::new(BufReader::new(file));
            name
        } else {
            src = Box::new(std::io::stdin().lock());
            "stdin".to_string()
        };
        let reader = match self.format {
            LogFormat::Csv => ImuReader::csv(src, opts),
            LogFormat::Kfgins => ImuReader::kf_gins(src, opts),
        }
        .map_err(|e| CliError::from(e).context(&name))?;
        let cal = match &self.calibration {
            Some(path) => Some(self.read_calibration(path)?),
            None => None,
        };
        Ok(LogPass { reader, cal, name })
    }

    /// [`Self::load`]'s checks after a pass that read `n` samples.
    pub fn check_pass(&self, pass: &LogPass, n: usize) -> Result<(), CliError> {
        self.check_read(&pass.name, pass.reader.meta(&pass.name).form, n)
    }
}

/// One pass over a log file ([`LogArgs::open_pass`]).
pub struct LogPass {
    reader: ImuReader<Box<dyn BufRead>>,
    cal: Option<taraz_calib::Calibration>,
    name: String,
}

impl LogPass {
    /// The next sample (`None` at the end); a read error names the file.
    pub fn next_sample(&mut self) -> Result<Option<ImuSample>, CliError> {
        match self.reader.next() {
            None => Ok(None),
            Some(Err(e)) => Err(CliError::from(e).context(&self.name)),
            Some(Ok(s)) => Ok(Some(match &self.cal {
                Some(c) => taraz_calib::apply(c, &s),
                None => s,
            })),
        }
    }

    /// Nominal interval (s), once two samples were read (1 s before, as `collect_log`).
    pub fn dt(&self) -> f64 {
        self.reader.nominal_dt().unwrap_or(1.0)
    }

    /// Data form of the file.
    pub fn form(&self) -> DataForm {
        self.reader.meta(&self.name).form
    }
}
