//! The Allan deviation's vectorised sums against the former sequential loop (issue 12,
//! throughput): the same curve to 1e-12 relative on white noise, a random walk, a large
//! offset and quantised data, for lengths that are and are not multiples of the lane count.

use taraz_imu::allan::{allan_deviation, AllanOptions};

/// The former implementation: θ_j = Σ_{k<j} (x_k − mean), then one running sum per τ.
fn reference(x: &[f64], opts: &AllanOptions) -> (Vec<usize>, Vec<f64>) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut theta = vec![0.0];
    let mut acc = 0.0f64;
    for v in x {
        acc += v - mean;
        theta.push(acc);
    }
    let m_max = (((n as f64) * opts.max_fraction.min(0.5)) as usize)
        .min((n - 1) / 2)
        .max(1);
    let mut ms = Vec::new();
    let mut k = 0u32;
    loop {
        let m = 10f64
            .powf(f64::from(k) / opts.points_per_decade as f64)
            .round() as usize;
        if m > m_max {
            break;
        }
        if ms.last() != Some(&m) {
            ms.push(m);
        }
        k += 1;
    }
    let adev = ms
        .iter()
        .map(|&m| {
            let terms = n + 1 - 2 * m;
            let mut s = 0.0f64;
            for j in 0..terms {
                let d = theta[j + 2 * m] - 2.0 * theta[j + m] + theta[j];
                s += d * d;
            }
            let mf = m as f64;
            (s / (2.0 * mf * mf * terms as f64)).sqrt()
        })
        .collect();
    (ms, adev)
}

/// A small portable generator (SplitMix64) so the test needs no random-number crate.
struct SplitMix(u64);
impl SplitMix {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

fn check(name: &str, x: &[f64], dt: f64) {
    let opts = AllanOptions::default();
    let c = allan_deviation(x, dt, &opts).unwrap();
    let (ms, adev) = reference(x, &opts);
    assert_eq!(c.m, ms, "{name}: cluster sizes");
    for (i, (&a, &b)) in c.adev.iter().zip(&adev).enumerate() {
        // Both sums add the same non-negative terms in a different order: each rounding is
        // ≤ 2^-53 relative of a partial sum ≤ the total, so the totals agree to
        // ≈ terms · 1.1e-16 in the worst case and ≈ √terms · 1.1e-16 typically (1e-14 at
        // 10^5 terms); σ = √(σ²) halves it. 1e-12 leaves a wide margin without hiding a
        // dropped or doubled term (≥ 1/terms ≈ 1e-5 relative here).
        let rel = (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
        assert!(
            rel <= 1e-12,
            "{name}: m = {} σ {a:e} vs sequential {b:e} (rel {rel:e})",
            ms[i]
        );
    }
}

#[test]
fn vectorised_sums_match_the_sequential_loop() {
    let mut g = SplitMix(12);
    for n in [5, 7, 8, 9, 17, 1000, 4099, 100_003] {
        let white: Vec<f64> = (0..n).map(|_| 1e-3 * g.uniform()).collect();
        check(&format!("white n={n}"), &white, 0.005);
    }
    let n = 65_537;
    let mut acc = 0.0;
    let walk: Vec<f64> = (0..n)
        .map(|_| {
            acc += 1e-6 * g.uniform();
            acc
        })
        .collect();
    check("random walk", &walk, 0.01);
    let offset: Vec<f64> = (0..n).map(|_| -9.8 + 1e-4 * g.uniform()).collect();
    check("offset", &offset, 0.01);
    // quantised rates: integer counts × step (many equal θ differences, exact zeros)
    let quant: Vec<f64> = (0..n).map(|_| (3.0 * g.uniform()).round() * 1e-5).collect();
    check("quantised", &quant, 0.002);
}
