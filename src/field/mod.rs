//! 2-D field rendering data: velocity grids, single streamlines, and evenly spaced streamlines
//! (Jobard & Lefer, "Creating evenly-spaced streamlines of arbitrary density", 1997).
//!
//! Streamlines are integral curves of the unit direction field `u(x) = f(x) / |f(x)|`, traced with RK4
//! at a fixed arc-length step, so their spacing does not depend on the speed; the speed `|f|` is kept
//! per point for colouring and arrows.

use std::collections::VecDeque;

use glam::DVec2;

use crate::dynamics::Dynamics;
use crate::error::{Error, Result, ensure_finite, ensure_non_negative, ensure_positive};
use crate::geometry::{Rect, ensure_planar};
use crate::grid::Grid;

mod respace;
pub use respace::{ChangedCells, respace_streamlines};

/// Velocities `f(x)` at the `nx * ny` nodes of a grid over `rect` (2-D fields only).
/// Cost: `nx * ny` field evaluations, one allocation. Errors: [`Error::DimensionMismatch`] if
/// `field.dim() != 2`, [`Error::TooFewPoints`] if `nx` or `ny < 2`.
pub fn sample_grid<D: Dynamics + ?Sized>(
    field: &D,
    rect: &Rect,
    nx: usize,
    ny: usize,
) -> Result<Grid<[f64; 2]>> {
    check_planar(field)?;
    Grid::from_fn(*rect, nx, ny, |p| velocity(field, p.into()).to_array())
}

/// A polyline along the flow, ordered in the direction of motion, with `|f|` at each point.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Streamline {
    /// Points, upstream first.
    pub points: Vec<[f64; 2]>,
    /// `|f(points[k])|`, same length as `points`.
    pub speeds: Vec<f64>,
}

impl Streamline {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Arc length `sum_k |p_{k+1} - p_k|`. O(len).
    pub fn length(&self) -> f64 {
        self.points.windows(2).map(|w| dist(w[0], w[1])).sum()
    }
}

/// Plain settings for [`trace_streamline`]; validate with [`StreamlineParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamlineParams {
    /// Arc-length step: finite, > 0.
    pub step: f64,
    /// Largest arc length traced in *each* direction from the seed: finite, >= `step`.
    pub max_length: f64,
    /// Stop once within this distance of the attractor: finite, >= 0.
    pub attractor_radius: f64,
    /// Stop where `|f| <= min_speed` (stagnation): finite, >= 0.
    pub min_speed: f64,
}

impl Default for StreamlineParams {
    /// `step = 0.01`, `max_length = 10`, `attractor_radius = 0.01`, `min_speed = 1e-12`.
    fn default() -> Self {
        Self { step: 0.01, max_length: 10.0, attractor_radius: 0.01, min_speed: 1e-12 }
    }
}

/// [`StreamlineParams`] that passed [`StreamlineParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidStreamlineParams(StreamlineParams);

impl StreamlineParams {
    /// Checks the ranges documented on each field. Errors: [`Error::OutOfRange`]. O(1).
    pub fn check(&self) -> Result<ValidStreamlineParams> {
        ensure_positive("streamline step", self.step)?;
        if !(self.max_length >= self.step && self.max_length.is_finite()) {
            return Err(Error::OutOfRange {
                what: "streamline max_length",
                value: self.max_length,
                allowed: "finite and >= step",
            });
        }
        ensure_non_negative("streamline attractor_radius", self.attractor_radius)?;
        ensure_non_negative("streamline min_speed", self.min_speed)?;
        Ok(ValidStreamlineParams(*self))
    }
}

/// Traces the streamline through `seed` in both directions inside `rect`.
///
/// Each direction advances by RK4 steps of arc length `step` on `±u(x)` and stops at the rect boundary
/// (the last segment is clipped to it), within `attractor_radius` of the attractor, at `max_length`,
/// where `|f| <= min_speed` or is not finite, or where a stage direction turns by more than 30° from
/// the step's first one (a sink, source, tight focus or discontinuity inside the step). Returns an empty streamline
/// if the seed itself is outside `rect` or stagnant.
///
/// Cost: at most `2 ceil(max_length / step)` steps of 4 field evaluations (+1 per point for the
/// speed). Errors: [`Error::DimensionMismatch`] if `field.dim() != 2`, [`Error::NonFinite`] seed.
pub fn trace_streamline<D: Dynamics + ?Sized>(
    field: &D,
    rect: &Rect,
    seed: [f64; 2],
    params: &ValidStreamlineParams,
) -> Result<Streamline> {
    check_planar(field)?;
    ensure_finite("streamline seed", &seed)?;
    let tracer = Tracer { field, rect: *rect, params: params.0 };
    let mut accept = |_: [f64; 2], _: f64| true;
    Ok(tracer.trace(seed, &mut accept).unwrap_or_default())
}

/// Plain settings for [`evenly_spaced_streamlines`], as ratios of the separation `d_sep`;
/// validate with [`SpacingParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpacingParams {
    /// `d_test = test_ratio * d_sep`: a line stops when it comes this close to another: in `(0, 1]`.
    pub test_ratio: f64,
    /// Arc-length step `= step_ratio * d_sep`: in `(0, 1]`.
    pub step_ratio: f64,
    /// Lines shorter than `min_length_ratio * d_sep` are dropped: finite, >= 0.
    pub min_length_ratio: f64,
    /// Each direction of a line is at most `max_length_ratio * d_sep` long: finite, >= `step_ratio`.
    pub max_length_ratio: f64,
    /// Lines stop within `attractor_ratio * d_sep` of the attractor: finite, >= 0.
    pub attractor_ratio: f64,
    /// Stagnation threshold on `|f|` (absolute): finite, >= 0.
    pub min_speed: f64,
    /// Seeds tried first, in order; empty means the rect centre.
    pub seeds: Vec<[f64; 2]>,
    /// Stop adding lines once this many points exist in total: >= 1.
    pub max_points: usize,
}

impl Default for SpacingParams {
    /// `test_ratio = 0.5`, `step_ratio = 0.25`, `min_length_ratio = 1`, `max_length_ratio = 1000`,
    /// `attractor_ratio = 0.5`, `min_speed = 1e-12`, no seeds, `max_points = 200_000`.
    fn default() -> Self {
        Self {
            test_ratio: 0.5,
            step_ratio: 0.25,
            min_length_ratio: 1.0,
            max_length_ratio: 1000.0,
            attractor_ratio: 0.5,
            min_speed: 1e-12,
            seeds: Vec::new(),
            max_points: 200_000,
        }
    }
}

/// [`SpacingParams`] that passed [`SpacingParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidSpacingParams(SpacingParams);

impl ValidSpacingParams {
    /// The checked settings.
    pub fn get(&self) -> &SpacingParams {
        &self.0
    }
}

impl SpacingParams {
    /// Checks the ranges documented on each field. Errors: [`Error::OutOfRange`], [`Error::NonFinite`]
    /// for a seed. O(seeds).
    pub fn check(&self) -> Result<ValidSpacingParams> {
        unit_interval("spacing test_ratio", self.test_ratio)?;
        unit_interval("spacing step_ratio", self.step_ratio)?;
        ensure_non_negative("spacing min_length_ratio", self.min_length_ratio)?;
        if !(self.max_length_ratio >= self.step_ratio && self.max_length_ratio.is_finite()) {
            return Err(Error::OutOfRange {
                what: "spacing max_length_ratio",
                value: self.max_length_ratio,
                allowed: "finite and >= step_ratio",
            });
        }
        ensure_non_negative("spacing attractor_ratio", self.attractor_ratio)?;
        ensure_non_negative("spacing min_speed", self.min_speed)?;
        for s in &self.seeds {
            ensure_finite("spacing seed", s)?;
        }
        if self.max_points == 0 {
            return Err(Error::OutOfRange { what: "spacing max_points", value: 0.0, allowed: ">= 1" });
        }
        Ok(ValidSpacingParams(self.clone()))
    }
}

/// Most cells the separation grid may have (`d_sep` is rejected below `sqrt(area / MAX_CELLS)`).
pub const MAX_CELLS: usize = 1 << 22;

/// Evenly spaced streamlines over `rect` with separation `d_sep` (Jobard & Lefer 1997).
///
/// Points are binned in a uniform grid of `d_sep`-sized cells, so "is any point of another line within
/// `d <= d_sep` of `p`" looks at 3 x 3 cells. The first lines start at `params.seeds` (or the rect
/// centre); every accepted line is queued, and seeds are tried at distance `d_sep` on both sides
/// (along the normal) of each of its points, kept if no point is closer than `0.99 d_sep`. A line grows
/// both ways (see [`trace_streamline`] for the other stopping rules) until its next point would be
/// within `d_test` of another line, or of its own points more than `2 d_test` of arc length away.
/// Lines shorter than `min_length_ratio * d_sep` are dropped. When the queue empties, the centre of
/// every cell farther than `d_sep` from all lines is tried as a seed, so disconnected regions are
/// filled too. Guarantee: points of different lines are at least `d_test` apart.
///
/// Cost: O(total points) field work (4-5 evaluations per point, about `area / (d_sep * step)` points
/// in all) plus O(1) expected distance checks per point and per seed candidate, and
/// `O(area / d_sep^2)` cells of memory. Errors: [`Error::DimensionMismatch`] if `field.dim() != 2`,
/// [`Error::OutOfRange`] if `d_sep` is not finite and > 0 or gives more than [`MAX_CELLS`] cells.
///
/// ```
/// use gpmds::dynamics::LinearDynamics;
/// use gpmds::field::{evenly_spaced_streamlines, SpacingParams};
/// use gpmds::geometry::Rect;
/// let sys = LinearDynamics::planar(1.0, 0.6, [0.0, 0.0]).unwrap();
/// let rect = Rect::centered([0.0, 0.0], 1.0).unwrap();
/// let lines = evenly_spaced_streamlines(&sys, &rect, 0.2, &SpacingParams::default().check().unwrap()).unwrap();
/// assert!(lines.len() > 5);
/// ```
pub fn evenly_spaced_streamlines<D: Dynamics + ?Sized>(
    field: &D,
    rect: &Rect,
    d_sep: f64,
    params: &ValidSpacingParams,
) -> Result<Vec<Streamline>> {
    let mut build = StreamlineBuild::new(field, rect, d_sep, params)?;
    build.step(field, || true);
    Ok(build.into_lines())
}

/// [`evenly_spaced_streamlines`] spread over calls: each [`StreamlineBuild::step`] does the next
/// seeds until its `more` callback says stop, and the build resumes exactly where it stopped, so the
/// lines at the end equal the blocking call's bit for bit however the work was split. For an app that
/// keeps the previous lines on screen while a slow field (a learned base) is traced over frames.
///
/// Every `step` must be given the field `new` was given (or one equal to it): the state is that of
/// the algorithm on that field. Cost: the blocking call's, in pieces; `more` is asked after every
/// seed candidate taken from a line (two per point) and after every line grown from a cell centre.
#[derive(Debug, Clone)]
pub struct StreamlineBuild {
    state: SpacingState,
    rect: Rect,
    params: StreamlineParams,
    seeds: Vec<[f64; 2]>,
}

impl StreamlineBuild {
    /// An empty build over `rect` at separation `d_sep` for `field`. Errors as
    /// [`evenly_spaced_streamlines`]. O(area / d_sep^2) for the empty cell grid.
    pub fn new<D: Dynamics + ?Sized>(
        field: &D,
        rect: &Rect,
        d_sep: f64,
        params: &ValidSpacingParams,
    ) -> Result<Self> {
        let spacing = Spacing::new(field, rect, d_sep, params)?;
        let seeds = if params.0.seeds.is_empty() { vec![rect.center()] } else { params.0.seeds.clone() };
        Ok(Self { params: spacing.tracer.params, rect: *rect, state: spacing.s, seeds })
    }

    /// Continues the build on `field` until it is finished (returns true) or `more()` returns false
    /// (returns false; call again to go on). A field that is not planar finishes it as it stands.
    pub fn step<D: Dynamics + ?Sized>(&mut self, field: &D, mut more: impl FnMut() -> bool) -> bool {
        if check_planar(field).is_err() {
            self.state.stage = Stage::Done;
            return true;
        }
        let tracer = Tracer { field, rect: self.rect, params: self.params };
        let mut spacing = Spacing { tracer, s: std::mem::take(&mut self.state) };
        let done = spacing.run(&self.seeds, &mut more);
        self.state = spacing.s;
        done
    }

    /// Whether the build is finished.
    pub fn is_done(&self) -> bool {
        // `run` reaches `Done` only with the queue drained.
        self.state.stage == Stage::Done
    }

    /// The lines so far (all of them once finished).
    pub fn lines(&self) -> &[Streamline] {
        &self.state.lines
    }

    /// The lines, consuming the build.
    pub fn into_lines(self) -> Vec<Streamline> {
        self.state.lines
    }
}

/// Where a build stands between the seeds of [`evenly_spaced_streamlines`]: the given seeds in order,
/// then the cell centres (row-major), each followed by draining the queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// The next given seed to try.
    Seeds(usize),
    /// The next cell centre to try.
    Cells(usize),
    Done,
}

impl Default for Stage {
    fn default() -> Self {
        Self::Seeds(0)
    }
}

/// One binned point of an accepted (or growing) line.
#[derive(Debug, Clone, Copy)]
struct Entry {
    p: [f64; 2],
    line: u32,
    /// Signed arc length from the line's seed.
    s: f64,
}

/// Binned entries: one singly linked list per cell, threaded through flat vectors (no allocation per
/// cell). Push O(1) amortised; `truncate` drops the latest entries, O(dropped).
#[derive(Debug, Clone, Default)]
struct Bins {
    /// Latest entry of each cell, [`Bins::NONE`] if empty.
    head: Vec<u32>,
    entries: Vec<Entry>,
    /// Per entry: the previous entry of its cell, and its cell.
    links: Vec<(u32, u32)>,
}

impl Bins {
    const NONE: u32 = u32::MAX;

    fn new(cells: usize) -> Self {
        Self { head: vec![Self::NONE; cells], entries: Vec::new(), links: Vec::new() }
    }

    fn len(&self) -> usize {
        self.entries.len()
    }

    fn reserve(&mut self, additional: usize) {
        self.entries.reserve(additional);
        self.links.reserve(additional);
    }

    fn push(&mut self, cell: usize, e: Entry) {
        let Some(head) = self.head.get_mut(cell) else { return };
        self.links.push((*head, cell as u32));
        *head = self.entries.len() as u32;
        self.entries.push(e);
    }

    /// Removes the entries pushed after the first `len`, newest first.
    fn truncate(&mut self, len: usize) {
        while self.entries.len() > len {
            self.entries.pop();
            if let Some((prev, cell)) = self.links.pop()
                && let Some(head) = self.head.get_mut(cell as usize)
            {
                *head = prev;
            }
        }
    }

    /// The entries of `cell`, newest first.
    fn iter(&self, cell: usize) -> impl Iterator<Item = &Entry> {
        let mut k = self.head.get(cell).copied().unwrap_or(Self::NONE);
        std::iter::from_fn(move || {
            let e = self.entries.get(k as usize)?;
            k = self.links.get(k as usize).map_or(Self::NONE, |l| l.0);
            Some(e)
        })
    }
}

struct Spacing<'a, D: ?Sized> {
    tracer: Tracer<'a, D>,
    s: SpacingState,
}

/// Everything of a [`Spacing`] but the field it traces, so a build can be kept between calls.
#[derive(Debug, Clone, Default)]
struct SpacingState {
    d_sep: f64,
    d_test: f64,
    min_length: f64,
    max_points: usize,
    ncx: usize,
    ncy: usize,
    bins: Bins,
    lines: Vec<Streamline>,
    total_points: usize,
    queue: VecDeque<usize>,
    /// The queued line being seeded from and its next point (a drain stopped midway).
    current: Option<(usize, usize)>,
    stage: Stage,
    /// Lines `0..seed_limited` seed only from points in cells flagged here (see `respace`); empty: all.
    seed_cells: Vec<bool>,
    seed_limited: usize,
}

impl<'a, D: Dynamics + ?Sized> Spacing<'a, D> {
    /// Empty state for `rect` at separation `d_sep`. Errors as [`evenly_spaced_streamlines`].
    fn new(field: &'a D, rect: &Rect, d_sep: f64, params: &ValidSpacingParams) -> Result<Self> {
        check_planar(field)?;
        ensure_positive("d_sep", d_sep)?;
        let p = &params.0;
        let ncx = (rect.width() / d_sep).ceil().max(1.0);
        let ncy = (rect.height() / d_sep).ceil().max(1.0);
        if ncx * ncy > MAX_CELLS as f64 {
            return Err(Error::OutOfRange {
                what: "d_sep",
                value: d_sep,
                allowed: "at most MAX_CELLS cells",
            });
        }
        let (ncx, ncy) = (ncx as usize, ncy as usize);
        Ok(Spacing {
            tracer: Tracer {
                field,
                rect: *rect,
                params: StreamlineParams {
                    step: p.step_ratio * d_sep,
                    max_length: p.max_length_ratio * d_sep,
                    attractor_radius: p.attractor_ratio * d_sep,
                    min_speed: p.min_speed,
                },
            },
            s: SpacingState {
                d_sep,
                d_test: p.test_ratio * d_sep,
                min_length: p.min_length_ratio * d_sep,
                max_points: p.max_points,
                ncx,
                ncy,
                bins: Bins::new(ncx * ncy),
                ..SpacingState::default()
            },
        })
    }

    /// The whole algorithm from where it stands (see [`StreamlineBuild`]): returns true once the last
    /// cell centre is done, false as soon as `more()` says stop.
    fn run(&mut self, seeds: &[[f64; 2]], more: &mut impl FnMut() -> bool) -> bool {
        loop {
            if !self.drain_within(more) {
                return false;
            }
            let cells = self.s.ncx * self.s.ncy;
            match self.s.stage {
                Stage::Seeds(k) => match seeds.get(k) {
                    Some(&seed) => {
                        self.s.stage = Stage::Seeds(k + 1);
                        self.try_seed(seed);
                    }
                    None => self.s.stage = Stage::Cells(0),
                },
                Stage::Cells(c) if c < cells => {
                    self.s.stage = Stage::Cells(c + 1);
                    if self.try_seed(self.cell_centre(c)) && !more() {
                        return false;
                    }
                }
                Stage::Cells(_) | Stage::Done => {
                    self.s.stage = Stage::Done;
                    return true;
                }
            }
        }
    }

    /// Tries the centre of cell `cell` (row-major) as a seed, then drains the queue.
    fn try_cell_centre(&mut self, cell: usize) {
        self.try_seed(self.cell_centre(cell));
        self.drain_queue();
    }

    /// The centre of cell `cell` (row-major), clamped into the rect.
    fn cell_centre(&self, cell: usize) -> [f64; 2] {
        let (ci, cj) = (cell % self.s.ncx, cell / self.s.ncx);
        let (min, max) = (self.tracer.rect.min(), self.tracer.rect.max());
        let c = [min[0] + (ci as f64 + 0.5) * self.s.d_sep, min[1] + (cj as f64 + 0.5) * self.s.d_sep];
        [c[0].min(max[0]), c[1].min(max[1])]
    }

    fn cell_of(&self, p: [f64; 2]) -> (usize, usize) {
        let min = self.tracer.rect.min();
        let ci = ((p[0] - min[0]) / self.s.d_sep).floor().clamp(0.0, (self.s.ncx - 1) as f64) as usize;
        let cj = ((p[1] - min[1]) / self.s.d_sep).floor().clamp(0.0, (self.s.ncy - 1) as f64) as usize;
        (ci, cj)
    }

    /// Whether some binned point within `d` of `p` is rejected by `conflicts`.
    fn any_near(&self, p: [f64; 2], d: f64, conflicts: impl Fn(&Entry) -> bool) -> bool {
        self.first_near(p, d, conflicts).is_some()
    }

    /// The first binned point within `d` of `p` that `conflicts` rejects (3 x 3 cells).
    fn first_near(&self, p: [f64; 2], d: f64, conflicts: impl Fn(&Entry) -> bool) -> Option<Entry> {
        let (ci, cj) = self.cell_of(p);
        let d2 = d * d;
        for j in cj.saturating_sub(1)..=(cj + 1).min(self.s.ncy - 1) {
            for i in ci.saturating_sub(1)..=(ci + 1).min(self.s.ncx - 1) {
                let near = |e: &&Entry| DVec2::from(e.p).distance_squared(p.into()) < d2 && conflicts(e);
                if let Some(e) = self.s.bins.iter(j * self.s.ncx + i).find(near) {
                    return Some(*e);
                }
            }
        }
        None
    }

    fn cell_index(&self, p: [f64; 2]) -> usize {
        let (ci, cj) = self.cell_of(p);
        cj * self.s.ncx + ci
    }

    fn insert(&mut self, e: Entry) {
        let idx = self.cell_index(e.p);
        self.s.bins.push(idx, e);
    }

    /// Grows a line from `seed` if it is a valid seed; queues it if kept. Returns whether a line was
    /// traced (kept or not).
    fn try_seed(&mut self, seed: [f64; 2]) -> bool {
        if self.s.total_points >= self.s.max_points
            || !self.tracer.rect.contains(seed)
            || self.any_near(seed, 0.99 * self.s.d_sep, |_| true)
        {
            return false;
        }
        let id = self.s.lines.len() as u32;
        let mark = self.s.bins.len();
        let (d_test, window) = (self.s.d_test, 2.0 * self.s.d_test);
        // The closure needs `self` mutably (to insert) and immutably (to test), so it works on a
        // temporary that is put back afterwards.
        let tracer = Tracer { field: self.tracer.field, rect: self.tracer.rect, params: self.tracer.params };
        let mut accept = |p: [f64; 2], s: f64| {
            let blocked = self.any_near(p, d_test, |e| e.line != id || (e.s - s).abs() > window);
            if !blocked {
                self.insert(Entry { p, line: id, s });
            }
            !blocked
        };
        let line = tracer.trace(seed, &mut accept);
        match line {
            Some(line) if line.length() >= self.s.min_length && line.len() >= 2 => {
                self.s.total_points += line.len();
                self.s.lines.push(line);
                self.s.queue.push_back(id as usize);
            }
            _ => self.s.bins.truncate(mark),
        }
        true
    }

    fn drain_queue(&mut self) {
        self.drain_within(&mut || true);
    }

    /// Tries seeds at `d_sep` on both sides of every point of every queued line, in queue order, until
    /// the queue is empty (true) or `more()`, asked after each point, says stop (false; the next call
    /// goes on from the next point).
    fn drain_within(&mut self, more: &mut impl FnMut() -> bool) -> bool {
        loop {
            let (l, k) = match self.s.current.take() {
                Some(at) => at,
                None => match self.s.queue.pop_front() {
                    Some(l) => (l, 0),
                    None => return true,
                },
            };
            let n = self.s.lines.get(l).map_or(0, Streamline::len);
            if k >= n {
                continue;
            }
            self.s.current = Some((l, k + 1));
            self.seed_beside(l, k, n);
            if !more() {
                return false;
            }
        }
    }

    /// Tries the two seeds beside point `k` of line `l` (of `n` points), along its normal.
    fn seed_beside(&mut self, l: usize, k: usize, n: usize) {
        let limited = l < self.s.seed_limited;
        // Line `l` is not modified while its seeds are tried (only new lines are added).
        let Some(pts) = self.s.lines.get(l).map(|line| &line.points) else { return };
        let (a, p, b) = (pts[k.saturating_sub(1)], pts[k], pts[(k + 1).min(n - 1)]);
        if limited && !self.s.seed_cells.get(self.cell_index(p)).copied().unwrap_or(false) {
            return;
        }
        let t = DVec2::from(b) - DVec2::from(a);
        let len = t.length();
        if len <= 0.0 || !len.is_finite() {
            return;
        }
        let nrm = t.perp() / len;
        for side in [1.0, -1.0] {
            self.try_seed((DVec2::from(p) + side * self.s.d_sep * nrm).to_array());
        }
    }
}

/// The shared RK4 tracer on the unit direction field.
struct Tracer<'a, D: ?Sized> {
    field: &'a D,
    rect: Rect,
    params: StreamlineParams,
}

impl<D: Dynamics + ?Sized> Tracer<'_, D> {
    /// Both halves through `seed`, or `None` if the seed is rejected (outside, stagnant, or by
    /// `accept`). `accept(p, s)` is asked for every point, with `s` its signed arc length from the seed;
    /// returning `false` stops that direction without adding `p`.
    fn trace(&self, seed: [f64; 2], accept: &mut impl FnMut([f64; 2], f64) -> bool) -> Option<Streamline> {
        if !self.rect.contains(seed) {
            return None;
        }
        let speed = velocity(self.field, seed.into()).length();
        if !(speed > self.params.min_speed && speed.is_finite()) || self.near_attractor(seed.into()) {
            return None;
        }
        if !accept(seed, 0.0) {
            return None;
        }
        let mut forward = Streamline { points: vec![seed], speeds: vec![speed] };
        self.half(&mut forward, 1.0, accept);
        let mut backward = Streamline::default();
        backward.points.push(seed);
        backward.speeds.push(speed);
        self.half(&mut backward, -1.0, accept);
        backward.points.reverse();
        backward.speeds.reverse();
        backward.points.pop();
        backward.speeds.pop();
        backward.points.extend_from_slice(&forward.points);
        backward.speeds.extend_from_slice(&forward.speeds);
        Some(backward)
    }

    fn near_attractor(&self, p: DVec2) -> bool {
        let a = self.field.attractor();
        match a {
            [ax, ay, ..] => p.distance_squared(DVec2::new(*ax, *ay)) <= self.params.attractor_radius.powi(2),
            _ => false,
        }
    }

    /// `sign * f / |f|`, `None` if stagnant or not finite.
    fn direction(&self, p: DVec2, sign: f64) -> Option<(DVec2, f64)> {
        let v = velocity(self.field, p);
        let speed = v.length();
        (speed > self.params.min_speed && speed.is_finite()).then(|| (sign * v / speed, speed))
    }

    /// Extends `line` (which holds the seed) in direction `sign`.
    fn half(&self, line: &mut Streamline, sign: f64, accept: &mut impl FnMut([f64; 2], f64) -> bool) {
        let h = self.params.step;
        let max_steps = (self.params.max_length / h).ceil() as usize;
        let Some(&seed) = line.points.last() else {
            return;
        };
        let seed = DVec2::from(seed);
        let Some((mut k1, _)) = self.direction(seed, sign) else {
            return;
        };
        let mut p = seed;
        let mut s = 0.0;
        for _ in 0..max_steps {
            let Some(step) = self.rk4(p, k1, sign) else {
                return;
            };
            let mut q = p + h * step;
            let mut clipped = false;
            if !self.rect.contains(q.to_array()) {
                let Some(t) = exit_fraction(&self.rect, p, q) else {
                    return;
                };
                q = p + t * (q - p);
                clipped = true;
            }
            let ds = p.distance(q);
            let next = self.direction(q, sign);
            let speed = match next {
                Some((_, sp)) => sp,
                None => velocity(self.field, q).length(),
            };
            if ds <= 0.0 || ds.is_nan() || !speed.is_finite() || !accept(q.to_array(), s + sign * ds) {
                return;
            }
            s += sign * ds;
            line.points.push(q.to_array());
            line.speeds.push(speed);
            p = q;
            let Some((k, _)) = next else {
                return;
            };
            if clipped || self.near_attractor(q) {
                return;
            }
            k1 = k;
        }
    }

    /// RK4 increment direction on the unit field from `p` with first stage `k1`; `None` if a stage is
    /// stagnant or turns by more than 30° from `k1`.
    fn rk4(&self, p: DVec2, k1: DVec2, sign: f64) -> Option<DVec2> {
        let h = self.params.step;
        let at = |k: DVec2, c: f64| p + c * h * k;
        let (k2, _) = self.direction(at(k1, 0.5), sign)?;
        let (k3, _) = self.direction(at(k2, 0.5), sign)?;
        let (k4, _) = self.direction(at(k3, 1.0), sign)?;
        if [k2, k3, k4].iter().any(|k| k.dot(k1) < COS_MAX_TURN) {
            return None;
        }
        Some((k1 + 2.0 * (k2 + k3) + k4) / 6.0)
    }
}

/// `cos 30°`: a step whose stage directions turn more than this stops the line (the curvature radius
/// is then below about two steps, so the fixed-step RK4 polyline would cut corners).
const COS_MAX_TURN: f64 = 0.866_025_403_784_438_6;

/// The largest `t in [0, 1]` with `p + t (q - p)` in `rect`, for `p` inside; `None` if degenerate.
fn exit_fraction(rect: &Rect, p: DVec2, q: DVec2) -> Option<f64> {
    let (min, max) = (rect.min(), rect.max());
    let mut t = 1.0f64;
    for k in 0..2 {
        let d = q[k] - p[k];
        if d > 0.0 && q[k] > max[k] {
            t = t.min((max[k] - p[k]) / d);
        } else if d < 0.0 && q[k] < min[k] {
            t = t.min((min[k] - p[k]) / d);
        }
    }
    (t > 0.0 && t.is_finite()).then_some(t.clamp(0.0, 1.0))
}

/// `f(p)` for a 2-D field: `p` and the result pass through stack arrays (`DVec2` is not a slice).
fn velocity<D: Dynamics + ?Sized>(field: &D, p: DVec2) -> DVec2 {
    let mut v = [0.0; 2];
    field.velocity_into(&p.to_array(), &mut v);
    DVec2::from(v)
}

fn check_planar<D: Dynamics + ?Sized>(field: &D) -> Result<()> {
    ensure_planar("field dimension (2-D only)", field)
}

/// `|a - b|` for points stored as arrays (`DVec2::distance`: `sqrt` of the squares, no `hypot` overflow
/// guard, several times cheaper; a distance or speed beyond 1e154 gives infinity, which the tracer
/// treats as "not finite" and stops).
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    DVec2::from(a).distance(b.into())
}

fn unit_interval(what: &'static str, value: f64) -> Result<()> {
    if value > 0.0 && value <= 1.0 {
        Ok(())
    } else {
        Err(Error::OutOfRange { what, value, allowed: "in (0, 1]" })
    }
}
