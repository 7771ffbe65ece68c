//! `taraz align FILE` for the static methods in memory bounded by the span, not the log:
//! passes over the file instead of loading it (docs/performance.md, "Memory").
//!
//! 1. The whole file into a [`StreamSummary`] (per-block statistics, blocks of the static
//!    detector's hop): the reader's at-rest checks, the sanity checks, the detector, the
//!    span choice (and, for given windows, each window's statistics).
//! 2. Only when spans may be joined across a gap: the rotation over each gap
//!    ([`GapRotation`]).
//! 3. The chosen span: its own summary (priors, grade) and the first
//!    [`NOISE_PREFIX_SAMPLES`] for the noise.
//! 4. The aligners over the span ([`align_methods`]: the coarse start pass, then the
//!    filters), the file re-read each time.
//!
//! Every rule is the library's (`taraz_align::policy::*_summary`); the outputs are those
//! of the in-memory path (tests/cli_stream.rs). Falls back to the in-memory path
//! (`Ok(None)`) when the detector cannot run on blocks at this rate (window ≠ two hops)
//! and for a refusal whose message describes the motion.

use std::cell::RefCell;
use std::rc::Rc;

use taraz_align::config::Mode;
use taraz_align::policy::{
    choose_span_summary, config_for_log, config_for_summary, estimate_grade,
    estimate_grade_summary, methods_for, plan_span_summary, require_static_summary,
    windows_group_summary, GapRotation, LogOptions, NoisePrefix, SpanOptions, SpanStats,
    NOISE_PREFIX_SAMPLES,
};
use taraz_align::report::MethodReport;
use taraz_align::sanity::check_summary;
use taraz_align::{align_methods, AlignError};
use taraz_earth::Geodetic;
use taraz_imu::detect::{DetectorOptions, Interval};
use taraz_imu::streaming::{BlockStats, StreamSummary};
use taraz_imu::validate::check_static_summary;
use taraz_imu::{ImuLog, ImuSample};

use super::align::{auto_how, sanity_context, static_checks, AlignArgs, Prepared};
use super::align_output::Outcome;
use super::cli_error::CliError;
use super::common::parse_window;
use super::log_args::LogArgs;

/// Block length (samples) of the detector's hop at interval `dt`, when its window is
/// exactly two hops (what [`taraz_imu::detect::detect_static_summary`] requires).
fn block_len(dt: f64) -> Option<usize> {
    let d = DetectorOptions::default();
    let n_w = ((d.window / dt).round() as usize).max(2);
    let hop = ((d.hop / dt).round() as usize).max(1);
    (dt.is_finite() && dt > 0.0 && n_w == 2 * hop).then_some(hop)
}

/// The span to align: sample ranges of the file, re-stamped from the first span's start
/// at the nominal interval when joined (as `QuietGroup::joined_log`).
#[derive(Clone)]
struct Span {
    ranges: Vec<(usize, usize)>,
    restamp: Option<f64>,
}

impl Span {
    fn samples(&self) -> usize {
        self.ranges.iter().map(|(a, b)| b - a).sum()
    }
}

/// A re-iterable source of the span's samples: every iteration re-opens the file. A read
/// error (or a file that changed: fewer samples than the first pass saw) ends the
/// iteration and is kept in `err` for the caller.
#[derive(Clone)]
struct SpanSource<'a> {
    input: &'a LogArgs,
    span: Span,
    dt: f64,
    err: Rc<RefCell<Option<CliError>>>,
}

struct SpanIter<'a> {
    src: SpanSource<'a>,
    pass: Option<super::log_args::LogPass>,
    range: usize,
    index: usize,
    yielded: usize,
}

impl<'a> IntoIterator for SpanSource<'a> {
    type Item = ImuSample;
    type IntoIter = SpanIter<'a>;

    fn into_iter(self) -> SpanIter<'a> {
        let pass = match self.input.open_pass() {
            Ok(p) => Some(p),
            Err(e) => {
                self.err.borrow_mut().get_or_insert(e);
                None
            }
        };
        SpanIter {
            src: self,
            pass,
            range: 0,
            index: 0,
            yielded: 0,
        }
    }
}

impl Iterator for SpanIter<'_> {
    type Item = ImuSample;

    fn next(&mut self) -> Option<ImuSample> {
        let pass = self.pass.as_mut()?;
        loop {
            let &(first, end) = self.src.span.ranges.get(self.range)?;
            if self.index >= end {
                self.range += 1;
                continue;
            }
            let s = match pass.next_sample() {
                Ok(Some(s)) => s,
                Ok(None) => {
                    let e = CliError::usage(format!(
                        "{}: the file changed while it was read (it ended at sample {}; the \
                         first pass saw more); align a copy that is not being written",
                        self.src.input.log.display(),
                        self.index
                    ));
                    self.src.err.borrow_mut().get_or_insert(e);
                    self.pass = None;
                    return None;
                }
                Err(e) => {
                    self.src.err.borrow_mut().get_or_insert(e);
                    self.pass = None;
                    return None;
                }
            };
            let i = self.index;
            self.index += 1;
            if i < first {
                continue;
            }
            let mut s = s;
            if let Some(t0) = self.src.span.restamp {
                s.t = t0 + self.yielded as f64 * self.src.dt;
            }
            self.yielded += 1;
            return Some(s);
        }
    }
}

impl SpanSource<'_> {
    fn check(&self) -> Result<(), CliError> {
        match self.err.borrow_mut().take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// Integrates the gap rotations in one pass over the file (stops after the last gap).
fn scan_gaps(input: &LogArgs, gaps: &mut [&mut GapRotation]) -> Result<(), CliError> {
    let Some(last) = gaps.iter().map(|g| g.end).max() else {
        return Ok(());
    };
    let mut pass = input.open_pass()?;
    for i in 0..last {
        let Some(s) = pass.next_sample()? else {
            return Err(CliError::usage(format!(
                "{}: the file changed while it was read (it ended at sample {i})",
                input.log.display()
            )));
        };
        for g in gaps.iter_mut() {
            g.push(i, &s);
        }
    }
    Ok(())
}

/// A given `--window START:END`: the samples with START ≤ t ≤ END, gathered in pass 1.
struct WindowAcc {
    bounds: Option<(f64, f64)>,
    first: usize,
    end: usize,
    stats: Option<BlockStats>,
    /// The window's samples (stdin only: it cannot be read again).
    keep: Option<Vec<ImuSample>>,
}

impl WindowAcc {
    fn push(&mut self, i: usize, s: &ImuSample) {
        let Some((a, b)) = self.bounds else { return };
        if s.t < a {
            self.first = i + 1;
        }
        if s.t <= b {
            self.end = i + 1;
        }
        if s.t >= a && s.t <= b {
            match self.stats.as_mut() {
                Some(st) => st.push(s),
                None => self.stats = Some(BlockStats::start(i, s)),
            }
            if let Some(k) = self.keep.as_mut() {
                k.push(*s);
            }
        }
    }
}

/// The span, how it was chosen, the spans used and the quiet spans found, (start, stop) s.
type Selected = (Span, &'static str, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// [`Prepared`] through passes over the file; `Ok(None)`: use the in-memory path.
pub fn prepare(
    args: &AlignArgs,
    position: Geodetic,
    mode: &Mode,
    opts: &LogOptions,
) -> Result<Option<Prepared>, CliError> {
    let input = &args.input;
    let name = input.log.display().to_string();
    // `all` and a method name do not look at the log
    let no_log = ImuLog {
        samples: Vec::new(),
        dt: 1.0,
        meta: Default::default(),
    };
    let (methods, why) = methods_for(&args.method, &no_log)?;

    // stdin is read once: bounded only for one given window (its samples are kept)
    let stdin = !input.rereadable();
    if stdin && args.window.len() != 1 {
        return Ok(None);
    }

    // Pass 1: the whole file into a summary (and the given windows' statistics).
    let mut pass = input.open_pass()?;
    let mut head = Vec::with_capacity(2);
    while head.len() < 2 {
        match pass.next_sample()? {
            Some(s) => head.push(s),
            None => break,
        }
    }
    if head.len() < 2 {
        input.check_pass(&pass, head.len())?;
    }
    let dt = pass.dt();
    // stdin runs no detector on the whole stream: any block length serves its checks
    let block = match block_len(dt) {
        Some(b) => b,
        None if stdin => ((DetectorOptions::default().hop / dt).round() as usize).max(1),
        None => return Ok(None),
    };
    // the whole log's noise prefix, used when the span is the whole log
    let mut whole_prefix = NoisePrefix::new(NOISE_PREFIX_SAMPLES);
    let mut summary = StreamSummary::new(block)?;
    let mut windows: Vec<WindowAcc> = args
        .window
        .iter()
        .map(|w| WindowAcc {
            bounds: parse_window(w).ok(),
            first: 0,
            end: 0,
            stats: None,
            keep: stdin.then(Vec::new),
        })
        .collect();
    let mut i = 0;
    let mut push = |s: &ImuSample, summary: &mut StreamSummary| {
        summary.push(s);
        if !stdin && args.window.is_empty() {
            whole_prefix.push(s);
        }
        for w in windows.iter_mut() {
            w.push(i, s);
        }
        i += 1;
    };
    for s in &head {
        push(s, &mut summary);
    }
    while let Some(s) = pass.next_sample()? {
        push(&s, &mut summary);
    }
    input.check_pass(&pass, summary.len())?;
    let form = pass.form();
    drop(pass);
    let total = *summary
        .total()
        .ok_or_else(|| CliError::usage(format!("{name}: no samples")))?;
    let n = summary.len();
    let full_span = (total.t[0], total.t[1], n);

    // The reader's at-rest checks, then the sanity checks (as the in-memory path).
    check_static_summary(&summary, dt, form, &static_checks(position))
        .map_err(|e| CliError::from(e).context(&name))?;
    let sc = sanity_context(position, mode, opts)?;
    let sanity = check_summary(&summary, dt, &sc).map_err(|e| CliError::from(e).context(&name))?;

    // The span (the rules of `select_span`).
    let span_of = |s: &BlockStats| (s.t[0], s.t[1] + dt);
    let (span, how, used, quiet): Selected = if !args.window.is_empty() {
        let mut sel = Vec::new();
        for (w, acc) in args.window.iter().zip(&windows) {
            parse_window(w)?;
            let end = acc.end.max(acc.first);
            if end - acc.first < 2 {
                return Err(CliError::usage(format!(
                    "--window {w} holds {} samples; the log spans {} .. {} s",
                    end - acc.first,
                    total.t[0],
                    total.t[1]
                )));
            }
            let stats = acc
                .stats
                .ok_or_else(|| CliError::usage("--window: no samples"))?;
            sel.push(SpanStats {
                span: Interval {
                    first: acc.first,
                    end,
                    start: stats.t[0],
                    stop: stats.t[1] + dt,
                },
                stats,
            });
        }
        sel.sort_unstable_by_key(|w| (w.span.first, w.span.end));
        if sel.len() == 1 {
            let w = &sel[0];
            (
                Span {
                    ranges: vec![(w.span.first, w.span.end)],
                    restamp: None,
                },
                "--window",
                vec![span_of(&w.stats)],
                Vec::new(),
            )
        } else {
            let mut gaps: Vec<GapRotation> = sel
                .windows(2)
                .map(|p| GapRotation::between(&p[0], &p[1], dt))
                .collect();
            scan_gaps(input, &mut gaps.iter_mut().collect::<Vec<_>>())?;
            let group = windows_group_summary(&sel, &gaps)
                .map_err(|e| CliError::usage(format!("--window: {e}")))?;
            (
                Span {
                    ranges: group.spans.iter().map(|s| (s.first, s.end)).collect(),
                    restamp: Some(group.spans[0].start),
                },
                "several --window (joined)",
                group.spans.iter().map(|s| (s.start, s.stop)).collect(),
                Vec::new(),
            )
        }
    } else if args.auto_window {
        let sopts = SpanOptions {
            min_quiet: args.min_quiet,
            ..SpanOptions::default()
        };
        let auto = |e: AlignError| CliError::usage(format!("--auto-window: {e}"));
        let mut plan = plan_span_summary(&summary, dt, &sopts).map_err(auto)?;
        scan_gaps(
            input,
            &mut plan.gaps.iter_mut().flatten().collect::<Vec<_>>(),
        )?;
        let choice = match choose_span_summary(plan).map_err(auto)? {
            Ok(c) => c,
            Err(_) => return Ok(None),
        };
        let best = &choice.groups[0];
        let how = auto_how(&choice);
        (
            Span {
                ranges: best.spans.iter().map(|s| (s.first, s.end)).collect(),
                restamp: Some(best.spans[0].start),
            },
            how,
            best.spans.iter().map(|s| (s.start, s.stop)).collect(),
            choice
                .report
                .quiet
                .iter()
                .map(|q| (q.start, q.stop))
                .collect(),
        )
    } else {
        match require_static_summary(&summary, dt) {
            Err(e @ AlignError::Moving { .. }) => {
                return Err(CliError::usage(format!(
                    "{e}; use --auto-window or --window START:END"
                )))
            }
            Err(e) => return Err(e.into()),
            Ok(Err(_)) => return Ok(None),
            Ok(Ok(_)) => (
                Span {
                    ranges: vec![(0, n)],
                    restamp: None,
                },
                "whole log",
                vec![span_of(&total)],
                Vec::new(),
            ),
        }
    };
    let earth = taraz_earth::Earth::default();
    let gravity = earth.gravity(position.lat, position.height);
    let samples = span.samples();
    // (the whole log given as a window has no prefix from pass 1: read it again)
    let whole = args.window.is_empty() && span.restamp.is_none() && span.ranges == [(0, n)];
    let kept = windows.first_mut().and_then(|w| w.keep.take());
    let (grade, setup, results) = if let Some(kept) = kept {
        // stdin and one window: the window's samples, as the in-memory path
        drop(summary);
        let log = ImuLog {
            samples: kept,
            dt,
            meta: Default::default(),
        };
        let grade = estimate_grade(&log, earth.omega_ie, gravity);
        let setup = config_for_log(&log, position, mode.clone(), opts)?;
        let results = align_methods(log.samples.iter(), &setup.config, &methods)?;
        (grade, setup, results)
    } else {
        let src = SpanSource {
            input,
            span: span.clone(),
            dt,
            err: Rc::new(RefCell::new(None)),
        };
        // Pass 3 (unless the span is the whole log, summarised in pass 1): the span's own
        // summary and noise prefix.
        let (span_summary, prefix) = if whole {
            (summary, whole_prefix)
        } else {
            drop(summary);
            drop(whole_prefix);
            let mut span_summary = StreamSummary::new(block)?;
            let mut prefix = NoisePrefix::new(NOISE_PREFIX_SAMPLES);
            for s in src.clone() {
                span_summary.push(&s);
                prefix.push(&s);
            }
            src.check()?;
            (span_summary, prefix)
        };
        if span_summary.len() != samples {
            return Err(CliError::usage(format!(
                "{name}: the file changed while it was read; align a copy that is not being \
                 written"
            )));
        }
        let grade = estimate_grade_summary(&span_summary, dt, earth.omega_ie, gravity);
        let seen = prefix.noise(dt)?;
        drop(prefix);
        let setup = config_for_summary(&span_summary, dt, seen, position, mode.clone(), opts)?;
        drop(span_summary);
        // Pass 4 (and 5 for the coarse start): the aligners.
        let results = align_methods(src.clone(), &setup.config, &methods)?;
        src.check()?;
        (grade, setup, results)
    };
    let cfg = &setup.config;
    let outcomes: Vec<Outcome> = methods
        .iter()
        .zip(results)
        .map(|(m, r)| (*m, r.map(|r| MethodReport::new(&r, cfg))))
        .collect();
    Ok(Some(Prepared {
        full_span,
        dt,
        used,
        quiet,
        sanity,
        grade,
        samples,
        how,
        why,
        setup,
        outcomes,
    }))
}
