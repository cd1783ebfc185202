//! Lockstep round-trip statistics: the time from publishing step k to having all its inputs.

use std::time::Duration;

/// Lockstep round-trip times in a fixed-size log-linear histogram (values below 128 ns exact,
/// above 64 buckets per octave: under 0.8 % error), so memory does not grow with the number of
/// steps (a `Vec` of every round trip was 16 B per step: 58 MB for an hour at 1 kHz).
pub struct RoundTrips {
    counts: Vec<u64>,
    n: u64,
    max_ns: u64,
}

impl RoundTrips {
    const SUB_BITS: u32 = 7;
    const HALF: usize = 1 << (Self::SUB_BITS - 1);

    pub fn new() -> RoundTrips {
        RoundTrips {
            counts: vec![0; Self::index(u64::MAX) + 1],
            n: 0,
            max_ns: 0,
        }
    }

    pub fn index(ns: u64) -> usize {
        if ns < 1 << Self::SUB_BITS {
            return ns as usize;
        }
        let shift = 64 - ns.leading_zeros() - Self::SUB_BITS;
        shift as usize * Self::HALF + (ns >> shift) as usize
    }

    /// The middle of bucket `i`, ns.
    pub fn value(i: usize) -> f64 {
        if i < 1 << Self::SUB_BITS {
            return i as f64;
        }
        let shift = i / Self::HALF - 1;
        let m = (i % Self::HALF + Self::HALF) as u64;
        ((m << shift) as f64) + ((1u64 << shift) as f64 - 1.0) / 2.0
    }

    pub fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        self.counts[Self::index(ns)] += 1;
        self.n += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The `q` quantile (as the sorted sample at index `(n - 1)·q`), µs.
    pub fn quantile_us(&self, q: f64) -> f64 {
        let rank = ((self.n - 1) as f64 * q) as u64;
        if rank + 1 >= self.n {
            return self.max_ns as f64 / 1e3;
        }
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                return Self::value(i).min(self.max_ns as f64) / 1e3;
            }
        }
        self.max_ns as f64 / 1e3
    }

    /// The line the plant logs at the end of a run, `None` without round trips.
    pub fn report(&self) -> Option<String> {
        if self.is_empty() {
            return None;
        }
        let at = |q: f64| self.quantile_us(q);
        Some(format!(
            "lockstep round trip (publish step k to all inputs of step k), µs: p50 {:.0}, p90 {:.0}, p99 {:.0}, max {:.0}",
            at(0.5),
            at(0.9),
            at(0.99),
            at(1.0)
        ))
    }
}

impl Default for RoundTrips {
    fn default() -> RoundTrips {
        RoundTrips::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_quantiles_match_the_sorted_samples() {
        let mut h = RoundTrips::new();
        assert_eq!(h.counts.len(), 3776);
        let mut all: Vec<u64> = (0..20_000u64)
            .map(|i| (i * 7919) % 3_000_000 + i % 97)
            .collect();
        for &ns in &all {
            h.record(Duration::from_nanos(ns));
        }
        all.sort();
        for q in [0.0, 0.5, 0.9, 0.99, 1.0] {
            let exact = all[((all.len() - 1) as f64 * q) as usize] as f64 / 1e3;
            let got = h.quantile_us(q);
            assert!(
                (got - exact).abs() <= exact * 0.008 + 1e-3,
                "q {q}: {got} vs {exact}"
            );
        }
        assert_eq!(h.quantile_us(1.0), *all.last().unwrap() as f64 / 1e3);
        for ns in [0, 1, 127, 128, 129, 255, 256, 1 << 40, u64::MAX] {
            let i = RoundTrips::index(ns);
            assert!(RoundTrips::index(ns.saturating_add(1)) >= i);
            let v = RoundTrips::value(i);
            assert!(
                (v - ns as f64).abs() <= ns as f64 / 128.0 + 0.5,
                "{ns}: {v}"
            );
        }
    }

    #[test]
    fn the_report_gives_the_percentiles_in_microseconds() {
        let mut h = RoundTrips::new();
        assert_eq!(h.report(), None);
        for us in 1..=100u64 {
            h.record(Duration::from_micros(us));
        }
        let r = h.report().unwrap();
        assert!(
            r.starts_with("lockstep round trip (publish step k to all inputs of step k), µs: "),
            "{r}"
        );
        let tail = r.rsplit("µs: ").next().unwrap();
        let got: Vec<f64> = tail
            .split(", ")
            .map(|kv| kv.split(' ').nth(1).unwrap().parse().unwrap())
            .collect();
        for (g, want) in got.iter().zip([50.0, 90.0, 99.0, 100.0]) {
            assert!((g - want).abs() <= 1.0, "{r}");
        }
        assert!(r.ends_with("max 100"), "{r}");
    }
}
