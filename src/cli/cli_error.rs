//! Shared CLI plumbing of the data subcommands: the error type and exit codes, and a
//! progress bar. (Output files: [`super::outputs`].)
//!
//! Exit codes (conventional): 0 success, 2 bad input or usage (the message names the
//! problem), 1 internal error, 3 ran but the model does not fit the data (the report and
//! outputs are written, with their warnings).

use std::io::{self, IsTerminal};
use std::path::Path;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use taraz_align::AlignError;
use taraz_imu::ImuError;

/// Error of a CLI subcommand; the variant fixes the exit code.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CliError {
    /// Bad input data, file or option (exit code 2). One line naming the problem.
    Usage(String),
    /// Internal failure (exit code 1).
    Internal(String),
    /// The command ran and wrote its report, but the model does not fit the data
    /// (exit code 3; the warnings are in the report).
    Misfit(String),
}

impl CliError {
    /// A bad-input error (exit 2).
    pub fn usage(msg: impl Into<String>) -> Self {
        CliError::Usage(msg.into())
    }

    /// An internal error (exit 1).
    pub fn internal(msg: impl Into<String>) -> Self {
        CliError::Internal(msg.into())
    }

    /// Process exit code: 2 for bad input, 1 for internal errors.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Internal(_) => 1,
            CliError::Misfit(_) => 3,
        }
    }

    /// The one-line message.
    pub fn message(&self) -> &str {
        match self {
            CliError::Usage(m) | CliError::Internal(m) | CliError::Misfit(m) => m,
        }
    }

    /// Prefixes the message with a context (e.g. the file name).
    pub fn context(self, ctx: &str) -> Self {
        match self {
            CliError::Usage(m) => CliError::Usage(format!("{ctx}: {m}")),
            CliError::Internal(m) => CliError::Internal(format!("{ctx}: {m}")),
            CliError::Misfit(m) => CliError::Misfit(format!("{ctx}: {m}")),
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Keep it to one line whatever the source said.
        let one: String = self
            .message()
            .chars()
            .map(|c| if c == '\n' { ' ' } else { c })
            .collect();
        f.write_str(&one)
    }
}

impl std::error::Error for CliError {}

impl From<ImuError> for CliError {
    /// Every IMU-reader / validation / parameter error is bad input.
    fn from(e: ImuError) -> Self {
        CliError::Usage(e.to_string())
    }
}

impl From<AlignError> for CliError {
    /// Aligner errors come from the data or the options given: bad input. A log without
    /// noise is refused by `taraz_align::policy::config_for_log` with a message naming
    /// `--arw`/`--vrw`.
    fn from(e: AlignError) -> Self {
        CliError::Usage(e.to_string())
    }
}

/// Runs a subcommand result to completion for `cli::run`: on error prints
/// `taraz: <message>` to stderr and exits with [`CliError::exit_code`].
pub fn exit_on_error(r: Result<(), CliError>) -> Result<(), String> {
    match r {
        Ok(()) => Ok(()),
        Err(e) => {
            eprintln!("taraz: {e}");
            std::process::exit(e.exit_code());
        }
    }
}

/// A progress bar over `len` steps on stderr; hidden when stderr is not a terminal or
/// `quiet` is set. (For `reproduce` / `monte-carlo`.)
#[allow(dead_code)]
pub fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet || !io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    }
    let pb = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {eta} left") {
        pb.set_style(style);
    }
    pb
}

/// Checks an output path's extension against the accepted ones (lower case, no dot).
pub fn require_extension<'a>(path: &'a Path, accepted: &[&str]) -> Result<&'a str, CliError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    accepted
        .iter()
        .find(|a| a.eq_ignore_ascii_case(ext))
        .map(|_| ext)
        .ok_or_else(|| {
            CliError::usage(format!(
                "{}: unsupported file type '.{ext}', expected one of {}",
                path.display(),
                accepted
                    .iter()
                    .map(|a| format!(".{a}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

/// The error of drawing the plot `path` (the drawing backend's debug text): an I/O
/// failure of the plot file (disk full, file-size limit, permissions) is a one-line
/// "cannot write" naming the file and the system's reason (exit 2, as for the other
/// outputs); anything else is an internal error (exit 1), still naming the file.
pub fn draw_error(path: &Path, debug: &str) -> CliError {
    // plotters wraps io::Error: `… Os { code: 27, kind: FileTooLarge, message: "File too
    // large" }` (SVG) or `… IoError(Custom { kind: Other, error: "File too large (os error
    // 27)" })` (PNG through the image crate).
    let quoted = |key: &str| {
        let start = debug.find(key)? + key.len();
        let len = debug[start..].find('"')?;
        Some(debug[start..start + len].to_string())
    };
    match quoted("message: \"").or_else(|| quoted("error: \"")) {
        Some(reason) => CliError::usage(format!(
            "cannot write the plot {}: {reason}; nothing was written",
            path.display()
        )),
        None => CliError::internal(format!(
            "cannot draw the plot {}: the drawing backend failed ({debug})",
            path.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draw_errors_of_the_file_are_one_sentence_naming_it() {
        // The backends' debug text as seen for a write over `ulimit -f`.
        let svg = r#"BackendError(DrawingError(Os { code: 27, kind: FileTooLarge, message: "File too large" }))"#;
        let png = r#"BackendError(DrawingError(ImageError(IoError(Custom { kind: Other, error: "File too large (os error 27)" }))))"#;
        let e = draw_error(Path::new("a.svg"), svg);
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.message(),
            "cannot write the plot a.svg: File too large; nothing was written"
        );
        let e = draw_error(Path::new("a.png"), png);
        assert_eq!(e.exit_code(), 2);
        assert!(e.message().contains("a.png: File too large (os error 27)"));
        // Not an I/O error: internal, still naming the file.
        let e = draw_error(Path::new("b.png"), "FontError(NoSuchFont)");
        assert_eq!(e.exit_code(), 1);
        assert!(e.message().contains("b.png"));
    }

    #[test]
    fn aligner_configuration_errors_are_usage_errors_passed_through() {
        // A noise-less log is refused in taraz_align::policy (tests/cli_inputs.rs
        // checks its message); here: the CLI keeps the library's sentence, exit 2.
        let e = CliError::from(AlignError::Config("priors.velocity must be > 0".into()));
        assert_eq!(e.exit_code(), 2);
        assert!(e.message().contains("priors.velocity must be > 0"));
    }
}
