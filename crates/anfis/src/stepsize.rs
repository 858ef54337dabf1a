//! Jang's step-size heuristics (Jang 1993; MATLAB `learning.c`,
//! `anfisUpdateStepSize`, `anfisCheckDecreaseSs`, `anfisCheckIncreaseSs`).
//!
//! With `E[i]` the training-RMSE history (epoch index `i` from 0) and the controller
//! called once after epoch `i`:
//!
//! * **decrease** (checked first): `E[i] < E[i−1] > E[i−2] < E[i−3] > E[i−4]`
//!   (two down–up alternations) → `k ← decrease · k`, then no increase check;
//! * **increase**: `E[i] < E[i−1] < E[i−2] < E[i−3] < E[i−4]` (four consecutive
//!   reductions) → `k ← increase · k`.
//!
//! Each rule fires only if `i − last ≥ 4`, where `last` is the epoch index at which that
//! same rule last fired, **initially 0**. So the earliest firing is after epoch index 4
//! (the fifth epoch), and the step size used in the premise update of that epoch is the
//! old one. A rate equal to 1 disables its rule (and, as in `learning.c`, a disabled
//! decrease does not block the increase check).
//!
//! This reproduces the golden step sizes of the Mackey–Glass run: 0.01 at epochs 1 and
//! 5, and 0.0121 at epoch 10 (increases after epochs 5 and 9).

/// Step-size state for one training run.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSize {
    k: f64,
    decrease: f64,
    increase: f64,
    last_dec: usize,
    last_inc: usize,
}

/// What [`StepSize::update`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepChange {
    /// Unchanged.
    None,
    /// Multiplied by the decrease rate.
    Decreased,
    /// Multiplied by the increase rate.
    Increased,
}

impl StepSize {
    /// Initial step `k0` (the Euclidean length of the premise step) and the two rates.
    pub fn new(k0: f64, decrease: f64, increase: f64) -> Self {
        Self {
            k: k0,
            decrease,
            increase,
            last_dec: 0,
            last_inc: 0,
        }
    }

    /// Current step size.
    pub fn get(&self) -> f64 {
        self.k
    }

    /// Applies the heuristics after the epoch whose error is the last of `history`.
    pub fn update(&mut self, history: &[f64]) -> StepChange {
        let Some(i) = history.len().checked_sub(1) else {
            return StepChange::None;
        };
        if self.decrease != 1.0 && i >= self.last_dec + 4 {
            let e = &history[i - 4..=i];
            if e[4] < e[3] && e[3] > e[2] && e[2] < e[1] && e[1] > e[0] {
                self.k *= self.decrease;
                self.last_dec = i;
                return StepChange::Decreased;
            }
        }
        if self.increase != 1.0 && i >= self.last_inc + 4 {
            let e = &history[i - 4..=i];
            if e[4] < e[3] && e[3] < e[2] && e[2] < e[1] && e[1] < e[0] {
                self.k *= self.increase;
                self.last_inc = i;
                return StepChange::Increased;
            }
        }
        StepChange::None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `errors` one epoch at a time; returns the step size recorded at each epoch
    /// (the one used for that epoch's premise update, MATLAB's `ss_array[i]`).
    fn run(errors: &[f64]) -> Vec<f64> {
        let mut s = StepSize::new(1.0, 0.5, 2.0);
        (0..errors.len())
            .map(|i| {
                let used = s.get();
                s.update(&errors[..=i]);
                used
            })
            .collect()
    }

    #[test]
    fn monotone_decrease_fires_every_fourth_epoch_from_index_4() {
        let e: Vec<f64> = (0..14).map(|i| 10.0 - i as f64).collect();
        let ss = run(&e);
        assert_eq!(
            ss,
            vec![1., 1., 1., 1., 1., 2., 2., 2., 2., 4., 4., 4., 4., 8.]
        );
    }

    #[test]
    fn oscillation_decreases_at_most_every_fourth_epoch() {
        // The down-up pattern holds at i = 4, 6 and 8; i = 6 is too close to 4.
        let e = [1.0, 3.0, 2.0, 4.0, 3.0, 5.0, 4.0, 6.0, 5.0, 7.0];
        let mut s = StepSize::new(1.0, 0.5, 2.0);
        let mut changes = Vec::new();
        for i in 0..e.len() {
            changes.push(s.update(&e[..=i]));
        }
        use StepChange::*;
        assert_eq!(
            changes,
            vec![None, None, None, None, Decreased, None, None, None, Decreased, None]
        );
        assert_eq!(s.get(), 0.25);
    }

    #[test]
    fn rates_of_one_disable_a_rule() {
        let e: Vec<f64> = (0..6).map(|i| 10.0 - i as f64).collect();
        let mut s = StepSize::new(1.0, 0.9, 1.0);
        for i in 0..e.len() {
            assert_eq!(s.update(&e[..=i]), StepChange::None);
        }
        assert_eq!(s.get(), 1.0);
        assert_eq!(StepSize::new(1.0, 0.9, 1.1).update(&[]), StepChange::None);
    }
}
