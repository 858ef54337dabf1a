//! Fail-safe logic of the damper node: when the active controller's commands stop (missing
//! for more than N ticks) or its liveliness token disappears, the dampers fall back to a
//! fixed safe command until fresh commands return (docs/cosim-protocol.md §6).

use railcosim_msgs::SenderId;

/// A fail-safe transition raised by [`FailSafe::tick`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// Fail-safe engaged.
    Enter {
        /// The liveliness token of the active controller was lost.
        token_lost: bool,
        /// Consecutive ticks without a fresh command.
        missing_ticks: u64,
    },
    /// Fresh commands are back.
    Exit,
}

/// Fail-safe state machine, ticked once per step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FailSafe {
    after: u64,
    missing: u64,
    engaged: bool,
    token_lost: bool,
    entries: u64,
    engaged_ticks: u64,
}

impl FailSafe {
    /// Engages after more than `after_ticks` consecutive ticks without a fresh command.
    pub fn new(after_ticks: u64) -> Self {
        Self {
            after: after_ticks,
            missing: 0,
            engaged: false,
            token_lost: false,
            entries: 0,
            engaged_ticks: 0,
        }
    }

    /// Records the loss (or return) of the active controller's liveliness token. A loss
    /// engages the fail-safe at the next tick without a fresh command.
    pub fn set_token_lost(&mut self, lost: bool) {
        self.token_lost = lost;
    }

    /// Consecutive ticks without a fresh command that are tolerated [-].
    pub fn after_ticks(&self) -> u64 {
        self.after
    }

    /// Starts counting missing ticks afresh (after a controller swap).
    pub fn reset_missing(&mut self) {
        self.missing = 0;
    }

    /// One tick: `fresh` is whether a fresh, valid command of the active controller arrived.
    pub fn tick(&mut self, fresh: bool) -> Option<Transition> {
        let t = if fresh {
            self.missing = 0;
            self.token_lost = false;
            if self.engaged {
                self.engaged = false;
                Some(Transition::Exit)
            } else {
                None
            }
        } else {
            self.missing = self.missing.saturating_add(1);
            if !self.engaged && (self.token_lost || self.missing > self.after) {
                self.engaged = true;
                self.entries += 1;
                Some(Transition::Enter {
                    token_lost: self.token_lost,
                    missing_ticks: self.missing,
                })
            } else {
                None
            }
        };
        if self.engaged {
            self.engaged_ticks += 1;
        }
        t
    }

    /// Whether the fail-safe command is applied.
    pub fn engaged(&self) -> bool {
        self.engaged
    }
    /// Whether the active controller's token is known lost.
    pub fn token_lost(&self) -> bool {
        self.token_lost
    }
    /// Consecutive ticks without a fresh command.
    pub fn missing_ticks(&self) -> u64 {
        self.missing
    }
    /// How many times the fail-safe engaged.
    pub fn entries(&self) -> u64 {
        self.entries
    }
    /// Ticks spent in fail-safe.
    pub fn engaged_ticks(&self) -> u64 {
        self.engaged_ticks
    }
}

/// Capacity of [`LostTokens`].
pub const LOST_CAPACITY: usize = 8;

/// Senders whose liveliness token is known gone (fixed capacity, no allocation; the oldest
/// entry is dropped when full).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LostTokens {
    ids: [Option<SenderId>; LOST_CAPACITY],
    next: usize,
}

impl LostTokens {
    /// Records a liveliness change.
    pub fn set(&mut self, id: SenderId, alive: bool) {
        if alive {
            self.ids
                .iter_mut()
                .filter(|s| **s == Some(id))
                .for_each(|s| *s = None);
        } else if !self.contains(id) {
            self.ids[self.next] = Some(id);
            self.next = (self.next + 1) % LOST_CAPACITY;
        }
    }
    /// Whether `id`'s token is known gone.
    pub fn contains(&self, id: SenderId) -> bool {
        self.ids.contains(&Some(id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enters_after_n_missing_and_exits_on_fresh() {
        let mut f = FailSafe::new(5);
        assert_eq!(f.tick(true), None);
        for _ in 0..5 {
            assert_eq!(f.tick(false), None);
        }
        assert_eq!(
            f.tick(false),
            Some(Transition::Enter {
                token_lost: false,
                missing_ticks: 6
            })
        );
        assert!(f.engaged());
        assert_eq!(f.tick(false), None);
        assert_eq!(f.tick(true), Some(Transition::Exit));
        assert!(!f.engaged());
        assert_eq!((f.entries(), f.engaged_ticks()), (1, 2));
    }

    #[test]
    fn token_loss_engages_at_once() {
        let mut f = FailSafe::new(5);
        f.tick(true);
        f.set_token_lost(true);
        assert_eq!(
            f.tick(false),
            Some(Transition::Enter {
                token_lost: true,
                missing_ticks: 1
            })
        );
        assert!(f.token_lost());
        assert_eq!(f.tick(true), Some(Transition::Exit));
        assert!(!f.token_lost());
    }

    #[test]
    fn lost_tokens_set() {
        let mut l = LostTokens::default();
        let ids: Vec<SenderId> = (0..10)
            .map(|i| SenderId::new(&format!("c{i}")).unwrap())
            .collect();
        l.set(ids[0], false);
        assert!(l.contains(ids[0]) && !l.contains(ids[1]));
        l.set(ids[0], true);
        assert!(!l.contains(ids[0]));
        for id in &ids {
            l.set(*id, false);
        }
        assert!(!l.contains(ids[0]) && !l.contains(ids[1]) && l.contains(ids[9]));
    }
}
