//! How many queries the tick thread answers: at most [`QUERIES_PER_TICK`] of each kind per
//! tick, and at most [`REPLIES_PER_S`] of each kind per second of wall time.
//!
//! Each reply is a send from the tick thread (tens of microseconds on the 2-core
//! development host). Per tick alone was not a bound in lockstep, which steps as fast as
//! the nodes can: a flood of summary and admin queries answered two a tick slowed a
//! 22 000 ticks/s run on the shared-memory plane to 4 900 ticks/s, and 6 300 with this
//! bound (one run each; the rest is the flood's cost outside the tick thread: README,
//! Floods). The wall-time rate is the per-tick bound of a 1 kHz realtime run, so realtime
//! answers as before, and a lockstep run's tick thread pays at most what a realtime one's
//! does. Queries beyond it wait (and once [`super::admit::QUERIES_PENDING_MAX`] wait, are
//! refused and counted).

use super::admit::QUERIES_PER_TICK;
use std::time::Instant;

/// Most replies of each kind per second of wall time [1/s]: [`QUERIES_PER_TICK`] per
/// 1 ms tick.
pub const REPLIES_PER_S: f64 = 2_000.0;

/// A token bucket of replies: [`QUERIES_PER_TICK`] deep, refilled at [`REPLIES_PER_S`]
/// (full at the start, so a query that finds no flood is answered at the tick it is due).
#[derive(Debug)]
pub(crate) struct ReplyBudget {
    tokens: f64,
    at: Option<Instant>,
}

impl Default for ReplyBudget {
    fn default() -> Self {
        Self {
            tokens: QUERIES_PER_TICK as f64,
            at: None,
        }
    }
}

impl ReplyBudget {
    /// Replies that may be sent at `now` (refills for the time since the last call).
    pub fn allowed(&mut self, now: Instant) -> usize {
        if let Some(at) = self.at {
            let dt = now.saturating_duration_since(at).as_secs_f64();
            self.tokens = (self.tokens + dt * REPLIES_PER_S).min(QUERIES_PER_TICK as f64);
        }
        self.at = Some(now);
        self.tokens.floor() as usize
    }

    /// Takes `n` replies sent out of the bucket.
    pub fn spend(&mut self, n: usize) {
        self.tokens = (self.tokens - n as f64).max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_full_bucket_answers_one_tick_and_refills_at_the_wall_rate() {
        let mut b = ReplyBudget::default();
        let t0 = Instant::now();
        assert_eq!(b.allowed(t0), QUERIES_PER_TICK);
        b.spend(QUERIES_PER_TICK);
        assert_eq!(b.allowed(t0), 0, "a lockstep tick right after answers none");
        assert_eq!(b.allowed(t0 + Duration::from_micros(250)), 0);
        assert_eq!(b.allowed(t0 + Duration::from_micros(500)), 1);
        b.spend(1);
        assert_eq!(b.allowed(t0 + Duration::from_micros(500)), 0);
        // A 1 kHz realtime tick refills it whole; a long pause no deeper than one tick.
        assert_eq!(
            b.allowed(t0 + Duration::from_micros(1500)),
            QUERIES_PER_TICK
        );
        assert_eq!(b.allowed(t0 + Duration::from_secs(60)), QUERIES_PER_TICK);
    }

    #[test]
    fn a_second_of_calls_answers_about_the_wall_rate() {
        let mut b = ReplyBudget::default();
        let t0 = Instant::now();
        let mut sent = 0;
        // A lockstep run at 20 000 ticks/s, a query always waiting.
        for k in 0..20_000u64 {
            let n = b.allowed(t0 + Duration::from_micros(50 * k));
            b.spend(n);
            sent += n;
        }
        assert!((1_995..=2_002).contains(&sent), "{sent} replies in 1 s");
    }
}
