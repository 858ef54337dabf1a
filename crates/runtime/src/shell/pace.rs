//! Realtime pacing: absolute releases `t0 + phase + k dt`, shedding of ticks whose release
//! has passed, and the gather budget inside a tick.
//!
//! The pacer reads time through [`Clock`], so that the shedding rule is tested on a fake
//! clock with injected step costs (which ticks are shed, never how long anything took).
//!
//! # Shedding
//!
//! A node that overruns does not run the late ticks back to back (that drifts behind the
//! wall clock and makes every later tick late too). When it comes back for tick `k` and
//! the wall clock is already in the window of tick `m > k` (`release(m) <= now <
//! release(m+1)`), ticks `k..m` are shed: the model is not stepped for them and **nothing
//! is published stamped with them** (no output claims a tick the model did not compute).
//! Consumers hold the last value they have (zero-order hold, counted stale), the recorder
//! marks the gap, and the shell publishes a `ticks-shed` event naming the first and last
//! shed tick. The node then steps tick `m` (late within its window: counted as jitter) with
//! its usual `dt`, so its model time stays on the tick grid.
//!
//! A sink (a node without outputs: the recorder) is not on the control path and records
//! every tick by its stamp: it runs [`sink_lag_ticks`] behind the others (late inputs have
//! arrived by then) and, after a stall (a file flush, a loaded host), runs the late ticks
//! back to back from its queued inputs instead of shedding them, up to
//! [`sink_catch_up_ticks`] behind; only beyond that does it shed too.

use std::time::{Duration, Instant};

/// Time as the pacer sees it: the wall clock in a run, a fake one in tests.
pub trait Clock {
    /// Now.
    fn now(&self) -> Instant;
    /// Blocks until `t` (returns at once if it has passed).
    fn sleep_until(&self, t: Instant);
}

/// The machine's monotonic clock. Sleeps only: no busy spin before a release. With 1 us
/// timer slack ([`crate::clock::tighten_timer_slack`]) a sleeper wakes within tens of
/// microseconds of its release, and a node now waits for its inputs on their arrival
/// anyway (the gather budget), so a spin would only burn the CPU the Zenoh threads need:
/// five processes spinning 100 us per 1 ms tick take half a core of the two.
#[derive(Debug, Clone, Copy, Default)]
pub struct WallClock;

impl Clock for WallClock {
    fn now(&self) -> Instant {
        Instant::now()
    }
    fn sleep_until(&self, t: Instant) {
        let now = Instant::now();
        if t > now {
            std::thread::sleep(t - now);
        }
    }
}

/// What the pacer hands the loop for one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Release {
    /// Tick to step.
    pub tick: u64,
    /// How late the loop got to its release (release jitter).
    pub late: Duration,
    /// Ticks shed just before this one (`first..=last`), if any.
    pub shed: Option<(u64, u64)>,
}

/// Absolute releases of one node's ticks.
#[derive(Debug, Clone)]
pub struct Pacer {
    /// Release of tick 0 (the run's t0 plus this node's phase).
    origin: Instant,
    dt_ns: u64,
    next: u64,
    end: u64,
    catch_up: u64,
}

impl Pacer {
    /// Ticks `first..=end` of `dt` released at `t0 + phase + k dt`; a node may be up to
    /// `catch_up` ticks behind before it sheds (0 on the control path).
    pub fn new(t0: Instant, phase: Duration, dt: f64, first: u64, end: u64, catch_up: u64) -> Self {
        Self {
            origin: t0 + phase,
            dt_ns: (dt * 1e9).round().max(1.0) as u64,
            next: first,
            end,
            catch_up,
        }
    }

    /// Release instant of tick `k`.
    pub fn release(&self, k: u64) -> Instant {
        self.origin + Duration::from_nanos(self.dt_ns.saturating_mul(k))
    }

    /// The tick whose window holds `now` (`release(m) <= now < release(m+1)`).
    fn current(&self, now: Instant) -> u64 {
        now.saturating_duration_since(self.origin).as_nanos() as u64 / self.dt_ns
    }

    /// Waits for the next tick's release and returns it, after shedding the ticks whose
    /// release passed more than `catch_up` ticks ago; `None` after the end tick.
    pub fn next(&mut self, clock: &impl Clock) -> Option<Release> {
        if self.next > self.end {
            return None;
        }
        let k = self.next;
        let behind_to = self.current(clock.now()).saturating_sub(self.catch_up);
        let step = behind_to.clamp(k, self.end);
        let shed = (step > k).then(|| (k, step - 1));
        clock.sleep_until(self.release(step));
        let late = clock.now().saturating_duration_since(self.release(step));
        self.next = step + 1;
        Some(Release {
            tick: step,
            late,
            shed,
        })
    }
}

/// Phase and catch-up of a sink [ticks]: it steps tick k at `release(k + lag)` and may fall
/// `lag` ticks behind before it sheds. 20 ms (at least 2 ticks): late inputs have arrived
/// by then on a loaded host, and a flush of the recorder's 1000-row block fits in it.
pub fn sink_lag_ticks(dt: f64) -> u64 {
    if dt.is_nan() || dt <= 0.0 {
        return 2;
    }
    ((SINK_LAG_S / dt).ceil() as u64).max(2)
}

/// [`sink_lag_ticks`] in seconds.
pub const SINK_LAG_S: f64 = 0.020;

/// How far a sink may fall behind before it sheds [ticks]: [`SINK_CATCH_UP_S`], at least
/// [`sink_lag_ticks`]. Its inputs wait in its queue meanwhile (about 1 kB a tick).
pub fn sink_catch_up_ticks(dt: f64) -> u64 {
    if dt.is_nan() || dt <= 0.0 {
        return sink_lag_ticks(dt);
    }
    ((SINK_CATCH_UP_S / dt).ceil() as u64).max(sink_lag_ticks(dt))
}

/// [`sink_catch_up_ticks`] in seconds: a recorder stalled for less than this loses no row.
pub const SINK_CATCH_UP_S: f64 = 5.0;

/// The step-cost margin a node keeps before its next release: the gather waits for late
/// inputs until `release(k+1) - margin`, so that the step and its publication still end
/// before the next release.
///
/// Measured, not configured: twice the longest step (model, publication, events) of the
/// last [`StepCost::WINDOW`] ticks plus [`StepCost::FLOOR`], at most half a tick. The
/// node's own recent cost adapts to the host's load and to the node (the recorder's flush
/// ticks, a controller's ANFIS); the factor 2 covers the step that is slower than the
/// recent worst, and a deadline miss is counted when it is not enough.
#[derive(Debug, Clone)]
pub struct StepCost {
    recent_us: [u32; StepCost::WINDOW],
    at: usize,
}

impl Default for StepCost {
    fn default() -> Self {
        Self {
            recent_us: [0; StepCost::WINDOW],
            at: 0,
        }
    }
}

impl StepCost {
    /// Ticks of history.
    pub const WINDOW: usize = 64;
    /// Smallest margin: the wake-up latency of a sleeping thread on a loaded host.
    pub const FLOOR: Duration = Duration::from_micros(50);

    /// Notes the cost of one step.
    pub fn record(&mut self, cost: Duration) {
        self.recent_us[self.at] = cost.as_micros().min(u32::MAX as u128) as u32;
        self.at = (self.at + 1) % Self::WINDOW;
    }

    /// The margin to keep before the next release, for ticks of `dt`.
    pub fn margin(&self, dt: Duration) -> Duration {
        let worst = self.recent_us.iter().copied().max().unwrap_or(0);
        let m = Duration::from_micros(2 * worst as u64) + Self::FLOOR;
        m.min(dt / 2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// A clock that only moves when told to (or when slept on).
    struct FakeClock(Cell<Instant>);
    impl FakeClock {
        fn advance(&self, d: Duration) {
            self.0.set(self.0.get() + d);
        }
    }
    impl Clock for FakeClock {
        fn now(&self) -> Instant {
            self.0.get()
        }
        fn sleep_until(&self, t: Instant) {
            if t > self.0.get() {
                self.0.set(t);
            }
        }
    }

    const DT: Duration = Duration::from_millis(1);

    /// Runs a pacer of ticks 1..=end whose steps cost `cost(k)`; returns the stepped ticks
    /// and the shed ranges.
    fn run(end: u64, catch_up: u64, cost: impl Fn(u64) -> Duration) -> (Vec<u64>, Vec<(u64, u64)>) {
        let t0 = Instant::now();
        let clock = FakeClock(Cell::new(t0));
        let mut p = Pacer::new(t0, Duration::ZERO, 1e-3, 1, end, catch_up);
        let (mut stepped, mut shed) = (Vec::new(), Vec::new());
        while let Some(r) = p.next(&clock) {
            stepped.push(r.tick);
            shed.extend(r.shed);
            clock.advance(cost(r.tick));
        }
        (stepped, shed)
    }

    #[test]
    fn on_time_steps_every_tick() {
        let (stepped, shed) = run(10, 0, |_| DT / 3);
        assert_eq!(stepped, (1..=10).collect::<Vec<_>>());
        assert!(shed.is_empty());
    }

    #[test]
    fn an_overrun_sheds_the_ticks_whose_release_passed() {
        // Tick 5 starts at 5 ms and takes 3.5 ms: it ends at 8.5 ms, inside tick 8's
        // window. Ticks 6 and 7 are shed, 8 is stepped (late), 9.. as usual.
        let (stepped, shed) = run(12, 0, |k| if k == 5 { DT * 7 / 2 } else { DT / 4 });
        assert_eq!(stepped, vec![1, 2, 3, 4, 5, 8, 9, 10, 11, 12]);
        assert_eq!(shed, vec![(6, 7)]);
    }

    #[test]
    fn an_overrun_into_the_next_window_only_sheds_nothing_but_is_late() {
        // Tick 3 takes 1.5 ms: it ends at 4.5 ms, in tick 4's window: 4 runs late, no shed.
        let (stepped, shed) = run(6, 0, |k| if k == 3 { DT * 3 / 2 } else { DT / 4 });
        assert_eq!(stepped, (1..=6).collect::<Vec<_>>());
        assert!(shed.is_empty());
    }

    #[test]
    fn an_overrun_past_the_end_steps_the_end_tick() {
        let (stepped, shed) = run(6, 0, |k| if k == 4 { DT * 10 } else { DT / 4 });
        assert_eq!(stepped, vec![1, 2, 3, 4, 6]);
        assert_eq!(shed, vec![(5, 5)]);
    }

    #[test]
    fn a_sink_catches_up_within_its_lag_and_sheds_beyond() {
        // Behind by 3.5 ticks with a catch-up of 5: nothing shed, ticks run back to back.
        let (stepped, shed) = run(12, 5, |k| if k == 5 { DT * 7 / 2 } else { DT / 10 });
        assert_eq!(stepped, (1..=12).collect::<Vec<_>>());
        assert!(shed.is_empty());
        // Behind by 9.5 ticks with a catch-up of 5: shed down to 5 behind.
        // Tick 5 ends at 14.5 ms (tick 14's window); 14 - 5 = 9: shed 6..=8, step 9.
        let (stepped, shed) = run(20, 5, |k| if k == 5 { DT * 19 / 2 } else { DT / 10 });
        assert_eq!(shed, vec![(6, 8)]);
        assert_eq!(stepped[..6], [1, 2, 3, 4, 5, 9]);
        assert_eq!(*stepped.last().unwrap_or(&0), 20);
    }

    #[test]
    fn release_jitter_is_the_lateness_within_the_window() {
        let t0 = Instant::now();
        let clock = FakeClock(Cell::new(t0));
        let mut p = Pacer::new(t0, Duration::ZERO, 1e-3, 1, 5, 0);
        let r = p.next(&clock).map(|r| (r.tick, r.late));
        assert_eq!(r, Some((1, Duration::ZERO)));
        clock.advance(DT * 5 / 4); // ends at 2.25 ms
        let r = p.next(&clock).map(|r| (r.tick, r.late));
        assert_eq!(r, Some((2, DT / 4)));
    }

    #[test]
    fn the_margin_follows_the_recent_worst_step() {
        let mut c = StepCost::default();
        assert_eq!(c.margin(DT), StepCost::FLOOR);
        c.record(Duration::from_micros(100));
        assert_eq!(c.margin(DT), Duration::from_micros(250));
        c.record(Duration::from_micros(900));
        assert_eq!(c.margin(DT), DT / 2);
        for _ in 0..StepCost::WINDOW {
            c.record(Duration::from_micros(10));
        }
        assert_eq!(c.margin(DT), Duration::from_micros(70));
    }

    #[test]
    fn the_sink_lag_is_20_ms_and_at_least_two_ticks() {
        assert_eq!(sink_lag_ticks(1e-3), 20);
        assert_eq!(sink_lag_ticks(0.05), 2);
        assert_eq!(sink_lag_ticks(f64::NAN), 2);
        assert_eq!(sink_catch_up_ticks(1e-3), 5000);
        assert_eq!(sink_catch_up_ticks(f64::NAN), 2);
    }
}
