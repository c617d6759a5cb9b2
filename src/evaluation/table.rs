//! Result rows of an evaluation and their CSV / Markdown forms.

use super::Scores;

/// Label of the row made by [`mean_row`].
pub const MEAN_LABEL: &str = "mean";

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
}

/// The column names of [`ShapeRow::csv`], comma-separated.
pub fn csv_header() -> &'static str {
    "shape,collected,selected,base_fit_s,train_s,\
     base_vrmse,gpmds_vrmse,base_edot,gpmds_edot,base_dtwd,gpmds_dtwd,base_sea,gpmds_sea,\
     base_reached,gpmds_reached,rollouts"
}

impl ShapeRow {
    /// One CSV line (no newline), columns as [`csv_header`]. O(1).
    pub fn csv(&self) -> String {
        let (b, g) = (&self.base, &self.gpmds);
        format!(
            "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.4},{:.4},{:.2},{:.2},{},{},{}",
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
            b.reached,
            g.reached,
            b.rollouts
        )
    }
}

/// The mean of every numeric column over `rows`, labelled [`MEAN_LABEL`]; the reached counts and
/// rollouts are *summed* (so "all reached" reads off directly). `None` for no rows. O(rows).
pub fn mean_row(rows: &[ShapeRow]) -> Option<ShapeRow> {
    if rows.is_empty() {
        return None;
    }
    let n = rows.len() as f64;
    let mean = |f: &dyn Fn(&ShapeRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
    let scores = |pick: &dyn Fn(&ShapeRow) -> &Scores| Scores {
        vrmse: mean(&|r| pick(r).vrmse),
        edot: mean(&|r| pick(r).edot),
        dtwd: mean(&|r| pick(r).dtwd),
        sea: mean(&|r| pick(r).sea),
        reached: rows.iter().map(|r| pick(r).reached).sum(),
        rollouts: rows.iter().map(|r| pick(r).rollouts).sum(),
    };
    Some(ShapeRow {
        name: MEAN_LABEL.to_owned(),
        collected: mean(&|r| r.collected),
        selected: mean(&|r| r.selected),
        base_fit_seconds: mean(&|r| r.base_fit_seconds),
        train_seconds: mean(&|r| r.train_seconds),
        base: scores(&|r| &r.base),
        gpmds: scores(&|r| &r.gpmds),
    })
}

/// A Markdown table of `rows` (base vs GP-MDS side by side; times in milliseconds), one line per row.
/// O(rows).
pub fn markdown_table(rows: &[ShapeRow]) -> String {
    let mut out = String::from(
        "| shape | collected | selected | base fit ms | train ms | Vrmse base | Vrmse GP-MDS | \
         e_dot base | e_dot GP-MDS | DTWD base | DTWD GP-MDS | SEA base | SEA GP-MDS | \
         reached base | reached GP-MDS |\n",
    );
    out.push_str(&format!("|{}\n", "---|".repeat(15)));
    for r in rows {
        let (b, g) = (&r.base, &r.gpmds);
        let name =
            if r.name == MEAN_LABEL { format!("**{MEAN_LABEL}**") } else { r.name.replace('_', "\\_") };
        out.push_str(&format!(
            "| {name} | {:.0} | {:.0} | {:.1} | {:.1} | {:.2} | {:.2} | {:.3} | {:.3} | {:.2} | {:.2} | \
             {:.0} | {:.0} | {}/{} | {}/{} |\n",
            r.collected,
            r.selected,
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
            b.reached,
            b.rollouts,
            g.reached,
            g.rollouts,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(name: &str, v: f64, reached: usize) -> ShapeRow {
        let s = Scores { vrmse: v, edot: v / 10.0, dtwd: 2.0 * v, sea: 100.0 * v, reached, rollouts: 7 };
        ShapeRow {
            name: name.into(),
            collected: 10.0 * v,
            selected: v,
            base_fit_seconds: 0.0,
            train_seconds: 0.01 * v,
            base: s,
            gpmds: Scores { vrmse: v / 2.0, ..s },
        }
    }

    #[test]
    fn the_mean_row_averages_values_and_sums_counts() {
        let m = mean_row(&[row("a", 1.0, 7), row("b", 3.0, 5)]).unwrap();
        assert_eq!(m.name, MEAN_LABEL);
        assert_eq!(m.base.vrmse, 2.0);
        assert_eq!(m.gpmds.vrmse, 1.0);
        assert_eq!(m.collected, 20.0);
        assert_eq!((m.base.reached, m.base.rollouts), (12, 14));
        assert!(mean_row(&[]).is_none());
    }

    #[test]
    fn csv_and_markdown_have_one_field_per_column() {
        let r = row("Leaf_1", 1.0, 7);
        let columns = csv_header().split(',').count();
        assert_eq!(r.csv().split(',').count(), columns);
        assert!(r.csv().starts_with("Leaf_1,10,1,"));
        let table = markdown_table(&[r.clone(), mean_row(&[r]).unwrap()]);
        let lines: Vec<_> = table.lines().collect();
        assert_eq!(lines.len(), 4);
        for l in &lines {
            assert_eq!(l.matches('|').count(), 16, "{l}");
        }
        assert!(lines[2].contains("Leaf\\_1") && lines[3].contains("**mean**"));
    }
}
