//! Turn windows: the odometry turn error accumulated over a run of steps, bounded by a bound of
//! its own, as a constraint between the heading interval of `steps` steps ago and the
//! predicted one.
//!
//! The per-step bound `eps_turn` of [`super::PoseSlam::predict`] must hold at every step, so
//! over a run the heading interval widens by the sum of the per-step bounds. Where the errors
//! of a run partly cancel, a window bound is much smaller than that sum (on MRCLAM the summed
//! turn error over 256 steps is 0.2-0.4 times the summed per-step bound, README "MRCLAM without
//! a compass").
//!
//! A [`TurnWindow`] `(steps, a, b)` states: over any `steps` consecutive time updates, the
//! true turn minus the commanded turn sums to at most `steps a + b |S|` in magnitude, `S` the
//! sum of the commanded turns. With `H_j` the heading interval after step `j` (it holds the
//! true heading's direction) the true heading after step `k` has its direction in
//! `H_(k - steps) + S ± (steps a + b |S|)`, intersected into the predicted heading by
//! [`HeadingInterval::intersect_direction`]. Sound whenever the window bounds hold (as the
//! per-step bounds, they are the user's statement); rounded outward, including the rounding of
//! the running sum of the commanded turns.

use super::contract::{down, up};
use super::heading::HeadingInterval;
use crate::check::{finite_scalar, nonnegative};
use crate::rounding::gamma;
use crate::{Error, Result};

use std::f64::consts::TAU;

/// Most windows a filter takes.
pub const MAX_TURN_WINDOWS: usize = 16;

/// Longest window, in steps.
pub const MAX_TURN_WINDOW_STEPS: usize = 1 << 16;

/// A window bound on the accumulated turn error (module documentation): over any `steps`
/// consecutive steps, `|sum(true turn - commanded turn)| <= steps * a + b * |sum(commanded
/// turn)|` (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnWindow {
    /// Length of the run, in time updates (`1..=MAX_TURN_WINDOW_STEPS`).
    pub steps: usize,
    /// Constant part of the bound, per step (radians, `>= 0`).
    pub a: f64,
    /// Part of the bound proportional to the run's net commanded turn (`>= 0`).
    pub b: f64,
}

impl TurnWindow {
    fn validate(&self) -> Result<()> {
        if self.steps == 0 || self.steps > MAX_TURN_WINDOW_STEPS {
            return Err(Error::Invalid(format!(
                "turn window steps must be in 1..={MAX_TURN_WINDOW_STEPS}, got {}",
                self.steps
            )));
        }
        for (v, what) in [(self.a, "turn window a"), (self.b, "turn window b")] {
            finite_scalar(v, what)?;
            nonnegative(v, what)?;
        }
        Ok(())
    }

    /// The bound of a run whose summed commanded turn is within `s_abs` (rounded up).
    fn bound(&self, s_abs: f64) -> f64 {
        up(up(self.steps as f64 * self.a) + up(self.b * s_abs))
    }
}

/// One past step: its heading interval (after its update), the running sum of the commanded
/// turns through it, and a bound on that sum's rounding error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnRecord {
    /// The heading interval after the step.
    pub heading: HeadingInterval,
    /// Running (floating-point) sum of the commanded turns through the step.
    pub sum: f64,
    /// Bound on `|sum - exact sum|`.
    pub err: f64,
}

/// The windows of a filter and the heading history they need (the last `max steps` records):
/// O(windows) per step, no allocation after the history is full.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TurnWindows {
    windows: Vec<TurnWindow>,
    /// Ring buffer of the last `cap` records; `next` the slot the next record goes to.
    ring: Vec<TurnRecord>,
    next: usize,
    cap: usize,
    sum: f64,
    err: f64,
    conflicts: usize,
}

impl TurnWindows {
    /// Windows without history (validated: at most [`MAX_TURN_WINDOWS`], each
    /// [`TurnWindow`] in range).
    pub fn new(windows: &[TurnWindow]) -> Result<Self> {
        if windows.len() > MAX_TURN_WINDOWS {
            return Err(Error::Invalid(format!(
                "at most {MAX_TURN_WINDOWS} turn windows, got {}",
                windows.len()
            )));
        }
        for w in windows {
            w.validate()?;
        }
        Ok(TurnWindows {
            windows: windows.to_vec(),
            cap: windows.iter().map(|w| w.steps).max().unwrap_or(0),
            ..Default::default()
        })
    }

    /// The windows.
    pub fn windows(&self) -> &[TurnWindow] {
        &self.windows
    }

    /// Windows whose interval missed the predicted heading (skipped in the reject policy).
    pub fn conflicts(&self) -> usize {
        self.conflicts
    }

    /// Whether no window is set.
    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }

    /// The time update: with `before` (the heading after the previous step) as the newest
    /// record and `turn` added to the running sum, intersect `predicted` with every window
    /// whose run the history covers. A window that misses `predicted` is an error
    /// ([`Error::Empty`]) when `strict`, otherwise skipped and counted. Changes nothing: the
    /// returned [`PendingTurn`] is applied by [`TurnWindows::commit`].
    pub(crate) fn advance(
        &self,
        before: HeadingInterval,
        turn: f64,
        predicted: HeadingInterval,
        strict: bool,
    ) -> Result<(HeadingInterval, PendingTurn)> {
        let record = TurnRecord {
            heading: before,
            sum: self.sum,
            err: self.err,
        };
        let sum = self.sum + turn;
        if !sum.is_finite() {
            return Err(Error::Overflow {
                what: "turn window sum",
            });
        }
        let err = up(self.err + gamma(2) * sum.abs());
        let mut pending = PendingTurn {
            record,
            sum,
            err,
            conflicts: 0,
        };
        let mut h = predicted;
        for w in &self.windows {
            let old = if w.steps == 1 {
                &pending.record
            } else {
                match self.back(w.steps - 1) {
                    Some(r) => r,
                    None => continue,
                }
            };
            let s = sum - old.sum;
            // |s - exact window sum| <= e: both running sums' errors and the subtraction's.
            let e = up(up(err + old.err) + gamma(1) * s.abs());
            let m = up(w.bound(up(s.abs() + e)) + e);
            let lo = down(down(old.heading.lower() + s) - m);
            let hi = up(up(old.heading.upper() + s) + m);
            if !(lo.is_finite() && hi.is_finite()) || hi - lo >= TAU {
                continue;
            }
            match h.intersect_direction(lo, hi) {
                Some(c) => h = c,
                None if strict => {
                    return Err(Error::Empty {
                        measurement: None,
                        step: None,
                    })
                }
                None => pending.conflicts += 1,
            }
        }
        Ok((h, pending))
    }

    /// The state [`TurnWindows::rollback`] returns to (taken before a [`TurnWindows::commit`]).
    /// O(1).
    pub(crate) fn mark(&self) -> TurnMark {
        TurnMark {
            next: self.next,
            len: self.ring.len(),
            slot: self.ring.get(self.next).copied(),
            sum: self.sum,
            err: self.err,
            conflicts: self.conflicts,
        }
    }

    /// Apply a time update computed by [`TurnWindows::advance`]. O(1).
    pub(crate) fn commit(&mut self, p: PendingTurn) {
        if self.cap > 0 {
            self.push(p.record);
        }
        self.sum = p.sum;
        self.err = p.err;
        self.conflicts += p.conflicts;
    }

    /// Undo the one [`TurnWindows::commit`] made since `m` was taken.
    pub(crate) fn rollback(&mut self, m: TurnMark) {
        self.ring.truncate(m.len);
        if let Some(r) = m.slot {
            if m.next < self.ring.len() {
                self.ring[m.next] = r;
            }
        }
        self.next = m.next;
        self.sum = m.sum;
        self.err = m.err;
        self.conflicts = m.conflicts;
    }

    fn push(&mut self, r: TurnRecord) {
        if self.ring.len() < self.cap {
            self.ring.push(r);
            self.next = self.ring.len() % self.cap;
        } else {
            self.ring[self.next] = r;
            self.next = (self.next + 1) % self.cap;
        }
    }

    /// The record `k` steps back (`k = 1`: the newest), if held.
    fn back(&self, k: usize) -> Option<&TurnRecord> {
        let n = self.ring.len();
        if k == 0 || k > n {
            return None;
        }
        let newest = (self.next + self.cap - 1) % self.cap;
        Some(&self.ring[(newest + self.cap - (k - 1)) % self.cap])
    }

    /// The history, oldest first, the running sum and its error bound, the conflict count
    /// (checkpoints).
    pub fn history(&self) -> (Vec<TurnRecord>, f64, f64, usize) {
        let n = self.ring.len();
        let v = (0..n)
            .rev()
            .filter_map(|k| self.back(k + 1).copied())
            .collect();
        (v, self.sum, self.err, self.conflicts)
    }

    /// Windows with a saved history (oldest first; at most the longest window's length).
    pub fn with_history(
        windows: &[TurnWindow],
        history: &[TurnRecord],
        sum: f64,
        err: f64,
        conflicts: usize,
    ) -> Result<Self> {
        let mut t = TurnWindows::new(windows)?;
        if history.len() > t.cap {
            return Err(Error::Invalid(
                "turn window history longer than the longest window".into(),
            ));
        }
        for r in history {
            for v in [r.sum, r.err, r.heading.lower(), r.heading.upper()] {
                finite_scalar(v, "turn window history")?;
            }
            nonnegative(r.err, "turn window history error")?;
            t.push(*r);
        }
        finite_scalar(sum, "turn window sum")?;
        finite_scalar(err, "turn window error")?;
        nonnegative(err, "turn window error")?;
        t.sum = sum;
        t.err = err;
        t.conflicts = conflicts;
        Ok(t)
    }
}

/// A time update computed by [`TurnWindows::advance`], not applied yet.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PendingTurn {
    record: TurnRecord,
    sum: f64,
    err: f64,
    conflicts: usize,
}

/// What [`TurnWindows::rollback`] needs to undo one commit ([`TurnWindows::mark`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TurnMark {
    next: usize,
    len: usize,
    slot: Option<TurnRecord>,
    sum: f64,
    err: f64,
    conflicts: usize,
}
