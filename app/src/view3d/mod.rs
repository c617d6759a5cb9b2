//! The 3-D view (the seed's Fig. 1): a 3-D session of its own, an orbit camera, trajectories coloured
//! by whether they pass through the reshaped region, the influence surface (a level set of the GP's
//! predictive variance, sliced by a movable plane), and strokes drawn on a plane the user places.
//!
//! [`Space`] owns everything 3-D: the 3-D [`Session`] (history, undo/redo, save/load go through it
//! like the 2-D one), the camera, the starts and the [`Scene`] derived from the model. The 2-D canvas
//! and its document are untouched; the app shows one view or the other.

mod bench;
mod input;
mod paint;
mod panel;

use glam::DVec3;
use gpmds::demo_csv::CsvDemos;
use gpmds::demonstration::median_speed;
use gpmds::dynamics::Dynamics as _;
use gpmds::scene3d::camera::{OrbitCamera, Plane};
use gpmds::scene3d::{Scene, SceneStatus, SpatialReport, fig1};
use gpmds::session::{Session, UndoStart};

pub use input::Tool;
pub use panel::{PlaneChoice, SpaceChanges, panel};

use super::layout::record;
use super::{AppError, Messages};
use gpmds::interactive::status::WidgetRects;

/// Wall time a frame gives to rebuilding trajectories and the surface (ms).
pub const SCENE_BUDGET_MS: f64 = 6.0;
/// Most launched trajectories kept (the oldest go first).
pub const MAX_LAUNCHED: usize = 24;

/// `x` as a 3-D point, if it has three coordinates.
pub fn vec3(x: &[f64]) -> Option<DVec3> {
    match *x {
        [a, b, c] => Some(DVec3::new(a, b, c)),
        _ => None,
    }
}

/// The coordinate at fraction `at` (clamped to 0..1) of `bounds` along `axis` (clamped to 0..=2).
pub fn along_axis(bounds: ([f64; 3], [f64; 3]), axis: usize, at: f64) -> f64 {
    let axis = axis.min(2);
    bounds.0[axis] + at.clamp(0.0, 1.0) * (bounds.1[axis] - bounds.0[axis])
}

/// Which view the central area shows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ViewKind {
    /// The 2-D canvas.
    #[default]
    Planar,
    /// The 3-D view.
    Spatial,
}

impl ViewKind {
    /// `"2d"` or `"3d"`, as `gpmdsStatus()` reports it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Planar => "2d",
            Self::Spatial => "3d",
        }
    }
}

/// The slicing plane: `axis`-aligned (0 = x, 1 = y, 2 = z) at `at` (a fraction 0..1 of the shown box);
/// the surface is kept on the plane's far side from the camera, so the cut opens it to the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slice {
    /// Slicing on.
    pub on: bool,
    /// Axis index.
    pub axis: usize,
    /// Position along the axis, 0..1 of the box.
    pub at: f64,
}

impl Default for Slice {
    fn default() -> Self {
        Self { on: false, axis: 1, at: 0.5 }
    }
}

/// Everything the 3-D view owns.
pub struct Space {
    session: Session,
    /// Bumped when what is shown changes without a model revision (session replaced, undo/redo).
    epoch: u64,
    /// The box shown (and the volume's extent).
    bounds: ([f64; 3], [f64; 3]),
    /// The camera (orbit, zoom, pan).
    pub camera: OrbitCamera,
    /// Starts of the trajectories: the example's (or the loaded strokes') first, then the launched.
    starts: Vec<[f64; 3]>,
    /// How many of `starts` are the example's.
    fixed_starts: usize,
    scene: Scene,
    last_status: SceneStatus,
    /// What a primary drag does.
    pub tool: Tool,
    /// Where strokes are drawn.
    pub plane: PlaneChoice,
    /// The slicing plane of the surface.
    pub slice: Slice,
    /// Whether the influence surface is drawn.
    pub show_surface: bool,
    input: input::InputState,
    paint: paint::PaintCache,
    /// Frame the box on the next frame (when the view's aspect is known).
    needs_framing: bool,
    /// The orbit benchmark, if this page runs it.
    bench: Option<bench::OrbitBench>,
}

impl Space {
    /// An empty 3-D session over the Fig. 1 base, camera framing the example's box. The session's
    /// settings are constants (tested in the core), so this only fails on a programming error.
    pub fn new() -> Result<Self, AppError> {
        Ok(Self::with_session(fig1::empty_session()?, Vec::new()))
    }

    fn with_session(session: Session, example_starts: Vec<[f64; 3]>) -> Self {
        let bounds = fig1::BOUNDS;
        Self {
            session,
            epoch: 0,
            bounds,
            camera: OrbitCamera::framing(bounds.0, bounds.1, 1.0),
            needs_framing: true,
            bench: None,
            fixed_starts: example_starts.len(),
            starts: example_starts,
            scene: Scene::default(),
            last_status: SceneStatus::default(),
            tool: Tool::default(),
            plane: PlaneChoice::default(),
            slice: Slice::default(),
            show_surface: true,
            input: input::InputState::default(),
            paint: paint::PaintCache::default(),
        }
    }

    /// The 3-D session.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The scene shown (trajectories, influence surface).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The sample under the pointer (index into the session's points), as of the last frame.
    pub fn hovered(&self) -> Option<usize> {
        self.input.hovered
    }

    /// The box shown (min, max).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        self.bounds
    }

    /// Loads the Fig. 1 example (replaces the 3-D session).
    pub fn load_fig1(&mut self) -> Result<(), AppError> {
        *self = Self::with_session(fig1::session()?, fig1::starts());
        Ok(())
    }

    /// Loads the Fig. 1 example grown to M >= 500 and starts the orbit benchmark on it.
    pub fn start_orbit_bench(&mut self) -> Result<(), AppError> {
        *self = Self::with_session(fig1::dense_session(bench::BENCH_M)?, fig1::starts());
        self.bench = Some(bench::OrbitBench::new(self.session.model().len()));
        Ok(())
    }

    /// Installs a loaded 3-D session (a file or a link); trajectories start where its strokes and
    /// demonstrations start.
    pub fn install(&mut self, session: Session) {
        let (tool, plane) = (self.tool, self.plane);
        let starts = session
            .to_file()
            .operations
            .iter()
            .filter_map(|op| Some(vec3(&op.pairs()?.first()?.x)?.to_array()))
            .collect();
        *self = Self::with_session(session, starts);
        self.tool = tool;
        self.plane = plane;
        self.frame_content();
    }

    /// Feeds 3-D demonstrations (a `demo,t,x,y,z` file) into a fresh 3-D session as recorded
    /// demonstrations, each with its median speed as the rest rule's reference; the view frames them.
    /// Errors change nothing.
    pub fn load_demos(&mut self, demos: &CsvDemos) -> Result<(), AppError> {
        let CsvDemos::Spatial(demos) = demos else {
            return Err(AppError::Io("not a 3-D file (header demo,t,x,y,z)".to_owned()));
        };
        let mut session = fig1::empty_session()?;
        for d in demos {
            let pairs = d.training_pairs(1);
            let v = median_speed(pairs.iter().map(|p| p.xdot.as_slice()));
            session.begin_demonstration(v)?;
            session.push_pairs(pairs)?;
            session.end_stroke();
        }
        self.install(session);
        Ok(())
    }

    /// Grows the shown box to hold the session's points and the attractor, and frames it.
    fn frame_content(&mut self) {
        let (mut lo, mut hi) = (DVec3::splat(-0.3), DVec3::splat(0.3));
        for p in self.session.points().iter().filter_map(|p| vec3(&p.x)) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let pad = 0.15 * (hi - lo).max_element().max(0.5);
        self.bounds = ((lo - pad).to_array(), (hi + pad).to_array());
        self.needs_framing = true;
    }

    /// Puts the camera back to the view of the box.
    pub fn reset_camera(&mut self) {
        self.needs_framing = true;
    }

    /// Undoes the last 3-D edit; errors change nothing.
    pub fn undo(&mut self) -> Result<(), AppError> {
        if self.session.undo()? {
            self.epoch += 1;
        }
        Ok(())
    }

    /// Redoes the last undone 3-D edit.
    pub fn redo(&mut self) -> Result<(), AppError> {
        if self.session.redo()? {
            self.epoch += 1;
        }
        Ok(())
    }

    /// Removes every stroke of the 3-D session (undoable).
    pub fn clear(&mut self) -> Result<(), AppError> {
        self.session.clear()?;
        self.epoch += 1;
        Ok(())
    }

    /// Launches a trajectory from `start` (the oldest launched one goes beyond [`MAX_LAUNCHED`]).
    pub fn launch(&mut self, start: DVec3) {
        if start.is_finite() {
            if self.starts.len() - self.fixed_starts >= MAX_LAUNCHED {
                self.starts.remove(self.fixed_starts);
            }
            self.starts.push(start.to_array());
            self.epoch += 1;
        }
    }

    /// Removes the launched trajectories.
    pub fn clear_launched(&mut self) {
        self.starts.truncate(self.fixed_starts);
        self.epoch += 1;
    }

    /// Takes back the stroke being drawn (a two-finger gesture began); a replay it needs runs at
    /// once (3-D sessions are small).
    fn take_back_stroke(&mut self) -> Result<(), AppError> {
        if let UndoStart::Replay(mut replay) = self.session.cancel_stroke()? {
            while !replay.step(usize::MAX)? {}
            self.session.finish_replay(*replay)?;
        }
        self.epoch += 1;
        Ok(())
    }

    /// Undo / redo depths.
    pub fn history(&self) -> (usize, usize) {
        self.session.history_depth()
    }

    /// Changes whenever what is shown may change.
    pub fn fingerprint(&self) -> u64 {
        self.session.model().revision().wrapping_add(self.epoch << 32)
    }

    /// The plane strokes are drawn on and launches start from, this frame.
    pub fn drawing_plane(&self) -> Option<Plane> {
        self.plane.plane(&self.camera, self.attractor(), self.bounds)
    }

    /// The attractor as a 3-D point (the origin if the session is not 3-D, which `Space` never holds).
    fn attractor(&self) -> DVec3 {
        vec3(self.session.model().base().attractor()).unwrap_or(DVec3::ZERO)
    }

    /// Advances the scene's rebuild (trajectories, surface) by [`SCENE_BUDGET_MS`]; true while it is
    /// not complete (the caller asks for another frame).
    pub fn step(&mut self) -> Result<bool, AppError> {
        let fingerprint = self.fingerprint();
        self.last_status = self.scene.update(
            self.session.model(),
            fingerprint,
            &self.starts,
            self.bounds,
            SCENE_BUDGET_MS,
        )?;
        Ok(!self.scene.is_current(fingerprint))
    }

    /// The status report's 3-D part.
    pub fn status(&self) -> SpatialReport {
        let counts = self.session.counts();
        SpatialReport {
            camera: self.camera.status(),
            collected: counts.collected,
            selected: counts.selected,
            strokes: self.session.strokes().len(),
            scene: self.last_status,
            drawn_triangles: self.paint.drawn_triangles,
            primitives: self.paint.primitives,
            orbit_bench: self.bench.as_ref().map(bench::OrbitBench::report),
        }
    }
}

impl Space {
    /// The view over `ui`'s whole area: input, a step of the scene's rebuild, painting, and the
    /// overlay toolbar (tool and camera reset, for touch screens without the panel). Errors go to
    /// `messages`.
    pub fn show(
        &mut self,
        ui: &mut egui::Ui,
        cpu_ms: Option<f32>,
        messages: &mut Messages,
        rects: &mut WidgetRects,
    ) {
        let rect = ui.max_rect();
        let building = self.bench.is_some() && !self.scene.is_current(self.fingerprint());
        if let Some(bench) = self.bench.as_mut() {
            let tick = bench.tick(cpu_ms, building);
            self.camera.orbit(tick.turn, 0.0);
            if tick.add_stroke {
                match self.session.add_pairs(fig1::turned_spiral(61)) {
                    Ok(_) => bench.stroke_added(self.session.model().len()),
                    Err(e) => messages.fail(e),
                }
            }
            if !bench.done() {
                ui.ctx().request_repaint();
            }
        }
        if std::mem::take(&mut self.needs_framing) {
            let aspect = f64::from(rect.width()) / f64::from(rect.height().max(1.0));
            self.camera = OrbitCamera::framing(self.bounds.0, self.bounds.1, aspect);
        }
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        if let Err(e) = self.handle_input(ui, &response, rect) {
            messages.fail(e.context("3-D input"));
        }
        let t0 = gpmds::clock::now_ms();
        let stepped = self.step();
        if let Some(bench) = self.bench.as_mut() {
            bench.record_step(gpmds::clock::now_ms() - t0);
        }
        match stepped {
            Ok(true) => ui.ctx().request_repaint(),
            Ok(false) => {}
            Err(e) => messages.fail(e.context("3-D scene")),
        }
        self.paint(&ui.painter_at(rect), rect);
        self.overlay(ui, rect, rects);
    }

    /// The tool buttons and "Reset" at the view's top-left corner.
    fn overlay(&mut self, ui: &mut egui::Ui, rect: egui::Rect, rects: &mut WidgetRects) {
        let area = egui::Area::new(egui::Id::unique("view3d_tools"))
            .fixed_pos(rect.left_top() + egui::vec2(8.0, 8.0));
        area.show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.horizontal(|ui| {
                    for (tool, label) in
                        [(Tool::Orbit, "Orbit"), (Tool::Draw, "Draw"), (Tool::Launch, "Launch")]
                    {
                        let r = ui.selectable_value(&mut self.tool, tool, label);
                        record(rects, "", &format!("view3d.{}", tool.name()), &r);
                    }
                    let reset = ui.button("Reset view");
                    record(rects, "", "view3d.reset", &reset);
                    if reset.clicked() {
                        self.reset_camera();
                    }
                });
            });
        });
    }
}
