//! One-pass summary of a sample stream, for a two-pass `align` over a file: the first pass
//! keeps per-block statistics (what the static detector's windows and the at-rest checks
//! need), the second pushes the chosen span into the aligners.
//!
//! Memory is one [`BlockStats`] (≈ 140 bytes) per block of `block_len` samples, whatever
//! the block length: with the detector's hop (0.5 s) a 12 h, 200 Hz log keeps 86,400
//! blocks ≈ 12 MB instead of 8.64 M samples (≈ 480 MB as `ImuSample`s). Blocks are merged
//! exactly into windows (Chan et al. pairwise update of mean and sum of squares), so the
//! window statistics equal the two-pass values to rounding (tested).

use std::collections::VecDeque;

use nalgebra::Vector3;

use crate::error::ImuError;
use crate::sample::ImuSample;

/// Statistics of consecutive samples (a block, or a merge of adjacent blocks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockStats {
    /// Index of the first sample.
    pub first: usize,
    /// Number of samples.
    pub n: usize,
    /// Time of the first and last sample (s).
    pub t: [f64; 2],
    /// Mean angular rate (rad/s) and specific force (m/s²).
    pub mean_gyro: Vector3<f64>,
    /// Mean specific force (m/s²).
    pub mean_accel: Vector3<f64>,
    /// Σ |ω_k − mean|² (rad²/s²).
    pub m2_gyro: f64,
    /// Σ |f_k − mean|² (m²/s⁴).
    pub m2_accel: f64,
    /// Σ |ω_{k+1} − ω_k|² over the pairs inside (rad²/s²).
    pub diff2_gyro: f64,
    /// Σ |f_{k+1} − f_k|² over the pairs inside (m²/s⁴).
    pub diff2_accel: f64,
    /// First and last sample's rates (for the differences across a merge).
    pub ends_gyro: [Vector3<f64>; 2],
    /// First and last sample's specific forces.
    pub ends_accel: [Vector3<f64>; 2],
}

impl BlockStats {
    /// The statistics of one sample, index `index` of its stream.
    pub fn start(index: usize, s: &ImuSample) -> Self {
        BlockStats {
            first: index,
            n: 1,
            t: [s.t, s.t],
            mean_gyro: s.gyro,
            mean_accel: s.accel,
            m2_gyro: 0.0,
            m2_accel: 0.0,
            diff2_gyro: 0.0,
            diff2_accel: 0.0,
            ends_gyro: [s.gyro; 2],
            ends_accel: [s.accel; 2],
        }
    }

    /// Welford update with one more sample (the next one of the stream).
    pub fn push(&mut self, s: &ImuSample) {
        self.n += 1;
        let k = self.n as f64;
        let dg = s.gyro - self.mean_gyro;
        self.mean_gyro += dg / k;
        self.m2_gyro += dg.dot(&(s.gyro - self.mean_gyro));
        let da = s.accel - self.mean_accel;
        self.mean_accel += da / k;
        self.m2_accel += da.dot(&(s.accel - self.mean_accel));
        self.diff2_gyro += (s.gyro - self.ends_gyro[1]).norm_squared();
        self.diff2_accel += (s.accel - self.ends_accel[1]).norm_squared();
        self.ends_gyro[1] = s.gyro;
        self.ends_accel[1] = s.accel;
        self.t[1] = s.t;
    }

    /// The statistics of `self` followed directly by `next` (adjacent samples).
    pub fn merge(&self, next: &BlockStats) -> BlockStats {
        let (na, nb) = (self.n as f64, next.n as f64);
        let n = na + nb;
        let dg = next.mean_gyro - self.mean_gyro;
        let da = next.mean_accel - self.mean_accel;
        BlockStats {
            first: self.first,
            n: self.n + next.n,
            t: [self.t[0], next.t[1]],
            mean_gyro: self.mean_gyro + dg * (nb / n),
            mean_accel: self.mean_accel + da * (nb / n),
            m2_gyro: self.m2_gyro + next.m2_gyro + dg.norm_squared() * na * nb / n,
            m2_accel: self.m2_accel + next.m2_accel + da.norm_squared() * na * nb / n,
            diff2_gyro: self.diff2_gyro
                + next.diff2_gyro
                + (next.ends_gyro[0] - self.ends_gyro[1]).norm_squared(),
            diff2_accel: self.diff2_accel
                + next.diff2_accel
                + (next.ends_accel[0] - self.ends_accel[1]).norm_squared(),
            ends_gyro: [self.ends_gyro[0], next.ends_gyro[1]],
            ends_accel: [self.ends_accel[0], next.ends_accel[1]],
        }
    }

    /// Σ_axes sample variance of the rates, Σ|ω − mean|² / (n − 1) (rad²/s²).
    pub fn gyro_var(&self) -> f64 {
        self.m2_gyro / (self.n as f64 - 1.0).max(1.0)
    }

    /// Σ_axes sample variance of the specific force (m²/s⁴).
    pub fn accel_var(&self) -> f64 {
        self.m2_accel / (self.n as f64 - 1.0).max(1.0)
    }

    /// White-noise variance from first differences, Σ|Δω|² / (2 (n − 1)) (rad²/s²).
    pub fn gyro_diff_var(&self) -> f64 {
        self.diff2_gyro / (2.0 * (self.n as f64 - 1.0).max(1.0))
    }

    /// White-noise variance of the specific force from first differences (m²/s⁴).
    pub fn accel_diff_var(&self) -> f64 {
        self.diff2_accel / (2.0 * (self.n as f64 - 1.0).max(1.0))
    }
}

/// Running output-resolution state of the six channels (gyro x, y, z, accel x, y, z): the
/// streaming form of [`crate::detect::resolution`].
#[derive(Debug, Clone, PartialEq)]
struct StepTracker {
    last: Option<[f64; 6]>,
    steps: usize,
    zeros: [usize; 6],
    q: [f64; 6],
    whole: [bool; 6],
}

/// `d` is a whole multiple of `q` (relative 1e-6, as in [`crate::detect::resolution`]).
fn whole_multiple(d: f64, q: f64) -> bool {
    let k = d / q;
    (k - k.round()).abs() <= 1e-6 * k.max(1.0)
}

impl StepTracker {
    fn new() -> Self {
        StepTracker {
            last: None,
            steps: 0,
            zeros: [0; 6],
            q: [f64::INFINITY; 6],
            whole: [true; 6],
        }
    }

    fn push(&mut self, s: &ImuSample) {
        let v = [
            s.gyro.x, s.gyro.y, s.gyro.z, s.accel.x, s.accel.y, s.accel.z,
        ];
        if let Some(prev) = self.last {
            self.steps += 1;
            for i in 0..6 {
                let d = (v[i] - prev[i]).abs();
                if d == 0.0 {
                    self.zeros[i] += 1;
                } else if d < self.q[i] {
                    // every earlier step is a multiple of the old minimum; it stays one
                    // of the new minimum when the old minimum is
                    if self.q[i].is_finite() {
                        self.whole[i] &= whole_multiple(self.q[i], d);
                    }
                    self.q[i] = d;
                } else {
                    self.whole[i] &= whole_multiple(d, self.q[i]);
                }
            }
        }
        self.last = Some(v);
    }

    fn resolution(&self, offset: usize) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            let j = i + offset;
            if !self.q[j].is_finite() || self.zeros[j] * 20 < self.steps || !self.whole[j] {
                0.0
            } else {
                self.q[j]
            }
        })
    }
}

/// One-pass summary of a stream: per-block statistics and the whole-stream statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamSummary {
    block_len: usize,
    blocks: Vec<BlockStats>,
    total: Option<BlockStats>,
    /// The last `3 × block_len + 1` samples (the detector's final, unaligned window, the
    /// sample before it and the partial block before that).
    tail: VecDeque<ImuSample>,
    steps: StepTracker,
    /// Plain running sums in sample order (the in-memory reductions' order, so the
    /// results are bit-identical): Σω, Σf, per-axis Σ(Δω)², Σ(Δf)².
    sums: [Vector3<f64>; 4],
}

impl StreamSummary {
    /// A summary with blocks of `block_len` ≥ 1 samples (e.g. the detector's hop).
    pub fn new(block_len: usize) -> Result<Self, ImuError> {
        if block_len == 0 {
            return Err(ImuError::param("block_len", 0.0, "at least 1 sample"));
        }
        Ok(StreamSummary {
            block_len,
            blocks: Vec::new(),
            total: None,
            tail: VecDeque::with_capacity(3 * block_len + 1),
            steps: StepTracker::new(),
            sums: [Vector3::zeros(); 4],
        })
    }

    /// Summarises every sample of `samples` (stops at the first error and returns it).
    pub fn from_samples<I>(block_len: usize, samples: I) -> Result<Self, ImuError>
    where
        I: IntoIterator<Item = Result<ImuSample, ImuError>>,
    {
        let mut s = StreamSummary::new(block_len)?;
        for x in samples {
            s.push(&x?);
        }
        Ok(s)
    }

    /// Adds the next sample.
    pub fn push(&mut self, s: &ImuSample) {
        let index = self.len();
        match self.total.as_mut() {
            Some(t) => t.push(s),
            None => self.total = Some(BlockStats::start(index, s)),
        }
        match self.blocks.last_mut() {
            Some(b) if b.n < self.block_len => b.push(s),
            _ => self.blocks.push(BlockStats::start(index, s)),
        }
        self.sums[0] += s.gyro;
        self.sums[1] += s.accel;
        if let Some(prev) = self.tail.back() {
            self.sums[2] += (s.gyro - prev.gyro).map(|x| x * x);
            self.sums[3] += (s.accel - prev.accel).map(|x| x * x);
        }
        if self.tail.len() > 3 * self.block_len {
            self.tail.pop_front();
        }
        self.tail.push_back(*s);
        self.steps.push(s);
    }

    /// Statistics of the last `2 × block_len` samples (`None` while fewer were seen): the
    /// detector's last window when the length is not a whole number of hops.
    pub fn tail_window(&self) -> Option<BlockStats> {
        let w = 2 * self.block_len;
        if self.tail.len() < w {
            return None;
        }
        let first = self.len() - w;
        let mut it = self.tail.iter().skip(self.tail.len() - w);
        let mut b = BlockStats::start(first, it.next()?);
        for s in it {
            b.push(s);
        }
        Some(b)
    }

    /// Time (s) of sample `i` when the summary holds it: the first or last sample of a
    /// block, or one of the last `3 × block_len + 1` samples; else `None`.
    pub fn time_of(&self, i: usize) -> Option<f64> {
        let tail_first = self.len() - self.tail.len();
        let bl = self.block_len;
        if (tail_first..self.len()).contains(&i) {
            Some(self.tail[i - tail_first].t)
        } else if i.is_multiple_of(bl) {
            self.blocks.get(i / bl).map(|b| b.t[0])
        } else if (i + 1).is_multiple_of(bl) {
            self.blocks.get(i / bl).map(|b| b.t[1])
        } else {
            None
        }
    }

    /// Statistics of samples `first..end` (`None` when empty or not held): `first` a
    /// block start or among the last samples kept, `end` a block start, the stream's end
    /// or among the last samples kept (every detector interval bound qualifies).
    pub fn span_stats(&self, first: usize, end: usize) -> Option<BlockStats> {
        if first >= end || end > self.len() {
            return None;
        }
        let bl = self.block_len;
        let tail_first = self.len() - self.tail.len();
        let from_tail = |a: usize, b: usize| -> Option<BlockStats> {
            let mut it = self.tail.range(a - tail_first..b - tail_first);
            let mut s = BlockStats::start(a, it.next()?);
            for x in it {
                s.push(x);
            }
            Some(s)
        };
        if first >= tail_first {
            return from_tail(first, end);
        }
        if !first.is_multiple_of(bl) {
            return None;
        }
        let (b0, b1) = (first / bl, end / bl);
        if end == self.len() {
            return self.window(b0, self.blocks.len() - b0);
        }
        let head = if b1 > b0 {
            self.window(b0, b1 - b0)
        } else {
            None
        };
        let rest_first = b1 * bl;
        if rest_first == end {
            return head;
        }
        if rest_first < tail_first.max(first) {
            return None;
        }
        let rest = from_tail(rest_first.max(first), end)?;
        Some(match head {
            Some(h) => h.merge(&rest),
            None => rest,
        })
    }

    /// Whole-stream means (ω̄ rad/s, f̄ m/s²) as plain sums / n: bit-identical to
    /// [`crate::ImuLog::mean_gyro`] and `mean_accel` on the same samples.
    pub fn means(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let n = self.len();
        (n > 0).then(|| (self.sums[0] / n as f64, self.sums[1] / n as f64))
    }

    /// Per-axis sums of squared first differences over the whole stream, (Σ(Δω)²,
    /// Σ(Δf)²), summed in sample order.
    pub fn diff2_axes(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.sums[2], self.sums[3])
    }

    /// Output resolution of the gyro (`gyro = true`) or accelerometer axes, as
    /// [`crate::detect::resolution`] on the whole stream (equal unless a step sits at its
    /// relative 1e-6 tolerance).
    pub fn resolution(&self, gyro: bool) -> Vector3<f64> {
        self.steps.resolution(if gyro { 0 } else { 3 })
    }

    /// Samples seen.
    pub fn len(&self) -> usize {
        self.total.map_or(0, |t| t.n)
    }

    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.total.is_none()
    }

    /// Block length (samples).
    pub fn block_len(&self) -> usize {
        self.block_len
    }

    /// The blocks, in order (the last one may be short).
    pub fn blocks(&self) -> &[BlockStats] {
        &self.blocks
    }

    /// Statistics of the whole stream (`None` when empty): means for the at-rest checks,
    /// time span, variances.
    pub fn total(&self) -> Option<&BlockStats> {
        self.total.as_ref()
    }

    /// Statistics of `count` consecutive blocks from block `first` (`None` when out of
    /// range or `count` is 0): a detector window of `count × block_len` samples.
    pub fn window(&self, first: usize, count: usize) -> Option<BlockStats> {
        let bs = self.blocks.get(first..first.checked_add(count)?)?;
        let (head, rest) = bs.split_first()?;
        Some(rest.iter().fold(*head, |acc, b| acc.merge(b)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A noisy, drifting, partly moving stream (deterministic).
    fn stream(n: usize) -> Vec<ImuSample> {
        (0..n)
            .map(|k| {
                let x = k as f64;
                let wobble = if (3000..3400).contains(&k) {
                    0.3 * (x * 0.05).sin()
                } else {
                    0.0
                };
                ImuSample::new(
                    x * 0.005,
                    Vector3::new(
                        1e-4 * (x * 1.7).sin() + 7e-5 + wobble,
                        1e-4 * (x * 2.3).cos(),
                        -4e-5 + 1e-9 * x,
                    ),
                    Vector3::new(
                        0.01 + 0.003 * (x * 0.9).sin(),
                        -0.02 + wobble,
                        -9.79 + 0.002 * (x * 3.1).cos(),
                    ),
                )
            })
            .collect()
    }

    /// Two-pass reference statistics of a slice (the in-memory detector's).
    fn reference(w: &[ImuSample]) -> [f64; 6] {
        let (mg, ma, vg, va, dg, da) = crate::detect::window_moments(w);
        [mg.norm(), ma.norm(), vg, va, dg, da]
    }

    #[test]
    fn windows_equal_the_in_memory_two_pass_statistics() {
        let xs = stream(10_001);
        let block = 100;
        let mut s = StreamSummary::new(block).unwrap();
        for x in &xs {
            s.push(x);
        }
        assert_eq!(s.len(), xs.len());
        assert_eq!(s.blocks().len(), 101, "100 full blocks and one of 1 sample");
        // Every detector-like window of 2 blocks (hop 1 block), the whole stream, and a
        // long window across the moving part.
        let mut cases: Vec<(usize, usize)> = (0..99).map(|b| (b, 2)).collect();
        cases.push((0, 101));
        cases.push((25, 20));
        for (b, c) in cases {
            let w = s.window(b, c).unwrap();
            let first = b * block;
            let end = (first + c * block).min(xs.len());
            assert_eq!((w.first, w.n), (first, end - first));
            assert_eq!(w.t, [xs[first].t, xs[end - 1].t]);
            let want = reference(&xs[first..end]);
            let got = [
                w.mean_gyro.norm(),
                w.mean_accel.norm(),
                w.gyro_var(),
                w.accel_var(),
                w.gyro_diff_var(),
                w.accel_diff_var(),
            ];
            for (g, r) in got.iter().zip(want) {
                // Welford / pairwise merging against the two-pass sums: both are backward
                // stable, so they agree to a few ulps times the number of terms (≤ 1e4).
                assert!(
                    (g - r).abs() <= 1e-10 * r.abs().max(1e-300),
                    "window {b}+{c}: {g} vs {r}"
                );
            }
        }
        let total = s.total().unwrap();
        let want = reference(&xs);
        assert!((total.mean_accel.norm() - want[1]).abs() <= 1e-12 * want[1]);
        assert!((total.gyro_var() - want[2]).abs() <= 1e-10 * want[2]);
        assert!(s.window(100, 2).is_none() && s.window(0, 0).is_none());
        assert!(StreamSummary::new(0).is_err());
    }

    #[test]
    fn from_reader_stops_at_the_first_error() {
        let text =
            "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n0.02,0,0,x,0,0,-9.8\n";
        let r = crate::io::ImuReader::csv(text.as_bytes(), Default::default()).unwrap();
        let e = StreamSummary::from_samples(10, r).unwrap_err();
        assert!(e.to_string().starts_with("line 4:"), "{e}");
        let ok = "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.7\n";
        let r = crate::io::ImuReader::csv(ok.as_bytes(), Default::default()).unwrap();
        let s = StreamSummary::from_samples(10, r).unwrap();
        assert_eq!(s.len(), 2);
        assert!((s.total().unwrap().mean_accel.z + 9.75).abs() < 1e-12);
    }
}
