//! Typed errors of the IMU crate.
//!
//! Every variant's `Display` is a single line that names where the problem is (a 1-based
//! file line, or a 0-based sample index) and what was expected instead.

use std::fmt;

/// Where in the input a problem was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loc {
    /// 1-based line number in a text file.
    Line(usize),
    /// 0-based sample index in an in-memory log.
    Sample(usize),
    /// A span of an in-memory log, 0-based sample indices `first..=last` (for a value
    /// computed over many samples, such as a mean).
    Span {
        /// First sample of the span.
        first: usize,
        /// Last sample of the span.
        last: usize,
    },
}

impl fmt::Display for Loc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Loc::Line(n) => write!(f, "line {n}"),
            Loc::Sample(i) => write!(f, "sample {i}"),
            Loc::Span { first, last } => write!(f, "samples {first}-{last}"),
        }
    }
}

/// Errors from reading, validating, simulating or analysing IMU data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImuError {
    /// The input has no data rows at all.
    #[error("{loc}: input is empty, expected {expected}")]
    Empty {
        /// Line where the data were expected (the end of the input).
        loc: Loc,
        /// What was expected (e.g. "a header line and at least one data row").
        expected: String,
    },
    /// The first line looks like data, not like a header.
    #[error("{loc}: no header found (got '{found}'), expected a header naming the columns, e.g. '{expected}'")]
    MissingHeader {
        /// Location of the offending line.
        loc: Loc,
        /// A short excerpt of what was found.
        found: String,
        /// An example of a valid header.
        expected: String,
    },
    /// The header does not name the columns that are needed.
    #[error("{loc}: header has no column for {missing} (columns found: {found}); expected one of {expected}")]
    UnknownColumns {
        /// Location of the header line.
        loc: Loc,
        /// Which quantity has no column (e.g. "gyro x").
        missing: String,
        /// The columns that the header does name.
        found: String,
        /// The names that would have been accepted.
        expected: String,
    },
    /// A data row has the wrong number of fields.
    #[error("{loc}: found {found} fields, expected {expected}")]
    ColumnCount {
        /// Location of the row.
        loc: Loc,
        /// Number of fields expected (from the header or the format).
        expected: usize,
        /// Number of fields found.
        found: usize,
    },
    /// A field is not a number.
    #[error("{loc}: column '{column}' holds '{text}', expected a decimal number")]
    ParseNumber {
        /// Location of the row.
        loc: Loc,
        /// Column name.
        column: String,
        /// The text that did not parse (truncated).
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("{loc}: column '{column}' is {value}, expected a finite number")]
    NonFinite {
        /// Location of the row or sample.
        loc: Loc,
        /// Column or quantity name.
        column: String,
        /// The offending value.
        value: f64,
    },
    /// The time stamp does not increase (a repeated time stamp; see [`ImuError::OutOfOrder`]
    /// for rows whose time goes backwards).
    #[error("{loc}: time {t} s is not after the previous time {t_prev} s (a repeated time stamp: a duplicated row?), expected strictly increasing time; remove the repeated row")]
    TimeNotIncreasing {
        /// Location of the row or sample.
        loc: Loc,
        /// Previous time stamp (s).
        t_prev: f64,
        /// This time stamp (s).
        t: f64,
    },
    /// Rows out of time order: the time goes backwards (rows swapped, or files joined in
    /// the wrong order).
    #[error("{loc}: rows out of order: t = {t} s is not after t = {t_prev} s, expected increasing time; sort the rows by time, e.g. (head -n 1 IN; tail -n +2 IN | sort -t, -k1,1g) > OUT")]
    OutOfOrder {
        /// Location of the first row whose time is earlier than the row before it.
        loc: Loc,
        /// Time of the row before (s).
        t_prev: f64,
        /// This row's time (s).
        t: f64,
    },
    /// A gap between two samples is larger than allowed.
    #[error("{loc}: gap of {} s after t = {t_prev} s ({} missing samples?), expected at most {} s ({} x the nominal interval {} s); if the recording has gaps, allow them (--allow-gaps, TimingRules::allow_gaps)", Sig(*.dt), Sig((*.dt / *.nominal - 1.0).round()), Sig(*.max), Sig(*.max / *.nominal), Sig(*.nominal))]
    Gap {
        /// Location of the row or sample after the gap.
        loc: Loc,
        /// Time before the gap (s).
        t_prev: f64,
        /// Interval found (s).
        dt: f64,
        /// Largest allowed interval (s).
        max: f64,
        /// Nominal interval (s).
        nominal: f64,
    },
    /// The sample interval does not match the nominal one.
    #[error("{loc}: sample interval {} s is inconsistent with the nominal interval {} s, expected {expected}", Sig(*.dt), Sig(*.nominal))]
    RateInconsistent {
        /// Location of the row or sample.
        loc: Loc,
        /// Interval found (s).
        dt: f64,
        /// Nominal interval (s).
        nominal: f64,
        /// What was expected (e.g. "an interval within 50..150 % of nominal").
        expected: String,
    },
    /// Not enough data for the requested method.
    #[error("{loc}: {what} expected {need}, the data have {have}")]
    TooLittleData {
        /// Location (end of the data).
        loc: Loc,
        /// The method or check that needs more data.
        what: String,
        /// What is needed (e.g. "300 s" or "1000 samples").
        need: String,
        /// What is available.
        have: String,
    },
    /// The mean specific force is not near gravity for a log said to be static.
    #[error("{loc} (t = {}..{} s): mean |f| = {} m/s^2, expected about {} m/s^2 at rest; {hint}", .t_span[0], .t_span[1], Sig(*.mean_f), Sig(*.expected))]
    GravityMismatch {
        /// Location (the range of samples averaged).
        loc: Loc,
        /// Time of the first and last sample averaged (s).
        t_span: [f64; 2],
        /// Mean specific-force magnitude found (m/s^2).
        mean_f: f64,
        /// Gravity expected (m/s^2).
        expected: f64,
        /// The likely cause.
        hint: String,
    },
    /// Gyro magnitudes are impossible for a sensor at rest.
    #[error(
        "{loc} (t = {}..{} s): mean |omega| = {} rad/s, expected below {} rad/s at rest; {hint}",
        .t_span[0],
        .t_span[1],
        Sig(*.magnitude),
        Sig(*.limit)
    )]
    GyroTooLarge {
        /// Location (the range of samples averaged).
        loc: Loc,
        /// Time of the first and last sample averaged (s).
        t_span: [f64; 2],
        /// Mean angular-rate magnitude found (rad/s).
        magnitude: f64,
        /// Limit (rad/s).
        limit: f64,
        /// The likely cause.
        hint: String,
    },
    /// A line is longer than the reader accepts (memory stays bounded).
    #[error("{loc}: line is longer than {max} bytes, expected a text line of an IMU log")]
    LineTooLong {
        /// Location of the line.
        loc: Loc,
        /// Largest accepted length (bytes).
        max: usize,
    },
    /// A text encoding other than UTF-8 (UTF-16 or UTF-32 byte-order mark, NUL bytes).
    #[error("{loc}: the file is {found} text, expected UTF-8 (or ASCII); convert it, e.g. iconv -f {iconv} -t UTF-8 IN > OUT")]
    Encoding {
        /// Location of the line where it was seen.
        loc: Loc,
        /// The encoding found (e.g. "UTF-16 little-endian").
        found: String,
        /// The name of the encoding for `iconv -f`.
        iconv: String,
    },
    /// Lines end with a bare carriage return (classic Mac OS), not LF or CR LF.
    #[error("{loc}: lines end with CR only (old Mac OS line endings), expected LF or CR LF line endings; convert them, e.g. tr '\\r' '\\n' < IN > OUT")]
    CrLineEndings {
        /// Location of the (apparent) line.
        loc: Loc,
    },
    /// A column name appears twice in the header, or explicit column names pick one
    /// column twice.
    #[error("{loc}: column '{name}' {what}, expected each column once; {fix}")]
    DuplicateColumn {
        /// Location of the header line.
        loc: Loc,
        /// The repeated column name.
        name: String,
        /// How it is repeated (e.g. "appears twice in the header (columns 2 and 3)").
        what: String,
        /// What to do.
        fix: String,
    },
    /// The time column is not in seconds (milli-, micro- or nanoseconds, e.g. an epoch).
    #[error("{loc}: time stamps step by {} per row, a sample rate of {} Hz if they were seconds; expected seconds: they look like {unit} ({} Hz); divide the time column by {} (or read with --time-units {short})", Sig(*.dt), Sig(1.0 / *.dt), Sig(*.factor / *.dt), Sig(*.factor))]
    TimeUnit {
        /// Location of the second data row.
        loc: Loc,
        /// First interval, in the file's unit.
        dt: f64,
        /// The likely unit ("microseconds", ...).
        unit: String,
        /// Its short name (`ms`, `us`, `ns`).
        short: String,
        /// File units per second (1e3, 1e6, 1e9).
        factor: f64,
    },
    /// A line is not valid UTF-8.
    #[error("{loc}: text is not valid UTF-8, expected a UTF-8 (or ASCII) text file")]
    NotUtf8 {
        /// Location of the line.
        loc: Loc,
    },
    /// An I/O error from the underlying reader or writer.
    #[error("{loc}: I/O error: {message}")]
    Io {
        /// Location (line being read or written).
        loc: Loc,
        /// The I/O error message.
        message: String,
    },
    /// An axis-mapping string did not parse.
    #[error("axis map '{text}' is invalid: {reason}; expected a preset (frd, rfu, flu, enu) or 'x=<±axis>,y=<±axis>,z=<±axis>' using each of x, y, z once")]
    AxisMap {
        /// The text given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A unit name did not parse.
    #[error("unit '{text}' is not known for {quantity}; expected one of {expected}")]
    Unit {
        /// The text given.
        text: String,
        /// The quantity (gyro, accel, angle increment, ...).
        quantity: String,
        /// Accepted names.
        expected: String,
    },
    /// A parameter (of the simulator, detector, error spec, ...) is out of range.
    #[error("parameter {name} = {value} is invalid, expected {expected}")]
    InvalidParameter {
        /// Parameter name.
        name: String,
        /// Value given.
        value: f64,
        /// What is expected.
        expected: String,
    },
}

impl ImuError {
    /// Builds an [`ImuError::InvalidParameter`].
    pub fn param(name: &str, value: f64, expected: &str) -> Self {
        ImuError::InvalidParameter {
            name: name.to_string(),
            value,
            expected: expected.to_string(),
        }
    }
}

/// Displays a number with 4 significant digits (`0.02`, `96.06`, `1.962e3`), for values
/// measured from data (intervals, means) whose last digits are rounding noise.
#[derive(Debug, Clone, Copy)]
pub struct Sig(pub f64);

impl fmt::Display for Sig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let e = x.abs().log10().floor() as i32;
        if (-4..6).contains(&e) {
            let decimals = (3 - e).max(0) as usize;
            let s = format!("{x:.decimals$}");
            let s = if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.')
            } else {
                &s
            };
            f.write_str(s)
        } else {
            write!(f, "{x:.3e}")
        }
    }
}

/// Truncates text for an error message (at most 40 characters, one line).
pub(crate) fn excerpt(s: &str) -> String {
    let one_line: String = s
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if one_line.chars().count() > 40 {
        let mut out: String = one_line.chars().take(37).collect();
        out.push_str("...");
        out
    } else {
        one_line
    }
}
