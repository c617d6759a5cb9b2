//! Replaying a session's history a bounded number of offers at a time, so that a new base system,
//! re-judging every sample under new settings, undoing past a deletion or redoing a long stroke never
//! blocks an interactive caller for the whole O(sum of adds) of a replay.
//!
//! **Identity.** A [`Replay`] runs exactly the calls of a blocking replay, in the same order, on a
//! fresh session of its own (`begin_stroke`, one `offer` (or `offer_repair`) per pair, `end_stroke` per stroke; deletions
//! and clears whole), so the session [`Session::finish_replay`] installs equals the blocking result
//! bit for bit, however the work was split (tested in `src/session/tests.rs`). The session being
//! replayed is not touched until then; a replay started before the session changed is refused.

use super::{Applied, Operation, PenStroke, Session};
use crate::dynamics::BaseDynamics;
use crate::error::Result;
use crate::model::ModelSettings;

/// What identifies the state a replay was started from: the model revision and the history depths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    revision: u64,
    history: usize,
    redo: usize,
}

/// A history being replayed onto a fresh session (see the module docs).
#[derive(Debug, Clone)]
pub struct Replay {
    fresh: Session,
    /// The operations to replay, oldest first, their strokes' pen samples, and the finished session's
    /// redo stack.
    ops: Vec<Operation>,
    strokes: Vec<PenStroke>,
    redo: Vec<(Operation, PenStroke)>,
    next_op: usize,
    next_pair: usize,
    /// `(gp_len_before, points_before, pruned)` of the stroke being replayed.
    stroke: Option<(usize, usize, bool)>,
    stamp: Stamp,
    done: usize,
    total: usize,
}

/// How [`Session::begin_undo`] went.
#[derive(Debug, Clone)]
pub enum UndoStart {
    /// Nothing to undo.
    Nothing,
    /// The last operation was a stroke the GP could drop exactly: undone already.
    Done,
    /// The undo needs a replay of everything before the last operation: step it, then
    /// [`Session::finish_replay`].
    Replay(Box<Replay>),
}

/// Work units of replaying `op` (see [`Replay::progress`]): one per offered pair, at least one.
fn work_units(op: &Operation) -> usize {
    op.pairs().map_or(1, |p| p.len().max(1))
}

impl Replay {
    fn new(
        from: &Session,
        base: BaseDynamics,
        settings: ModelSettings,
        (ops, strokes): (Vec<Operation>, Vec<PenStroke>),
        redo: Vec<(Operation, PenStroke)>,
    ) -> Result<Self> {
        let fresh = Session::new(base, settings, *from.demo.params())?;
        Ok(Self::starting(fresh, from, ops, strokes, redo))
    }

    /// A replay of `ops` onto `fresh`, stamped with `from` (the session it will replace).
    fn starting(
        fresh: Session,
        from: &Session,
        ops: Vec<Operation>,
        strokes: Vec<PenStroke>,
        redo: Vec<(Operation, PenStroke)>,
    ) -> Self {
        let total = ops.iter().map(work_units).sum();
        Self {
            fresh,
            ops,
            strokes,
            redo,
            next_op: 0,
            next_pair: 0,
            stroke: None,
            stamp: from.stamp(),
            done: 0,
            total,
        }
    }

    /// Replays `op` (with its pen samples `pen`) on top of a copy of `from`, leaving `redo` as the
    /// finished session's redo stack: the stepped form of a redo. O(M^2) to copy the model.
    fn on_top(from: &Session, op: Operation, pen: PenStroke, redo: Vec<(Operation, PenStroke)>) -> Self {
        let mut strokes = from.strokes.clone();
        if op.pairs().is_some() {
            strokes.push(pen);
        }
        let mut fresh = from.clone();
        fresh.redo.clear();
        Self::starting(fresh, from, vec![op], strokes, redo)
    }

    /// Work units done and in all (one per offered pair, per empty stroke, per deletion or clear).
    pub fn progress(&self) -> (usize, usize) {
        (self.done, self.total)
    }

    /// True when every operation is replayed.
    pub fn is_complete(&self) -> bool {
        self.next_op == self.ops.len()
    }

    /// Replays up to `units` more work units (at least one); true when complete. One unit is an
    /// offer (O(M), plus O(M^2) if the pair is selected), a deletion (O(M^2 P)) or a clear. Errors:
    /// those of the operations; the replay is then useless and the session it came from unchanged.
    pub fn step(&mut self, units: usize) -> Result<bool> {
        let mut spent = 0;
        while !self.is_complete() && spent < units.max(1) {
            let op = &self.ops[self.next_op];
            let Some(pairs) = op.pairs() else {
                let applied = self.fresh.replay_one(op)?;
                self.fresh.history.push((op.clone(), applied));
                self.next_op += 1;
                (spent, self.done) = (spent + 1, self.done + 1);
                continue;
            };
            let (gp_len_before, points_before, pruned) = match self.stroke {
                Some(s) => s,
                None => {
                    op.begin_in(&mut self.fresh.model);
                    (self.fresh.model.len(), self.fresh.points.len(), false)
                }
            };
            if let Some(pair) = pairs.get(self.next_pair) {
                let decision = self.fresh.offer_recorded(pair, op.is_repair())?;
                let pruned_now = decision.is_some_and(|d| d.pruned.is_some());
                self.stroke = Some((gp_len_before, points_before, pruned || pruned_now));
                self.next_pair += 1;
                (spent, self.done) = (spent + 1, self.done + 1);
                continue;
            }
            self.fresh.model.end_stroke();
            let applied = Applied { gp_len_before, points_before, truncatable: !pruned };
            self.fresh.history.push((op.clone(), applied));
            if pairs.is_empty() {
                (spent, self.done) = (spent + 1, self.done + 1);
            }
            (self.stroke, self.next_op, self.next_pair) = (None, self.next_op + 1, 0);
        }
        Ok(self.is_complete())
    }

    fn into_session(mut self) -> Result<Session> {
        while !self.step(usize::MAX)? {}
        self.fresh.strokes = self.strokes;
        self.fresh.redo = self.redo;
        Ok(self.fresh)
    }
}

impl Session {
    fn stamp(&self) -> Stamp {
        Stamp { revision: self.model.revision(), history: self.history.len(), redo: self.redo.len() }
    }

    /// The history's operations and its strokes' pen samples (what a replay starts from).
    fn history_ops(&self) -> (Vec<Operation>, Vec<PenStroke>) {
        (self.history.iter().map(|(op, _)| op.clone()).collect(), self.strokes.clone())
    }

    /// Starts re-deriving every target over a new original system (the stepped form of
    /// [`Session::set_base`]). Ends the active stroke. O(history) to copy it.
    pub fn begin_set_base(&mut self, base: BaseDynamics) -> Result<Replay> {
        self.end_stroke();
        Replay::new(self, base, *self.model.settings(), self.history_ops(), self.redo.clone())
    }

    /// Starts judging the whole history again under `settings` (the stepped form of
    /// [`Session::set_settings`] with `reselect`). Ends the active stroke.
    pub fn begin_rejudge(&mut self, settings: ModelSettings) -> Result<Replay> {
        self.end_stroke();
        let settings = settings.check()?;
        Replay::new(self, self.model.base().clone(), settings, self.history_ops(), self.redo.clone())
    }

    /// Undoes the last operation at once if that is exact and cheap (a stroke the GP can drop),
    /// otherwise starts the replay of everything before it (the stepped form of [`Session::undo`]).
    pub fn begin_undo(&mut self) -> Result<UndoStart> {
        self.begin_undo_keeping(true)
    }

    /// [`Session::begin_undo`]; the undone operation goes onto the redo stack only if `redoable`.
    pub(super) fn begin_undo_keeping(&mut self, redoable: bool) -> Result<UndoStart> {
        self.end_stroke();
        let Some((_, applied)) = self.history.last() else { return Ok(UndoStart::Nothing) };
        if applied.truncatable {
            self.undo()?;
            if !redoable {
                self.redo.pop();
            }
            return Ok(UndoStart::Done);
        }
        let (mut ops, mut strokes) = self.history_ops();
        let mut redo = self.redo.clone();
        if let Some(op) = ops.pop() {
            let pen =
                if op.pairs().is_some() { strokes.pop().unwrap_or_default() } else { PenStroke::default() };
            if redoable {
                redo.push((op, pen));
            }
        }
        let (base, settings) = (self.model.base().clone(), *self.model.settings());
        let replay = Replay::new(self, base, settings, (ops, strokes), redo)?;
        Ok(UndoStart::Replay(Box::new(replay)))
    }

    /// Starts redoing the last undone operation (the stepped form of [`Session::redo`]): `None` if
    /// there is none. Ends the active stroke. The redo stack is untouched until
    /// [`Session::finish_replay`] installs the result, which equals [`Session::redo`]'s bit for bit.
    /// O(M^2) to start; the replay costs the operation's offers.
    pub fn begin_redo(&mut self) -> Option<Replay> {
        self.end_stroke();
        let mut redo = self.redo.clone();
        let (op, pen) = redo.pop()?;
        Some(Replay::on_top(self, op, pen, redo))
    }

    /// Installs a replay started from this session (finishing its remaining work first). Returns
    /// `Ok(false)` and changes nothing if the session changed since the replay started. Errors: those
    /// of the remaining operations (nothing changes).
    pub fn finish_replay(&mut self, replay: Replay) -> Result<bool> {
        if replay.stamp != self.stamp() {
            return Ok(false);
        }
        *self = replay.into_session()?;
        Ok(true)
    }

    /// Rebuilds the model over `base` from the history (targets depend on the base) in one go.
    /// O(sum of adds). On error the session is unchanged.
    pub(super) fn replay_all(&mut self, base: BaseDynamics) -> Result<()> {
        let replay = Replay::new(self, base, *self.model.settings(), self.history_ops(), self.redo.clone())?;
        *self = replay.into_session()?;
        Ok(())
    }
}
