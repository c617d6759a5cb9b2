//! Animated particles flowing along the reshaped field (a fieldplay-like look).
//!
//! Each particle is advected with explicit Euler steps on the cached [`GridField`](gpmds::render::GridField)
//! (O(1) per step, whatever M is), lives a random number of frames, and is drawn as a short streak
//! `x -> x - v tau` that fades in and out with its age. Respawn positions come from a small
//! deterministic xorshift generator, so runs are reproducible.

use egui::emath::RectTransform;
use egui::{Color32, Painter, Shape, Stroke};
use glam::DVec2;

use gpmds::dynamics::Dynamics;

use super::canvas::screen_of;
use super::layer::{Layer, PaintCx};
use gpmds::geometry;

/// Most particles (density 1).
pub const MAX_PARTICLES: usize = 4000;
/// Streak length in seconds of flow.
const TAU: f64 = 0.06;

#[derive(Debug, Clone, Copy)]
struct Particle {
    x: DVec2,
    age: u32,
    life: u32,
}

/// The particle system.
#[derive(Debug, Clone)]
pub struct Particles {
    items: Vec<Particle>,
    rng: u64,
}

impl Default for Particles {
    fn default() -> Self {
        Self { items: Vec::new(), rng: 0x9E37_79B9_7F4A_7C15 }
    }
}

impl Particles {
    fn next(&mut self) -> f64 {
        // xorshift64*
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        (self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn spawn(&mut self, area: &geometry::Rect) -> Particle {
        let (u, v, l) = (self.next(), self.next(), self.next());
        Particle { x: area.lerp(u, v).into(), age: 0, life: 40 + (l * 80.0) as u32 }
    }

    /// Number of live particles.
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Keeps `count` particles inside `area` and advances them by `dt` seconds on `field`. O(count).
    pub fn step(&mut self, field: &dyn Dynamics, area: &geometry::Rect, count: usize, dt: f64) {
        let count = count.min(MAX_PARTICLES);
        self.items.truncate(count);
        while self.items.len() < count {
            let mut p = self.spawn(area);
            p.age = (self.next() * f64::from(p.life)) as u32;
            self.items.push(p);
        }
        for k in 0..self.items.len() {
            let p = self.items[k];
            let v = velocity(field, p.x);
            let x = p.x + dt * v;
            let dead = p.age >= p.life || !area.contains(x.to_array()) || !v.is_finite();
            self.items[k] = if dead { self.spawn(area) } else { Particle { x, age: p.age + 1, ..p } };
        }
    }

    /// Paints the streaks. O(count).
    pub fn paint(&self, painter: &Painter, field: &dyn Dynamics, to_screen: &RectTransform) {
        let mut shapes = Vec::with_capacity(self.items.len());
        for p in &self.items {
            let v = velocity(field, p.x);
            let a = screen_of(to_screen, p.x.to_array());
            let b = screen_of(to_screen, (p.x - TAU * v).to_array());
            let t = f64::from(p.age) / f64::from(p.life.max(1));
            let fade = (4.0 * t * (1.0 - t)).clamp(0.0, 1.0);
            let c = Color32::from_rgba_unmultiplied(225, 240, 255, (200.0 * fade) as u8);
            shapes.push(Shape::line_segment([b, a], Stroke::new(1.6, c)));
        }
        painter.extend(shapes);
    }
}

/// `f(x)` of a 2-D field at a glam point (converted by value at the slice API, no allocation). O(f).
fn velocity(field: &dyn Dynamics, x: DVec2) -> DVec2 {
    let mut v = [0.0; 2];
    field.velocity_into(&x.to_array(), &mut v);
    DVec2::from(v)
}

impl Layer for Particles {
    /// Steps the particles on the render data's field and paints them; with the layer off, empties
    /// the set.
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        if !cx.display.particles {
            self.step(&cx.field, &cx.visible, 0, 0.0);
            return false;
        }
        let area = cx.visible.expand(0.02);
        let count =
            (f64::from(cx.display.particle_density) * MAX_PARTICLES as f64 * f64::from(cx.rect.area())
                / 1.0e6) as usize;
        self.step(&cx.field, &area, count, cx.dt);
        Particles::paint(self, cx.painter, &cx.field, cx.to_screen);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpmds::dynamics::LinearDynamics;

    #[test]
    fn particles_stay_inside_and_follow_the_flow() {
        let sys = LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap();
        let area = geometry::Rect::UNIT;
        let mut ps = Particles::default();
        ps.step(&sys, &area, 100, 0.0);
        assert_eq!(ps.len(), 100);
        let r0: f64 = ps.items.iter().map(|p| p.x.length()).sum();
        ps.step(&sys, &area, 100, 0.05);
        assert!(ps.items.iter().all(|p| area.contains(p.x.to_array())));
        let r1: f64 = ps.items.iter().filter(|p| p.age > 0).map(|p| p.x.length()).sum();
        let n1 = ps.items.iter().filter(|p| p.age > 0).count() as f64;
        assert!(r1 / n1 < r0 / 100.0 + 0.2, "particles must move inwards on a stable node");
        ps.step(&sys, &area, 10, 0.05);
        assert_eq!(ps.len(), 10);
    }
}
