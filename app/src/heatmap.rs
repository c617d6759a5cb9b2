//! Modulation grid -> texture: the GP influence in copper, or signed heat maps of phi or kappa.
//!
//! The image has one texel per grid node (row 0 = the top of the world), uploaded once per rebuild of
//! the render data and drawn stretched over the grid's world rectangle with linear filtering.

use egui::emath::RectTransform;
use egui::{Color32, ColorImage, Painter, Rect, TextureHandle, TextureOptions, pos2};
use glam::DVec2;

use gpmds::model::ModulationGrid;

use super::canvas::screen_of;
use super::colormap::{copper_overlay, diverging_overlay};
use super::layer::{Layer, PaintCx};

/// Which scalar the colour layer shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeatLayer {
    /// GP influence `a(x)^T 1` (about 1 on the data, 0 far away), copper.
    #[default]
    Influence,
    /// Rotation angle phi(x), blue (clockwise) to red (counter-clockwise), +-90 degrees full scale.
    Phi,
    /// Speed change kappa(x), blue (slower) to red (faster), +-1 full scale.
    Kappa,
    /// No colour layer.
    Off,
}

impl HeatLayer {
    /// All layers, for the panel.
    pub const ALL: [HeatLayer; 4] = [HeatLayer::Influence, HeatLayer::Phi, HeatLayer::Kappa, HeatLayer::Off];

    /// Short label.
    pub fn label(self) -> &'static str {
        match self {
            HeatLayer::Influence => "influence",
            HeatLayer::Phi => "phi (rotation)",
            HeatLayer::Kappa => "kappa (speed)",
            HeatLayer::Off => "off",
        }
    }
}

/// Colour of one node for `layer`. O(1).
fn colour(layer: HeatLayer, grid: &ModulationGrid, k: usize) -> Color32 {
    let get = |c: &[f64]| c.get(k).copied().unwrap_or(0.0) as f32;
    match layer {
        HeatLayer::Influence => copper_overlay(get(&grid.influence)),
        HeatLayer::Phi => diverging_overlay(get(&grid.phi) / std::f32::consts::FRAC_PI_2),
        HeatLayer::Kappa => diverging_overlay(get(&grid.kappa)),
        HeatLayer::Off => Color32::TRANSPARENT,
    }
}

/// The grid as an image for `layer` (row-flipped so north is up). O(nodes).
pub fn image(grid: &ModulationGrid, layer: HeatLayer) -> ColorImage {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut pixels = Vec::with_capacity(nx * ny);
    for row in 0..ny {
        let j = ny - 1 - row;
        pixels.extend((0..nx).map(|i| colour(layer, grid, j * nx + i)));
    }
    ColorImage::new([nx, ny], pixels)
}

/// A texture kept in step with the render data (re-uploaded only when `stamp` or the layer changes).
#[derive(Default)]
pub struct HeatTexture {
    handle: Option<TextureHandle>,
    stamp: Option<(u64, HeatLayer)>,
}

impl HeatTexture {
    /// Paints `grid` as `layer` under `to_screen`; `stamp` identifies the grid (e.g. the rebuild count).
    /// Upload O(nodes) when stale, else O(1).
    pub fn paint(
        &mut self,
        ctx: &egui::Context,
        painter: &Painter,
        grid: &ModulationGrid,
        stamp: u64,
        layer: HeatLayer,
        to_screen: &RectTransform,
    ) {
        if layer == HeatLayer::Off || grid.nx < 2 || grid.ny < 2 {
            return;
        }
        if self.stamp != Some((stamp, layer)) || self.handle.is_none() {
            let img = image(grid, layer);
            match &mut self.handle {
                Some(h) => h.set(img, TextureOptions::LINEAR),
                None => self.handle = Some(ctx.load_texture("gpmds-heat", img, TextureOptions::LINEAR)),
            }
            self.stamp = Some((stamp, layer));
        }
        let Some(h) = &self.handle else { return };
        // Texel centres sit on the nodes: the image spans half a step beyond the outer nodes.
        let (origin, step) = (DVec2::from(grid.origin), DVec2::from(grid.step));
        let half = 0.5 * step;
        let low = origin - half;
        let high = origin + DVec2::new((grid.nx - 1) as f64, (grid.ny - 1) as f64) * step + half;
        let rect =
            Rect::from_two_pos(screen_of(to_screen, [low.x, high.y]), screen_of(to_screen, [high.x, low.y]));
        let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
        painter.image(h.id(), rect, uv, Color32::WHITE);
    }
}

impl Layer for HeatTexture {
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool {
        HeatTexture::paint(self, cx.ctx, cx.painter, &cx.data.grid, cx.stamp, cx.display.heat, cx.to_screen);
        false
    }
}
