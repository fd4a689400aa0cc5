//! Loop-period statistics in fixed memory: a histogram of 1 µs bins up to
//! 50 ms (longer periods go in the last bin and into the maximum), so the
//! loop can count every period without allocating.

/// Histogram of periods.
#[derive(Debug, Clone)]
pub struct PeriodStats {
    bins: Vec<u32>,
    count: u64,
    max_us: f64,
    min_us: f64,
    overruns: u64,
}

/// The bin count (1 µs each).
const BINS: usize = 50_000;

impl Default for PeriodStats {
    fn default() -> Self {
        Self {
            bins: vec![0; BINS],
            count: 0,
            max_us: 0.0,
            min_us: f64::INFINITY,
            overruns: 0,
        }
    }
}

impl PeriodStats {
    /// Records one period, µs; `overrun` when the cycle missed its deadline.
    pub fn record(&mut self, period_us: f64, overrun: bool) {
        let i = if period_us.is_finite() && period_us > 0.0 {
            (period_us as usize).min(BINS - 1)
        } else {
            0
        };
        self.bins[i] = self.bins[i].saturating_add(1);
        self.count += 1;
        if period_us > self.max_us {
            self.max_us = period_us;
        }
        if period_us < self.min_us {
            self.min_us = period_us;
        }
        self.overruns += u64::from(overrun);
    }

    /// The `q`-quantile (0..1) of the periods, µs (bin resolution, 1 µs).
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = ((self.count as f64) * q.clamp(0.0, 1.0)).ceil().max(1.0) as u64;
        let mut acc = 0u64;
        for (i, &b) in self.bins.iter().enumerate() {
            acc += u64::from(b);
            if acc >= target {
                return i as f64 + 0.5;
            }
        }
        self.max_us
    }

    /// The `q`-quantile of the period jitter `|T_k − T|` against the
    /// nominal period `nominal_us`, µs, at the histogram's resolution
    /// (1 µs; periods beyond 50 ms count as 50 ms). 0 when empty.
    pub fn jitter_quantile_us(&self, nominal_us: f64, q: f64) -> f64 {
        if self.count == 0 || !nominal_us.is_finite() {
            return 0.0;
        }
        let target = ((self.count as f64) * q.clamp(0.0, 1.0)).ceil().max(1.0) as u64;
        let centre = (nominal_us.max(0.0) as usize).min(BINS - 1);
        let mut acc = 0u64;
        for d in 0..BINS {
            acc += u64::from(self.bins[centre.saturating_sub(d)]) * u64::from(d <= centre);
            if d > 0 && centre + d < BINS {
                acc += u64::from(self.bins[centre + d]);
            }
            if acc >= target {
                return d as f64;
            }
        }
        self.max_jitter_us(nominal_us)
    }

    /// The largest jitter `max |T_k − T|`, µs.
    pub fn max_jitter_us(&self, nominal_us: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        (self.max_us - nominal_us).max(nominal_us - self.min_us)
    }

    /// Periods recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The longest period, µs.
    pub fn max_us(&self) -> f64 {
        self.max_us
    }

    /// Cycles that missed their deadline.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_spread() {
        let mut s = PeriodStats::default();
        for i in 0..1000 {
            s.record(10_000.0 + i as f64, i >= 990);
        }
        assert!(
            (s.quantile_us(0.5) - 10_499.5).abs() <= 1.0,
            "{}",
            s.quantile_us(0.5)
        );
        assert!((s.quantile_us(0.99) - 10_989.5).abs() <= 1.0);
        assert_eq!(s.max_us(), 10_999.0);
        assert_eq!(s.overruns(), 10);
        // Jitter against 10 500 µs: |i − 500| for i in 0..1000, whose
        // median is 250 and 99th percentile 495, by hand.
        assert!((s.jitter_quantile_us(10_500.0, 0.5) - 250.0).abs() <= 1.0);
        assert!((s.jitter_quantile_us(10_500.0, 0.99) - 495.0).abs() <= 1.0);
        assert_eq!(s.max_jitter_us(10_500.0), 500.0);
        s.record(1e9, true);
        assert_eq!(s.max_us(), 1e9);
    }
}
