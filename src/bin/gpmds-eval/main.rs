//! `gpmds-eval`: GP-MDS on the LASA handwriting shapes, base alone vs reshaped, with figures.
//!
//! Parses arguments, shows progress, times training and writes `summary.md`, `summary.csv` and one PNG
//! per shape; the evaluation itself is [`gpmds::evaluation`].

mod args;
mod plot;

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use gpmds::evaluation::{
    BaseChoice, CheckedEvalParams, EvalParams, ShapeRow, assess, csv_header, fit_base, markdown_table,
    mean_row, train_gpmds,
};
use gpmds::lasa::parse_lasa;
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
    if let Some(b) = a.branch {
        model.branch = b;
    }
    EvalParams { base, model, horizon_factor: a.horizon, ..defaults }.check().map_err(|e| e.to_string())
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
    let started = Instant::now();
    let bar = ProgressBar::new(a.shapes.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
            .map_err(|e| e.to_string())?,
    );
    let mut rows = Vec::new();
    for name in &a.shapes {
        bar.set_message(name.clone());
        let row = evaluate_shape(a, name, &params)?;
        let line = format!(
            "{name:16} M {:>4.0}/{:<4.0} Vrmse {:7.2} -> {:6.2}  DTWD {:6.2} -> {:6.2}  reached {}/{} -> {}/{}",
            row.selected,
            row.collected,
            row.base.vrmse,
            row.gpmds.vrmse,
            row.base.dtwd,
            row.gpmds.dtwd,
            row.base.reached,
            row.base.rollouts,
            row.gpmds.reached,
            row.gpmds.rollouts
        );
        if bar.is_hidden() {
            eprintln!("{line}");
        } else {
            bar.println(line);
        }
        rows.push(row);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    write_summary(a, &params, &rows, wall)?;
    eprintln!(
        "gpmds-eval: {} shapes in {wall:.1} s; wrote {}",
        rows.len(),
        a.out.join("summary.md").display()
    );
    Ok(())
}

fn evaluate_shape(a: &args::Args, name: &str, params: &CheckedEvalParams) -> Result<ShapeRow, String> {
    let path = a.lasa.join(format!("{name}.mat"));
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let shape = parse_lasa(name, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let fail = |e: gpmds::Error| format!("{name}: {e}");
    let t0 = Instant::now();
    let base = fit_base(&shape.demos, [0.0, 0.0], params).map_err(fail)?;
    let base_fit_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let trained = train_gpmds(&base, &shape.demos, params).map_err(fail)?;
    let train_seconds = t1.elapsed().as_secs_f64();
    let eval = assess(base, trained, &shape.demos, params).map_err(fail)?;
    if a.plots {
        let title = format!(
            "{name} ({} base)   Vrmse {:.1} -> {:.1} mm/s   M = {}",
            a.base.label(),
            eval.base_scores.vrmse,
            eval.gpmds_scores.vrmse,
            eval.trained.selected
        );
        plot::draw(&a.out.join(format!("{name}.png")), &title, &shape.demos, &eval)?;
    }
    Ok(ShapeRow {
        name: name.to_owned(),
        collected: eval.trained.collected as f64,
        selected: eval.trained.selected as f64,
        base_fit_seconds,
        train_seconds,
        base: eval.base_scores,
        gpmds: eval.gpmds_scores,
    })
}

fn write_summary(
    a: &args::Args,
    params: &CheckedEvalParams,
    rows: &[ShapeRow],
    wall: f64,
) -> Result<(), String> {
    let mut all = rows.to_vec();
    all.extend(mean_row(rows));
    let write = |file: &str, text: String| {
        let path = a.out.join(file);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    };
    let mut csv = format!("{}\n", csv_header());
    for r in &all {
        csv.push_str(&r.csv());
        csv.push('\n');
    }
    write("summary.csv", csv)?;
    let p = params.get();
    let mut md = String::new();
    let _ = writeln!(md, "# gpmds-eval summary ({} base)\n", a.base.label());
    let _ = writeln!(md, "Data: {} ({} shapes). Wall time {wall:.1} s.\n", display(&a.lasa), rows.len());
    let _ = writeln!(
        md,
        "Settings: scale {} mm per unit, every {}th sample, reach radius {} mm, horizon {} x demo duration, \
         model {:?}, base {:?}.\n",
        p.scale, p.subsample, p.reach_radius, p.horizon_factor, p.model, p.base
    );
    let _ = writeln!(
        md,
        "Units: Vrmse mm/s, DTWD mm (DTW sum / demo samples), SEA mm^2; means over the 7 demonstrations; \
         reached = reproductions that entered the reach ball.\n"
    );
    md.push_str(&markdown_table(&all));
    write("summary.md", md)
}

fn display(p: &Path) -> String {
    p.display().to_string()
}
