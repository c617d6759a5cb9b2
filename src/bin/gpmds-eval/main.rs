//! `gpmds-eval`: GP-MDS on the LASA handwriting shapes, base alone vs reshaped, with figures.
//!
//! Parses arguments, shows progress, times training and writes `summary.md`, `summary.csv`,
//! `heldout.csv` (held-out protocol) and one PNG per shape; the evaluation itself is
//! [`gpmds::evaluation`].

mod args;
mod plot;

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use gpmds::evaluation::{
    BaseChoice, CheckedEvalParams, DisplacedParams, DisplacedRow, EvalParams, Evaluation, HeldOutRow,
    Integrator, ShapeRow, assess, convergence_table, csv_header, fit_base, held_out, held_out_evaluation,
    held_out_table, markdown_table, mean_row, reach_table, targets, train_gpmds,
};
use gpmds::lasa::{LasaShape, parse_lasa};
use gpmds::seds::SedsParams;
use indicatif::{ProgressBar, ProgressStyle};

use args::{BaseKind, Command};

fn main() -> ExitCode {
    match args::parse(std::env::args_os().skip(1)) {
        Ok(Command::Help) => {
            eprintln!("{}", args::USAGE);
            ExitCode::SUCCESS
        }
        Ok(Command::Run(a)) => match run(&a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(msg) => {
                eprintln!("gpmds-eval: error: {msg}");
                ExitCode::FAILURE
            }
        },
        Err(msg) => {
            eprintln!("gpmds-eval: error: {msg}\n\n{}", args::USAGE);
            ExitCode::from(2)
        }
    }
}

/// The one setting used for every shape (see EVALUATION.md).
fn settings(a: &args::Args) -> Result<CheckedEvalParams, String> {
    let base = match a.base {
        BaseKind::Linear => BaseChoice::Linear { rate: 1.5 },
        BaseKind::Seds => BaseChoice::Seds(SedsParams::default()),
    };
    let defaults = EvalParams::default();
    let mut model = defaults.model;
    if let Some(l) = a.length_scale {
        model.gp.length_scale = l;
    }
    if let Some(r) = a.rest_ratio {
        model.rest_ratio = r;
    }
    if let Some(r) = a.stroke_rest_ratio {
        model.stroke_rest_ratio = r;
    }
    if let Some(r) = a.start_rest_ratio {
        model.start_rest_ratio = r;
    }
    if let Some(b) = a.branch {
        model.branch = b;
    }
    if let Some(f) = a.funnel {
        model.funnel = f;
    }
    if let Some(e) = a.envelope {
        model.envelope = e;
    }
    model.selection.direction_only = a.direction_only;
    let displaced = a
        .displaced
        .then_some(DisplacedParams {
            ring_starts: a.ring,
            ring_radius: a.ring_radius,
            grid_nodes: a.grid,
            ..DisplacedParams::default()
        })
        .map(|d| if a.displaced_rk4 { DisplacedParams { integrator: Integrator::Rk4, ..d } } else { d });
    EvalParams {
        base,
        model,
        held_out_length_scale: a.held_out_length_scale.unwrap_or(defaults.held_out_length_scale),
        held_out_start_rest_ratio: a.held_out_start_rest_ratio.unwrap_or(defaults.held_out_start_rest_ratio),
        start_trim: a.start_trim,
        repair: a.repair,
        compact: a.compact,
        horizon_factor: a.horizon,
        displaced,
        held_out_anchors: a.held_out_anchors,
        ..defaults
    }
    .check()
    .map_err(|e| e.to_string())
}

/// What one run produced.
struct Results {
    rows: Vec<ShapeRow>,
    held_out: Vec<HeldOutRow>,
    main_seconds: f64,
    held_out_seconds: f64,
}

fn progress(len: usize) -> Result<ProgressBar, String> {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .map_err(|e| e.to_string())?,
    );
    Ok(bar)
}

fn say(bar: &ProgressBar, line: String) {
    if bar.is_hidden() {
        eprintln!("{line}");
    } else {
        bar.println(line);
    }
}

fn run(a: &args::Args) -> Result<(), String> {
    if !a.lasa.is_dir() {
        return Err(format!("LASA folder {} not found (pass --lasa DIR)", a.lasa.display()));
    }
    std::fs::create_dir_all(&a.out).map_err(|e| format!("cannot create {}: {e}", a.out.display()))?;
    if a.plots {
        plot::register_font()?;
    }
    let params = settings(a)?;
    let mut results =
        Results { rows: Vec::new(), held_out: Vec::new(), main_seconds: 0.0, held_out_seconds: 0.0 };
    if a.protocol.main() {
        let started = Instant::now();
        let bar = progress(a.shapes.len())?;
        for name in &a.shapes {
            bar.set_message(name.clone());
            let row = evaluate_shape(a, name, &params)?;
            say(&bar, progress_line(&row));
            results.rows.push(row);
            bar.inc(1);
        }
        bar.finish_and_clear();
        results.main_seconds = started.elapsed().as_secs_f64();
    }
    if a.protocol.held_out() {
        let started = Instant::now();
        let bar = progress(a.shapes.len())?;
        for name in &a.shapes {
            bar.set_message(format!("{name} (held out)"));
            let shape = load(a, name)?;
            let summary =
                held_out(&shape.demos, [0.0, 0.0], &params, &SedsParams::default(), a.held_out.as_deref())
                    .map_err(|e| format!("{name}: {e}"))?;
            if a.plots {
                held_out_figures(a, name, &shape, &params)?;
            }
            let row = HeldOutRow { name: name.clone(), summary };
            say(&bar, held_out_line(&row));
            results.held_out.push(row);
            bar.inc(1);
        }
        bar.finish_and_clear();
        results.held_out_seconds = started.elapsed().as_secs_f64();
    }
    write_summary(a, &params, &results)?;
    eprintln!(
        "gpmds-eval: {} shapes, main protocol {:.1} s, held-out protocol {:.1} s; wrote {}",
        a.shapes.len(),
        results.main_seconds,
        results.held_out_seconds,
        a.out.join("summary.md").display()
    );
    Ok(())
}

/// One figure per held-out choice (`{name}_heldout{k}.png`, k from 1): SEDS from the others, GP-MDS
/// from demonstration k, every demonstration reproduced. Only the first held-out choice unless
/// `--heldout-demo` names some.
fn held_out_figures(
    a: &args::Args,
    name: &str,
    shape: &LasaShape,
    params: &CheckedEvalParams,
) -> Result<(), String> {
    let first = [0];
    for &k in a.held_out.as_deref().unwrap_or(&first) {
        let eval = held_out_evaluation(&shape.demos, [0.0, 0.0], params, &SedsParams::default(), k)
            .map_err(|e| format!("{name}: {e}"))?;
        let title = format!("{name}: SEDS from the others + GP-MDS from demonstration {}", k + 1);
        plot::draw(&a.out.join(format!("{name}_heldout{}.png", k + 1)), &title, &shape.demos, &eval)?;
    }
    Ok(())
}

fn progress_line(row: &ShapeRow) -> String {
    let conv =
        |c: Option<(f64, f64)>| c.map_or_else(|| "-".to_owned(), |(b, g)| format!("{b:.0}% -> {g:.0}%"));
    let displaced = row.displaced.as_ref().map(|d| {
        let (b, g) = d.totals();
        (b.converged_percent(), g.converged_percent())
    });
    format!(
        "{:16} M {:>4.0}/{:<4.0} e_dot {:.3} -> {:.3}  DTWD {:6.2} -> {:6.2}  reached {}/{} -> {}/{}  displaced {}",
        row.name,
        row.selected,
        row.collected,
        row.base.edot,
        row.gpmds.edot,
        row.base.dtwd,
        row.gpmds.dtwd,
        row.base.reach.fair,
        row.base.reach.rollouts,
        row.gpmds.reach.fair,
        row.gpmds.reach.rollouts,
        conv(displaced)
    )
}

fn held_out_line(row: &HeldOutRow) -> String {
    let s = &row.summary;
    format!(
        "{:16} held-out DTWD {:6.2} -> {:6.2}  others {:6.2} -> {:6.2}  reached {}/{} -> {}/{}",
        row.name,
        s.held_out_seds,
        s.held_out_gpmds,
        s.others_seds,
        s.others_gpmds,
        s.reach_seds.fair,
        s.reach_seds.rollouts,
        s.reach_gpmds.fair,
        s.reach_gpmds.rollouts
    )
}

fn load(a: &args::Args, name: &str) -> Result<LasaShape, String> {
    let path = a.lasa.join(format!("{name}.mat"));
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    parse_lasa(name, &bytes).map_err(|e| format!("{}: {e}", path.display()))
}

fn evaluate_shape(a: &args::Args, name: &str, params: &CheckedEvalParams) -> Result<ShapeRow, String> {
    let shape = load(a, name)?;
    let fail = |e: gpmds::Error| format!("{name}: {e}");
    let t0 = Instant::now();
    let base = fit_base(&shape.demos, [0.0, 0.0], params).map_err(fail)?;
    let base_fit_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let trained = train_gpmds(&base, &shape.demos, params).map_err(fail)?;
    let train_seconds = t1.elapsed().as_secs_f64();
    let eval = assess(base, trained, &shape.demos, params).map_err(fail)?;
    if a.plots {
        plot::draw(&a.out.join(format!("{name}.png")), &title(a, name, &eval), &shape.demos, &eval)?;
    }
    let displaced = match (&eval.base_convergence, &eval.gpmds_convergence) {
        (Some(b), Some(g)) => Some(DisplacedRow {
            base_ring: b.ring,
            base_grid: b.grid,
            gpmds_ring: g.ring,
            gpmds_grid: g.grid,
        }),
        _ => None,
    };
    Ok(ShapeRow {
        name: name.to_owned(),
        collected: eval.trained.collected as f64,
        selected: eval.trained.selected as f64,
        base_fit_seconds,
        train_seconds,
        base: eval.base_scores,
        gpmds: eval.gpmds_scores,
        displaced,
    })
}

fn title(a: &args::Args, name: &str, eval: &Evaluation) -> String {
    let failed = eval.gpmds_convergence.as_ref().map_or_else(String::new, |c| {
        let all = c.all();
        format!("  displaced fail (x) {}/{}", all.failing(), all.total())
    });
    format!(
        "{name} ({}{})  e_dot {:.2} -> {:.2}  M {}{failed}",
        a.base.label(),
        if a.direction_only { ", dir. only" } else { "" },
        eval.base_scores.edot,
        eval.gpmds_scores.edot,
        eval.trained.selected
    )
}

fn mode(a: &args::Args) -> &'static str {
    if a.direction_only { "direction-only" } else { "speed-learning" }
}

fn write_summary(a: &args::Args, params: &CheckedEvalParams, res: &Results) -> Result<(), String> {
    let write = |file: &str, text: String| {
        let path = a.out.join(file);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    let mut all = res.rows.clone();
    all.extend(mean_row(&res.rows));
    if a.protocol.main() {
        let mut csv = format!("{}\n", csv_header());
        for r in &all {
            let _ = writeln!(csv, "{}", r.csv());
        }
        write("summary.csv", csv)?;
    }
    if a.protocol.held_out() {
        write("heldout.csv", held_out_csv(&res.held_out))?;
    }
    let mut md = String::new();
    let base = if a.protocol.main() { a.base.label() } else { "seds (held-out)" };
    let _ = writeln!(md, "# gpmds-eval summary ({base} base, {})\n", mode(a));
    md.push_str(&settings_text(a, params, res));
    if a.protocol.main() {
        md.push_str("\n## Reproductions from the demonstration starts\n\n");
        md.push_str(
            "Units: Vrmse mm/s, DTWD mm (DTW sum over the reproduction up to reaching / demo samples), \
             SEA mm^2 (first N points of the reproduction); means over the 7 demonstrations; \
             sel % = selected / offered; reached = reached the ball within the fair factor x the \
             demonstration's duration.\n\n",
        );
        md.push_str(&markdown_table(&all));
        md.push_str(
            "\n## Fair reach\n\nt/T = time to reach the ball / the demonstration's own duration, \
             over the reached reproductions; within 1x = the old protocol's count.\n\n",
        );
        md.push_str(&reach_table(&all));
        if params.get().displaced.is_some() {
            md.push_str(
                "\n## Displaced starts\n\nconv % = reached / all displaced starts (ring + grid); ring, grid = \
                 reached/total per set; cycle, stall, slow (timed out while moving), div = failures over \
                 both sets.\n\n",
            );
            md.push_str(&convergence_table(&all));
        }
    }
    if a.protocol.held_out() {
        md.push_str(
            "\n## Held-out SEDS + GP-MDS\n\nPer shape, for each held-out demonstration k: SEDS \
             (SedsParams::default) on the 6 others, GP-MDS over it from demonstration k only. DTWD in mm, \
             means over the held-out choices; reached = reproductions of all 7 demonstrations reaching \
             fairly, summed over the choices. Test columns: per shape (mean row: shapes passing).\n\n",
        );
        let p = params.get();
        let _ = writeln!(
            md,
            "GP-MDS length scale of this protocol: **l = {} = {:.2} mm** (`--heldout-length-scale`; the \
             main protocol's is {} = {:.1} mm). Before the held-out demonstration GP-MDS holds: {:?} \
             (`--heldout-anchors`). Start trim: {} mm (`--start-trim`). Start rule: the held-out \
             demonstration's first samples, until one moves at {} x its median speed, are at rest \
             (`--heldout-start-rest-ratio`; 0: off).\n",
            p.held_out_length_scale,
            p.held_out_length_scale * p.scale,
            p.model.gp.length_scale,
            p.model.gp.length_scale * p.scale,
            p.held_out_anchors,
            p.start_trim,
            p.held_out_start_rest_ratio
        );
        md.push_str(&held_out_table(&res.held_out));
    }
    md.push_str("\n## Targets (issue 11)\n\n");
    let held = a.protocol.held_out().then_some(res.held_out.as_slice());
    let t = targets(&res.rows, held);
    if a.protocol.main() {
        md.push_str(&t.markdown());
    } else if let Some((m, [improved, kept, reach])) = t.held_out {
        let _ = writeln!(md, "- held-out DTWD improved: {improved}/{m} (goal: >= 25/30)");
        let _ = writeln!(md, "- others' DTWD within 1.2x + 0.5 mm: {kept}/{m} (goal: >= 27/30)");
        let _ = writeln!(md, "- reached fairly not lower than SEDS alone: {reach}/{m} (goal: {m}/{m})");
    }
    write("summary.md", md)
}

fn settings_text(a: &args::Args, params: &CheckedEvalParams, res: &Results) -> String {
    let p = params.get();
    let g = &p.model.guards;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Data: {} ({} shapes). Mode: **{}** (`direction_only = {}`). Wall time: main protocol {:.1} s, \
         held-out protocol {:.1} s.\n",
        display(&a.lasa),
        a.shapes.len(),
        mode(a),
        p.model.selection.direction_only,
        res.main_seconds,
        res.held_out_seconds
    );
    let _ = writeln!(
        md,
        "Reach ball radius **{} mm**; attractor blend radii blend_inner = {} x {} = **{:.2} mm**, blend_outer = \
         {} x {} = **{:.2} mm** (M = I inside blend_inner); reproduction horizon {} x the demonstration's \
         duration, fair factor {} x.\n",
        p.reach_radius,
        g.blend_inner,
        p.scale,
        g.blend_inner * p.scale,
        g.blend_outer,
        p.scale,
        g.blend_outer * p.scale,
        p.horizon_factor,
        p.fair_factor
    );
    if let Some(d) = &p.displaced {
        let _ = writeln!(
            md,
            "Displaced starts: {} per demonstration start on a {} mm circle; a {} x {} grid over the bounding \
             box (with the attractor) enlarged by {:.0}% of each side at each end, nodes inside the reach ball \
             skipped; {}, horizon {} x the mean demo duration; stall = timed out with a \
             path shorter than the reach radius over the last {:.0}% of the horizon; cycle radius {} mm.\n",
            d.ring_starts,
            d.ring_radius,
            d.grid_nodes,
            d.grid_nodes,
            100.0 * d.grid_margin,
            match d.integrator {
                Integrator::Rk4 => "RK4 at the mean demo step".to_owned(),
                Integrator::Adaptive { rtol, max_step_factor } => format!(
                    "adaptive Dormand-Prince (rtol {rtol:e}, atol rtol x reach radius, steps up to \
                     {max_step_factor} x the mean demo step)"
                ),
            },
            d.horizon_factor,
            100.0 * d.stall_window,
            d.cycle_radius
        );
    }
    let _ = writeln!(
        md,
        "Settings: scale {} mm per unit, every {}th sample, start trim {} mm, repair pass {}, compaction {}, model {:?}, base {:?}.",
        p.scale,
        p.subsample,
        p.start_trim,
        if p.repair { "on" } else { "off (`--no-repair`)" },
        p.compact.map_or("off".to_owned(), |t| format!("at tolerance {t} (`--compact`)")),
        p.model,
        p.base
    );
    md
}

fn held_out_csv(rows: &[HeldOutRow]) -> String {
    let mut csv = String::from(
        "shape,held_out,collected,selected,held_out_seds,held_out_gpmds,others_seds,others_gpmds,\
         reached_seds,reached_gpmds,fair_seds,fair_gpmds,rollouts,anchors\n",
    );
    for row in rows {
        for r in &row.summary.runs {
            let _ = writeln!(
                csv,
                "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{},{}",
                row.name,
                r.held_out + 1,
                r.collected,
                r.selected,
                r.held_out_seds,
                r.held_out_gpmds,
                r.others_seds,
                r.others_gpmds,
                r.reach_seds.reached,
                r.reach_gpmds.reached,
                r.reach_seds.fair,
                r.reach_gpmds.fair,
                r.reach_seds.rollouts,
                r.anchors
            );
        }
    }
    csv
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
