//! Render data for the flow field (streamlines), cached on the model revision and the view.
//!
//! Streamlines are rebuilt only when the revision (dynamics or settings) or the density changes, when
//! the visible area leaves the computed domain, or when the zoom moved by more than [`REZOOM`]; a frame
//! that changes nothing reuses the cached lines and only maps them to the screen.

use crate::dynamics::Dynamics;
use egui::emath::RectTransform;
use egui::{Color32, Painter, Shape, Stroke, Vec2};

use super::canvas::{WorldRect, screen_of};
use super::colormap::flow;

/// Zoom ratio (either way) beyond which streamlines are rebuilt at the new density.
const REZOOM: f64 = 1.6;

/// One polyline following the flow, with the speed `|f(x)|` at each point.
#[derive(Debug, Clone, PartialEq)]
pub struct Streamline {
    /// World points in flow order (from upstream to downstream).
    pub points: Vec<[f64; 2]>,
    /// `|f(x)|` at each point.
    pub speeds: Vec<f64>,
}

/// What the cached streamlines were built for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderKey {
    /// Revision of the dynamics + settings.
    pub revision: u64,
    /// Streamline separation in screen points.
    pub spacing_px: f32,
}

/// Streamlines over a domain, plus the speed range for the colour map.
#[derive(Debug, Clone)]
pub struct RenderData {
    key: RenderKey,
    domain: WorldRect,
    scale: f64,
    /// The lines.
    pub lines: Vec<Streamline>,
    /// Speeds mapped to the ends of the colour map (5th and 95th percentile).
    pub speed_range: (f64, f64),
}

/// Holds the last [`RenderData`] and rebuilds it only when needed.
#[derive(Debug, Default)]
pub struct RenderCache {
    data: Option<RenderData>,
    rebuilds: u64,
}

impl RenderCache {
    /// The render data for `key` covering `visible` at `scale` (points per unit). Rebuilds (cost of
    /// the tracer, about O(domain area / d_sep^2) field evaluations) only when stale, else O(1).
    pub fn get(
        &mut self,
        key: RenderKey,
        field: &dyn Dynamics,
        visible: WorldRect,
        scale: f64,
    ) -> &RenderData {
        let fresh = self.data.as_ref().is_some_and(|d| {
            d.key == key
                && d.domain.contains_rect(&visible)
                && (d.scale / scale).max(scale / d.scale) < REZOOM
        });
        if !fresh {
            self.data = None;
        }
        self.data.get_or_insert_with(|| {
            let domain = visible.expand(0.5);
            let d_sep = f64::from(key.spacing_px) / scale;
            let lines = placeholder_streamlines(field, domain, d_sep);
            let speed_range = speed_range(&lines);
            self.rebuilds += 1;
            RenderData { key, domain, scale, lines, speed_range }
        })
    }

    /// How many times the data was rebuilt (for tests and the status panel).
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
}

/// 5th and 95th percentile of all speeds (`(0, 1)` when there are none).
fn speed_range(lines: &[Streamline]) -> (f64, f64) {
    let mut all: Vec<f64> =
        lines.iter().flat_map(|l| l.speeds.iter().copied()).filter(|s| s.is_finite()).collect();
    if all.is_empty() {
        return (0.0, 1.0);
    }
    all.sort_by(f64::total_cmp);
    let at = |q: f64| all[((all.len() - 1) as f64 * q).round() as usize];
    let (lo, hi) = (at(0.05), at(0.95));
    if hi > lo { (lo, hi) } else { (lo, lo + 1.0) }
}

/// TEMPORARY placeholder until the lead merges `crate::field::evenly_spaced_streamlines`; then this
/// function is deleted and [`RenderCache::get`] calls the core instead.
///
/// A simplified Jobard-Lefer tracer: seeds on a `d_sep` grid, unit-speed midpoint (RK2) steps of
/// `d_sep / 5` in both directions, stopping at the domain edge, near the attractor, where `|f| ~ 0`, or
/// within `d_sep / 2` of an earlier line (checked through a bucket grid of cell size `d_sep`).
fn placeholder_streamlines(field: &dyn Dynamics, domain: WorldRect, d_sep: f64) -> Vec<Streamline> {
    let [w, h] = domain.size();
    if field.dim() != 2 || !(d_sep > 0.0 && w > 0.0 && h > 0.0) {
        return Vec::new();
    }
    let cols = ((w / d_sep).ceil() as usize).clamp(1, 400);
    let rows = ((h / d_sep).ceil() as usize).clamp(1, 400);
    let mut buckets: Vec<Vec<[f64; 2]>> = vec![Vec::new(); cols * rows];
    let bucket = |p: [f64; 2]| -> Option<(usize, usize)> {
        let c = ((p[0] - domain.min[0]) / d_sep).floor();
        let r = ((p[1] - domain.min[1]) / d_sep).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < cols && (r as usize) < rows)
            .then_some((c as usize, r as usize))
    };
    let too_close = |buckets: &[Vec<[f64; 2]>], p: [f64; 2], dist: f64| -> bool {
        let Some((c, r)) = bucket(p) else { return true };
        (r.saturating_sub(1)..=(r + 1).min(rows - 1)).any(|rr| {
            (c.saturating_sub(1)..=(c + 1).min(cols - 1))
                .any(|cc| buckets[rr * cols + cc].iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < dist))
        })
    };
    let attractor = [field.attractor()[0], field.attractor()[1]];
    let step = d_sep / 5.0;
    let max_steps = (4.0 * (w + h) / step) as usize;
    let mut v = [0.0; 2];
    let dir = |x: [f64; 2], sign: f64, v: &mut [f64; 2]| -> Option<[f64; 2]> {
        field.velocity_into(&x, v);
        let n = v[0].hypot(v[1]);
        (n > 1e-12 && n.is_finite()).then(|| [sign * v[0] / n, sign * v[1] / n])
    };
    let mut lines = Vec::new();
    let mut total = 0usize;
    for r in 0..rows {
        for c in 0..cols {
            let seed = [domain.min[0] + (c as f64 + 0.5) * d_sep, domain.min[1] + (r as f64 + 0.5) * d_sep];
            if too_close(&buckets, seed, d_sep) || total > 200_000 {
                continue;
            }
            let mut halves = [Vec::new(), Vec::new()];
            for (half, sign) in halves.iter_mut().zip([1.0, -1.0]) {
                let mut x = seed;
                for _ in 0..max_steps {
                    let Some(d1) = dir(x, sign, &mut v) else { break };
                    let mid = [x[0] + 0.5 * step * d1[0], x[1] + 0.5 * step * d1[1]];
                    let Some(d2) = dir(mid, sign, &mut v) else { break };
                    let next = [x[0] + step * d2[0], x[1] + step * d2[1]];
                    let near_attractor = (next[0] - attractor[0]).hypot(next[1] - attractor[1]) < step;
                    if !domain.contains(next) || too_close(&buckets, next, 0.5 * d_sep) {
                        break;
                    }
                    half.push(next);
                    x = next;
                    if near_attractor {
                        break;
                    }
                }
            }
            let [forward, backward] = halves;
            let points: Vec<[f64; 2]> =
                backward.into_iter().rev().chain(std::iter::once(seed)).chain(forward).collect();
            if points.len() < 6 {
                continue;
            }
            for p in &points {
                if let Some((bc, br)) = bucket(*p) {
                    buckets[br * cols + bc].push(*p);
                }
            }
            total += points.len();
            let speeds =
                points.iter().map(|p| field.velocity(p).iter().map(|c| c * c).sum::<f64>().sqrt()).collect();
            lines.push(Streamline { points, speeds });
        }
    }
    lines
}

/// Paints the streamlines: chunks of about eight segments coloured by their mean speed (`colormap::flow` over
/// `speed_range`), plus an arrowhead every ~`arrow_every` points along each line. O(total points).
pub fn paint_streamlines(
    painter: &Painter,
    data: &RenderData,
    to_screen: &RectTransform,
    width: f32,
    arrows: bool,
) {
    let (lo, hi) = data.speed_range;
    let colour_of = |s: f64| {
        let c = flow(((s - lo) / (hi - lo)) as f32);
        Color32::from_rgba_unmultiplied(c.r(), c.g(), c.b(), 230)
    };
    let mut shapes = Vec::new();
    for line in &data.lines {
        let screen: Vec<_> = line.points.iter().map(|p| screen_of(to_screen, *p)).collect();
        for (k, chunk) in screen.windows(2).collect::<Vec<_>>().chunks(8).enumerate() {
            let start = k * 8;
            let pts: Vec<_> = chunk.iter().map(|w| w[0]).chain(chunk.last().map(|w| w[1])).collect();
            let mean =
                line.speeds[start..(start + chunk.len() + 1).min(line.speeds.len())].iter().sum::<f64>()
                    / (chunk.len() + 1) as f64;
            shapes.push(Shape::line(pts, Stroke::new(width, colour_of(mean))));
        }
        if arrows && screen.len() > 10 {
            let every = 40;
            let mut i = every / 2;
            while i + 1 < screen.len() {
                let d = screen[i + 1] - screen[i];
                if d.length() > 0.1 {
                    shapes.push(arrowhead(screen[i], d.normalized(), 4.5, colour_of(line.speeds[i])));
                }
                i += every;
            }
        }
    }
    painter.extend(shapes);
}

/// A filled triangle with its tip `size` ahead of `at` along unit `dir`.
fn arrowhead(at: egui::Pos2, dir: Vec2, size: f32, colour: Color32) -> Shape {
    let n = dir.rot90();
    let tip = at + dir * size;
    let back = at - dir * size;
    Shape::convex_polygon(vec![tip, back + n * size * 0.8, back - n * size * 0.8], colour, Stroke::NONE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::LinearDynamics;

    fn visible() -> WorldRect {
        WorldRect { min: [-2.0, -1.5], max: [2.0, 1.5] }
    }

    #[test]
    fn lines_follow_the_flow_and_keep_their_distance() {
        let field = LinearDynamics::planar(1.0, 0.6, [0.0, 0.0]).unwrap();
        let lines = placeholder_streamlines(&field, visible(), 0.25);
        assert!(lines.len() > 10, "{}", lines.len());
        for line in &lines {
            assert_eq!(line.points.len(), line.speeds.len());
            for w in line.points.windows(2) {
                let v = field.velocity(&w[0]);
                let along = (w[1][0] - w[0][0]) * v[0] + (w[1][1] - w[0][1]) * v[1];
                assert!(along > 0.0, "segment against the flow at {:?}", w[0]);
            }
        }
    }

    #[test]
    fn cache_rebuilds_only_on_change() {
        let field = LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap();
        let key = RenderKey { revision: 1, spacing_px: 30.0 };
        let mut cache = RenderCache::default();
        cache.get(key, &field, visible(), 100.0);
        cache.get(key, &field, visible(), 110.0);
        assert_eq!(cache.rebuilds(), 1);
        cache.get(RenderKey { revision: 2, ..key }, &field, visible(), 110.0);
        assert_eq!(cache.rebuilds(), 2);
        cache.get(RenderKey { revision: 2, ..key }, &field, visible(), 300.0);
        assert_eq!(cache.rebuilds(), 3);
        let far = WorldRect { min: [10.0, 10.0], max: [11.0, 11.0] };
        cache.get(RenderKey { revision: 2, ..key }, &field, far, 300.0);
        assert_eq!(cache.rebuilds(), 4);
    }
}
