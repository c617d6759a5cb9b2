//! The paint layers: one small trait over one shared paint context.
//!
//! Each frame the canvas builds a [`PaintCx`] (the painter, the world -> screen map, the render data,
//! the session) and hands it to every layer in order, bottom to top (`canvas_frame.rs`). A layer
//! paints only from the context and its own state. Adding a layer is a type implementing [`Layer`]
//! in its own file plus one entry in that order.

use egui::emath::RectTransform;
use egui::{Painter, Rect};

use super::controls::DisplaySettings;
use gpmds::field::Streamline;
use gpmds::geometry;
use gpmds::interactive::demos::LoadedDemos;
use gpmds::render::{FieldData, GridField};
use gpmds::session::Session;

/// What every layer sees this frame.
pub struct PaintCx<'a> {
    /// For textures.
    pub ctx: &'a egui::Context,
    /// Clipped to the canvas.
    pub painter: &'a Painter,
    /// The canvas (screen points).
    pub rect: Rect,
    /// World -> screen.
    pub to_screen: &'a RectTransform,
    /// The world rectangle on screen, and points per world unit.
    pub visible: geometry::Rect,
    pub scale: f64,
    /// Which layers are on, and how they look.
    pub display: DisplaySettings,
    /// egui's clock (s) and this frame's step (s, clamped).
    pub now: f64,
    pub dt: f64,
    /// The document: strokes, points, the model's base.
    pub session: &'a Session,
    /// The picked point, if any.
    pub picked: Option<usize>,
    /// Render data of the model shown, its field, and the render counter it was built at.
    pub data: &'a FieldData,
    pub field: GridField<'a>,
    pub stamp: u64,
    /// The original dynamics' streamlines (empty unless the overlay is on).
    pub base_lines: &'a [Streamline],
    /// Loaded demonstrations, if any.
    pub demos: Option<&'a LoadedDemos>,
}

/// One layer of the canvas picture.
pub trait Layer {
    /// Paints this frame's part; true if the layer animates (it needs another frame soon).
    fn paint(&mut self, cx: &PaintCx<'_>) -> bool;
}
