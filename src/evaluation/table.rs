//! Result rows of an evaluation, their CSV / Markdown forms, and the issue-11 target counts.

use std::fmt::Write as _;

use super::{HeldOutSummary, ReachStats, Scores, VerdictCounts};

/// Label of the row made by [`mean_row`].
pub const MEAN_LABEL: &str = "mean";

/// Displaced-start counts of one data set (see [`super::displaced`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DisplacedRow {
    /// The base, ring starts.
    pub base_ring: VerdictCounts,
    /// The base, grid starts.
    pub base_grid: VerdictCounts,
    /// GP-MDS, ring starts.
    pub gpmds_ring: VerdictCounts,
    /// GP-MDS, grid starts.
    pub gpmds_grid: VerdictCounts,
}

impl DisplacedRow {
    /// Ring and grid together, base then GP-MDS.
    pub fn totals(&self) -> (VerdictCounts, VerdictCounts) {
        let (mut b, mut g) = (self.base_ring, self.gpmds_ring);
        b.merge(&self.base_grid);
        g.merge(&self.gpmds_grid);
        (b, g)
    }

    fn merge(&mut self, o: &Self) {
        self.base_ring.merge(&o.base_ring);
        self.base_grid.merge(&o.base_grid);
        self.gpmds_ring.merge(&o.gpmds_ring);
        self.gpmds_grid.merge(&o.gpmds_grid);
    }
}

/// One data set's results.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeRow {
    /// Data-set name (e.g. the LASA shape).
    pub name: String,
    /// Samples offered to GP-MDS.
    pub collected: f64,
    /// Samples selected (training-set size M).
    pub selected: f64,
    /// Time to fit the base, seconds (0 for the linear base), measured by the caller.
    pub base_fit_seconds: f64,
    /// Time to train GP-MDS, seconds, measured by the caller.
    pub train_seconds: f64,
    /// Scores of the base alone.
    pub base: Scores,
    /// Scores of GP-MDS.
    pub gpmds: Scores,
    /// Displaced-start counts, if that protocol ran.
    pub displaced: Option<DisplacedRow>,
}

impl ShapeRow {
    /// `selected / collected` in percent (0 for nothing offered).
    pub fn selected_percent(&self) -> f64 {
        if self.collected > 0.0 { 100.0 * self.selected / self.collected } else { 0.0 }
    }
}

const FATE_COLUMNS: [&str; 6] = ["reached", "cycle", "stall", "slow", "diverged", "total"];

/// The column names of [`ShapeRow::csv`], comma-separated.
pub fn csv_header() -> String {
    let mut h = String::from(
        "shape,collected,selected,base_fit_s,train_s,\
         base_vrmse,gpmds_vrmse,base_edot,gpmds_edot,base_dtwd,gpmds_dtwd,base_sea,gpmds_sea,\
         base_reached,gpmds_reached,rollouts,base_fair,gpmds_fair,base_within_1x,gpmds_within_1x,\
         base_ratio_mean,base_ratio_max,gpmds_ratio_mean,gpmds_ratio_max",
    );
    for set in ["base_ring", "base_grid", "gpmds_ring", "gpmds_grid"] {
        for c in FATE_COLUMNS {
            let _ = write!(h, ",{set}_{c}");
        }
    }
    h
}

/// `mean` with 4 decimals, empty for `None`.
fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.4}"))
}

fn fate_csv(c: &VerdictCounts) -> String {
    format!("{},{},{},{},{},{}", c.reached, c.cycle, c.stall, c.too_slow, c.diverged, c.total())
}

impl ShapeRow {
    /// One CSV line (no newline), columns as [`csv_header`] (displaced columns empty if not run). O(1).
    pub fn csv(&self) -> String {
        let (b, g) = (&self.base, &self.gpmds);
        let (rb, rg) = (&b.reach, &g.reach);
        let mut line = format!(
            "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.4},{:.4},{:.2},{:.2},{},{},{},{},{},{},{},{},{:.4},{},{:.4}",
            self.name,
            self.collected,
            self.selected,
            self.base_fit_seconds,
            self.train_seconds,
            b.vrmse,
            g.vrmse,
            b.edot,
            g.edot,
            b.dtwd,
            g.dtwd,
            b.sea,
            g.sea,
            rb.reached,
            rg.reached,
            rb.rollouts,
            rb.fair,
            rg.fair,
            rb.within_duration,
            rg.within_duration,
            opt(rb.ratio_mean()),
            rb.ratio_max,
            opt(rg.ratio_mean()),
            rg.ratio_max,
        );
        match &self.displaced {
            Some(d) => {
                for c in [&d.base_ring, &d.base_grid, &d.gpmds_ring, &d.gpmds_grid] {
                    let _ = write!(line, ",{}", fate_csv(c));
                }
            }
            None => line.push_str(&",".repeat(4 * FATE_COLUMNS.len())),
        }
        line
    }
}

/// The mean of every numeric column over `rows`, labelled [`MEAN_LABEL`]; counts (reached, rollouts,
/// displaced fates) are *summed* so "all reached" reads off directly, reach ratios are merged
/// ([`ReachStats::merge`]: the mean over all reached reproductions, the largest ratio). The displaced
/// counts are summed over the rows that have them. `None` for no rows. O(rows).
pub fn mean_row(rows: &[ShapeRow]) -> Option<ShapeRow> {
    if rows.is_empty() {
        return None;
    }
    let n = rows.len() as f64;
    let mean = |f: &dyn Fn(&ShapeRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
    let scores = |pick: &dyn Fn(&ShapeRow) -> &Scores| {
        let mut reach = ReachStats::default();
        for r in rows {
            reach.merge(&pick(r).reach);
        }
        Scores {
            vrmse: mean(&|r| pick(r).vrmse),
            edot: mean(&|r| pick(r).edot),
            dtwd: mean(&|r| pick(r).dtwd),
            sea: mean(&|r| pick(r).sea),
            reach,
        }
    };
    let displaced = rows.iter().filter_map(|r| r.displaced.as_ref()).fold(None, |acc, d| {
        let mut sum: DisplacedRow = acc.unwrap_or_default();
        sum.merge(d);
        Some(sum)
    });
    Some(ShapeRow {
        name: MEAN_LABEL.to_owned(),
        collected: mean(&|r| r.collected),
        selected: mean(&|r| r.selected),
        base_fit_seconds: mean(&|r| r.base_fit_seconds),
        train_seconds: mean(&|r| r.train_seconds),
        base: scores(&|r| &r.base),
        gpmds: scores(&|r| &r.gpmds),
        displaced,
    })
}

/// The name cell: Markdown-escaped, the mean row in bold.
fn name_cell(name: &str) -> String {
    if name == MEAN_LABEL { format!("**{MEAN_LABEL}**") } else { name.replace('_', "\\_") }
}

/// A Markdown header line and its separator for `columns`.
fn header(columns: &[&str]) -> String {
    format!("| {} |\n|{}\n", columns.join(" | "), "---|".repeat(columns.len()))
}

/// The main Markdown table of `rows` (base vs GP-MDS side by side; times in milliseconds; "reached"
/// = reached fairly, see [`super::reach`]), one line per row. O(rows).
pub fn markdown_table(rows: &[ShapeRow]) -> String {
    let mut out = header(&[
        "shape",
        "collected",
        "selected",
        "sel %",
        "base fit ms",
        "train ms",
        "Vrmse base",
        "Vrmse GP-MDS",
        "e_dot base",
        "e_dot GP-MDS",
        "DTWD base",
        "DTWD GP-MDS",
        "SEA base",
        "SEA GP-MDS",
        "reached base",
        "reached GP-MDS",
    ]);
    for r in rows {
        let (b, g) = (&r.base, &r.gpmds);
        let _ = writeln!(
            out,
            "| {} | {:.0} | {:.0} | {:.0} | {:.1} | {:.1} | {:.2} | {:.2} | {:.3} | {:.3} | {:.2} | {:.2} | \
             {:.0} | {:.0} | {}/{} | {}/{} |",
            name_cell(&r.name),
            r.collected,
            r.selected,
            r.selected_percent(),
            1e3 * r.base_fit_seconds,
            1e3 * r.train_seconds,
            b.vrmse,
            g.vrmse,
            b.edot,
            g.edot,
            b.dtwd,
            g.dtwd,
            b.sea,
            g.sea,
            b.reach.fair,
            b.reach.rollouts,
            g.reach.fair,
            g.reach.rollouts,
        );
    }
    out
}

fn ratio_cells(r: &ReachStats) -> String {
    match r.ratio_mean() {
        Some(m) => format!("{m:.2} | {:.2}", r.ratio_max),
        None => "- | -".to_owned(),
    }
}

/// The fair-reach Markdown table: reached within the fair factor and within 1x the duration, and the
/// reach ratio `t / T` (mean and max over the reached reproductions). O(rows).
pub fn reach_table(rows: &[ShapeRow]) -> String {
    let mut out = header(&[
        "shape",
        "reached base",
        "reached GP-MDS",
        "within 1x base",
        "within 1x GP-MDS",
        "t/T mean base",
        "t/T max base",
        "t/T mean GP-MDS",
        "t/T max GP-MDS",
    ]);
    for r in rows {
        let (b, g) = (&r.base.reach, &r.gpmds.reach);
        let _ = writeln!(
            out,
            "| {} | {}/{} | {}/{} | {}/{} | {}/{} | {} | {} |",
            name_cell(&r.name),
            b.fair,
            b.rollouts,
            g.fair,
            g.rollouts,
            b.within_duration,
            b.rollouts,
            g.within_duration,
            g.rollouts,
            ratio_cells(b),
            ratio_cells(g),
        );
    }
    out
}

fn fate_cells(ring: &VerdictCounts, grid: &VerdictCounts) -> String {
    let mut all = *ring;
    all.merge(grid);
    format!(
        "{:.1} | {}/{} | {}/{} | {} | {} | {} | {}",
        all.converged_percent(),
        ring.reached,
        ring.total(),
        grid.reached,
        grid.total(),
        all.cycle,
        all.stall,
        all.too_slow,
        all.diverged
    )
}

/// The displaced-start Markdown table (rows without displaced counts are skipped): converged percent
/// over ring + grid, reached/total per set, and the failures by kind over both sets. O(rows).
pub fn convergence_table(rows: &[ShapeRow]) -> String {
    let mut out = header(&[
        "shape",
        "conv % base",
        "ring base",
        "grid base",
        "cycle base",
        "stall base",
        "slow base",
        "div base",
        "conv % GP-MDS",
        "ring GP-MDS",
        "grid GP-MDS",
        "cycle GP-MDS",
        "stall GP-MDS",
        "slow GP-MDS",
        "div GP-MDS",
    ]);
    for r in rows {
        let Some(d) = &r.displaced else { continue };
        let _ = writeln!(
            out,
            "| {} | {} | {} |",
            name_cell(&r.name),
            fate_cells(&d.base_ring, &d.base_grid),
            fate_cells(&d.gpmds_ring, &d.gpmds_grid)
        );
    }
    out
}

/// One data set's held-out results ([`super::heldout`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOutRow {
    /// Data-set name.
    pub name: String,
    /// The runs and their means.
    pub summary: HeldOutSummary,
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The held-out Markdown table, one line per data set and a mean row (means of the per-set means;
/// reach counts summed; the test columns count the sets that pass). O(rows).
pub fn held_out_table(rows: &[HeldOutRow]) -> String {
    let mut out = header(&[
        "shape",
        "runs",
        "held-out SEDS",
        "held-out +GP-MDS",
        "others SEDS",
        "others +GP-MDS",
        "reached SEDS",
        "reached +GP-MDS",
        "held-out improved",
        "others within 1.2x+0.5",
        "reach not lower",
    ]);
    let line = |out: &mut String,
                name: &str,
                runs: usize,
                v: [f64; 4],
                rs: &ReachStats,
                rg: &ReachStats,
                t: [String; 3]| {
        let _ = writeln!(
            out,
            "| {} | {runs} | {:.2} | {:.2} | {:.2} | {:.2} | {}/{} | {}/{} | {} | {} | {} |",
            name_cell(name),
            v[0],
            v[1],
            v[2],
            v[3],
            rs.fair,
            rs.rollouts,
            rg.fair,
            rg.rollouts,
            t[0],
            t[1],
            t[2]
        );
    };
    let (mut rs, mut rg, mut sums, mut runs) = (ReachStats::default(), ReachStats::default(), [0.0; 4], 0);
    let mut passed = [0usize; 3];
    for r in rows {
        let s = &r.summary;
        let v = [s.held_out_seds, s.held_out_gpmds, s.others_seds, s.others_gpmds];
        let tests = [s.held_out_improved(), s.others_kept(), s.reach_kept()];
        for (p, t) in passed.iter_mut().zip(tests) {
            *p += usize::from(t);
        }
        for (a, b) in sums.iter_mut().zip(v) {
            *a += b;
        }
        rs.merge(&s.reach_seds);
        rg.merge(&s.reach_gpmds);
        runs += s.runs.len();
        line(
            &mut out,
            &r.name,
            s.runs.len(),
            v,
            &s.reach_seds,
            &s.reach_gpmds,
            tests.map(|t| yes(t).to_owned()),
        );
    }
    if !rows.is_empty() {
        let n = rows.len() as f64;
        let counts = passed.map(|p| format!("{p}/{}", rows.len()));
        line(&mut out, MEAN_LABEL, runs, sums.map(|s| s / n), &rs, &rg, counts);
    }
    out
}

/// The issue-11 targets counted over the data sets run (see [`targets`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Targets {
    /// Data sets counted.
    pub shapes: usize,
    /// GP-MDS reproductions from the demonstration starts that reached fairly, and all of them.
    pub fair: (usize, usize),
    /// Data sets on which every GP-MDS reproduction reached fairly.
    pub fair_shapes: usize,
    /// GP-MDS displaced starts that converged, and all of them (0, 0 if the protocol did not run).
    pub displaced: (usize, usize),
    /// Data sets with >= 99% of GP-MDS's displaced starts converging.
    pub displaced_shapes: usize,
    /// Data sets with the displaced-start protocol.
    pub displaced_run: usize,
    /// Data sets with GP-MDS's e_dot below the base's.
    pub edot_below: usize,
    /// Data sets with GP-MDS's DTWD below the base's.
    pub dtwd_below: usize,
    /// Data sets selecting at most 50% of the offered samples.
    pub selected_half: usize,
    /// Held-out sets run, and how many pass each test (improved, others kept, reach kept).
    pub held_out: Option<(usize, [usize; 3])>,
}

/// Counts the issue-11 targets over `rows` (not a mean row) and, if given, the held-out rows. O(rows).
pub fn targets(rows: &[ShapeRow], held_out: Option<&[HeldOutRow]>) -> Targets {
    let mut t = Targets { shapes: rows.len(), ..Targets::default() };
    for r in rows {
        let g = &r.gpmds.reach;
        t.fair.0 += g.fair;
        t.fair.1 += g.rollouts;
        t.fair_shapes += usize::from(g.all_fair());
        if let Some(d) = &r.displaced {
            let (_, all) = d.totals();
            t.displaced.0 += all.reached;
            t.displaced.1 += all.total();
            t.displaced_shapes += usize::from(all.converged_percent() >= 99.0);
            t.displaced_run += 1;
        }
        t.edot_below += usize::from(r.gpmds.edot < r.base.edot);
        t.dtwd_below += usize::from(r.gpmds.dtwd < r.base.dtwd);
        t.selected_half += usize::from(r.selected_percent() <= 50.0);
    }
    t.held_out = held_out.map(|rows| {
        let mut pass = [0; 3];
        for r in rows {
            let s = &r.summary;
            for (p, ok) in pass.iter_mut().zip([s.held_out_improved(), s.others_kept(), s.reach_kept()]) {
                *p += usize::from(ok);
            }
        }
        (rows.len(), pass)
    });
    t
}

impl Targets {
    /// The targets as a Markdown list, each with its goal. O(1).
    pub fn markdown(&self) -> String {
        let n = self.shapes;
        let pct = |(a, b): (usize, usize)| if b == 0 { 100.0 } else { 100.0 * a as f64 / b as f64 };
        let mut out = String::new();
        let _ = writeln!(
            out,
            "- GP-MDS reproductions reaching fairly: {}/{} (goal: all); shapes with all reaching: {}/{n}",
            self.fair.0, self.fair.1, self.fair_shapes
        );
        if self.displaced_run > 0 {
            let _ = writeln!(
                out,
                "- displaced starts converging (GP-MDS): {}/{} = {:.1}% (goal: >= 99%); shapes >= 99%: {}/{}",
                self.displaced.0,
                self.displaced.1,
                pct(self.displaced),
                self.displaced_shapes,
                self.displaced_run
            );
        }
        let _ = writeln!(out, "- e_dot below base: {}/{n} (goal: {n}/{n})", self.edot_below);
        let _ = writeln!(out, "- DTWD below base: {}/{n} (goal: >= 28/30)", self.dtwd_below);
        let _ = writeln!(out, "- selected <= 50% of offered: {}/{n} (goal: {n}/{n})", self.selected_half);
        if let Some((m, [improved, kept, reach])) = self.held_out {
            let _ = writeln!(out, "- held-out DTWD improved: {improved}/{m} (goal: >= 25/30)");
            let _ = writeln!(out, "- others' DTWD within 1.2x + 0.5 mm: {kept}/{m} (goal: >= 27/30)");
            let _ = writeln!(out, "- reached fairly not lower than SEDS alone: {reach}/{m} (goal: {m}/{m})");
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::HeldOutRun;

    fn reach(fair: usize) -> ReachStats {
        ReachStats {
            rollouts: 7,
            reached: fair,
            fair,
            within_duration: fair / 2,
            ratio_sum: 1.5 * fair as f64,
            ratio_max: 2.0,
        }
    }

    fn row(name: &str, v: f64, reached: usize) -> ShapeRow {
        let s = Scores { vrmse: v, edot: v / 10.0, dtwd: 2.0 * v, sea: 100.0 * v, reach: reach(reached) };
        let c = VerdictCounts { reached: 50, cycle: 3, stall: 1, too_slow: 2, diverged: 0 };
        ShapeRow {
            name: name.into(),
            collected: 10.0 * v,
            selected: v,
            base_fit_seconds: 0.0,
            train_seconds: 0.01 * v,
            base: s,
            gpmds: Scores { vrmse: v / 2.0, edot: v / 20.0, dtwd: v, ..s },
            displaced: Some(DisplacedRow { base_ring: c, base_grid: c, gpmds_ring: c, gpmds_grid: c }),
        }
    }

    #[test]
    fn the_mean_row_averages_values_and_sums_counts() {
        let m = mean_row(&[row("a", 1.0, 7), row("b", 3.0, 5)]).unwrap();
        assert_eq!(m.name, MEAN_LABEL);
        assert_eq!(m.base.vrmse, 2.0);
        assert_eq!(m.gpmds.vrmse, 1.0);
        assert_eq!(m.collected, 20.0);
        assert_eq!((m.base.reached(), m.base.rollouts()), (12, 14));
        assert_eq!(m.base.reach.ratio_mean(), Some(1.5));
        assert_eq!(m.displaced.unwrap().gpmds_grid.total(), 112);
        assert!(mean_row(&[]).is_none());
        let mut bare = row("c", 1.0, 7);
        bare.displaced = None;
        assert!(mean_row(&[bare.clone()]).unwrap().displaced.is_none());
        assert_eq!(mean_row(&[bare, row("d", 1.0, 7)]).unwrap().displaced.unwrap().base_ring.total(), 56);
    }

    #[test]
    fn csv_and_markdown_have_one_field_per_column() {
        let r = row("Leaf_1", 1.0, 7);
        let columns = csv_header().split(',').count();
        assert_eq!(r.csv().split(',').count(), columns);
        let mut bare = r.clone();
        bare.displaced = None;
        assert_eq!(bare.csv().split(',').count(), columns);
        assert!(r.csv().starts_with("Leaf_1,10,1,"));
        let all = [r.clone(), mean_row(&[r]).unwrap()];
        for (table, cols) in
            [(markdown_table(&all), 16), (reach_table(&all), 9), (convergence_table(&all), 15)]
        {
            let lines: Vec<_> = table.lines().collect();
            assert_eq!(lines.len(), 4, "{table}");
            for l in &lines {
                assert_eq!(l.matches('|').count(), cols + 1, "{l}");
            }
            assert!(lines[2].contains("Leaf\\_1") && lines[3].contains("**mean**"));
        }
        assert!(convergence_table(&all).contains("| 89.3 | 50/56 | 50/56 | 6 | 2 | 4 | 0 |"));
    }

    fn held(name: &str, gpmds_held: f64) -> HeldOutRow {
        let run = HeldOutRun {
            held_out: 0,
            held_out_seds: 2.0,
            held_out_gpmds: gpmds_held,
            others_seds: 1.0,
            others_gpmds: 1.5,
            reach_seds: reach(7),
            reach_gpmds: reach(6),
            collected: 200,
            selected: 20,
            anchors: 0,
        };
        HeldOutRow { name: name.into(), summary: HeldOutSummary::new(vec![run]).unwrap() }
    }

    #[test]
    fn targets_count_each_goal() {
        let mut slow = row("b", 3.0, 5);
        slow.gpmds.dtwd = 100.0;
        slow.selected = 16.0;
        let rows = [row("a", 1.0, 7), slow];
        let held = [held("a", 1.0), held("b", 3.0)];
        let t = targets(&rows, Some(&held));
        assert_eq!(t.shapes, 2);
        assert_eq!(t.fair, (12, 14));
        assert_eq!(t.fair_shapes, 1);
        assert_eq!((t.edot_below, t.dtwd_below, t.selected_half), (2, 1, 1));
        assert_eq!(t.displaced, (200, 224));
        assert_eq!(t.displaced_shapes, 0);
        assert_eq!(t.held_out, Some((2, [1, 2, 0])));
        let md = t.markdown();
        assert!(md.contains("DTWD below base: 1/2"), "{md}");
        assert!(md.contains("held-out DTWD improved: 1/2"), "{md}");
        let table = held_out_table(&held);
        assert_eq!(table.lines().count(), 5);
        assert!(table.lines().last().unwrap().contains("| 1/2 | 2/2 | 0/2 |"), "{table}");
    }
}
