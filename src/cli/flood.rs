//! `railcosim flood`: a misbehaving session beside a run, to measure and test the nodes'
//! admission gate (docs/cosim-protocol.md §10). Hidden from `--help`: a test and
//! benchmark tool, not a user command.
//!
//! ```text
//! railcosim flood --connect tcp/127.0.0.1:7447 --run r1 --attack repeats --rate 100000 --seconds 20
//! railcosim flood --zenoh-config runs/R/access/monitor.json5 --run r1 --attack queries --seconds 20
//! ```
//!
//! It follows the run's tick on `<run>/plant/state` and, per attack, sends `--rate`
//! messages (or queries) a second from a thread of its own:
//! - `repeats`: the plant's state, in the plant's name on its key, stamped with 8 ticks every
//!   subscriber of it has already taken: before the tick of the recorder's last progress
//!   report minus 1 (a lockstep recorder at tick r took the state r-1; the damper and the
//!   controller, whose outputs stamped r-1 it took, the state r-2);
//! - `foreign`: a state in the name of another sender on the plant's key;
//! - `past-end`: a state in the plant's name stamped far past any run's end;
//! - `senders`: commands from 32 made-up controllers, each on its own key;
//! - `queries`: summary queries to the recorder and admin requests to the damper.
//!
//! It stops after `--seconds`, or when the run's final summary is published, and prints one
//! JSON line: the messages (queries) sent per attack, and the replies to its queries that
//! were answers (`ok`) and errors (`err`).

use anyhow::Context;
use clap::{Args, ValueEnum};
use railcosim_msgs::codec::{decode_header, encode_to_vec};
use railcosim_msgs::{keys, DamperCommand, Envelope, PlantState, SenderId};
use railcosim_runtime::session::Credentials;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use zenoh::{Session, Wait};

/// Arguments of `flood`.
#[derive(Debug, Args)]
pub struct FloodArgs {
    /// Router endpoints to connect to (the run's router).
    #[arg(long, required_unless_present = "zenoh_config")]
    pub connect: Vec<String>,
    /// A complete Zenoh client config instead (endpoint and credentials), e.g. a secure
    /// run's `<run>/access/monitor.json5`.
    #[arg(long, conflicts_with_all = ["connect", "user"])]
    pub zenoh_config: Option<std::path::PathBuf>,
    /// Run id of the run to flood.
    #[arg(long)]
    pub run: String,
    /// What to send (comma-separated; each in a thread of its own).
    #[arg(long, value_enum, value_delimiter = ',', required = true)]
    pub attack: Vec<Attack>,
    /// Messages (queries) per second, per attack.
    #[arg(long, default_value_t = 100_000)]
    pub rate: u64,
    /// Longest flood [s] (it also ends with the run).
    #[arg(long)]
    pub seconds: f64,
    /// Identity to log in with (`usrpwd`), looked up in `--credentials`: a router with the
    /// run's access control lets only that identity's keys through.
    #[arg(long, requires = "credentials")]
    pub user: Option<String>,
    /// File holding the identity's `user:password`.
    #[arg(long, requires = "user")]
    pub credentials: Option<std::path::PathBuf>,
}

/// One way of misbehaving.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, ValueEnum)]
pub enum Attack {
    /// The plant's own stamps again, in its name on its key.
    Repeats,
    /// Another sender's state on the plant's key.
    Foreign,
    /// States stamped past the run's end.
    PastEnd,
    /// Commands from 32 made-up controllers.
    Senders,
    /// Summary queries and admin requests.
    Queries,
}

/// Stamps far past any run's end (a run has at most 2^32 ticks).
const PAST_END: u64 = 1 << 40;
/// Stamps below the last one known taken that the `repeats` attack sends again.
const REPEATED: u64 = 8;
/// Made-up controllers of the `senders` attack.
const SENDERS: usize = 32;

/// Floods the run and prints what it sent.
pub fn run(a: FloodArgs) -> anyhow::Result<ExitCode> {
    let login = match (&a.user, &a.credentials) {
        (Some(u), Some(f)) => Some(Credentials::from_file(f, u)?),
        _ => None,
    };
    let session = match &a.zenoh_config {
        Some(f) => zenoh::open(
            zenoh::Config::from_file(f).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?,
        )
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("connecting the flooding session")?,
        None => open(&a.connect, login.as_ref())?,
    };
    let newest = Arc::new(AtomicU64::new(0));
    let n2 = newest.clone();
    let _sub = session
        .declare_subscriber(keys::port(&a.run, "plant", "state"))
        .callback(move |s| {
            // This session hears its own states too: the past-end ones do not count.
            if let Ok(h) = decode_header(&s.payload().to_bytes()) {
                if h.tick < PAST_END {
                    n2.fetch_max(h.tick, Ordering::Relaxed);
                }
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let taken = Arc::new(AtomicU64::new(0));
    let t2 = taken.clone();
    let _progress = session
        .declare_subscriber(keys::progress(&a.run))
        .callback(move |s| {
            let p: Option<serde_json::Value> = serde_json::from_slice(&s.payload().to_bytes()).ok();
            if let Some(k) = p.and_then(|p| p["tick"].as_u64()) {
                t2.fetch_max(k.saturating_sub(2), Ordering::Relaxed);
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let _end = session
        .declare_subscriber(keys::summary(&a.run))
        .callback(move |_| s2.store(true, Ordering::Relaxed))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let replies = Arc::new([AtomicU64::new(0), AtomicU64::new(0)]);
    let threads: Vec<_> = a
        .attack
        .iter()
        .map(|&attack| {
            let f = Flooder {
                s: session.clone(),
                run: a.run.clone(),
                rate: a.rate.max(1),
                newest: newest.clone(),
                taken: taken.clone(),
                stop: stop.clone(),
                replies: replies.clone(),
            };
            std::thread::spawn(move || f.flood(attack))
        })
        .collect();
    let t0 = Instant::now();
    while !stop.load(Ordering::Relaxed) && t0.elapsed().as_secs_f64() < a.seconds {
        std::thread::sleep(Duration::from_millis(10));
    }
    stop.store(true, Ordering::Relaxed);
    let mut sent = BTreeMap::new();
    for (attack, t) in a.attack.iter().zip(threads) {
        let n = t
            .join()
            .map_err(|_| anyhow::anyhow!("flood thread panicked"))??;
        let name = attack.to_possible_value().map(|v| v.get_name().to_owned());
        sent.insert(name.unwrap_or_default(), n);
    }
    let [ok, err] = &*replies;
    let replies =
        serde_json::json!({ "ok": ok.load(Ordering::Relaxed), "err": err.load(Ordering::Relaxed) });
    println!(
        "{}",
        serde_json::json!({ "sent": sent, "replies": replies })
    );
    Ok(ExitCode::SUCCESS)
}

fn open(connect: &[String], login: Option<&Credentials>) -> anyhow::Result<Session> {
    let mut c = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, k: &str, v: String| {
        c.insert_json5(k, &v)
            .map_err(|e| anyhow::anyhow!("zenoh config {k}: {e}"))
    };
    set(&mut c, "mode", "\"client\"".into())?;
    set(&mut c, "connect/endpoints", serde_json::to_string(connect)?)?;
    set(&mut c, "scouting/multicast/enabled", "false".into())?;
    if let Some(l) = login {
        set(
            &mut c,
            "transport/auth/usrpwd/user",
            serde_json::to_string(&l.user)?,
        )?;
        let pw = serde_json::to_string(&l.password)?;
        set(&mut c, "transport/auth/usrpwd/password", pw)?;
    }
    zenoh::open(c)
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("connecting the flooding session")
}

/// One flooding thread's session and shared state.
struct Flooder {
    s: Session,
    run: String,
    rate: u64,
    /// Newest plant stamp seen.
    newest: Arc<AtomicU64>,
    /// Newest plant stamp every subscriber of it has taken.
    taken: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    /// Replies to queries: answers, errors.
    replies: Arc<[AtomicU64; 2]>,
}

impl Flooder {
    /// Sends `attack` at the rate until stopped; the count sent.
    fn flood(self, attack: Attack) -> anyhow::Result<u64> {
        let plant = SenderId::new("plant")?;
        let run = self.run.as_str();
        let state_key = keys::port(run, "plant", "state");
        let senders: Vec<(String, SenderId)> = (0..SENDERS)
            .map(|i| {
                let name = format!("flood{i}");
                Ok((keys::port(run, &name, "command"), SenderId::new(&name)?))
            })
            .collect::<anyhow::Result<_>>()?;
        let foreign = SenderId::new("flood")?;
        let queries = [
            keys::port(run, "recorder", "summary"),
            keys::admin(run, "damper", "flood"),
        ];
        let state = |tick, id| encode_to_vec(&Envelope::new(tick, id, PlantState::default()));
        let t0 = Instant::now();
        let mut n = 0u64;
        while !self.stop.load(Ordering::Relaxed) {
            let t = self.newest.load(Ordering::Relaxed);
            let taken = self.taken.load(Ordering::Relaxed);
            if attack == Attack::Repeats && taken < REPEATED {
                // No stamp known taken yet that could be repeated (a stamp not yet taken
                // would be the first of it, not a repeat).
                std::thread::sleep(Duration::from_millis(1));
                continue;
            }
            let put = |key: &str, bytes: Vec<u8>| {
                let _ = self.s.put(key, bytes).wait();
            };
            match attack {
                Attack::Repeats => put(&state_key, state(taken - n % REPEATED, plant)),
                Attack::Foreign => put(&state_key, state(t, foreign)),
                Attack::PastEnd => put(&state_key, state(PAST_END + n, plant)),
                Attack::Senders => {
                    let (key, id) = &senders[n as usize % SENDERS];
                    let env = Envelope::new(t, *id, DamperCommand { command: [0.0; 4] });
                    put(key, encode_to_vec(&env))
                }
                Attack::Queries => self.query(&queries[n as usize % 2]),
            }
            n += 1;
            pace(t0, n, self.rate);
        }
        Ok(n)
    }

    /// Sends one query without waiting for its replies (they are counted as they come).
    fn query(&self, key: &str) {
        let replies = self.replies.clone();
        let _ = self
            .s
            .get(key)
            .timeout(Duration::from_millis(500))
            .callback(move |r| {
                let i = usize::from(r.result().is_err());
                replies[i].fetch_add(1, Ordering::Relaxed);
            })
            .wait();
    }
}

/// Sleeps while `n` messages are ahead of `rate` a second since `t0` (in 1 ms steps, so
/// the flood comes in bursts of about `rate / 1000`).
fn pace(t0: Instant, n: u64, rate: u64) {
    let due = Duration::from_secs_f64(n as f64 / rate as f64);
    let el = t0.elapsed();
    if due > el + Duration::from_millis(1) {
        std::thread::sleep(due - el);
    }
}
