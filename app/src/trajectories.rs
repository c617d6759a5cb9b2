//! Launched example trajectories: a rollout of the reshaped model from a clicked point, drawn as a
//! polyline with a dot that travels along it in real time.

use egui::emath::RectTransform;
use egui::{Color32, Painter, Pos2, Shape, Stroke};
use glam::DVec2;

use gpmds::dynamics::Dynamics;
use gpmds::integrate::{Method, RolloutParams, rollout};

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};

/// Most trajectories kept at once (the oldest is dropped).
pub const MAX_TRAJECTORIES: usize = 32;

/// One launched rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Points of the rollout, start first.
    pub points: Vec<[f64; 2]>,
    /// Time of each point (seconds from the start).
    pub times: Vec<f64>,
    /// App time (seconds) when it was launched.
    pub launched_at: f64,
}

impl Trajectory {
    /// The rollout of `field` from `start` (RK4, step 0.01 s, horizon 40 s). Cost O(steps) field
    /// evaluations (at most 4000 steps). `None` if the core rejects the start.
    pub fn launch(field: &dyn Dynamics, start: [f64; 2], now: f64) -> Option<Self> {
        let params = RolloutParams {
            method: Method::Rk4,
            step: 0.01,
            horizon: 40.0,
            max_steps: 4000,
            attractor_radius: 1e-3,
            escape_radius: 1e3,
        }
        .check()
        .ok()?;
        let r = rollout(field, &start, &params).ok()?;
        let points: Vec<[f64; 2]> = r.iter_points().filter_map(|p| Some([*p.first()?, *p.get(1)?])).collect();
        (points.len() >= 2).then(|| Self { points, times: r.times().to_vec(), launched_at: now })
    }

    /// Position of the travelling dot at app time `now` (linear between recorded points), and whether
    /// it is still moving. O(log len).
    pub fn dot(&self, now: f64) -> ([f64; 2], bool) {
        let t = (now - self.launched_at).max(0.0);
        let (Some(first), Some(last), Some(t_end)) =
            (self.points.first(), self.points.last(), self.times.last())
        else {
            return ([0.0, 0.0], false);
        };
        if t >= *t_end {
            return (*last, false);
        }
        let k = self.times.partition_point(|&s| s <= t).max(1);
        let (Some(a), Some(b)) = (self.points.get(k - 1), self.points.get(k)) else { return (*first, false) };
        let (ta, tb) = (self.times[k - 1], self.times[k]);
        let f = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
        (DVec2::from(*a).lerp_monotonic(DVec2::from(*b), f).to_array(), true)
    }
}

/// Paints every trajectory (black line with a light halo, so it reads on dark and copper) and its dot;
/// returns whether any dot is still moving (the caller keeps repainting). O(total points).
pub fn paint(painter: &Painter, trajectories: &[Trajectory], to_screen: &RectTransform, now: f64) -> bool {
    let mut moving = false;
    for tr in trajectories {
        let pts: Vec<Pos2> = tr.points.iter().map(|p| screen_of(to_screen, *p)).collect();
        painter.add(Shape::line(
            pts.clone(),
            Stroke::new(4.0, Color32::from_rgba_unmultiplied(235, 235, 240, 150)),
        ));
        painter.add(Shape::line(pts.clone(), Stroke::new(2.0, Color32::BLACK)));
        if let Some(start) = pts.first() {
            painter.circle(*start, 3.5, Color32::BLACK, Stroke::new(1.5, Color32::WHITE));
        }
        let (at, m) = tr.dot(now);
        moving |= m;
        let p = screen_of(to_screen, at);
        painter.circle(p, 5.5, Color32::BLACK, Stroke::new(2.0, Color32::from_rgb(250, 250, 255)));
    }
    moving
}

/// The launched trajectories.
impl Layer for Vec<Trajectory> {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        paint(cx.painter, self, cx.to_screen, cx.now)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpmds::dynamics::LinearDynamics;

    #[test]
    fn launch_reaches_the_attractor_and_the_dot_moves_in_time() {
        let sys = LinearDynamics::planar(1.0, 0.3, [0.0, 0.0]).unwrap();
        let tr = Trajectory::launch(&sys, [1.0, 1.0], 10.0).unwrap();
        let end = tr.points.last().unwrap();
        assert!(end[0].hypot(end[1]) < 0.01, "{end:?}");
        let (p0, moving0) = tr.dot(10.0);
        assert_eq!(p0, [1.0, 1.0]);
        assert!(moving0);
        let (p1, _) = tr.dot(10.5);
        assert!(p1[0].hypot(p1[1]) < p0[0].hypot(p0[1]));
        let (p2, moving2) = tr.dot(1000.0);
        assert_eq!(p2, *end);
        assert!(!moving2);
    }
}
