//! Realtime pacing: absolute releases `t0 + phase + k dt`, catch-up after a short stall,
//! shedding of ticks whose release has passed, and the gather budget inside a tick.
//!
//! The pacer reads time through [`Clock`], so that the shedding rule is tested on a fake
//! clock with injected step costs (which ticks are shed, never how long anything took).
//!
//! # Catch-up
//!
//! A stall of the whole host (this VM's host takes its vCPUs away for a few milliseconds
//! at a time) stops every node at once. If each then shed the ticks it missed, the run
//! would lose them for nothing: every node is back, and one tick of the co-simulation costs
//! about one message hop (~0.1 ms), far less than its 1 ms period. So a node that comes
//! back at most `catch_up` ticks behind the wall clock (`run.catch_up_s`, default
//! [`CONTROL_CATCH_UP_S`], 30 ms) steps the late ticks back to back, each as soon as its inputs
//! stamped k-1 are there ([`Pacer::budget_end`]: a late tick waits for them until the
//! end of the window after the one the wall clock is in); every one of them counts as a
//! deadline miss and its lateness as release jitter. The run is back on the wall clock a few hops
//! later and never falls further behind than `catch_up` ticks.
//!
//! # Shedding
//!
//! Beyond that window a node does not run the late ticks back to back (that drifts behind
//! the wall clock and makes every later tick late too). When it comes back for tick `k` and
//! the wall clock is already in the window of tick `m > k + catch_up` (`release(m) <= now <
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
//! back to back from its queued inputs, up to [`sink_catch_up_ticks`] behind; only beyond
//! that does it shed too, and then only down to that many ticks behind
//! ([`Pacer::sink`]).

pub use crate::schedule::{CONTROL_CATCH_UP_S, SINK_LAG_S};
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
    /// How far behind the wall clock a node resumes after shedding [ticks].
    resume_behind: u64,
}

impl Pacer {
    /// Ticks `first..=end` of `dt` released at `t0 + phase + k dt`; a node up to
    /// `catch_up` ticks behind steps the late ticks back to back, one further behind sheds
    /// them down to the tick the wall clock is in (a control-path node).
    pub fn new(t0: Instant, phase: Duration, dt: f64, first: u64, end: u64, catch_up: u64) -> Self {
        Self {
            origin: t0 + phase,
            dt_ns: (dt * 1e9).round().max(1.0) as u64,
            next: first,
            end,
            catch_up,
            resume_behind: 0,
        }
    }

    /// As [`Pacer::new`] for a sink, which sheds only down to `catch_up` ticks behind: its
    /// inputs wait in its queue, and every tick it need not shed is a row kept.
    pub fn sink(
        t0: Instant,
        phase: Duration,
        dt: f64,
        first: u64,
        end: u64,
        catch_up: u64,
    ) -> Self {
        Self {
            resume_behind: catch_up,
            ..Self::new(t0, phase, dt, first, end, catch_up)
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

    /// End of the gather budget of tick `k` at `now`: the next release for a tick on time;
    /// for a late tick being caught up, the end of the window after the one the wall clock
    /// is in, since its inputs are being caught up too (one hop each, and the step-cost
    /// margin the caller subtracts is at most half a tick, so a late tick waits at least
    /// half a tick for them).
    pub fn budget_end(&self, k: u64, now: Instant) -> Instant {
        let now_tick = self.current(now);
        if k >= now_tick {
            self.release(k + 1)
        } else {
            self.release(now_tick + 2)
        }
    }

    /// Waits for the next tick's release and returns it: the next tick itself if it is at
    /// most `catch_up` ticks behind the wall clock, else a later one after shedding the
    /// ticks between; `None` after the end tick.
    pub fn next(&mut self, clock: &impl Clock) -> Option<Release> {
        if self.next > self.end {
            return None;
        }
        let k = self.next;
        let now_tick = self.current(clock.now());
        let step = if now_tick.saturating_sub(k) <= self.catch_up {
            k
        } else {
            (now_tick - self.resume_behind).clamp(k, self.end)
        };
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
/// `lag` ticks behind before it sheds. 50 ms (at least 2 ticks): late inputs have arrived
/// by then on a loaded host, a flush of the recorder's 1000-row block fits in it, and so
/// do the ticks the control path catches up after a stall ([`CONTROL_CATCH_UP_S`]).
pub fn sink_lag_ticks(dt: f64) -> u64 {
    if dt.is_nan() || dt <= 0.0 {
        return 2;
    }
    ((SINK_LAG_S / dt).ceil() as u64).max(2)
}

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

/// A control-path node's catch-up window in ticks of `dt`: `catch_up_s / dt`, rounded
/// down (0 for a bad `dt`).
pub fn control_catch_up_ticks(catch_up_s: f64, dt: f64) -> u64 {
    if dt.is_nan() || dt <= 0.0 || catch_up_s.is_nan() || catch_up_s <= 0.0 {
        return 0;
    }
    (catch_up_s / dt + 1e-9).floor() as u64
}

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

    type Trace = (Vec<u64>, Vec<(u64, u64)>);

    /// Runs a control-path pacer of ticks 1..=end whose steps cost `cost(k)`; returns the
    /// stepped ticks and the shed ranges.
    fn run(end: u64, catch_up: u64, cost: impl Fn(u64) -> Duration) -> Trace {
        run_pacer(
            |t0| Pacer::new(t0, Duration::ZERO, 1e-3, 1, end, catch_up),
            cost,
        )
    }

    /// [`run`] for a sink's pacer.
    fn run_sink(end: u64, catch_up: u64, cost: impl Fn(u64) -> Duration) -> Trace {
        run_pacer(
            |t0| Pacer::sink(t0, Duration::ZERO, 1e-3, 1, end, catch_up),
            cost,
        )
    }

    fn run_pacer(pacer: impl Fn(Instant) -> Pacer, cost: impl Fn(u64) -> Duration) -> Trace {
        let t0 = Instant::now();
        let clock = FakeClock(Cell::new(t0));
        let mut p = pacer(t0);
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
    fn a_control_node_catches_up_a_short_stall_and_sheds_a_long_one_to_now() {
        // Tick 5 ends at 8.5 ms (tick 8's window), 3 behind with a catch-up of 10: ticks
        // 6, 7, 8 run back to back (each a tenth of a tick), nothing is shed.
        let (stepped, shed) = run(14, 10, |k| if k == 5 { DT * 7 / 2 } else { DT / 10 });
        assert_eq!(stepped, (1..=14).collect::<Vec<_>>());
        assert!(shed.is_empty());
        // Exactly the window: tick 5 ends at 16.5 ms, tick 6 is 10 behind: caught up.
        let (stepped, shed) = run(30, 10, |k| if k == 5 { DT * 23 / 2 } else { DT / 10 });
        assert_eq!(stepped, (1..=30).collect::<Vec<_>>());
        assert!(shed.is_empty());
        // One past the window: tick 5 ends at 17.5 ms, tick 6 is 11 behind: 6..=16 are
        // shed and the node resumes at the wall clock's tick 17, not 10 behind it.
        let (stepped, shed) = run(30, 10, |k| if k == 5 { DT * 25 / 2 } else { DT / 10 });
        assert_eq!(shed, vec![(6, 16)]);
        assert_eq!(stepped[..7], [1, 2, 3, 4, 5, 17, 18]);
    }

    #[test]
    fn a_late_tick_waits_for_its_inputs_until_the_window_after_the_clocks() {
        let t0 = Instant::now();
        let p = Pacer::new(t0, Duration::ZERO, 1e-3, 1, 100, 10);
        // On time: tick 7 at 7.3 ms waits until tick 8's release.
        assert_eq!(p.budget_end(7, t0 + DT * 73 / 10), t0 + DT * 8);
        // Caught up: tick 7 at 9.3 ms waits until tick 11's release, not 8's (past).
        assert_eq!(p.budget_end(7, t0 + DT * 93 / 10), t0 + DT * 11);
    }

    #[test]
    fn the_control_catch_up_window_in_ticks() {
        assert_eq!(control_catch_up_ticks(CONTROL_CATCH_UP_S, 1e-3), 30);
        assert_eq!(control_catch_up_ticks(0.0105, 1e-3), 10);
        assert_eq!(control_catch_up_ticks(0.010, 0.005), 2);
        assert_eq!(control_catch_up_ticks(0.0, 1e-3), 0);
        assert_eq!(control_catch_up_ticks(0.010, f64::NAN), 0);
    }

    #[test]
    fn a_sink_catches_up_within_its_lag_and_sheds_beyond() {
        // Behind by 3.5 ticks with a catch-up of 5: nothing shed, ticks run back to back.
        let (stepped, shed) = run_sink(12, 5, |k| if k == 5 { DT * 7 / 2 } else { DT / 10 });
        assert_eq!(stepped, (1..=12).collect::<Vec<_>>());
        assert!(shed.is_empty());
        // Behind by 9.5 ticks with a catch-up of 5: shed down to 5 behind.
        // Tick 5 ends at 14.5 ms (tick 14's window); 14 - 5 = 9: shed 6..=8, step 9.
        let (stepped, shed) = run_sink(20, 5, |k| if k == 5 { DT * 19 / 2 } else { DT / 10 });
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
    fn the_sink_lag_is_50_ms_and_at_least_two_ticks() {
        assert_eq!(sink_lag_ticks(1e-3), 50);
        assert_eq!(sink_lag_ticks(0.05), 2);
        assert_eq!(sink_lag_ticks(f64::NAN), 2);
        assert_eq!(sink_catch_up_ticks(1e-3), 5000);
        assert_eq!(sink_catch_up_ticks(f64::NAN), 2);
    }
}
