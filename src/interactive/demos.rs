//! Loaded demonstrations (a LASA `.mat` shape or a `demo,t,x,y` CSV): mapped into the canvas world,
//! streamed into a [`Session`] a few pairs per frame, and scored against the model.
//!
//! Units: a file's coordinates `x_data` map to the world as `x_world = x_data / s` (velocities alike),
//! the data's target (the origin, for LASA) landing on the world origin. `s` is chosen so the shape
//! fits the default view (about `[-2, 2] x [-1.5, 1.5]`): `s = max(max|x| / 1.8, max|y| / 1.3)`.

use glam::DVec2;
use thiserror::Error;

use crate::clock;
use crate::demo_csv::{CsvDemos, CsvError, parse_csv_bytes};
use crate::demonstration::{TrainingPair, median_speed};
use crate::dynamics::Dynamics;
use crate::lasa::{LasaError, parse_lasa};
use crate::recorded::Demonstration2;
use crate::session::Session;

pub use super::demo_metrics::{DemoMetrics, MetricsJob, demo_metrics};

/// CPU per frame the feeder may spend offering pairs (a selected pair with its funnel rows costs a few
/// milliseconds at M = 1000 in the browser).
pub const FEED_BUDGET_MS: f64 = 8.0;
/// First bytes of every MATLAB level-5 MAT-file.
const MAT_MAGIC: &[u8] = b"MATLAB 5.0 MAT-file";
/// Half-extent of the world box a loaded shape is scaled into.
const FIT_HALF: [f64; 2] = [1.8, 1.3];

/// Why a file could not be loaded as demonstrations.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum DemosError {
    /// A MAT-file that is not a LASA shape.
    #[error("{name}: {source}")]
    Lasa {
        /// File name.
        name: String,
        /// The parser's reason.
        source: LasaError,
    },
    /// A text file that is not a `demo,t,x,y` recording.
    #[error("{name}: {source}")]
    Csv {
        /// File name.
        name: String,
        /// The parser's reason.
        source: CsvError,
    },
    /// A 3-D recording (the canvas is planar).
    #[error("{name}: 3-D recordings (demo,t,x,y,z) cannot be shown on the planar canvas")]
    Spatial {
        /// File name.
        name: String,
    },
    /// Every position is at the target, so no scale fits.
    #[error("{name}: every position is at the target; nothing to show")]
    Degenerate {
        /// File name.
        name: String,
    },
}

/// Demonstrations in world units, with the data-units scale to map back. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedDemos {
    name: String,
    world: Vec<Demonstration2>,
    scale: f64,
}

impl LoadedDemos {
    /// Parses `bytes` (a MAT v5 file if it starts with the MAT header, else CSV text) and scales the
    /// demonstrations into the world. Errors: [`DemosError`]; nothing is kept on error. O(file size).
    pub fn from_bytes(name: &str, bytes: &[u8]) -> Result<Self, DemosError> {
        let demos = if bytes.starts_with(MAT_MAGIC) {
            parse_lasa(name, bytes).map_err(|source| DemosError::Lasa { name: name.into(), source })?.demos
        } else {
            match parse_csv_bytes(bytes) {
                Ok(CsvDemos::Planar(d)) => d,
                Ok(CsvDemos::Spatial(_)) => return Err(DemosError::Spatial { name: name.into() }),
                Err(source) => return Err(DemosError::Csv { name: name.into(), source }),
            }
        };
        Self::from_data(name, demos)
    }

    /// Scales demonstrations given in data units (target at the origin). Errors:
    /// [`DemosError::Degenerate`] if every position is at the origin. O(samples).
    pub fn from_data(name: &str, demos: Vec<Demonstration2>) -> Result<Self, DemosError> {
        let mut reach = [0.0f64; 2];
        for p in demos.iter().flat_map(|d| &d.pos) {
            reach = [reach[0].max(p[0].abs()), reach[1].max(p[1].abs())];
        }
        let scale = (reach[0] / FIT_HALF[0]).max(reach[1] / FIT_HALF[1]);
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(DemosError::Degenerate { name: name.into() });
        }
        let shrink = |v: &[f64; 2]| [v[0] / scale, v[1] / scale];
        let world = demos
            .into_iter()
            .map(|d| Demonstration2 {
                t: d.t,
                pos: d.pos.iter().map(shrink).collect(),
                vel: d.vel.iter().map(shrink).collect(),
                acc: d.acc.map(|a| a.iter().map(shrink).collect()),
            })
            .collect();
        Ok(Self { name: name.into(), world, scale })
    }

    /// The file name it was loaded from.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The demonstrations in world units.
    pub fn demos(&self) -> &[Demonstration2] {
        &self.world
    }

    /// Data units per world unit `s`.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// World point back in data units, `x_data = s x_world`. O(1).
    pub fn to_data(&self, w: [f64; 2]) -> [f64; 2] {
        (DVec2::from(w) * self.scale).to_array()
    }

    /// Total number of samples.
    pub fn sample_count(&self) -> usize {
        self.world.iter().map(Demonstration2::len).sum()
    }

    /// Every `subsample`-th `(x, xdot)` of each demonstration (world units), one list per
    /// demonstration; `subsample = 0` counts as 1. O(samples / subsample).
    pub fn training_pairs(&self, subsample: usize) -> Vec<Vec<TrainingPair>> {
        self.world.iter().map(|d| d.training_pairs(subsample)).collect()
    }

    /// World bounding box `(min, max)` of every sample, for fitting the view. O(samples).
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in self.world.iter().flat_map(|d| &d.pos) {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        (lo, hi)
    }
}

/// In the repair pass, how many pairs [`Feeder::step`] may offer per pair it is allowed.
pub const UNJUDGED_PER_JUDGED: usize = 16;

/// How far a [`Feeder`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeedProgress {
    /// Pairs offered so far.
    pub offered: usize,
    /// Pairs in total.
    pub total: usize,
    /// Everything has been offered.
    pub done: bool,
    /// The feeder is in its repair pass.
    pub repairing: bool,
}

/// Streams loaded demonstrations into a session, a few pairs per frame, so the user sees each point
/// accepted or rejected. Each demonstration enters as one stroke with its median speed as the rest
/// rule's reference ([`Session::begin_demonstration`]), as `gpmds-eval` offers it (the funnel's rules
/// tell strokes apart), and is undone as a whole. With the repair pass on, every demonstration is then
/// offered once more as a repair ([`Session::begin_repair`], [`crate::model::GpMds::offer_repair`]),
/// again one stroke each, as `gpmds-eval` trains by default. If something else ends the feeder's
/// stroke meanwhile (an undo, a new setting), the rest of the demonstration goes on in a new stroke;
/// while another stroke is active (the user drawing) the feeder waits.
#[derive(Debug, Clone)]
pub struct Feeder {
    queue: Vec<Vec<TrainingPair>>,
    /// Each demonstration's reference speed ([`crate::demonstration::median_speed`] of its pairs).
    speeds: Vec<f64>,
    /// The stroke being fed: `0..n` the demonstrations, `n..2n` their repairs (with the repair pass).
    demo: usize,
    next: usize,
    offered: usize,
    total: usize,
    /// Offer every demonstration again as a repair after all of them.
    repair: bool,
    /// The feeder's stroke ([`Session::active_stroke_number`]), while one is open.
    stroke: Option<u64>,
}

impl Feeder {
    /// A feeder over every `subsample`-th sample of `demos`, with the repair pass if `repair`.
    /// O(samples / subsample).
    pub fn new(demos: &LoadedDemos, subsample: usize, repair: bool) -> Self {
        let queue = demos.training_pairs(subsample);
        let passes = if repair { 2 } else { 1 };
        let total = passes * queue.iter().map(Vec::len).sum::<usize>();
        let speeds = queue.iter().map(|d| median_speed(d.iter().map(|p| p.xdot.as_slice()))).collect();
        Self { queue, speeds, demo: 0, next: 0, offered: 0, total, repair, stroke: None }
    }

    /// Strokes to feed: the demonstrations, and their repairs with the repair pass.
    fn strokes(&self) -> usize {
        if self.repair { 2 * self.queue.len() } else { self.queue.len() }
    }

    /// The pairs of stroke `k` (a demonstration or its repair).
    fn pairs_of(&self, k: usize) -> Option<&Vec<TrainingPair>> {
        (k < self.strokes()).then(|| self.queue.get(k % self.queue.len().max(1))).flatten()
    }

    /// True while the stroke being fed is a repair.
    fn in_repair(&self) -> bool {
        self.demo >= self.queue.len() && self.demo < self.strokes()
    }

    /// Offers up to `per_frame` (at least 1) more pairs, stopping early once `budget_ms` is spent
    /// (after at least one). In the repair pass only the pairs the repair judges count against
    /// `per_frame` (at most [`UNJUDGED_PER_JUDGED`] times as many in all): the others cost two velocity
    /// evaluations each and change nothing. On an error the feeder stops and reports it; the session
    /// keeps the pairs already offered. Cost: the session's offer cost per pair.
    pub fn step(
        &mut self,
        session: &mut Session,
        per_frame: usize,
        budget_ms: f64,
    ) -> crate::Result<FeedProgress> {
        let t0 = clock::now_ms();
        let (mut counted, mut pushed) = (0, 0);
        while counted < per_frame.max(1) && pushed < UNJUDGED_PER_JUDGED * per_frame.max(1) {
            let Some(pair) = self.pairs_of(self.demo).and_then(|d| d.get(self.next)).cloned() else {
                break;
            };
            match session.active_stroke_number() {
                Some(id) if Some(id) != self.stroke => break,
                Some(_) => {}
                None => {
                    let n = self.queue.len().max(1);
                    let speed = self.speeds.get(self.demo % n).copied().filter(|v| v.is_finite() && *v > 0.0);
                    match (self.in_repair(), speed) {
                        (true, speed) => session.begin_repair(speed)?,
                        (false, Some(v)) => session.begin_demonstration(v)?,
                        // All at rest: no reference, a plain stroke.
                        (false, None) => session.begin_stroke()?,
                    }
                    self.stroke = session.active_stroke_number();
                }
            }
            let judged = match session.push_pairs(vec![pair]) {
                Ok(o) => o.offered,
                Err(e) => {
                    self.demo = self.strokes();
                    return Err(e);
                }
            };
            (counted, pushed) = (counted + if self.in_repair() { judged } else { 1 }, pushed + 1);
            (self.next, self.offered) = (self.next + 1, self.offered + 1);
            if self.pairs_of(self.demo).is_some_and(|d| self.next >= d.len()) {
                if self.stroke.is_some() && session.active_stroke_number() == self.stroke {
                    session.end_stroke();
                }
                (self.stroke, self.demo, self.next) = (None, self.demo + 1, 0);
            }
            if clock::now_ms() - t0 >= budget_ms {
                break;
            }
        }
        Ok(self.progress())
    }

    /// Progress without stepping.
    pub fn progress(&self) -> FeedProgress {
        FeedProgress {
            offered: self.offered,
            total: self.total,
            done: self.offered >= self.total,
            repairing: self.in_repair(),
        }
    }
}

/// What the demonstrations panel shows and owns.
#[derive(Debug, Clone)]
pub struct DemosState {
    /// The loaded file, if any.
    pub loaded: Option<LoadedDemos>,
    /// Streaming in progress.
    pub feeder: Option<Feeder>,
    /// Last computed metrics (the app recomputes them when the model changes).
    pub metrics: Option<DemoMetrics>,
    /// The metrics of the current model, being computed.
    pub metrics_job: Option<MetricsJob>,
    /// Offer every `subsample`-th sample (>= 1).
    pub subsample: usize,
    /// Pairs offered per frame while feeding (>= 1).
    pub per_frame: usize,
    /// Feed with the repair pass ([`Feeder`]).
    pub repair: bool,
}

impl Default for DemosState {
    fn default() -> Self {
        Self {
            loaded: None,
            feeder: None,
            metrics: None,
            metrics_job: None,
            subsample: 10,
            per_frame: 4,
            repair: true,
        }
    }
}

impl DemosState {
    /// Loads a file; on error keeps the previous demonstrations.
    pub fn load(&mut self, name: &str, bytes: &[u8]) -> Result<(), DemosError> {
        let d = LoadedDemos::from_bytes(name, bytes)?;
        self.loaded = Some(d);
        self.feeder = None;
        self.metrics = None;
        self.metrics_job = None;
        Ok(())
    }

    /// Starts streaming the loaded demonstrations (no-op without any).
    pub fn start_feed(&mut self) {
        self.feeder = self.loaded.as_ref().map(|d| Feeder::new(d, self.subsample, self.repair));
    }

    /// Advances the feeder one frame; returns true if the session changed. An error stops the
    /// feeding (the session may have changed).
    pub fn feed_frame(&mut self, session: &mut Session) -> crate::Result<bool> {
        let Some(feeder) = self.feeder.as_mut() else { return Ok(false) };
        let before = feeder.progress().offered;
        match feeder.step(session, self.per_frame, FEED_BUDGET_MS) {
            Ok(p) => {
                if p.done {
                    self.feeder = None;
                }
                Ok(p.offered > before)
            }
            Err(e) => {
                self.feeder = None;
                Err(e)
            }
        }
    }

    /// Recomputes [`DemosState::metrics`] for `model` at once.
    pub fn refresh_metrics(&mut self, model: &dyn Dynamics) {
        self.metrics = self.loaded.as_ref().and_then(|d| demo_metrics(d, model).ok());
        self.metrics_job = None;
    }

    /// Works for about `budget_ms` on the metrics of `model` at `revision` (a new revision restarts
    /// the work; the last finished metrics stay shown meanwhile). Returns true while metrics for
    /// `revision` are still being computed. Nothing happens while feeding or without demonstrations.
    pub fn metrics_frame(&mut self, model: &dyn Dynamics, revision: u64, budget_ms: f64) -> bool {
        let Some(demos) = self.loaded.as_ref().filter(|_| self.feeder.is_none()) else { return false };
        let job = match &mut self.metrics_job {
            Some(job) if job.revision() == revision => job,
            _ => self.metrics_job.insert(MetricsJob::new(revision)),
        };
        match job.step(demos, model, budget_ms) {
            Ok(None) => return true,
            Ok(Some(m)) => self.metrics = Some(m),
            Err(_) => self.metrics = None,
        }
        // Done for this revision: the finished job stays, so the same revision is not redone.
        false
    }

    /// True while the metrics shown are those of an earlier model.
    pub fn metrics_updating(&self) -> bool {
        self.metrics_job.as_ref().is_some_and(|j| !j.is_done())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::print_stdout)]
    use super::*;
    use crate::demonstration::DemoParams;
    use crate::dynamics::{BaseDynamics, LinearDynamics};
    use crate::model::ModelSettings;
    use std::fmt::Write as _;

    /// Two arcs in "mm" ending at the origin, as CSV text, 100 samples each.
    pub(crate) fn synthetic_csv() -> String {
        let mut s = String::from("demo,t,x,y\n");
        for (k, lift) in [(0, 30.0), (1, 36.0)] {
            for i in 0..100 {
                let u = i as f64 / 99.0;
                let (x, y) = (-60.0 * (1.0 - u), lift * (std::f64::consts::PI * u).sin() * (1.0 - u));
                writeln!(s, "{k},{},{x},{y}", u * 2.0).unwrap();
            }
        }
        s
    }

    fn session() -> Session {
        let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
        Session::new(base, ModelSettings::default(), DemoParams::default()).unwrap()
    }

    #[test]
    fn csv_loads_scaled_into_the_view() {
        let d = LoadedDemos::from_bytes("arcs.csv", synthetic_csv().as_bytes()).unwrap();
        assert_eq!(d.demos().len(), 2);
        assert_eq!(d.sample_count(), 200);
        let (lo, hi) = d.bounds();
        assert!(lo[0] >= -1.8 - 1e-9 && hi[0] <= 1.8 + 1e-9 && lo[1] >= -1.3 - 1e-9 && hi[1] <= 1.3 + 1e-9);
        assert!((lo[0] + 1.8).abs() < 1e-9, "the wider axis fills the box: {lo:?}");
        let p = d.demos()[0].pos[10];
        let back = d.to_data(p);
        assert!((back[0] + 60.0 * (1.0 - 10.0 / 99.0)).abs() < 1e-9);
        assert_eq!(d.training_pairs(10)[0].len(), 10);
    }

    #[test]
    fn corrupt_files_are_errors_and_keep_the_previous_demos() {
        let mut state = DemosState::default();
        assert!(state.load("arcs.csv", synthetic_csv().as_bytes()).is_ok());
        let before = state.loaded.clone();
        let mut mat = b"MATLAB 5.0 MAT-file, garbage".to_vec();
        mat.resize(200, 0);
        let zero = "demo,t,x,y\na,0,0,0\na,1,0,0\n";
        for (name, bytes) in [
            ("bad.mat", mat),
            ("bad.csv", b"hello".to_vec()),
            ("bin", vec![0xff, 0xfe, 0x00]),
            ("3d.csv", b"demo,t,x,y,z\na,0,1,1,1\na,1,0,0,0\n".to_vec()),
            ("zero.csv", zero.as_bytes().to_vec()),
            ("empty", Vec::new()),
        ] {
            let msg = state.load(name, &bytes).unwrap_err().to_string();
            assert!(msg.starts_with(name), "{msg}");
            assert_eq!(state.loaded, before);
        }
    }

    #[test]
    fn feeder_streams_every_pair_and_improves_the_fit() {
        let d = LoadedDemos::from_bytes("arcs.csv", synthetic_csv().as_bytes()).unwrap();
        let mut s = session();
        let before = demo_metrics(&d, s.model()).unwrap();
        let mut feeder = Feeder::new(&d, 5, false);
        let total = feeder.progress().total;
        assert_eq!(total, 40);
        let mut frames = 0;
        loop {
            let p = feeder.step(&mut s, 3, f64::INFINITY).unwrap();
            frames += 1;
            assert!(p.offered <= 3 * frames);
            if p.done {
                break;
            }
        }
        assert!(frames >= total / 3);
        assert_eq!(s.counts().collected, total);
        assert_eq!(s.history_depth().0, d.demos().len(), "one stroke per demonstration");
        assert_eq!(s.active_stroke_number(), None, "the last stroke is closed");
        // Streamed in chunks, the model is the one of each demonstration offered whole, and the one
        // `gpmds-eval` trains: one stroke per demonstration, its median speed the rest reference.
        let mut whole = session();
        let mut eval_like =
            crate::model::GpMds::new(s.model().base().clone(), *s.model().settings()).unwrap();
        for pairs in d.training_pairs(5) {
            let v = median_speed(pairs.iter().map(|p| p.xdot.as_slice()));
            eval_like.begin_stroke();
            eval_like.set_stroke_speed(v);
            for p in &pairs {
                eval_like.offer(&p.x, &p.xdot).unwrap();
            }
            eval_like.end_stroke();
            whole.begin_demonstration(v).unwrap();
            whole.push_pairs(pairs).unwrap();
            whole.end_stroke();
        }
        assert_eq!(whole.to_json(), s.to_json());
        assert_eq!(whole.model().gp().weights(), s.model().gp().weights());
        assert_eq!(eval_like.gp().weights(), s.model().gp().weights());
        assert!(s.to_json().contains("reference_speed"), "fed as demonstrations");
        let after = demo_metrics(&d, s.model()).unwrap();
        assert!(after.vrmse < 0.8 * before.vrmse, "{before:?} -> {after:?}");
        assert!(after.edot < before.edot, "{before:?} -> {after:?}");
    }

    /// A straight demonstration into the origin, as the linear base flows, and a weaving one beside
    /// it whose rows turn the flow over the first, as CSV text in "mm", 100 samples each.
    fn straight_and_weaving_csv() -> String {
        let mut s = String::from("demo,t,x,y\n");
        for i in 0..100 {
            let u = i as f64 / 99.0;
            writeln!(s, "0,{},{},0", u * 2.0, -60.0 * (1.0 - u)).unwrap();
        }
        for i in 0..100 {
            let u = i as f64 / 99.0;
            let y = (3.0 + 9.0 * (3.0 * std::f64::consts::PI * u).sin()) * (1.0 - u);
            writeln!(s, "1,{},{},{y}", u * 2.0, -60.0 * (1.0 - u)).unwrap();
        }
        s
    }

    #[test]
    fn the_repair_pass_follows_the_demonstrations_as_gpmds_eval_trains_and_undoes_exactly() {
        let d = LoadedDemos::from_bytes("two.csv", straight_and_weaving_csv().as_bytes()).unwrap();
        let (mut one_pass, mut s) = (session(), session());
        let mut feeder = Feeder::new(&d, 2, false);
        while !feeder.step(&mut one_pass, 7, f64::INFINITY).unwrap().done {}
        let mut feeder = Feeder::new(&d, 2, true);
        assert_eq!(feeder.progress().total, 200, "every pair twice");
        let (mut repair_steps, mut last) = (0, 0);
        while let Ok(p) = feeder.step(&mut s, 7, f64::INFINITY) {
            assert!(p.offered - last <= UNJUDGED_PER_JUDGED * 7, "{} pairs in one step", p.offered - last);
            repair_steps += usize::from(p.repairing || (p.done && last >= 100));
            last = p.offered;
            if p.done {
                break;
            }
        }
        assert!(feeder.progress().done && !feeder.progress().repairing);
        // Pairs the repair does not judge do not count against the 7 per step.
        assert!(repair_steps > 0 && repair_steps < 100 / 7, "the repair pass took {repair_steps} steps");
        assert_eq!(s.history_depth().0, 4, "two demonstrations and their two repairs");
        let repaired = s.model().len() - one_pass.model().len();
        assert!(repaired > 0, "the weaving demonstration turned the flow over the straight one");
        // The model is what `gpmds-eval` trains: one pass, then one repair stroke per demonstration.
        let mut eval_like =
            crate::model::GpMds::new(s.model().base().clone(), *s.model().settings()).unwrap();
        let speeds: Vec<f64> =
            d.training_pairs(2).iter().map(|p| median_speed(p.iter().map(|q| q.xdot.as_slice()))).collect();
        for repair in [false, true] {
            for (pairs, v) in d.training_pairs(2).iter().zip(&speeds) {
                eval_like.begin_stroke();
                eval_like.set_stroke_speed(*v);
                for p in pairs {
                    match repair {
                        true => drop(eval_like.offer_repair(&p.x, &p.xdot).unwrap()),
                        false => drop(eval_like.offer(&p.x, &p.xdot).unwrap()),
                    }
                }
                eval_like.end_stroke();
            }
        }
        assert_eq!(eval_like.gp().weights(), s.model().gp().weights());
        // One point record per judged repair, each a new row.
        assert_eq!(s.counts().selected, one_pass.counts().selected + repaired);
        // Saved and loaded, and re-judged from scratch, the repairs come back bit for bit (points
        // compared without the decisions' errors, NaN near the attractor).
        let points = |s: &Session| -> Vec<(Vec<f64>, bool, Option<usize>)> {
            s.points().iter().map(|p| (p.x.clone(), p.decision.accepted, p.gp_index)).collect()
        };
        let loaded = Session::from_json(&s.to_json()).unwrap();
        assert_eq!(loaded.model().gp().weights(), s.model().gp().weights());
        assert_eq!(points(&loaded), points(&s));
        let mut rejudged = s.clone();
        let replay = rejudged.begin_rejudge(*s.model().settings()).unwrap();
        assert!(rejudged.finish_replay(replay).unwrap());
        assert_eq!(rejudged.model().gp().weights(), s.model().gp().weights());
        // Undoing the two repairs gives the one-pass model back.
        assert!(s.undo().unwrap() && s.undo().unwrap());
        assert_eq!(s.model().gp().weights(), one_pass.model().gp().weights());
        assert_eq!(points(&s), points(&one_pass));
    }

    #[test]
    fn a_repair_needs_a_usable_reference_speed() {
        let mut s = session();
        assert!(s.begin_repair(Some(f64::NAN)).is_err());
        assert!(s.begin_repair(Some(0.0)).is_err());
        assert!(!s.stroke_active(), "nothing started");
        s.begin_repair(None).unwrap();
        assert!(s.stroke_active());
    }

    #[test]
    fn the_feeder_waits_for_another_stroke_and_resumes_after_an_interruption() {
        let d = LoadedDemos::from_bytes("arcs.csv", synthetic_csv().as_bytes()).unwrap();
        let mut s = session();
        let mut feeder = Feeder::new(&d, 5, true);
        assert_eq!(feeder.step(&mut s, 2, f64::INFINITY).unwrap().offered, 2);
        // Something ends the feeder's stroke (an undo would): the demonstration goes on in a new one.
        s.end_stroke();
        assert_eq!(s.history_depth().0, 1);
        assert_eq!(feeder.step(&mut s, 2, f64::INFINITY).unwrap().offered, 4);
        s.end_stroke();
        // The user draws: the feeder waits until the pen stroke ends.
        s.begin_stroke().unwrap();
        let pen = s.active_stroke_number();
        assert_eq!(feeder.step(&mut s, 2, f64::INFINITY).unwrap().offered, 4);
        assert_eq!(s.active_stroke_number(), pen);
        s.end_stroke();
        assert_eq!(feeder.step(&mut s, 2, f64::INFINITY).unwrap().offered, 6);
        // A zero budget still offers one pair per step.
        assert_eq!(feeder.step(&mut s, 50, 0.0).unwrap().offered, 7);
        assert_eq!(s.counts().collected, 7);
    }

    #[test]
    fn real_lasa_shape_loads_when_present() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/lasa");
        let Ok(bytes) = std::fs::read(format!("{dir}/Angle.mat")) else {
            println!("skipping: ../shared/lasa not found");
            return;
        };
        let d = LoadedDemos::from_bytes("Angle.mat", &bytes).unwrap();
        assert_eq!(d.demos().len(), 7);
        assert!(d.scale() > 10.0 && d.scale() < 60.0, "{}", d.scale());
        let (lo, hi) = d.bounds();
        assert!(lo[0] >= -1.81 && hi[0] <= 1.81 && lo[1] >= -1.31 && hi[1] <= 1.31);
        let mut truncated = bytes.clone();
        truncated.truncate(bytes.len() / 2);
        assert!(matches!(LoadedDemos::from_bytes("Angle.mat", &truncated), Err(DemosError::Lasa { .. })));
    }
}
