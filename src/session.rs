//! The front the app (or a script) drives: strokes in, decisions out, undo/redo, save/load.
//!
//! A session is a base model plus a history of operations (strokes, point deletions, clears). The
//! model is always the result of replaying the history on a fresh model: selection is deterministic,
//! so a replay reproduces every decision. Every stroke ends with [`GpMds::end_stroke`] (canonical GP
//! weights), live and in a replay alike, so between operations a replay reproduces the model bit for bit.
//! Undoing the last stroke truncates the GP (exact, O(M^2)); anything else (an undo past a prune or a
//! deletion, a new base system) replays.

use serde::{Deserialize, Serialize};

use crate::demonstration::{CheckedDemoParams, DemoParams, StrokeBuilder, TrainingPair};
use crate::dynamics::BaseDynamics;
use crate::error::{Error, Result};
use crate::io::{check_header, parse_json};
use crate::model::{GpMds, GpParamsJob, ModelSettings};
use crate::selection::Decision;

mod pen;
mod replay;
pub use pen::{Offered, PenSample, PenStroke, StrokeEnd};
pub use replay::{Replay, UndoStart};

/// Format tag of session files.
pub const SESSION_FORMAT: &str = "gpmds-session";
/// Session-file version this build writes and reads.
pub const SESSION_VERSION: u32 = 1;

/// One edit of the training data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Operation {
    /// A demonstrated stroke: its training pairs in order.
    Stroke(Vec<TrainingPair>),
    /// A recorded demonstration (fed from a loaded file): its training pairs in order and its
    /// reference speed `v` (the median `|xdot|` of the pairs, finite and > 0). Its samples slower
    /// than `stroke_rest_ratio v` are at rest ([`GpMds::set_stroke_speed`]), as `gpmds-eval` offers
    /// LASA's demonstrations; a drawn stroke, whose speed is not known ahead, has no such reference.
    Demonstration {
        /// Training pairs in order.
        pairs: Vec<TrainingPair>,
        /// The reference speed `v`.
        reference_speed: f64,
    },
    /// A repair pass over a demonstration offered before: its training pairs in order, each through
    /// [`GpMds::offer_repair`] (a row only where the base followed the pair and the reshaped flow no
    /// longer does), with the demonstration's reference speed if it had one.
    Repair {
        /// Training pairs in order.
        pairs: Vec<TrainingPair>,
        /// The reference speed `v` (finite and > 0), as in [`Operation::Demonstration`].
        reference_speed: Option<f64>,
    },
    /// Removal of the GP training point with this index.
    DeletePoint(usize),
    /// Removal of everything before it.
    Clear,
}

impl Operation {
    /// The training pairs of a stroke or a demonstration; `None` for other operations.
    pub fn pairs(&self) -> Option<&[TrainingPair]> {
        match self {
            Self::Stroke(pairs) | Self::Demonstration { pairs, .. } | Self::Repair { pairs, .. } => {
                Some(pairs)
            }
            Self::DeletePoint(_) | Self::Clear => None,
        }
    }

    /// True for a [`Operation::Repair`].
    pub fn is_repair(&self) -> bool {
        matches!(self, Self::Repair { .. })
    }

    /// The reference speed of a demonstration or a repair, if it has one.
    fn reference_speed(&self) -> Option<f64> {
        match self {
            Self::Demonstration { reference_speed, .. } => Some(*reference_speed),
            Self::Repair { reference_speed, .. } => *reference_speed,
            _ => None,
        }
    }

    /// Starts this stroke's or demonstration's stroke in `model` (with the demonstration's reference).
    fn begin_in(&self, model: &mut GpMds) {
        model.begin_stroke();
        if let Some(v) = self.reference_speed() {
            model.set_stroke_speed(v);
        }
    }
}

/// Errors unless `v` is a usable reference speed (finite and > 0). O(1).
fn check_reference_speed(v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::OutOfRange { what: "demonstration reference speed", value: v, allowed: "finite and > 0" })
    }
}

/// Every offered sample, for display: where, what was demonstrated, and the decision.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRecord {
    /// Position.
    pub x: Vec<f64>,
    /// Demonstrated velocity.
    pub xdot: Vec<f64>,
    /// Selection outcome.
    pub decision: Decision,
    /// Current row in the GP training set, if it is (still) in it.
    pub gp_index: Option<usize>,
}

/// Counts for a status line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    /// Samples offered.
    pub collected: usize,
    /// Samples currently in the GP.
    pub selected: usize,
    /// Samples rejected by the criterion, the guards or the outlier test.
    pub rejected: usize,
}

/// Where the history after the last clear starts: the first shown stroke and point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SinceClear {
    /// Index into [`Session::strokes`].
    pub strokes: usize,
    /// Index into [`Session::points`].
    pub points: usize,
}

#[derive(Debug, Clone)]
struct ActiveStroke {
    builder: StrokeBuilder,
    pairs: Vec<TrainingPair>,
    pen: PenStroke,
    gp_len_before: usize,
    points_before: usize,
    pruned: bool,
    /// [`Session::active_stroke_number`].
    serial: u64,
    /// Set for a demonstration ([`Session::begin_demonstration`]) or a repair with a reference.
    reference_speed: Option<f64>,
    /// A repair pass ([`Session::begin_repair`]): pairs go through [`GpMds::offer_repair`].
    repair: bool,
}

/// Bookkeeping for an applied stroke, so that undoing it can truncate instead of replaying.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Applied {
    gp_len_before: usize,
    points_before: usize,
    truncatable: bool,
}

/// On-disk form of a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionFile {
    /// Always [`SESSION_FORMAT`].
    pub format: String,
    /// Always [`SESSION_VERSION`].
    pub version: u32,
    /// Original dynamics.
    pub base: BaseDynamics,
    /// Model settings.
    pub settings: ModelSettings,
    /// Stroke processing.
    pub demo: DemoParams,
    /// History, oldest first.
    pub operations: Vec<Operation>,
}

/// See the module docs.
#[derive(Debug, Clone)]
pub struct Session {
    model: GpMds,
    demo: CheckedDemoParams,
    history: Vec<(Operation, Applied)>,
    /// The raw pen samples of each stroke in `history`, in order (one per [`Operation::Stroke`]).
    strokes: Vec<PenStroke>,
    /// Undone operations, the last undone last; the pen samples are empty for non-strokes.
    redo: Vec<(Operation, PenStroke)>,
    points: Vec<PointRecord>,
    active: Option<ActiveStroke>,
    /// Strokes begun so far (numbers the active one).
    strokes_begun: u64,
}

impl Session {
    /// An empty session.
    pub fn new(base: BaseDynamics, settings: ModelSettings, demo: DemoParams) -> Result<Self> {
        Ok(Self {
            model: GpMds::new(base, settings)?,
            demo: demo.check()?,
            history: Vec::new(),
            strokes: Vec::new(),
            redo: Vec::new(),
            points: Vec::new(),
            active: None,
            strokes_begun: 0,
        })
    }

    /// The current model.
    pub fn model(&self) -> &GpMds {
        &self.model
    }

    /// Every offered sample, oldest first.
    pub fn points(&self) -> &[PointRecord] {
        &self.points
    }

    /// Stroke processing parameters.
    pub fn demo_params(&self) -> &DemoParams {
        self.demo.params()
    }

    /// Collected / selected / rejected.
    pub fn counts(&self) -> Counts {
        let selected = self.points.iter().filter(|p| p.gp_index.is_some()).count();
        let rejected = self.points.iter().filter(|p| !p.decision.accepted).count();
        Counts { collected: self.points.len(), selected, rejected }
    }

    /// True while a stroke is being drawn.
    pub fn stroke_active(&self) -> bool {
        self.active.is_some()
    }

    /// The raw pen samples of every stroke in the history, oldest first.
    pub fn strokes(&self) -> &[PenStroke] {
        &self.strokes
    }

    /// The raw pen samples of the stroke being drawn, if any.
    pub fn active_stroke(&self) -> Option<&PenStroke> {
        self.active.as_ref().map(|a| &a.pen)
    }

    /// Where the history after the last clear starts (what a canvas shows). O(history).
    pub fn since_clear(&self) -> SinceClear {
        let Some(i) = self.history.iter().rposition(|(op, _)| *op == Operation::Clear) else {
            return SinceClear::default();
        };
        let strokes = self.history[..i].iter().filter(|(op, _)| op.pairs().is_some()).count();
        SinceClear { strokes, points: self.history[i].1.points_before }
    }

    /// Number of operations that can be undone / redone.
    pub fn history_depth(&self) -> (usize, usize) {
        (self.history.len(), self.redo.len())
    }

    /// Starts a stroke (ending any active one).
    pub fn begin_stroke(&mut self) -> Result<()> {
        self.end_stroke();
        self.model.begin_stroke();
        self.active = Some(ActiveStroke {
            builder: StrokeBuilder::new(self.model.modulation().dim(), &self.demo)?,
            pairs: Vec::new(),
            pen: PenStroke::default(),
            gp_len_before: self.model.len(),
            points_before: self.points.len(),
            pruned: false,
            serial: self.strokes_begun,
            reference_speed: None,
            repair: false,
        });
        self.strokes_begun += 1;
        Ok(())
    }

    /// Starts a recorded demonstration (ending any active stroke): like [`Session::begin_stroke`], with
    /// the demonstration's reference speed `v` ([`crate::demonstration::median_speed`] of its pairs)
    /// for the rest rule; it is recorded as an [`Operation::Demonstration`]. Errors: `v` not finite
    /// and > 0 (nothing changes).
    pub fn begin_demonstration(&mut self, reference_speed: f64) -> Result<()> {
        self.begin_recorded(Some(reference_speed), false)
    }

    /// Starts a repair pass over a demonstration offered before (ending any active stroke): the pairs
    /// pushed next ([`Session::push_pairs`]) go through [`GpMds::offer_repair`], and a pair it does
    /// not judge leaves no point record; the stroke is recorded as an [`Operation::Repair`] with
    /// `reference_speed` (the demonstration's, if it had one) for the rest rule. Errors: a reference
    /// speed not finite and > 0 (nothing changes).
    pub fn begin_repair(&mut self, reference_speed: Option<f64>) -> Result<()> {
        self.begin_recorded(reference_speed, true)
    }

    /// [`Session::begin_stroke`] with a reference speed for the rest rule and, if `repair`, as a repair
    /// pass. Errors: a reference speed not finite and > 0 (nothing changes).
    fn begin_recorded(&mut self, reference_speed: Option<f64>, repair: bool) -> Result<()> {
        if let Some(v) = reference_speed {
            check_reference_speed(v)?;
        }
        self.begin_stroke()?;
        if let Some(v) = reference_speed {
            self.model.set_stroke_speed(v);
        }
        if let Some(active) = self.active.as_mut() {
            (active.reference_speed, active.repair) = (reference_speed, repair);
        }
        Ok(())
    }

    /// The number of the active stroke (strokes are numbered as they begin), if one is active: lets a
    /// caller that streams pairs ([`Session::push_pairs`]) tell its own stroke from someone else's.
    pub fn active_stroke_number(&self) -> Option<u64> {
        self.active.as_ref().map(|a| a.serial)
    }

    /// Offers training pairs (e.g. a chunk of a demonstration from a file) in the active stroke,
    /// starting one if none is active; they are recorded with it when it ends. Pairs of the wrong
    /// dimension or with a non-finite value are an error and change nothing. O(pairs) offers.
    pub fn push_pairs(&mut self, pairs: Vec<TrainingPair>) -> Result<Offered> {
        let dim = self.model.modulation().dim();
        for p in &pairs {
            p.check_dim(dim, "training pair")?;
            crate::error::ensure_finite("training pair", &p.x)?;
            crate::error::ensure_finite("training pair", &p.xdot)?;
        }
        if self.active.is_none() {
            self.begin_stroke()?;
        }
        self.offer_pairs(pairs)
    }

    /// Feeds one pen sample (time in seconds, position); the stroke keeps it. New training pairs are
    /// offered to the model at once; returns what they did. A bad sample (NaN, time going backwards,
    /// wrong length) is an error and changes nothing. Without an active stroke, one starts.
    pub fn push_sample(&mut self, t: f64, x: &[f64]) -> Result<Offered> {
        if self.active.is_none() {
            self.begin_stroke()?;
        }
        let Some(active) = self.active.as_mut() else { return Ok(Offered::default()) };
        let mut new_pairs = Vec::new();
        active.builder.push(t, x, &mut new_pairs)?;
        active.pen.samples.push(PenSample { t, x: x.to_vec() });
        self.offer_pairs(new_pairs)
    }

    fn offer_pairs(&mut self, pairs: Vec<TrainingPair>) -> Result<Offered> {
        let mut done = Offered::default();
        let repair = self.active.as_ref().is_some_and(|a| a.repair);
        for pair in pairs {
            let decision = self.offer_recorded(&pair, repair)?;
            if let Some(active) = self.active.as_mut() {
                active.pruned |= decision.is_some_and(|d| d.pruned.is_some());
                active.pairs.push(pair);
            }
            if let Some(d) = decision {
                done = done.plus(Offered { offered: 1, accepted: usize::from(d.accepted) });
            }
        }
        Ok(done)
    }

    /// Offers `pair` to the model, as a repair if `repair` ([`GpMds::offer_repair`]), and records the
    /// point when it was judged; the decision, `None` for a repair not judged. Live strokes and
    /// replays offer through here alike.
    fn offer_recorded(&mut self, pair: &TrainingPair, repair: bool) -> Result<Option<Decision>> {
        let decision = match repair {
            true => self.model.offer_repair(&pair.x, &pair.xdot)?,
            false => Some(self.model.offer(&pair.x, &pair.xdot)?),
        };
        if let Some(d) = decision {
            self.record(pair, d);
        }
        Ok(decision)
    }

    fn record(&mut self, pair: &TrainingPair, decision: Decision) {
        if let Some(removed) = decision.pruned {
            self.forget_gp_index(removed);
        }
        let gp_index = decision.accepted.then(|| self.model.len() - 1 - usize::from(decision.funnel));
        self.points.push(PointRecord { x: pair.x.clone(), xdot: pair.xdot.clone(), decision, gp_index });
    }

    fn forget_gp_index(&mut self, removed: usize) {
        for p in &mut self.points {
            p.gp_index = match p.gp_index {
                Some(i) if i == removed => None,
                Some(i) if i > removed => Some(i - 1),
                other => other,
            };
        }
    }

    /// Ends the active stroke (flushing its last samples) and records it, with its pen samples, in the
    /// history. A stroke that produced no pairs leaves no history entry. No active stroke: no change.
    pub fn end_stroke(&mut self) -> StrokeEnd {
        let Some(active) = self.active.as_ref() else { return StrokeEnd::default() };
        let mut tail = Vec::new();
        active.builder.clone().finish(&mut tail);
        let (gp_len_before, points_before) = (active.gp_len_before, active.points_before);
        // The builder validated every sample, so offering its pairs cannot fail.
        let flushed = self.offer_pairs(tail).unwrap_or_default();
        self.model.end_stroke();
        let Some(active) = self.active.take() else { return StrokeEnd { flushed, recorded: false } };
        let recorded = !active.pairs.is_empty();
        if recorded {
            let applied = Applied { gp_len_before, points_before, truncatable: !active.pruned };
            let op = match (active.repair, active.reference_speed) {
                (true, reference_speed) => Operation::Repair { pairs: active.pairs, reference_speed },
                (false, Some(reference_speed)) => {
                    Operation::Demonstration { pairs: active.pairs, reference_speed }
                }
                (false, None) => Operation::Stroke(active.pairs),
            };
            self.push_entry(op, applied, active.pen);
            self.redo.clear();
        }
        StrokeEnd { flushed, recorded }
    }

    /// Ends the active stroke and takes it back (a gesture that turned out not to be a stroke): at
    /// once if the GP can drop it exactly, else by the replay returned. It is not redoable.
    pub fn cancel_stroke(&mut self) -> Result<UndoStart> {
        if !self.end_stroke().recorded {
            return Ok(UndoStart::Nothing);
        }
        self.begin_undo_keeping(false)
    }

    /// Offers a whole demonstration (e.g. from a file) as one stroke (with no pen samples); returns
    /// the number of points added.
    pub fn add_pairs(&mut self, pairs: Vec<TrainingPair>) -> Result<usize> {
        self.end_stroke();
        self.apply(Operation::Stroke(pairs))
    }

    /// Appends a history entry (with the stroke's pen samples if it is a stroke).
    fn push_entry(&mut self, op: Operation, applied: Applied, pen: PenStroke) {
        if op.pairs().is_some() {
            self.strokes.push(pen);
        }
        self.history.push((op, applied));
    }

    /// Removes the last history entry, with its pen samples (empty for non-strokes).
    fn pop_entry(&mut self) -> Option<(Operation, Applied, PenStroke)> {
        let (op, applied) = self.history.pop()?;
        let pen =
            if op.pairs().is_some() { self.strokes.pop().unwrap_or_default() } else { PenStroke::default() };
        Some((op, applied, pen))
    }

    /// Deletes GP training point `gp_index` (undoable).
    pub fn delete_point(&mut self, gp_index: usize) -> Result<()> {
        self.end_stroke();
        if gp_index >= self.model.len() {
            return Err(Error::IndexOutOfBounds { index: gp_index, len: self.model.len() });
        }
        self.apply(Operation::DeletePoint(gp_index)).map(|_| ())
    }

    /// Removes all training data (undoable).
    pub fn clear(&mut self) -> Result<()> {
        self.end_stroke();
        self.apply(Operation::Clear).map(|_| ())
    }

    /// Applies an operation as a new history entry (clears the redo stack).
    fn apply(&mut self, op: Operation) -> Result<usize> {
        let applied = self.replay_one(&op)?;
        self.push_entry(op, applied, PenStroke::default());
        self.redo.clear();
        Ok(self.points.len() - applied.points_before)
    }

    fn replay_one(&mut self, op: &Operation) -> Result<Applied> {
        let gp_len_before = self.model.len();
        let points_before = self.points.len();
        match op {
            Operation::Stroke(pairs)
            | Operation::Demonstration { pairs, .. }
            | Operation::Repair { pairs, .. } => {
                if let Some(v) = op.reference_speed() {
                    check_reference_speed(v)?;
                }
                op.begin_in(&mut self.model);
                let mut pruned = false;
                for pair in pairs {
                    let decision = self.offer_recorded(pair, op.is_repair())?;
                    pruned |= decision.is_some_and(|d| d.pruned.is_some());
                }
                self.model.end_stroke();
                Ok(Applied { gp_len_before, points_before, truncatable: !pruned })
            }
            Operation::DeletePoint(i) => {
                self.model.remove_point(*i)?;
                self.forget_gp_index(*i);
                Ok(Applied { gp_len_before, points_before, truncatable: false })
            }
            Operation::Clear => {
                self.model.clear();
                for p in &mut self.points {
                    p.gp_index = None;
                }
                Ok(Applied { gp_len_before, points_before, truncatable: false })
            }
        }
    }

    /// Undoes the last operation; false if there is none.
    pub fn undo(&mut self) -> Result<bool> {
        self.end_stroke();
        let Some((op, applied, pen)) = self.pop_entry() else { return Ok(false) };
        if applied.truncatable {
            self.model.truncate(applied.gp_len_before);
            self.points.truncate(applied.points_before);
        } else {
            self.replay_all(self.model.base().clone())?;
        }
        self.redo.push((op, pen));
        Ok(true)
    }

    /// Redoes the last undone operation; false if there is none.
    pub fn redo(&mut self) -> Result<bool> {
        self.end_stroke();
        let Some((op, pen)) = self.redo.pop() else { return Ok(false) };
        let applied = self.replay_one(&op)?;
        self.push_entry(op, applied, pen);
        Ok(true)
    }

    /// Switches the original dynamics and re-derives every target by replaying the history.
    pub fn set_base(&mut self, base: BaseDynamics) -> Result<()> {
        self.end_stroke();
        self.replay_all(base)
    }

    /// New model settings. GP hyperparameters refactor; selection and guards apply to future samples
    /// unless `reselect` is true, in which case the whole history is judged again by replay.
    pub fn set_settings(&mut self, settings: ModelSettings, reselect: bool) -> Result<()> {
        self.end_stroke();
        if reselect {
            let replay = self.begin_rejudge(settings)?;
            self.finish_replay(replay).map(|_| ())
        } else {
            self.model.set_settings(settings)
        }
    }

    /// Applies a GP hyperparameter change prepared with [`GpMds::begin_gp_params`] on this session's
    /// model (the non-blocking form of [`Session::set_settings`] for the GP part). `Ok(false)`, and no
    /// change, if the model changed since the job started. O(the job's remaining work).
    pub fn finish_gp_params(&mut self, job: GpParamsJob) -> Result<bool> {
        self.model.finish_gp_params(job)
    }

    /// New stroke-processing parameters (apply to the next strokes).
    pub fn set_demo_params(&mut self, demo: DemoParams) -> Result<()> {
        self.demo = demo.check()?;
        Ok(())
    }

    /// The session as a file.
    pub fn to_file(&self) -> SessionFile {
        SessionFile {
            format: SESSION_FORMAT.to_owned(),
            version: SESSION_VERSION,
            base: self.model.base().clone(),
            settings: *self.model.settings(),
            demo: *self.demo.params(),
            operations: self.history.iter().map(|(op, _)| op.clone()).collect(),
        }
    }

    /// Compact JSON of [`Session::to_file`].
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.to_file()).unwrap_or_default()
    }

    /// Validates and replays a session file. O(replay).
    pub fn from_file(file: SessionFile) -> Result<Self> {
        check_header(&file.format, SESSION_FORMAT, file.version, SESSION_VERSION)?;
        let mut session = Session::new(file.base, file.settings, file.demo)?;
        for (i, op) in file.operations.into_iter().enumerate() {
            let applied =
                session.replay_one(&op).map_err(|e| Error::Format(format!("operation {i}: {e}")))?;
            let pen = match op.pairs() {
                Some(pairs) => PenStroke {
                    samples: pairs.iter().map(|p| PenSample { t: 0.0, x: p.x.clone() }).collect(),
                },
                None => PenStroke::default(),
            };
            session.push_entry(op, applied, pen);
        }
        Ok(session)
    }

    /// Parses JSON written by [`Session::to_json`]. A bad file is an error; nothing else changes.
    pub fn from_json(text: &str) -> Result<Self> {
        Self::from_file(parse_json(text)?)
    }
}

#[cfg(test)]
mod tests;
