//! Text readers and writers: CSV with a header, and KF-GINS-style whitespace text.
//!
//! Readers are streaming iterators over any [`BufRead`] ([`ImuReader`]), so a long log is
//! read in bounded memory; [`read_csv`] and [`read_kf_gins`] collect into an [`ImuLog`].
//! Every reader validates as it goes (see [`crate::validate`]) and returns a typed
//! [`ImuError`] naming the 1-based line on bad input; it never panics.

use std::collections::VecDeque;
use std::fmt;
use std::io::{BufRead, Read, Write};
use std::str::FromStr;

use nalgebra::Vector3;

use crate::axes::AxisMap;
use crate::error::{excerpt, ImuError, Loc};
use crate::sample::{DataForm, ImuLog, ImuMeta, ImuSample};
use crate::spec::units::{DEG, DEG_PER_H, G0};
use crate::validate::TimingRules;

/// Unit of angular rate columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GyroUnit {
    /// rad/s (`rad/s`, `rad_s`).
    #[default]
    RadPerS,
    /// °/s (`deg/s`, `deg_s`, `dps`).
    DegPerS,
    /// °/h (`deg/h`, `deg_h`).
    DegPerH,
}

/// Unit of the time column (converted to seconds on read).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeUnit {
    /// Seconds (`s`).
    #[default]
    S,
    /// Milliseconds (`ms`).
    Ms,
    /// Microseconds (`us`, `µs`).
    Us,
    /// Nanoseconds (`ns`).
    Ns,
}

impl TimeUnit {
    /// Time-column units per second (1, 1e3, 1e6, 1e9): seconds = value / this.
    pub fn per_second(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e3,
            TimeUnit::Us => 1e6,
            TimeUnit::Ns => 1e9,
        }
    }
}

impl FromStr for TimeUnit {
    type Err = ImuError;
    fn from_str(s: &str) -> Result<Self, ImuError> {
        match norm_unit(s).as_str() {
            "s" | "sec" => Ok(TimeUnit::S),
            "ms" => Ok(TimeUnit::Ms),
            "us" | "µs" => Ok(TimeUnit::Us),
            "ns" => Ok(TimeUnit::Ns),
            _ => Err(unit_err(s, "time", "s, ms, us, ns")),
        }
    }
}

/// Unit of specific-force columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AccelUnit {
    /// m/s² (`m/s2`, `m_s2`, `m/s^2`).
    #[default]
    MPerS2,
    /// Standard gravity g₀ = 9.80665 m/s² (`g`).
    G,
}

/// Unit of angle-increment columns (velocity increments are always m/s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// rad.
    #[default]
    Rad,
    /// degree.
    Deg,
}

impl GyroUnit {
    /// Factor to rad/s.
    pub fn to_si(self) -> f64 {
        match self {
            GyroUnit::RadPerS => 1.0,
            GyroUnit::DegPerS => DEG,
            GyroUnit::DegPerH => DEG_PER_H,
        }
    }
}

impl AccelUnit {
    /// Factor to m/s².
    pub fn to_si(self) -> f64 {
        match self {
            AccelUnit::MPerS2 => 1.0,
            AccelUnit::G => G0,
        }
    }
}

impl AngleUnit {
    /// Factor to rad.
    pub fn to_si(self) -> f64 {
        match self {
            AngleUnit::Rad => 1.0,
            AngleUnit::Deg => DEG,
        }
    }
}

fn unit_err(text: &str, quantity: &str, expected: &str) -> ImuError {
    ImuError::Unit {
        text: excerpt(text),
        quantity: quantity.to_string(),
        expected: expected.to_string(),
    }
}

fn norm_unit(s: &str) -> String {
    s.trim()
        .to_ascii_lowercase()
        .replace(['/', '_', ' '], "")
        .replace('^', "")
}

impl FromStr for GyroUnit {
    type Err = ImuError;
    fn from_str(s: &str) -> Result<Self, ImuError> {
        match norm_unit(s).as_str() {
            "rads" => Ok(GyroUnit::RadPerS),
            "degs" | "dps" => Ok(GyroUnit::DegPerS),
            "degh" | "dph" => Ok(GyroUnit::DegPerH),
            _ => Err(unit_err(s, "angular rate", "rad/s, deg/s, deg/h")),
        }
    }
}

impl FromStr for AccelUnit {
    type Err = ImuError;
    fn from_str(s: &str) -> Result<Self, ImuError> {
        match norm_unit(s).as_str() {
            "ms2" => Ok(AccelUnit::MPerS2),
            "g" => Ok(AccelUnit::G),
            _ => Err(unit_err(s, "specific force", "m/s2, g")),
        }
    }
}

impl FromStr for AngleUnit {
    type Err = ImuError;
    fn from_str(s: &str) -> Result<Self, ImuError> {
        match norm_unit(s).as_str() {
            "rad" => Ok(AngleUnit::Rad),
            "deg" => Ok(AngleUnit::Deg),
            _ => Err(unit_err(s, "angle increment", "rad, deg")),
        }
    }
}

/// Explicit column names (override the automatic header matching).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnNames {
    /// Time column.
    pub time: String,
    /// Gyro (rate or angle-increment) x, y, z columns.
    pub gyro: [String; 3],
    /// Accelerometer (rate or velocity-increment) x, y, z columns.
    pub accel: [String; 3],
}

/// Options for the readers. `Default` reads SI rate or increment data (inferred from the
/// header), FRD axes, nominal interval from the first two time stamps, gaps > 1.5 × nominal
/// rejected.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReadOptions {
    /// Force rate or increment form for both groups (`None`: infer from column names).
    pub form: Option<DataForm>,
    /// Unit of gyro rate columns (`None`: from the column-name suffix, else rad/s).
    pub gyro_unit: Option<GyroUnit>,
    /// Unit of accelerometer rate columns (`None`: from the suffix, else m/s²).
    pub accel_unit: Option<AccelUnit>,
    /// Unit of angle-increment columns (`None`: from the suffix, else rad).
    pub angle_unit: Option<AngleUnit>,
    /// Explicit column names (`None`: match known names).
    pub columns: Option<ColumnNames>,
    /// Sensor-to-body axis map applied on read.
    pub axis_map: AxisMap,
    /// Nominal sample interval (s); `None`: the first interval in the file.
    pub nominal_dt: Option<f64>,
    /// Timing rules (gap and rate limits).
    pub timing: TimingRules,
    /// Unit of the time column (`None`: seconds, and a first interval over 1 s is
    /// refused as a time column in ms, µs or ns; `Some(TimeUnit::S)` accepts it).
    pub time_unit: Option<TimeUnit>,
}

const TIME_NAMES: [&str; 7] = ["t", "time", "t_s", "time_s", "timestamp", "sec", "seconds"];
const GYRO_RATE_BASES: [[&str; 4]; 3] = [
    ["gx", "gyro_x", "wx", "omega_x"],
    ["gy", "gyro_y", "wy", "omega_y"],
    ["gz", "gyro_z", "wz", "omega_z"],
];
const ACCEL_RATE_BASES: [[&str; 4]; 3] = [
    ["ax", "accel_x", "acc_x", "fx"],
    ["ay", "accel_y", "acc_y", "fy"],
    ["az", "accel_z", "acc_z", "fz"],
];
const THETA_BASES: [[&str; 4]; 3] = [
    ["theta_x", "dtheta_x", "dang_x", "dthx"],
    ["theta_y", "dtheta_y", "dang_y", "dthy"],
    ["theta_z", "dtheta_z", "dang_z", "dthz"],
];
const DV_BASES: [[&str; 4]; 3] = [
    ["dv_x", "dvel_x", "dvx", "delta_v_x"],
    ["dv_y", "dvel_y", "dvy", "delta_v_y"],
    ["dv_z", "dvel_z", "dvz", "delta_v_z"],
];
const SUFFIXES: [&str; 9] = [
    "_rad_s", "_deg_s", "_deg_h", "_dps", "_m_s2", "_m_s", "_g", "_rad", "_deg",
];

/// Splits a lower-case column name into (base, unit suffix).
fn split_suffix(name: &str) -> (&str, &str) {
    for suf in SUFFIXES {
        if let Some(base) = name.strip_suffix(suf) {
            if !base.is_empty() {
                return (base, suf);
            }
        }
    }
    (name, "")
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Delim {
    Comma,
    Semicolon,
    Tab,
    Whitespace,
}

impl Delim {
    /// The delimiter byte (`None`: runs of ASCII whitespace).
    fn byte(self) -> Option<u8> {
        match self {
            Delim::Comma => Some(b','),
            Delim::Semicolon => Some(b';'),
            Delim::Tab => Some(b'\t'),
            Delim::Whitespace => None,
        }
    }

    fn detect(header: &str) -> Delim {
        if header.contains(',') {
            Delim::Comma
        } else if header.contains(';') {
            Delim::Semicolon
        } else if header.contains('\t') {
            Delim::Tab
        } else {
            Delim::Whitespace
        }
    }
}

/// Field iterator for one line (no allocation).
enum Fields<'a> {
    Split(std::str::Split<'a, char>),
    Ws(std::str::SplitAsciiWhitespace<'a>),
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a str;
    #[inline]
    fn next(&mut self) -> Option<&'a str> {
        match self {
            Fields::Split(s) => s.next().map(str::trim),
            Fields::Ws(s) => s.next(),
        }
    }
}

fn fields_iter(line: &str, delim: Delim) -> Fields<'_> {
    match delim {
        Delim::Comma => Fields::Split(line.split(',')),
        Delim::Semicolon => Fields::Split(line.split(';')),
        Delim::Tab => Fields::Split(line.split('\t')),
        Delim::Whitespace => Fields::Ws(line.split_ascii_whitespace()),
    }
}

/// Longest accepted line (bytes), so that memory stays bounded on garbage input.
pub const MAX_LINE: usize = 65_536;

/// Role marker for a column that is not read.
const NO_ROLE: u8 = u8::MAX;

/// Resolved layout of a data row.
#[derive(Debug, Clone)]
struct Layout {
    delim: Delim,
    n_fields: usize,
    names: Vec<String>,
    gyro_form: DataForm,
    accel_form: DataForm,
    gyro_factor: f64,
    accel_factor: f64,
    /// Per column: 0 = time, 1..=3 gyro, 4..=6 accel, NO_ROLE = not read.
    roles: Vec<u8>,
}

fn find_col(names: &[String], bases: &[&str]) -> Option<(usize, String)> {
    names.iter().enumerate().find_map(|(i, n)| {
        let (base, suf) = split_suffix(n);
        (bases.contains(&n.as_str()) || bases.contains(&base)).then(|| {
            let s = if bases.contains(&n.as_str()) { "" } else { suf };
            (i, s.to_string())
        })
    })
}

fn find_group(names: &[String], bases: &[[&str; 4]; 3]) -> Option<([usize; 3], String)> {
    let mut cols = [0usize; 3];
    let mut suffix = String::new();
    for (k, b) in bases.iter().enumerate() {
        let (i, s) = find_col(names, b)?;
        cols[k] = i;
        if k == 0 {
            suffix = s;
        }
    }
    Some((cols, suffix))
}

fn expected_list(bases: &[[&str; 4]; 3], axis: usize) -> String {
    bases[axis].join("/")
}

/// Columns, unit suffix and data form of one sensor group (gyro or accelerometer), found by
/// name in rate form (`rate`) or increment form (`inc`); `form` restricts the search. On
/// failure, `Err((axis, expected))` names the first axis found in neither form.
#[allow(clippy::type_complexity)]
fn locate_group(
    names: &[String],
    rate: &[[&str; 4]; 3],
    inc: &[[&str; 4]; 3],
    form: Option<DataForm>,
) -> Result<([usize; 3], String, Option<DataForm>), (usize, String)> {
    let want_inc = form == Some(DataForm::Increment);
    let want_rate = form == Some(DataForm::Rate);
    match (
        find_group(names, rate).filter(|_| !want_inc),
        find_group(names, inc).filter(|_| !want_rate),
    ) {
        (Some((c, s)), _) => Ok((c, s, Some(DataForm::Rate))),
        (None, Some((c, s))) => Ok((c, s, Some(DataForm::Increment))),
        (None, None) => {
            let axis = (0..3)
                .find(|&k| {
                    find_col(names, &rate[k]).is_none() && find_col(names, &inc[k]).is_none()
                })
                .unwrap_or(0);
            Err((
                axis,
                format!(
                    "{} or {}",
                    expected_list(rate, axis),
                    expected_list(inc, axis)
                ),
            ))
        }
    }
}

impl Layout {
    fn from_header(header: &str, opts: &ReadOptions) -> Result<Layout, ImuError> {
        let delim = Delim::detect(header);
        let names: Vec<String> = fields_iter(header, delim)
            .map(|f| f.trim_matches('"').trim().to_ascii_lowercase())
            .collect();
        let loc = Loc::Line(1);
        let found = excerpt(&names.join(","));
        if names
            .iter()
            .all(|n| !n.is_empty() && n.parse::<f64>().is_ok())
        {
            return Err(ImuError::MissingHeader {
                loc,
                found: excerpt(header),
                expected: "t,gx,gy,gz,ax,ay,az".to_string(),
            });
        }
        let mut seen = std::collections::HashMap::with_capacity(names.len());
        for (j, n) in names.iter().enumerate() {
            if n.is_empty() {
                continue;
            }
            if let Some(i) = seen.insert(n.as_str(), j) {
                return Err(ImuError::DuplicateColumn {
                    loc,
                    name: excerpt(n),
                    what: format!(
                        "appears twice in the header (columns {} and {})",
                        i + 1,
                        j + 1
                    ),
                    fix: "rename or remove one of them".to_string(),
                });
            }
        }
        let unknown = |missing: &str, expected: String| ImuError::UnknownColumns {
            loc,
            missing: missing.to_string(),
            found: found.clone(),
            expected,
        };
        let index_of = |name: &str, what: &str| -> Result<usize, ImuError> {
            let lname = name.trim().to_ascii_lowercase();
            names
                .iter()
                .position(|n| *n == lname)
                .ok_or_else(|| unknown(what, format!("'{}'", excerpt(name))))
        };
        let (t_col, g, a) = if let Some(c) = &opts.columns {
            let t = index_of(&c.time, "time")?;
            let mut g = [0; 3];
            let mut a = [0; 3];
            for k in 0..3 {
                g[k] = index_of(&c.gyro[k], "gyro")?;
                a[k] = index_of(&c.accel[k], "accel")?;
            }
            let g_suf = split_suffix(&names[g[0]]).1.to_string();
            let a_suf = split_suffix(&names[a[0]]).1.to_string();
            (t, (g, g_suf, None), (a, a_suf, None))
        } else {
            let t = names
                .iter()
                .position(|n| TIME_NAMES.contains(&n.as_str()))
                .ok_or_else(|| unknown("time", TIME_NAMES.join("/")))?;
            let axis_name = ["x", "y", "z"];
            let g = locate_group(&names, &GYRO_RATE_BASES, &THETA_BASES, opts.form)
                .map_err(|(k, e)| unknown(&format!("gyro {}", axis_name[k]), e))?;
            let a = locate_group(&names, &ACCEL_RATE_BASES, &DV_BASES, opts.form)
                .map_err(|(k, e)| unknown(&format!("accel {}", axis_name[k]), e))?;
            (t, g, a)
        };
        let (g_cols, g_suf, g_form) = g;
        let (a_cols, a_suf, a_form) = a;
        let gyro_form = opts.form.or(g_form).unwrap_or_default();
        let accel_form = opts.form.or(a_form).unwrap_or_default();
        let gyro_factor = match gyro_form {
            DataForm::Rate => {
                let unit = match opts.gyro_unit {
                    Some(u) => u,
                    None => match g_suf.as_str() {
                        "_deg_s" | "_dps" => GyroUnit::DegPerS,
                        "_deg_h" => GyroUnit::DegPerH,
                        _ => GyroUnit::RadPerS,
                    },
                };
                unit.to_si()
            }
            DataForm::Increment => {
                let unit = match opts.angle_unit {
                    Some(u) => u,
                    None if g_suf == "_deg" => AngleUnit::Deg,
                    None => AngleUnit::Rad,
                };
                unit.to_si()
            }
        };
        let accel_factor = match accel_form {
            DataForm::Rate => {
                let unit = match opts.accel_unit {
                    Some(u) => u,
                    None if a_suf == "_g" => AccelUnit::G,
                    None => AccelUnit::MPerS2,
                };
                unit.to_si()
            }
            DataForm::Increment => 1.0,
        };
        let mut roles = vec![NO_ROLE; names.len()];
        const ROLE_NAMES: [&str; 7] = [
            "time", "gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z",
        ];
        let cols = [
            t_col, g_cols[0], g_cols[1], g_cols[2], a_cols[0], a_cols[1], a_cols[2],
        ];
        for (role, &col) in cols.iter().enumerate() {
            if roles[col] != NO_ROLE {
                return Err(ImuError::DuplicateColumn {
                    loc,
                    name: excerpt(&names[col]),
                    what: format!(
                        "is given for both {} and {}",
                        ROLE_NAMES[roles[col] as usize], ROLE_NAMES[role]
                    ),
                    fix: "name 7 different columns: TIME,GX,GY,GZ,AX,AY,AZ".to_string(),
                });
            }
            roles[col] = role as u8;
        }
        Ok(Layout {
            roles,
            delim,
            n_fields: names.len(),
            names,
            gyro_form,
            accel_form,
            gyro_factor,
            accel_factor,
        })
    }

    fn kf_gins() -> Layout {
        Layout {
            delim: Delim::Whitespace,
            n_fields: 7,
            names: [
                "t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            gyro_form: DataForm::Increment,
            accel_form: DataForm::Increment,
            gyro_factor: 1.0,
            accel_factor: 1.0,
            roles: vec![0, 1, 2, 3, 4, 5, 6],
        }
    }
}

/// A data row as parsed, before timing and unit conversion (time already in seconds).
#[derive(Debug, Clone, Copy)]
struct Row {
    line: usize,
    t: f64,
    g: Vector3<f64>,
    a: Vector3<f64>,
}

impl Row {
    /// A row from the values by role (time in the file's unit, divided by `time_div`).
    #[inline]
    fn new(line: usize, vals: [f64; 7], time_div: f64) -> Row {
        let t = if time_div == 1.0 {
            vals[0]
        } else {
            vals[0] / time_div
        };
        Row {
            line,
            t,
            g: Vector3::new(vals[1], vals[2], vals[3]),
            a: Vector3::new(vals[4], vals[5], vals[6]),
        }
    }
}

/// Outcome of parsing one line.
enum Parsed {
    /// Blank or comment line.
    Skip,
    /// A data row.
    Row(Row),
}

/// The common data line — numbers (module `number`) separated by the delimiter `d`,
/// unread columns of printable ASCII, nothing else (no blanks, comments, spaces or `\r`
/// inside) — parsed in one pass: the values by role (time in the file's unit). `None`
/// sends the line to [`parse_line`], which gives the same values or names the problem, so
/// errors do not depend on this path.
#[inline]
fn parse_line_fast(layout: &Layout, raw: &[u8], d: u8) -> Option<[f64; 7]> {
    let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
    if raw.first() == Some(&b'#') {
        return None;
    }
    let mut vals = [0.0f64; 7];
    let mut i = 0;
    let last = layout.roles.len().checked_sub(1)?;
    for (col, &role) in layout.roles.iter().enumerate() {
        if role == NO_ROLE {
            while let Some(&c) = raw.get(i) {
                if c == d {
                    break;
                }
                if !(b' '..=b'~').contains(&c) {
                    return None;
                }
                i += 1;
            }
        } else {
            let (v, k) = number::parse_prefix(&raw[i..])?;
            vals[role as usize] = v;
            i += k;
        }
        if col < last {
            if raw.get(i) != Some(&d) {
                return None;
            }
            i += 1;
        }
    }
    (i == raw.len()).then_some(vals)
}

/// The number conversion of the reader's fast path (`fast-float2`): the finite `f64` of a
/// decimal text, bit-identical to `str::parse::<f64>`; `None` for anything else — `inf`,
/// `nan`, overflow, malformed or partial text — which the reader hands to `str::parse`.
pub fn parse_plain_decimal(text: &[u8]) -> Option<f64> {
    number::parse_prefix(text).and_then(|(v, k)| (k == text.len()).then_some(v))
}

/// Parses one decimal number with `str::parse` (correctly rounded); `None` when it is not
/// one.
#[inline]
fn parse_f64(s: &str) -> Option<f64> {
    s.parse::<f64>().ok()
}

/// The encoding of a line that is not UTF-8 but looks like UTF-16/32 (byte-order mark or
/// NUL bytes), as (description, `iconv` name).
fn wide_encoding(raw: &[u8]) -> Option<(&'static str, &'static str)> {
    if raw.starts_with(&[0xff, 0xfe, 0, 0]) {
        return Some(("UTF-32 little-endian", "UTF-32LE"));
    }
    if raw.starts_with(&[0, 0, 0xfe, 0xff]) {
        return Some(("UTF-32 big-endian", "UTF-32BE"));
    }
    if raw.starts_with(&[0xff, 0xfe]) {
        return Some(("UTF-16 little-endian", "UTF-16LE"));
    }
    if raw.starts_with(&[0xfe, 0xff]) {
        return Some(("UTF-16 big-endian", "UTF-16BE"));
    }
    let nul = raw.iter().position(|&b| b == 0)?;
    // ASCII text in UTF-16 LE has the NULs at odd offsets; a line of a LE file may start
    // with the NUL left over from the previous line's "\n\0".
    let odd_nuls = raw.iter().skip(1).step_by(2).filter(|&&b| b == 0).count();
    let even_nuls = raw.iter().step_by(2).filter(|&&b| b == 0).count();
    Some(if odd_nuls >= even_nuls || nul == 0 && raw.len() < 3 {
        ("UTF-16 little-endian", "UTF-16LE")
    } else {
        ("UTF-16 big-endian", "UTF-16BE")
    })
}

/// The error for a line that is not usable text: UTF-16/32, CR-only line endings, or
/// otherwise invalid UTF-8 (`None` when the line is fine in these respects).
fn text_problem(raw: &[u8], line: usize) -> Option<ImuError> {
    let loc = Loc::Line(line);
    if let Some((found, iconv)) = wide_encoding(raw) {
        return Some(ImuError::Encoding {
            loc,
            found: found.to_string(),
            iconv: iconv.to_string(),
        });
    }
    if raw.contains(&b'\r') {
        return Some(ImuError::CrLineEndings { loc });
    }
    std::str::from_utf8(raw)
        .is_err()
        .then_some(ImuError::NotUtf8 { loc })
}

/// Parses one line (without its `\n`; a trailing `\r` is removed) into a row. One pass
/// over the fields: count them and parse the ones that are read; a wrong field count
/// takes precedence over a bad value on the same line.
fn parse_line<'a>(
    layout: &Layout,
    raw: &'a [u8],
    line: usize,
    time_div: f64,
) -> Result<Parsed, ImuError> {
    let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
    let Ok(text) = std::str::from_utf8(raw) else {
        return Err(text_problem(raw, line).unwrap_or(ImuError::NotUtf8 {
            loc: Loc::Line(line),
        }));
    };
    let text = if line == 1 {
        text.strip_prefix('\u{feff}').unwrap_or(text)
    } else {
        text
    };
    let trimmed = text.trim_ascii();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return Ok(Parsed::Skip);
    }
    let mut vals = [0.0f64; 7];
    let mut first_bad: Option<(usize, &str)> = None;
    let mut n = 0usize;
    let mut field = |col: usize, f: &'a str| {
        let role = layout.roles.get(col).copied().unwrap_or(NO_ROLE);
        if role == NO_ROLE || first_bad.is_some() {
            return;
        }
        match parse_f64(f) {
            Some(v) if v.is_finite() => vals[role as usize] = v,
            _ => first_bad = Some((col, f)),
        }
    };
    match layout.delim.byte() {
        Some(d) => {
            let bytes = trimmed.as_bytes();
            let mut start = 0;
            loop {
                let end = memchr::memchr(d, &bytes[start..]).map_or(bytes.len(), |k| start + k);
                // The delimiter is ASCII, so `start` and `end` are character boundaries.
                field(n, trimmed[start..end].trim_ascii());
                n += 1;
                if end == bytes.len() {
                    break;
                }
                start = end + 1;
            }
        }
        None => {
            for f in trimmed.split_ascii_whitespace() {
                field(n, f);
                n += 1;
            }
        }
    }
    let loc = Loc::Line(line);
    if n != layout.n_fields {
        if let Some(e) = text_problem(raw, line) {
            return Err(e);
        }
        return Err(ImuError::ColumnCount {
            loc,
            expected: layout.n_fields,
            found: n,
        });
    }
    if let Some((col, f)) = first_bad {
        let column = layout.names[col].clone();
        return Err(match f.parse::<f64>() {
            Ok(value) => ImuError::NonFinite { loc, column, value },
            Err(_) => text_problem(raw, line).unwrap_or(ImuError::ParseNumber {
                loc,
                column,
                text: excerpt(f),
            }),
        });
    }
    Ok(Parsed::Row(Row::new(line, vals, time_div)))
}

/// Streaming IMU text reader: an iterator of validated rate-form samples (SI, body axes).
///
/// After the first error the iterator ends. Memory use is bounded (one line buffer and at
/// most two pending rows) whatever the file length. Complete lines are parsed in place in
/// the source's buffer; only a line that straddles the end of that buffer is copied.
pub struct ImuReader<R: BufRead> {
    src: R,
    layout: Layout,
    opts: ReadOptions,
    /// Divisor from the file's time unit to seconds.
    time_div: f64,
    buf: Vec<u8>,
    line: usize,
    nominal_dt: Option<f64>,
    pending: VecDeque<Row>,
    prev_t: Option<f64>,
    done: bool,
    eof: bool,
    emitted: usize,
}

impl<R: BufRead> fmt::Debug for ImuReader<R> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ImuReader")
            .field("line", &self.line)
            .field("nominal_dt", &self.nominal_dt)
            .finish()
    }
}

enum Line {
    Text,
    Eof,
}

impl<R: BufRead> ImuReader<R> {
    /// A CSV reader: reads and resolves the header line (skipping blank and `#` lines).
    pub fn csv(src: R, opts: ReadOptions) -> Result<Self, ImuError> {
        let mut r = Self::raw(src, Layout::kf_gins(), opts)?;
        loop {
            match r.next_line()? {
                Line::Eof => {
                    return Err(ImuError::Empty {
                        loc: Loc::Line(r.line.max(1)),
                        expected: "a header line and at least one data row".to_string(),
                    })
                }
                Line::Text => {
                    let text = r.text()?;
                    if text.trim().is_empty() || text.trim_start().starts_with('#') {
                        continue;
                    }
                    let line = r.line;
                    let layout =
                        Layout::from_header(text, &r.opts).map_err(|e| relocate(e, line))?;
                    r.layout = layout;
                    break;
                }
            }
        }
        Ok(r)
    }

    /// A KF-GINS-style reader: whitespace-separated `t dθx dθy dθz dvx dvy dvz` (s, rad,
    /// m/s), no header; `#` lines are comments. Angle units follow `opts.angle_unit`.
    pub fn kf_gins(src: R, opts: ReadOptions) -> Result<Self, ImuError> {
        let mut layout = Layout::kf_gins();
        layout.gyro_factor = opts.angle_unit.unwrap_or_default().to_si();
        Self::raw(src, layout, opts)
    }

    fn raw(src: R, layout: Layout, opts: ReadOptions) -> Result<Self, ImuError> {
        if let Some(dt) = opts.nominal_dt {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(ImuError::param("nominal_dt", dt, "a finite interval > 0 s"));
            }
        }
        Ok(ImuReader {
            src,
            layout,
            nominal_dt: opts.nominal_dt,
            time_div: opts.time_unit.unwrap_or_default().per_second(),
            opts,
            buf: Vec::with_capacity(256),
            line: 0,
            pending: VecDeque::with_capacity(2),
            prev_t: None,
            done: false,
            eof: false,
            emitted: 0,
        })
    }

    /// Nominal sample interval (s), once known (given, or after the second data row).
    pub fn nominal_dt(&self) -> Option<f64> {
        self.nominal_dt
    }

    /// Number of the last line read (1-based).
    pub fn line(&self) -> usize {
        self.line
    }

    /// Metadata describing what was read (form, axis map, units applied).
    pub fn meta(&self, source: &str) -> ImuMeta {
        let mut notes = vec![format!("columns: {}", self.layout.names.join(","))];
        if self.layout.gyro_factor != 1.0 || self.layout.accel_factor != 1.0 {
            notes.push(format!(
                "unit factors to SI: gyro {}, accel {}",
                self.layout.gyro_factor, self.layout.accel_factor
            ));
        }
        if self.time_div != 1.0 {
            notes.push(format!("time divided by {} to seconds", self.time_div));
        }
        ImuMeta {
            source: source.to_string(),
            form: if self.layout.gyro_form == DataForm::Increment {
                DataForm::Increment
            } else {
                self.layout.accel_form
            },
            axis_map: self.opts.axis_map,
            notes,
        }
    }

    fn io_error(&self, e: &std::io::Error) -> ImuError {
        ImuError::Io {
            loc: Loc::Line(self.line + 1),
            message: excerpt(&e.to_string()),
        }
    }

    /// Reads the next line into `buf` (without the line end), bounded by [`MAX_LINE`].
    fn next_line(&mut self) -> Result<Line, ImuError> {
        self.buf.clear();
        let n = (&mut self.src)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| self.io_error(&e))?;
        if n == 0 {
            return Ok(Line::Eof);
        }
        self.line += 1;
        if self.buf.len() > MAX_LINE && self.buf.last() != Some(&b'\n') {
            if let Some(e @ (ImuError::Encoding { .. } | ImuError::CrLineEndings { .. })) =
                text_problem(&self.buf, self.line)
            {
                return Err(e);
            }
            return Err(ImuError::LineTooLong {
                loc: Loc::Line(self.line),
                max: MAX_LINE,
            });
        }
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        Ok(Line::Text)
    }

    /// The line in `buf` as text (a UTF-8 byte-order mark removed).
    fn text(&self) -> Result<&str, ImuError> {
        if let Some(e) = text_problem(&self.buf, self.line) {
            return Err(e);
        }
        let s = std::str::from_utf8(&self.buf).map_err(|_| ImuError::NotUtf8 {
            loc: Loc::Line(self.line),
        })?;
        Ok(s.strip_prefix('\u{feff}').unwrap_or(s))
    }

    /// Reads the next data row (skipping blank and comment lines); `None` at end of input.
    fn read_row(&mut self) -> Result<Option<Row>, ImuError> {
        loop {
            // Fast path: a complete line in the source's buffer is parsed where it is.
            let avail = match self.src.fill_buf() {
                Ok(a) => a,
                Err(e) => return Err(self.io_error(&e)),
            };
            if avail.is_empty() {
                return Ok(None);
            }
            if let Some(k) = memchr::memchr(b'\n', avail) {
                if k <= MAX_LINE {
                    let line = self.line + 1;
                    let fast = self
                        .layout
                        .delim
                        .byte()
                        .and_then(|d| parse_line_fast(&self.layout, &avail[..k], d));
                    if let Some(vals) = fast {
                        self.src.consume(k + 1);
                        self.line = line;
                        return Ok(Some(Row::new(line, vals, self.time_div)));
                    }
                    let parsed = parse_line(&self.layout, &avail[..k], line, self.time_div);
                    self.src.consume(k + 1);
                    self.line = line;
                    match parsed? {
                        Parsed::Skip => continue,
                        Parsed::Row(r) => return Ok(Some(r)),
                    }
                }
            }
            // Slow path: copy the line (it crosses the buffer's end, or is too long).
            if let Line::Eof = self.next_line()? {
                return Ok(None);
            }
            match parse_line(&self.layout, &self.buf, self.line, self.time_div)? {
                Parsed::Skip => continue,
                Parsed::Row(r) => return Ok(Some(r)),
            }
        }
    }

    /// Converts a row to a sample given the interval `dt` since the previous row.
    fn convert(&self, row: &Row, dt: f64) -> Result<ImuSample, ImuError> {
        let l = &self.layout;
        let mut g = row.g;
        let mut a = row.a;
        let scaled = l.gyro_factor != 1.0
            || l.accel_factor != 1.0
            || l.gyro_form == DataForm::Increment
            || l.accel_form == DataForm::Increment;
        if scaled {
            g *= l.gyro_factor;
            if l.gyro_form == DataForm::Increment {
                g /= dt;
            }
            a *= l.accel_factor;
            if l.accel_form == DataForm::Increment {
                a /= dt;
            }
        }
        let s = if self.opts.axis_map.is_identity() {
            ImuSample {
                t: row.t,
                gyro: g,
                accel: a,
            }
        } else {
            ImuSample {
                t: row.t,
                gyro: self.opts.axis_map.apply(&g),
                accel: self.opts.axis_map.apply(&a),
            }
        };
        // Unit conversion can overflow a huge but finite value (parsed values are finite).
        if scaled {
            crate::validate::check_finite(Loc::Line(row.line), &s)?;
        }
        Ok(s)
    }

    /// The next row without consuming it (`None` at the end or on a bad line).
    fn peek_row(&mut self) -> Option<(Loc, f64)> {
        if self.pending.is_empty() && !self.eof {
            match self.read_row() {
                Ok(Some(r)) => self.pending.push_back(r),
                _ => return None,
            }
        }
        self.pending.front().map(|r| (Loc::Line(r.line), r.t))
    }

    /// The first interval `dt` (in the file's time unit) when the time column is plainly
    /// not in seconds: longer than 1 s, i.e. a rate below 1 Hz, unless the time unit or
    /// the nominal interval is given explicitly.
    fn check_time_unit(&self, line: usize, dt_s: f64) -> Result<(), ImuError> {
        if self.opts.time_unit.is_some() || self.opts.nominal_dt.is_some() || dt_s <= 1.0 {
            return Ok(());
        }
        let dt = dt_s * self.time_div;
        // The unit that makes the interval 0.1 ms .. 1 s (1 Hz .. 10 kHz).
        let guess = [
            (1e3, "milliseconds", "ms"),
            (1e6, "microseconds", "us"),
            (1e9, "nanoseconds", "ns"),
        ]
        .into_iter()
        .find(|(f, _, _)| (1e-4..1.0).contains(&(dt / f)));
        match guess {
            Some((factor, unit, short)) => Err(ImuError::TimeUnit {
                loc: Loc::Line(line),
                dt,
                unit: unit.to_string(),
                short: short.to_string(),
                factor,
            }),
            None => Err(ImuError::RateInconsistent {
                loc: Loc::Line(line),
                dt: dt_s,
                nominal: dt_s,
                expected: "an IMU sample interval of at most 1 s (time in seconds; give ReadOptions::nominal_dt to read slower data)".to_string(),
            }),
        }
    }

    fn step(&mut self) -> Result<Option<ImuSample>, ImuError> {
        // Fill the pending queue so that the nominal interval is known.
        while !self.eof && (self.pending.is_empty() || self.nominal_dt.is_none()) {
            match self.read_row()? {
                Some(row) => {
                    if let Some(last) = self.pending.back().map(|r| r.t).or(self.prev_t) {
                        if self.nominal_dt.is_none() {
                            let loc = Loc::Line(row.line);
                            if row.t < last {
                                return Err(ImuError::OutOfOrder {
                                    loc,
                                    t_prev: last,
                                    t: row.t,
                                });
                            }
                            if row.t.partial_cmp(&last) != Some(std::cmp::Ordering::Greater) {
                                return Err(ImuError::TimeNotIncreasing {
                                    loc,
                                    t_prev: last,
                                    t: row.t,
                                });
                            }
                            self.check_time_unit(row.line, row.t - last)?;
                            self.nominal_dt = Some(row.t - last);
                        }
                    }
                    self.pending.push_back(row);
                }
                None => self.eof = true,
            }
        }
        let Some(row) = self.pending.pop_front() else {
            if self.emitted == 0 {
                return Err(ImuError::Empty {
                    loc: Loc::Line(self.line.max(1)),
                    expected: "at least one data row".to_string(),
                });
            }
            return Ok(None);
        };
        let Some(nominal) = self.nominal_dt else {
            return Err(ImuError::TooLittleData {
                loc: Loc::Line(row.line),
                what: "finding the sample interval".to_string(),
                need: "2 data rows (or ReadOptions::nominal_dt)".to_string(),
                have: "1 data row".to_string(),
            });
        };
        let dt = match self.prev_t {
            Some(tp) => {
                let first = row.t - tp;
                let declared = self.opts.nominal_dt.is_some();
                let r = &self.opts.timing;
                if self.emitted == 1
                    && declared
                    && first > 0.0
                    && (first > r.max_gap_factor * nominal
                        || first < r.min_interval_factor * nominal)
                {
                    return Err(ImuError::RateInconsistent {
                        loc: Loc::Line(row.line),
                        dt: first,
                        nominal,
                        expected: "a first interval near the declared nominal interval (is the sample rate right?)".to_string(),
                    });
                }
                if let Err(e) = r.check_interval(Loc::Line(row.line), tp, row.t, nominal) {
                    let next = self.peek_row();
                    return Err(crate::validate::swapped_after_gap(e, row.t, next));
                }
                first
            }
            None => nominal,
        };
        let s = self.convert(&row, dt)?;
        self.prev_t = Some(row.t);
        self.emitted += 1;
        Ok(Some(s))
    }

    /// Reads everything into an [`ImuLog`] (`source` goes into the metadata).
    pub fn collect_log(mut self, source: &str) -> Result<ImuLog, ImuError> {
        let mut samples = Vec::new();
        while let Some(s) = self.step()? {
            samples.push(s);
        }
        let dt = self.nominal_dt.unwrap_or(1.0);
        Ok(ImuLog {
            samples,
            dt,
            meta: self.meta(source),
        })
    }
}

fn relocate(e: ImuError, line: usize) -> ImuError {
    match e {
        ImuError::MissingHeader {
            found, expected, ..
        } => ImuError::MissingHeader {
            loc: Loc::Line(line),
            found,
            expected,
        },
        ImuError::UnknownColumns {
            missing,
            found,
            expected,
            ..
        } => ImuError::UnknownColumns {
            loc: Loc::Line(line),
            missing,
            found,
            expected,
        },
        other => other,
    }
}

impl<R: BufRead> Iterator for ImuReader<R> {
    type Item = Result<ImuSample, ImuError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.step() {
            Ok(Some(s)) => Some(Ok(s)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}

/// Reads a whole CSV log (header required) from a buffered reader.
pub fn read_csv<R: BufRead>(src: R, opts: &ReadOptions) -> Result<ImuLog, ImuError> {
    ImuReader::csv(src, opts.clone())?.collect_log("csv")
}

/// Reads a whole CSV log from a string.
pub fn read_csv_str(text: &str, opts: &ReadOptions) -> Result<ImuLog, ImuError> {
    read_csv(text.as_bytes(), opts)
}

/// Reads a whole KF-GINS-style increment file (`t dθ[3] dv[3]`, whitespace separated).
pub fn read_kf_gins<R: BufRead>(src: R, opts: &ReadOptions) -> Result<ImuLog, ImuError> {
    ImuReader::kf_gins(src, opts.clone())?.collect_log("kf-gins")
}

/// Reads a CSV file from a path.
pub fn read_csv_path(path: &std::path::Path, opts: &ReadOptions) -> Result<ImuLog, ImuError> {
    let f = std::fs::File::open(path).map_err(|e| ImuError::Io {
        loc: Loc::Line(0),
        message: excerpt(&format!("{}: {e}", path.display())),
    })?;
    let mut log = read_csv(std::io::BufReader::new(f), opts)?;
    log.meta.source = path.display().to_string();
    Ok(log)
}

/// Writes `x` with the shortest decimal text that parses back to the same `f64`.
pub fn write_f64<W: fmt::Write>(w: &mut W, x: f64) -> fmt::Result {
    let a = x.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        write!(w, "{x:e}")
    } else {
        write!(w, "{x}")
    }
}

/// Writes a log as CSV (header `t,gx,gy,gz,ax,ay,az` in rad/s and m/s², or
/// `t,theta_x,..,dv_z` in rad and m/s for increment form using the nominal interval), body
/// axes. Rate form round-trips exactly through [`read_csv`] (shortest round-trip floats).
pub fn write_csv<W: Write>(mut w: W, log: &ImuLog, form: DataForm) -> Result<(), ImuError> {
    let header = match form {
        DataForm::Rate => "t,gx,gy,gz,ax,ay,az",
        DataForm::Increment => "t,theta_x,theta_y,theta_z,dv_x,dv_y,dv_z",
    };
    let io = |line: usize| {
        move |e: std::io::Error| ImuError::Io {
            loc: Loc::Line(line),
            message: excerpt(&e.to_string()),
        }
    };
    writeln!(w, "{header}").map_err(io(1))?;
    let mut s = String::with_capacity(160);
    for (i, sample) in log.samples.iter().enumerate() {
        s.clear();
        let (g, a) = match form {
            DataForm::Rate => (sample.gyro, sample.accel),
            DataForm::Increment => (sample.gyro * log.dt, sample.accel * log.dt),
        };
        let vals = [sample.t, g[0], g[1], g[2], a[0], a[1], a[2]];
        for (k, v) in vals.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            // Writing into a String cannot fail.
            let _ = write_f64(&mut s, *v);
        }
        s.push('\n');
        w.write_all(s.as_bytes()).map_err(io(i + 2))?;
    }
    w.flush().map_err(io(log.samples.len() + 1))?;
    Ok(())
}

/// Writes a log in the KF-GINS text form (`t dθx dθy dθz dvx dvy dvz`, rad and m/s, one
/// space apart), increments over the nominal interval.
pub fn write_kf_gins<W: Write>(mut w: W, log: &ImuLog) -> Result<(), ImuError> {
    let mut s = String::with_capacity(160);
    for (i, sample) in log.samples.iter().enumerate() {
        s.clear();
        let inc = sample.to_increment(log.dt);
        let vals = [
            inc.t,
            inc.dtheta[0],
            inc.dtheta[1],
            inc.dtheta[2],
            inc.dv[0],
            inc.dv[1],
            inc.dv[2],
        ];
        for (k, v) in vals.iter().enumerate() {
            if k > 0 {
                s.push(' ');
            }
            let _ = write_f64(&mut s, *v);
        }
        s.push('\n');
        w.write_all(s.as_bytes()).map_err(|e| ImuError::Io {
            loc: Loc::Line(i + 1),
            message: excerpt(&e.to_string()),
        })?;
    }
    Ok(())
}

mod number;

#[cfg(test)]
mod tests;
