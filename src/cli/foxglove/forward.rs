//! The Zenoh side of `railcosim foxglove`: one subscriber per source, each decoding its
//! samples into the Foxglove channels ([`super::channels`]), counting what it forwarded and
//! what it rejected, and the end-of-run watch (final summary, liveliness tokens).

use super::channels::{self, Damper, Rejected, State};
use anyhow::Context;
use foxglove::{ChannelBuilder, PartialMetadata, RawChannel, Schema};
use railcosim_msgs::keys;
use std::collections::HashSet;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// Why serving stops.
#[derive(Debug)]
pub enum End {
    /// The recorder's final summary arrived (ticks recorded).
    Summary(u64),
    /// Every node's liveliness token that was seen has gone, without a summary.
    NodesGone,
    /// Ctrl-C or SIGTERM.
    Signal,
}

/// One Foxglove channel with its counts.
struct Out {
    channel: Arc<RawChannel>,
    forwarded: AtomicU64,
    rejected: AtomicU64,
    /// 1 + the last tick logged (0: none yet), for [`Out::log_tick`].
    next_tick: AtomicU64,
    /// Samples not newer than the last one logged, skipped.
    behind: AtomicU64,
}

impl Out {
    fn new(topic: &str, name: &str, schema: &serde_json::Value) -> anyhow::Result<Self> {
        let channel = ChannelBuilder::new(topic)
            .message_encoding("json")
            .schema(Schema::new(
                name,
                "jsonschema",
                schema.to_string().into_bytes(),
            ))
            .build_raw()
            .with_context(|| format!("Foxglove channel {topic}"))?;
        Ok(Out {
            channel,
            forwarded: AtomicU64::new(0),
            rejected: AtomicU64::new(0),
            next_tick: AtomicU64::new(0),
            behind: AtomicU64::new(0),
        })
    }

    /// Logs `msg` at simulated time `t` [s] (the log time, see the module doc of `foxglove`).
    fn log(&self, t: f64, msg: &[u8]) {
        self.channel.log_with_meta(
            msg,
            PartialMetadata {
                log_time: Some(channels::log_time_ns(t)),
            },
        );
        self.forwarded.fetch_add(1, Ordering::Relaxed);
    }

    /// [`Out::log`] for a per-tick sample: only one newer than the last logged, so each
    /// channel's log times increase as Foxglove expects; a repeated or overtaken sample
    /// is skipped and counted (logged the first and every 1000th time).
    fn log_tick(&self, tick: u64, t: f64, msg: &[u8]) {
        if self.next_tick.fetch_max(tick + 1, Ordering::AcqRel) <= tick {
            return self.log(t, msg);
        }
        let n = self.behind.fetch_add(1, Ordering::Relaxed) + 1;
        if n % 1000 == 1 {
            tracing::info!(
                "foxglove: {} sample of tick {tick} not newer than the last forwarded, skipped ({n} so far)",
                self.channel.topic()
            );
        }
    }

    /// Counts a rejected sample; logs the first and every 1000th, so a wrong run id or a
    /// schema mismatch is seen without flooding the log.
    fn reject(&self, why: &Rejected) {
        let n = self.rejected.fetch_add(1, Ordering::Relaxed) + 1;
        if n % 1000 == 1 {
            tracing::warn!(
                "foxglove: {} sample rejected ({n} so far): {why}",
                self.channel.topic()
            );
        }
    }
}

/// Decodes the run's samples into the four channels.
pub struct Forwarder {
    acc: Out,
    damper: Out,
    active: Out,
    indices: Out,
    every: u64,
    /// Tick length [s] as f64 bits: `--dt` until a plant state gives the run's own.
    dt_bits: AtomicU64,
    /// Last active controller sent and its time [s].
    last_active: Mutex<(String, f64)>,
}

/// The declared subscribers (dropping it undeclares them).
pub struct Subscriptions {
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Forwarder {
    /// The four channels (registered with the SDK's default context, so the server
    /// advertises them), forwarding every `every`-th tick, `dt` [s] until the run says.
    pub fn new(every: u64, dt: f64) -> anyhow::Result<Arc<Self>> {
        let mut outs = Vec::new();
        for (topic, name, schema) in channels::schemas() {
            outs.push(Out::new(topic, name, &schema)?);
        }
        let mut it = outs.into_iter();
        let mut next = || it.next().context("channel list");
        Ok(Arc::new(Forwarder {
            acc: next()?,
            damper: next()?,
            active: next()?,
            indices: next()?,
            every,
            dt_bits: AtomicU64::new(dt.to_bits()),
            last_active: Mutex::new((String::new(), f64::NEG_INFINITY)),
        }))
    }

    fn on_state(&self, s: &Sample) {
        match State::decode(&s.payload().to_bytes()) {
            Ok(st) => {
                if st.tick > 0 {
                    let dt = st.t / st.tick as f64;
                    self.dt_bits.store(dt.to_bits(), Ordering::Relaxed);
                }
                if st.tick % self.every == 0 && self.acc.channel.has_sinks() {
                    self.acc.log_tick(st.tick, st.t, &st.message());
                }
            }
            Err(e) => self.acc.reject(&e),
        }
    }

    fn on_force(&self, s: &Sample) {
        let d = match Damper::decode(&s.payload().to_bytes()) {
            Ok(d) => d,
            Err(e) => return self.damper.reject(&e),
        };
        let t = d.tick as f64 * f64::from_bits(self.dt_bits.load(Ordering::Relaxed));
        if d.tick % self.every == 0 && self.damper.channel.has_sinks() {
            self.damper.log_tick(d.tick, t, &d.message(t));
        }
        let Ok(mut last) = self.last_active.lock() else {
            return;
        };
        if last.0 != d.active || t >= last.1 + 1.0 {
            self.active.log(t, &channels::active(d.tick, t, &d.active));
            *last = (d.active, t);
        }
    }

    fn on_indices(&self, s: &Sample) {
        match channels::indices(&s.payload().to_bytes()) {
            Ok((t, msg)) => self.indices.log(t, &msg),
            Err(e) => self.indices.reject(&e),
        }
    }

    /// Subscribes to run `run`'s state, force, indices and final summary, and watches its
    /// nodes' liveliness tokens; the end of the run goes to `end`.
    pub fn subscribe(
        self: &Arc<Self>,
        session: &Session,
        run: &str,
        end: mpsc::Sender<End>,
    ) -> anyhow::Result<Subscriptions> {
        let sub = |key: String, f: Box<dyn Fn(Sample) + Send + Sync>| {
            session
                .declare_subscriber(key.clone())
                .callback(f)
                .wait()
                .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))
        };
        let (a, b, c) = (self.clone(), self.clone(), self.clone());
        let tx = Mutex::new(end.clone());
        let subs = vec![
            sub(
                keys::any_node_port(run, "state"),
                Box::new(move |s| a.on_state(&s)),
            )?,
            sub(
                keys::any_node_port(run, "force"),
                Box::new(move |s| b.on_force(&s)),
            )?,
            sub(keys::indices(run), Box::new(move |s| c.on_indices(&s)))?,
            sub(
                keys::summary(run),
                Box::new(move |s| {
                    let v: serde_json::Value =
                        serde_json::from_slice(&s.payload().to_bytes()).unwrap_or_default();
                    let ticks = v["ticks_recorded"].as_u64().unwrap_or(0);
                    if let Ok(tx) = tx.lock() {
                        let _ = tx.send(End::Summary(ticks));
                    }
                }),
            )?,
            watch_nodes(session, run, end)?,
        ];
        Ok(Subscriptions { _subs: subs })
    }

    /// `forwarded/rejected` per channel, for the last log line.
    pub fn counts(&self) -> String {
        [&self.acc, &self.damper, &self.active, &self.indices]
            .iter()
            .map(|o| {
                format!(
                    "{} {} forwarded, {} rejected",
                    o.channel.topic(),
                    o.forwarded.load(Ordering::Relaxed),
                    o.rejected.load(Ordering::Relaxed)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// Sends [`End::NodesGone`] once every liveliness token of the run that was seen is gone.
fn watch_nodes(
    session: &Session,
    run: &str,
    end: mpsc::Sender<End>,
) -> anyhow::Result<zenoh::pubsub::Subscriber<()>> {
    let alive = Mutex::new((HashSet::<String>::new(), end));
    session
        .liveliness()
        .declare_subscriber(keys::alive_all(run))
        .history(true)
        .callback(move |s| {
            let Ok(mut g) = alive.lock() else { return };
            let node = keys::last_segment(s.key_expr().as_str()).to_owned();
            match s.kind() {
                SampleKind::Put => {
                    g.0.insert(node);
                }
                SampleKind::Delete => {
                    if g.0.remove(&node) && g.0.is_empty() {
                        let _ = g.1.send(End::NodesGone);
                    }
                }
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("watching the run's liveliness tokens: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_or_overtaken_tick_is_skipped_and_counted() {
        let (_, name, schema) = &channels::schemas()[0];
        let out = Out::new("/test/log-tick", name, schema).unwrap();
        for tick in [10, 20, 20, 15, 30, 0] {
            out.log_tick(tick, tick as f64 * 1e-3, b"{}");
        }
        assert_eq!(out.forwarded.load(Ordering::Relaxed), 3, "10, 20 and 30");
        assert_eq!(out.behind.load(Ordering::Relaxed), 3, "20 again, 15 and 0");
    }
}
