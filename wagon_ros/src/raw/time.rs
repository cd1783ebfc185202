//! RTPS timestamps to and from ns since the epoch.

use std::time::{SystemTime, UNIX_EPOCH};

use ros2_client::dds::rustdds::Timestamp;

const NANOS: u128 = 1_000_000_000;

/// RTPS time (2^-32 s) to ns since the epoch, rounded; `None` for `INVALID`/`INFINITE`.
pub(super) fn timestamp_ns(t: Timestamp) -> Option<i64> {
    if t == Timestamp::INVALID || t == Timestamp::INFINITE {
        return None;
    }
    let ticks = u128::from(t.to_ticks());
    i64::try_from((ticks * NANOS + (1 << 31)) >> 32).ok()
}

/// ns since the epoch to RTPS time (rounded to the nearest tick).
pub(super) fn ns_timestamp(ns: i64) -> Timestamp {
    let ns = u128::try_from(ns.max(0)).unwrap_or(0);
    let secs = ns / NANOS;
    let frac = (((ns % NANOS) << 32) + NANOS / 2) / NANOS;
    let ticks = (secs << 32) + frac;
    Timestamp::from_ticks(u64::try_from(ticks).unwrap_or(u64::MAX))
}

/// The system clock in ns since the epoch.
pub fn system_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times() {
        for ns in [
            0i64,
            1,
            999_999_999,
            1_700_000_000_123_456_789,
            4_000_000_000_000_000_001,
        ] {
            assert_eq!(timestamp_ns(ns_timestamp(ns)), Some(ns), "{ns}");
        }
        assert_eq!(timestamp_ns(Timestamp::INVALID), None);
        let now = system_now_ns();
        assert!(now > 1_600_000_000_000_000_000);
    }
}
