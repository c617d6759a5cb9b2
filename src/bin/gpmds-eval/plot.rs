//! One figure per shape: influence region (copper), streamlines of the reshaped field (grey, with
//! arrow heads), demonstrations (red dots), reproductions (black), selected training points (magenta),
//! the attractor (black cross), displaced starts from which GP-MDS fails to reach the attractor (red
//! crosses: cycle, stall or too slow; a red ring: diverged).

use std::path::Path;

use gpmds::dynamics::Dynamics as _;
use gpmds::evaluation::{CellVerdict, Evaluation};
use gpmds::field::{SpacingParams, evenly_spaced_streamlines};
use gpmds::geometry::Rect;
use gpmds::recorded::Demonstration2;
use plotters::prelude::*;

/// Figure width in pixels (the height follows the data's aspect ratio).
const WIDTH: u32 = 720;
/// Influence cells per figure width.
const CELLS: usize = 180;
/// Streamline separation as a fraction of the larger side.
const SEPARATION: f64 = 1.0 / 28.0;

/// Registers the font used for captions (Hack, shipped inside `epaint_default_fonts`; no system
/// fonts are needed). Call once before [`draw`].
pub fn register_font() -> Result<(), String> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::HACK_REGULAR)
        .map_err(|_| "the bundled font could not be loaded".to_owned())
}

/// The demonstrations' bounding box, padded by 12% of its larger side on every side.
pub fn frame(demos: &[Demonstration2]) -> Result<Rect, String> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in demos.iter().flat_map(|d| &d.pos) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let pad = 0.12 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    Rect::new([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad]).map_err(|e| e.to_string())
}

/// White blended with the copper colour map by the influence `a` (clamped to [0, 1]): white far from
/// the data, a light copper tint where `a` is about 1, so the lines drawn over it stay readable.
fn influence_colour(a: f64) -> RGBColor {
    let a = a.clamp(0.0, 1.0);
    let RGBColor(r, g, b) = Copper::get_color(1.0 - 0.3 * a);
    let w = 0.55 * a * a;
    let mix = |c: u8| ((1.0 - w) * 255.0 + w * f64::from(c)).round() as u8;
    RGBColor(mix(r), mix(g), mix(b))
}

/// Draws the figure for one shape into `path` (PNG).
pub fn draw(path: &Path, title: &str, demos: &[Demonstration2], eval: &Evaluation) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let rect = frame(demos)?;
    let height = ((f64::from(WIDTH) * rect.height() / rect.width()).round() as u32).clamp(240, 1200);
    let model = &eval.trained.model;

    // Influence grid, evaluated in the model's normalised units.
    let nx = CELLS;
    let ny = ((CELLS as f64) * rect.height() / rect.width()).ceil().max(2.0) as usize;
    let step = [rect.width() / nx as f64, rect.height() / ny as f64];
    let (s, c) = (model.scale(), model.offset());
    let origin = [(rect.min()[0] + 0.5 * step[0] - c[0]) / s, (rect.min()[1] + 0.5 * step[1] - c[1]) / s];
    let grid =
        model.inner().modulation_grid(origin, [step[0] / s, step[1] / s], nx, ny).map_err(|e| err(&e))?;

    let d_sep = SEPARATION * rect.width().max(rect.height());
    let spacing =
        SpacingParams { seeds: demos.iter().map(|d| d.pos[0]).collect(), ..SpacingParams::default() };
    let spacing = spacing.check().map_err(|e| err(&e))?;
    let lines = evenly_spaced_streamlines(model, &rect, d_sep, &spacing).map_err(|e| err(&e))?;

    let root = BitMapBackend::new(path, (WIDTH, height + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (x0, y0, x1, y1) = (rect.min()[0], rect.min()[1], rect.max()[0], rect.max()[1]);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let plot = |e: DrawingAreaErrorKind<_>| err(&e);

    chart
        .draw_series((0..ny).flat_map(|j| (0..nx).map(move |i| (i, j))).filter_map(|(i, j)| {
            let a = grid.influence[j * nx + i];
            (a > 0.01).then(|| {
                let lo = (x0 + i as f64 * step[0], y0 + j as f64 * step[1]);
                let hi = (lo.0 + step[0], lo.1 + step[1]);
                Rectangle::new([lo, hi], influence_colour(a).filled())
            })
        }))
        .map_err(plot)?;

    let grey = RGBColor(120, 120, 120);
    for line in &lines {
        let pts: Vec<(f64, f64)> = line.points.iter().map(|p| (p[0], p[1])).collect();
        chart.draw_series(LineSeries::new(pts.iter().copied(), grey.stroke_width(1))).map_err(plot)?;
        if let Some(head) = arrow_head(&line.points, 0.35 * d_sep) {
            chart.draw_series(std::iter::once(Polygon::new(head, grey.filled()))).map_err(plot)?;
        }
    }

    let red = RGBColor(220, 30, 30);
    for demo in demos {
        chart
            .draw_series(demo.pos.iter().step_by(8).map(|p| Circle::new((p[0], p[1]), 2, red.filled())))
            .map_err(plot)?;
    }
    for rep in &eval.gpmds_reproductions {
        let pts = rep.points.iter().map(|p| (p[0], p[1]));
        chart.draw_series(LineSeries::new(pts, BLACK.stroke_width(2))).map_err(plot)?;
    }
    let magenta = RGBColor(230, 0, 230);
    chart
        .draw_series(
            eval.trained
                .training_points()
                .into_iter()
                .map(|p| Circle::new((p[0], p[1]), 3, magenta.filled())),
        )
        .map_err(plot)?;
    let a = model.attractor();
    chart.draw_series(std::iter::once(Cross::new((a[0], a[1]), 6, BLACK.stroke_width(2)))).map_err(plot)?;
    if let Some(conv) = &eval.gpmds_convergence {
        let failing = RGBColor(200, 0, 0);
        let shown = |diverged: bool| {
            conv.failures
                .iter()
                .filter(move |f| rect.contains(f.start) && (f.fate == CellVerdict::Diverged) == diverged)
                .map(|f| (f.start[0], f.start[1]))
        };
        chart.draw_series(shown(false).map(|p| Cross::new(p, 6, failing.stroke_width(3)))).map_err(plot)?;
        chart.draw_series(shown(true).map(|p| Circle::new(p, 6, failing.stroke_width(2)))).map_err(plot)?;
    }
    chart
        .draw_series(std::iter::once(Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1))))
        .map_err(plot)?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// A small triangle at the middle of a polyline, pointing along it (`size` in data units).
fn arrow_head(points: &[[f64; 2]], size: f64) -> Option<Vec<(f64, f64)>> {
    if points.len() < 4 {
        return None;
    }
    let k = points.len() / 2;
    let (p, q) = (points[k - 1], points[k + 1]);
    let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
    let n = dx.hypot(dy);
    if n <= 0.0 {
        return None;
    }
    let (ux, uy) = (dx / n, dy / n);
    let tip = points[k];
    let back = (tip[0] - size * ux, tip[1] - size * uy);
    let w = 0.45 * size;
    Some(vec![(tip[0], tip[1]), (back.0 - w * uy, back.1 + w * ux), (back.0 + w * uy, back.1 - w * ux)])
}
