//! Updating evenly spaced streamlines after the field changed in some cells only.
//!
//! The app's field changes near the pen with every accepted point; retracing all lines each frame costs
//! the whole view's field work and reshuffles lines far from the change. [`respace_streamlines`] keeps
//! every part of the old lines outside the changed cells, continues the cut lines through the changed
//! region on the new field (re-joining a cut line where its continuation meets its own downstream
//! part), and fills what is left with new lines, all under the usual Jobard–Lefer spacing rules.

use glam::DVec2;

use super::{Entry, Rect, Spacing, Streamline, dist};
use crate::dynamics::Dynamics;
use crate::error::ensure_positive;
use crate::error::{Error, Result};

/// Flags on the cells of the separation grid of [`super::evenly_spaced_streamlines`] (cells of size
/// `d_sep` from `rect.min()`, `ceil(width / d_sep) x ceil(height / d_sep)`), marking where the field
/// changed since the lines were traced.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangedCells {
    min: [f64; 2],
    d_sep: f64,
    ncx: usize,
    ncy: usize,
    flags: Vec<bool>,
    count: usize,
}

impl ChangedCells {
    /// No cell flagged. Errors: [`Error::OutOfRange`] for `d_sep` not finite and > 0, or more than
    /// [`super::MAX_CELLS`] cells. O(cells).
    pub fn new(rect: &Rect, d_sep: f64) -> Result<Self> {
        ensure_positive("d_sep", d_sep)?;
        let ncx = (rect.width() / d_sep).ceil().max(1.0);
        let ncy = (rect.height() / d_sep).ceil().max(1.0);
        if ncx * ncy > super::MAX_CELLS as f64 {
            return Err(Error::OutOfRange {
                what: "d_sep",
                value: d_sep,
                allowed: "at most MAX_CELLS cells",
            });
        }
        let (ncx, ncy) = (ncx as usize, ncy as usize);
        Ok(Self { min: rect.min(), d_sep, ncx, ncy, flags: vec![false; ncx * ncy], count: 0 })
    }

    /// Flags every cell that overlaps the box `[lo, hi]` (clamped to the grid; a non-finite or empty
    /// box flags nothing). O(cells in the box).
    pub fn mark_box(&mut self, lo: [f64; 2], hi: [f64; 2]) {
        let range = |k: usize, n: usize| {
            let a = ((lo[k] - self.min[k]) / self.d_sep).floor();
            let b = ((hi[k] - self.min[k]) / self.d_sep).floor();
            (a <= b && b >= 0.0 && a < n as f64).then(|| (a.max(0.0) as usize, (b as usize).min(n - 1)))
        };
        let (Some((i0, i1)), Some((j0, j1))) = (range(0, self.ncx), range(1, self.ncy)) else { return };
        for j in j0..=j1 {
            for flag in &mut self.flags[j * self.ncx + i0..=j * self.ncx + i1] {
                self.count += usize::from(!*flag);
                *flag = true;
            }
        }
    }

    /// Number of flagged cells.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Flagged share of all cells, in [0, 1].
    pub fn fraction(&self) -> f64 {
        self.count as f64 / self.flags.len() as f64
    }

    /// The flags grown by one cell in every direction (3 x 3 neighbourhoods). O(cells).
    fn dilated(&self) -> Vec<bool> {
        let mut out = vec![false; self.flags.len()];
        for (idx, _) in self.flags.iter().enumerate().filter(|(_, f)| **f) {
            let (ci, cj) = (idx % self.ncx, idx / self.ncx);
            for j in cj.saturating_sub(1)..=(cj + 1).min(self.ncy - 1) {
                for i in ci.saturating_sub(1)..=(ci + 1).min(self.ncx - 1) {
                    out[j * self.ncx + i] = true;
                }
            }
        }
        out
    }
}

/// Evenly spaced streamlines of `field` over `rect`, updated from `old` (traced by
/// [`super::evenly_spaced_streamlines`] or by this function with the same `rect`, `d_sep` and `params`)
/// after the field changed only inside the `changed` cells.
///
/// Every run of consecutive old points outside the changed cells is kept as it is (runs shorter than
/// the minimum line length are dropped); a run cut by a changed cell is continued from its cut end on
/// the new field, and where a forward continuation comes within `d_test` of the start of another cut
/// run flowing the same way, the two are joined into one line. Seeds are then tried beside the points in
/// and next to the changed cells (and at those cells' centres), exactly as in the full algorithm, so the
/// result obeys the same guarantee: points of different lines are at least `d_test` apart.
///
/// Identity (what the caller must maintain): the field outside the changed cells is the one the kept
/// points were traced on. Callers that flag cells by a tolerance on the field's change should compare
/// against the field the lines were traced on, not the previous frame's, so changes cannot pile up.
///
/// Cost: O(old points) to split the old lines, plus the full algorithm's cost restricted to the
/// changed region and its one-cell border; `old` returned unchanged when no cell is flagged. Errors as
/// [`super::evenly_spaced_streamlines`], and [`Error::DimensionMismatch`] when `changed` was made for
/// another grid.
pub fn respace_streamlines<D: Dynamics + ?Sized>(
    field: &D,
    rect: &Rect,
    d_sep: f64,
    params: &super::ValidSpacingParams,
    old: &[Streamline],
    changed: &ChangedCells,
) -> Result<Vec<Streamline>> {
    let mut state = Spacing::new(field, rect, d_sep, params)?;
    let same_grid = changed.ncx == state.s.ncx
        && changed.ncy == state.s.ncy
        && changed.d_sep == d_sep
        && changed.min == rect.min();
    if !same_grid {
        return Err(Error::DimensionMismatch {
            what: "changed cells (grid of another rect or d_sep)",
            expected: state.s.ncx * state.s.ncy,
            got: changed.ncx * changed.ncy,
        });
    }
    if changed.count == 0 {
        return Ok(old.to_vec());
    }
    let cuts = state.adopt_runs(old, &changed.flags);
    let runs = state.s.lines.len();
    state.s.seed_cells = changed.dilated();
    state.s.seed_limited = runs;

    let mut joins: Vec<Option<usize>> = vec![None; runs];
    let mut joined_into = vec![false; runs];
    for a in 0..runs {
        if cuts[a].end {
            let joinable = |b: usize| b != a && b < runs && cuts[b].start && !joined_into[b];
            if let Some(b) = state.extend(a, 1.0, joinable) {
                joins[a] = Some(b);
                joined_into[b] = true;
            }
        }
    }
    for a in 0..runs {
        if cuts[a].start && !joined_into[a] {
            state.extend(a, -1.0, |_| false);
        }
    }
    state.s.queue.extend(0..runs);
    state.drain_queue();
    let sweep: Vec<usize> = (0..state.s.seed_cells.len()).filter(|&c| state.s.seed_cells[c]).collect();
    for cell in sweep {
        state.try_cell_centre(cell);
    }
    Ok(chain(std::mem::take(&mut state.s.lines), &joins, &joined_into))
}

/// Whether a kept run was cut at its start and at its end.
#[derive(Debug, Clone, Copy)]
struct Cut {
    start: bool,
    end: bool,
}

/// Concatenates `lines` along `joins` (run `a` continues into run `b`); lines not reached from a chain
/// head (cycles) are returned on their own. O(points).
fn chain(mut lines: Vec<Streamline>, joins: &[Option<usize>], joined_into: &[bool]) -> Vec<Streamline> {
    let n = lines.len();
    let mut used = vec![false; n];
    let mut out = Vec::with_capacity(n);
    for head in 0..n {
        if used[head] || joined_into.get(head).copied().unwrap_or(false) {
            continue;
        }
        used[head] = true;
        let mut line = std::mem::take(&mut lines[head]);
        let mut cur = head;
        while let Some(&Some(next)) = joins.get(cur) {
            if used[next] {
                break;
            }
            used[next] = true;
            let tail = std::mem::take(&mut lines[next]);
            line.points.extend(tail.points);
            line.speeds.extend(tail.speeds);
            cur = next;
        }
        out.push(line);
    }
    out.extend(lines.into_iter().zip(used).filter(|(_, u)| !u).map(|(l, _)| l));
    out
}

impl<D: Dynamics + ?Sized> Spacing<'_, D> {
    /// Adds the runs of `old` outside the flagged cells as lines (binned, arc length from each run's
    /// start); returns where each kept run was cut. Dropped short runs leave their cells to be re-seeded
    /// through the flags' dilation (they always touch a flagged cell). O(old points).
    fn adopt_runs(&mut self, old: &[Streamline], flags: &[bool]) -> Vec<Cut> {
        let mut cuts = Vec::new();
        self.s.bins.reserve(old.iter().map(Streamline::len).sum());
        for line in old {
            let inside: Vec<bool> =
                line.points.iter().map(|p| flags.get(self.cell_index(*p)).copied().unwrap_or(true)).collect();
            let mut k = 0;
            while k < line.len() {
                if inside[k] {
                    k += 1;
                    continue;
                }
                let start = k;
                while k < line.len() && !inside[k] {
                    k += 1;
                }
                let run = Streamline {
                    points: line.points[start..k].to_vec(),
                    speeds: line.speeds.get(start..k).map_or_else(|| vec![0.0; k - start], <[f64]>::to_vec),
                };
                if run.len() >= 2 && run.length() >= self.s.min_length {
                    cuts.push(Cut { start: start > 0, end: k < line.len() });
                    self.adopt(run);
                }
            }
        }
        cuts
    }

    /// Bins `line`'s points under a new id and keeps it. O(len).
    fn adopt(&mut self, line: Streamline) {
        let id = self.s.lines.len() as u32;
        let mut s = 0.0;
        for (k, &p) in line.points.iter().enumerate() {
            if k > 0 {
                s += dist(line.points[k - 1], p);
            }
            self.insert(Entry { p, line: id, s });
        }
        self.s.total_points += line.len();
        self.s.lines.push(line);
    }

    /// Continues line `id` from its end (`sign > 0`, downstream) or its start (`sign < 0`) under the
    /// spacing rules. Going downstream, meeting the first points of a line `b` with `joinable(b)`
    /// whose start flows the same way stops the continuation there and returns `b`.
    fn extend(&mut self, id: usize, sign: f64, joinable: impl Fn(usize) -> bool) -> Option<usize> {
        let line = self.s.lines.get(id)?;
        let (seed, s0) =
            if sign > 0.0 { (*line.points.last()?, line.length()) } else { (*line.points.first()?, 0.0) };
        let seed_speed =
            if sign > 0.0 { line.speeds.last() } else { line.speeds.first() }.copied().unwrap_or(0.0);
        let (d_test, window, step) = (self.s.d_test, 2.0 * self.s.d_test, self.tracer.params.step);
        let tracer =
            super::Tracer { field: self.tracer.field, rect: self.tracer.rect, params: self.tracer.params };
        let me = id as u32;
        let mut join = None;
        let mut prev = seed;
        let mut accept = |p: [f64; 2], s: f64| {
            let s = s0 + s;
            let blocker = self.first_near(p, d_test, |e| e.line != me || (e.s - s).abs() > window);
            match blocker {
                None => {
                    self.insert(Entry { p, line: me, s });
                    prev = p;
                    true
                }
                Some(e) => {
                    let b = e.line as usize;
                    if sign > 0.0
                        && e.s < 1.5 * step
                        && joinable(b)
                        && self.starts_along(b, [p[0] - prev[0], p[1] - prev[1]])
                    {
                        join = Some(b);
                    }
                    false
                }
            }
        };
        let mut ext = Streamline { points: vec![seed], speeds: vec![seed_speed] };
        tracer.half(&mut ext, sign, &mut accept);
        let added = ext.len().saturating_sub(1);
        self.s.total_points += added;
        if let Some(line) = self.s.lines.get_mut(id) {
            if sign > 0.0 {
                line.points.extend_from_slice(&ext.points[1..]);
                line.speeds.extend_from_slice(&ext.speeds[1..]);
            } else {
                let mut points: Vec<[f64; 2]> = ext.points[1..].iter().rev().copied().collect();
                let mut speeds: Vec<f64> = ext.speeds[1..].iter().rev().copied().collect();
                points.append(&mut line.points);
                speeds.append(&mut line.speeds);
                (line.points, line.speeds) = (points, speeds);
            }
        }
        join
    }

    /// Whether line `b` starts in roughly direction `d` (within 60 degrees).
    fn starts_along(&self, b: usize, d: [f64; 2]) -> bool {
        let Some(line) = self.s.lines.get(b) else { return false };
        let (Some(p0), Some(p1)) = (line.points.first(), line.points.get(1)) else { return false };
        let (t, d) = (DVec2::from(*p1) - DVec2::from(*p0), DVec2::from(d));
        let (nt, nd) = (t.length(), d.length());
        nt > 0.0 && nd > 0.0 && t.dot(d) >= 0.5 * nt * nd
    }
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    use super::*;
    use crate::dynamics::LinearDynamics;
    use crate::field::{SpacingParams, evenly_spaced_streamlines};

    /// The base system rotated by up to `angle` inside the disc of radius `radius` around `centre`
    /// (smoothly, and exactly unchanged outside); counts evaluations.
    struct Bumped {
        base: LinearDynamics,
        centre: [f64; 2],
        radius: f64,
        angle: f64,
        calls: Cell<usize>,
    }

    impl Dynamics for Bumped {
        fn dim(&self) -> usize {
            2
        }
        fn attractor(&self) -> &[f64] {
            self.base.attractor()
        }
        fn velocity_into(&self, x: &[f64], out: &mut [f64]) {
            self.calls.set(self.calls.get() + 1);
            self.base.velocity_into(x, out);
            let r = dist([x[0], x[1]], self.centre) / self.radius;
            if r < 1.0 {
                let a = self.angle * (1.0 - r * r).powi(2);
                let v = DVec2::from_angle(a).rotate(DVec2::new(out[0], out[1]));
                out[..2].copy_from_slice(&v.to_array());
            }
        }
    }

    fn setup(angle: f64) -> (Bumped, Rect, f64, super::super::ValidSpacingParams) {
        let base = LinearDynamics::planar(1.0, 0.4, [0.0, 0.0]).unwrap();
        let field = Bumped { base, centre: [0.8, 0.5], radius: 0.5, angle, calls: Cell::new(0) };
        let rect = Rect::new([-2.0, -1.5], [2.0, 1.5]).unwrap();
        let params = SpacingParams { seeds: vec![[0.1, 0.0]], step_ratio: 0.4, ..SpacingParams::default() };
        (field, rect, 0.1, params.check().unwrap())
    }

    fn points(lines: &[Streamline]) -> Vec<(usize, [f64; 2])> {
        lines.iter().enumerate().flat_map(|(i, l)| l.points.iter().map(move |p| (i, *p))).collect()
    }

    #[test]
    fn nothing_changed_returns_the_old_lines() {
        let (field, rect, d_sep, params) = setup(0.0);
        let old = evenly_spaced_streamlines(&field, &rect, d_sep, &params).unwrap();
        let changed = ChangedCells::new(&rect, d_sep).unwrap();
        assert_eq!(respace_streamlines(&field, &rect, d_sep, &params, &old, &changed).unwrap(), old);
    }

    #[test]
    fn a_local_change_retraces_only_near_it_and_keeps_the_spacing() {
        let (mut field, rect, d_sep, params) = setup(0.0);
        let old = evenly_spaced_streamlines(&field, &rect, d_sep, &params).unwrap();
        field.angle = 0.9;
        let (c, r) = (field.centre, field.radius);
        let mut changed = ChangedCells::new(&rect, d_sep).unwrap();
        changed.mark_box([c[0] - r, c[1] - r], [c[0] + r, c[1] + r]);
        assert!(changed.fraction() < 0.12, "{}", changed.fraction());

        field.calls.set(0);
        let full = evenly_spaced_streamlines(&field, &rect, d_sep, &params).unwrap();
        let full_calls = field.calls.replace(0);
        let new = respace_streamlines(&field, &rect, d_sep, &params, &old, &changed).unwrap();
        let local_calls = field.calls.get();
        assert!(local_calls * 4 < full_calls, "respace {local_calls} vs full {full_calls} evaluations");

        // The spacing guarantee between different lines.
        let d_test = 0.5 * d_sep;
        let pts = points(&new);
        for (a, &(la, pa)) in pts.iter().enumerate() {
            for &(lb, pb) in &pts[a + 1..] {
                assert!(
                    la == lb || dist(pa, pb) >= d_test * (1.0 - 1e-9),
                    "lines {la}, {lb} at {pa:?}, {pb:?}"
                );
            }
        }
        // Far from the change, every old point is still there.
        let far = |p: [f64; 2]| (p[0] - c[0]).abs().max((p[1] - c[1]).abs()) > r + 3.0 * d_sep;
        let kept: std::collections::HashSet<[u64; 2]> =
            pts.iter().map(|(_, p)| [p[0].to_bits(), p[1].to_bits()]).collect();
        for (_, p) in points(&old).into_iter().filter(|(_, p)| far(*p)) {
            assert!(kept.contains(&[p[0].to_bits(), p[1].to_bits()]), "old point {p:?} lost");
        }
        // Near it, the lines follow the new field.
        let mut near = 0;
        for line in &new {
            for w in line.points.windows(2) {
                let (a, b) = (DVec2::from(w[0]), DVec2::from(w[1]));
                let m = a.midpoint(b).to_array();
                let len = a.distance(b);
                if dist(m, c) < 0.9 * r && len > 1e-3 * d_sep {
                    let v = DVec2::from_slice(&field.velocity(&m));
                    let cos = (b - a).dot(v) / (len * v.length());
                    assert!(cos > 0.97, "segment at {m:?} off the new field: cos {cos}");
                    near += 1;
                }
            }
        }
        assert!(near > 50, "{near} segments near the change");
        // No holes: every probe is about as close to a line as with a full rebuild; few extra pieces.
        let gap = |lines: &[Streamline]| {
            let pts = points(lines);
            let mut worst = 0.0f64;
            for j in 0..30 {
                for i in 0..40 {
                    let q = [-1.95 + 0.1 * f64::from(i), -1.45 + 0.1 * f64::from(j)];
                    worst = worst.max(pts.iter().map(|(_, p)| dist(*p, q)).fold(f64::INFINITY, f64::min));
                }
            }
            worst
        };
        let (g_new, g_full) = (gap(&new), gap(&full));
        assert!(g_new <= g_full.max(d_sep) + 0.5 * d_sep, "largest gap {g_new} vs full rebuild {g_full}");
        assert!(
            new.len() <= full.len() + full.len() / 4 + 3,
            "{} lines vs {} in a full rebuild",
            new.len(),
            full.len()
        );
    }

    #[test]
    fn changed_cells_of_another_grid_are_an_error() {
        let (field, rect, d_sep, params) = setup(0.0);
        let mut other = ChangedCells::new(&rect, 2.0 * d_sep).unwrap();
        other.mark_box([0.0, 0.0], [0.1, 0.1]);
        assert!(respace_streamlines(&field, &rect, d_sep, &params, &[], &other).is_err());
        assert!(ChangedCells::new(&rect, f64::NAN).is_err());
        let mut c = ChangedCells::new(&rect, d_sep).unwrap();
        c.mark_box([f64::NAN, 0.0], [1.0, 1.0]);
        c.mark_box([5.0, 5.0], [6.0, 6.0]);
        assert_eq!(c.count(), 0);
        c.mark_box([-10.0, -10.0], [10.0, 10.0]);
        assert_eq!(c.fraction(), 1.0);
    }
}
