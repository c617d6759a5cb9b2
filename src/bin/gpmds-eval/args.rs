//! Command-line arguments of `gpmds-eval`.

use std::path::PathBuf;

use gpmds::lasa::SHAPE_NAMES;

/// Usage text (printed by `--help` and after argument errors).
pub const USAGE: &str = "\
usage: gpmds-eval --lasa DIR [--shape NAME]... [--base linear|seds] [--out DIR]

  --lasa DIR      folder with the LASA handwriting .mat files (required)
  --shape NAME    evaluate this shape (repeatable; default: all 30)
  --base KIND     original dynamics: linear (default) or seds
  --out DIR       output folder for summary.md, summary.csv and <shape>.png (default: report)
  --horizon F     rollout horizon as a multiple of each demonstration's duration (default 1)
  --length-scale L  GP length scale in normalised units (data / 50; default 0.2)
  --rest-ratio R  samples slower than R |f(x)| are at rest and skipped (default: the crate's, 0 = off)
  --branch RULE   angle branch rule: local (default), prediction (before issue 11) or principal
  --no-plots      skip the PNG figures
  -h, --help      show this text";

/// Which original dynamics to reshape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseKind {
    /// The stable linear system.
    Linear,
    /// SEDS fitted to the same demonstrations.
    Seds,
}

impl BaseKind {
    /// Lower-case name as given on the command line.
    pub fn label(self) -> &'static str {
        match self {
            BaseKind::Linear => "linear",
            BaseKind::Seds => "seds",
        }
    }
}

/// Parsed arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct Args {
    /// LASA folder.
    pub lasa: PathBuf,
    /// Shapes in the order given (all 30 if none was given).
    pub shapes: Vec<String>,
    /// Base dynamics.
    pub base: BaseKind,
    /// Output folder.
    pub out: PathBuf,
    /// Write PNG figures.
    pub plots: bool,
    /// Rollout horizon / demonstration duration.
    pub horizon: f64,
    /// GP length scale override (normalised units).
    pub length_scale: Option<f64>,
    /// Rest-ratio override ([`gpmds::model::ModelSettings::rest_ratio`]).
    pub rest_ratio: Option<f64>,
    /// Angle-branch rule override.
    pub branch: Option<gpmds::model::AngleBranch>,
}

/// What the command line asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Run the evaluation.
    Run(Args),
    /// Print the usage text.
    Help,
}

/// Parses `args` (without the program name). Errors are messages for the user.
pub fn parse(args: impl IntoIterator<Item = std::ffi::OsString>) -> Result<Command, String> {
    use lexopt::prelude::*;
    let mut parser = lexopt::Parser::from_args(args);
    let mut lasa = None;
    let mut shapes = Vec::new();
    let mut base = BaseKind::Linear;
    let mut out = PathBuf::from("report");
    let mut plots = true;
    let mut horizon = 1.0;
    let mut length_scale = None;
    let mut rest_ratio = None;
    let mut branch = None;
    let text = |v: std::ffi::OsString, what: &str| {
        v.into_string().map_err(|v| format!("{what} is not valid UTF-8: {}", v.to_string_lossy()))
    };
    while let Some(arg) = parser.next().map_err(|e| e.to_string())? {
        match arg {
            Long("lasa") => lasa = Some(PathBuf::from(parser.value().map_err(|e| e.to_string())?)),
            Long("shape") => {
                let name = text(parser.value().map_err(|e| e.to_string())?, "--shape")?;
                let Some(known) = SHAPE_NAMES.iter().find(|s| s.eq_ignore_ascii_case(&name)) else {
                    return Err(format!("unknown shape `{name}`; known shapes: {}", SHAPE_NAMES.join(", ")));
                };
                shapes.push((*known).to_owned());
            }
            Long("base") => {
                let kind = text(parser.value().map_err(|e| e.to_string())?, "--base")?;
                base = match kind.as_str() {
                    "linear" => BaseKind::Linear,
                    "seds" => BaseKind::Seds,
                    other => return Err(format!("unknown base `{other}`: expected `linear` or `seds`")),
                };
            }
            Long("out") => out = PathBuf::from(parser.value().map_err(|e| e.to_string())?),
            Long("no-plots") => plots = false,
            Long("length-scale") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--length-scale")?;
                length_scale = match v.parse::<f64>() {
                    Ok(l) if l > 0.0 && l.is_finite() => Some(l),
                    _ => return Err(format!("--length-scale expects a positive number, got `{v}`")),
                };
            }
            Long("rest-ratio") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--rest-ratio")?;
                rest_ratio = match v.parse::<f64>() {
                    Ok(r) if (0.0..1.0).contains(&r) => Some(r),
                    _ => return Err(format!("--rest-ratio expects a number in [0, 1), got `{v}`")),
                };
            }
            Long("branch") => {
                use gpmds::model::AngleBranch;
                let v = text(parser.value().map_err(|e| e.to_string())?, "--branch")?;
                branch = Some(match v.as_str() {
                    "local" => AngleBranch::LocalTargets,
                    "prediction" => AngleBranch::NearestPrediction,
                    "principal" => AngleBranch::Principal,
                    other => {
                        return Err(format!(
                            "unknown branch rule `{other}`: expected `local`, `prediction` or `principal`"
                        ));
                    }
                });
            }
            Long("horizon") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--horizon")?;
                horizon = match v.parse::<f64>() {
                    Ok(h) if h > 0.0 && h.is_finite() => h,
                    _ => return Err(format!("--horizon expects a positive number, got `{v}`")),
                };
            }
            Short('h') | Long("help") => return Ok(Command::Help),
            other => return Err(other.unexpected().to_string()),
        }
    }
    let Some(lasa) = lasa else { return Err("missing --lasa DIR".into()) };
    if shapes.is_empty() {
        shapes = SHAPE_NAMES.iter().map(|s| (*s).to_owned()).collect();
    }
    Ok(Command::Run(Args { lasa, shapes, base, out, plots, horizon, length_scale, rest_ratio, branch }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(args: &[&str]) -> Result<Command, String> {
        parse(args.iter().map(std::ffi::OsString::from))
    }

    #[test]
    fn defaults_and_repeated_shapes() {
        let Ok(Command::Run(a)) = run(&["--lasa", "x"]) else { panic!("should parse") };
        assert_eq!((a.shapes.len(), a.base, a.out, a.plots), (30, BaseKind::Linear, "report".into(), true));
        let Ok(Command::Run(a)) =
            run(&["--lasa=x", "--shape", "nshape", "--shape", "Leaf_1", "--base", "seds"])
        else {
            panic!("should parse")
        };
        assert_eq!(a.shapes, vec!["NShape", "Leaf_1"]);
        assert_eq!(a.base, BaseKind::Seds);
    }

    #[test]
    fn bad_input_is_a_message() {
        assert!(run(&[]).unwrap_err().contains("--lasa"));
        assert!(run(&["--lasa", "x", "--shape", "Circle"]).unwrap_err().contains("unknown shape"));
        assert!(run(&["--lasa", "x", "--base", "gmr"]).unwrap_err().contains("unknown base"));
        assert!(run(&["--lasa", "x", "--frobnicate"]).is_err());
        assert!(run(&["--lasa"]).is_err());
        assert!(run(&["--lasa", "x", "--horizon", "-1"]).unwrap_err().contains("positive"));
        assert!(run(&["--lasa", "x", "--rest-ratio", "1"]).unwrap_err().contains("[0, 1)"));
        assert!(run(&["--lasa", "x", "--branch", "nearest"]).unwrap_err().contains("unknown branch"));
        assert_eq!(run(&["-h"]), Ok(Command::Help));
    }
}
