//! Command-line arguments of `gpmds-eval`.

use std::path::PathBuf;

use gpmds::lasa::SHAPE_NAMES;

/// Usage text (printed by `--help` and after argument errors).
pub const USAGE: &str = "\
usage: gpmds-eval --lasa DIR [--shape NAME]... [--base linear|seds] [--out DIR] [options]

  --lasa DIR        folder with the LASA handwriting .mat files (required)
  --shape NAME      evaluate this shape (repeatable; default: all 30)
  --base KIND       original dynamics: linear (default) or seds (main protocol only)
  --out DIR         output folder for summary.md, summary.csv, heldout.csv and <shape>.png
                    (default: report)
  --protocol P      main (default: reproductions, fair reach, displaced starts), heldout (SEDS from
                    all demonstrations but one + GP-MDS from that one; 7 SEDS fits per shape), or all
  --heldout-demo K  held-out protocol: hold out only demonstration K (1..7; repeatable; default all)
  --direction-only  learn the direction only (kappa = 0 targets); default: speed and direction
  --horizon F       reproduction horizon / the demonstration's duration (default 3)
  --no-displaced    skip the displaced-start protocol
  --no-repair       no repair pass after the demonstrations (default: each sample offered once more
                    where the base reproduced its direction and the reshaped flow no longer does)
  --compact T       after training, remove the rows the model without them predicts within T x
                    J1_max and J2_max (0 < T <= 1; 1: the seed's criterion run backwards; default off)
  --ring K          displaced starts per demonstration start, on a circle (default 8)
  --ring-radius MM  radius of that circle, mm (default 10)
  --displaced-rk4   integrate displaced starts with RK4 at the demo step (default: adaptive Dormand-Prince)
  --grid N          displaced starts on an N x N grid over the enlarged bounding box (default 12; 0: none)
  --length-scale L  GP length scale in normalised units (data / 50; default 0.2), main protocol
  --heldout-length-scale L  the same for the held-out protocol (default 0.075 = 3.75 mm, the
                    demonstrations' spacing; 0.2 gives the held-out runs before session 25)
  --start-trim MM   do not offer the first MM of each demonstration's path (default 0: off)
  --rest-ratio R    samples slower than R |f(x)| are at rest and skipped (default 0.2; 0: off)
  --stroke-rest-ratio R  and those slower than R x the demonstration's median speed (default 0.4; 0: off)
  --start-rest-ratio R  and a demonstration's first samples, until one moves at R x its median
                    speed (main protocol; default 0: off)
  --heldout-start-rest-ratio R  the same for the held-out protocol (default 0.8; 0: off, the
                    held-out runs before session 27)
  --branch RULE     angle branch rule: local (default), prediction (before issue 11), principal
  --funnel D,DEG[,MAXDEG]  funnel: virtual samples D length scales beside each selected sample,
                    turned DEG degrees towards it, skipped where their target is more than MAXDEG
                    from the sample's (default 0.3,35,60; 180: no bound), or `off`
  --envelope E      keep the GP mean inside its targets' envelope: slowdown (default: kappa not
                    below it), speed (kappa), full (every component) or off; gpmds::model::Envelope
  --heldout-anchors A  held-out protocol: before the held-out demonstration, GP-MDS gets theta = 0
                    rows at every Nth sample of the other demonstrations (every:N), at every 5th of
                    their first and last fraction F (ends:F), or the others offered as ordinary
                    demonstrations (offer); default off
  --no-plots        skip the PNG figures
  -h, --help        show this text";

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

/// Which protocols to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Protocol {
    /// Reproductions, fair reach and displaced starts.
    Main,
    /// The held-out SEDS protocol only.
    HeldOut,
    /// Both.
    All,
}

impl Protocol {
    /// Whether the main protocol runs.
    pub fn main(self) -> bool {
        matches!(self, Protocol::Main | Protocol::All)
    }

    /// Whether the held-out protocol runs.
    pub fn held_out(self) -> bool {
        matches!(self, Protocol::HeldOut | Protocol::All)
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
    /// Held-out protocol's length scale override (normalised units).
    pub held_out_length_scale: Option<f64>,
    /// Path length at each demonstration's start not offered, mm (0: off).
    pub start_trim: f64,
    /// Rest-ratio override ([`gpmds::model::ModelSettings::rest_ratio`]).
    pub rest_ratio: Option<f64>,
    /// Stroke rest-ratio override ([`gpmds::model::ModelSettings::stroke_rest_ratio`]).
    pub stroke_rest_ratio: Option<f64>,
    /// Start rest-ratio override of the main protocol ([`gpmds::model::ModelSettings::start_rest_ratio`]).
    pub start_rest_ratio: Option<f64>,
    /// The held-out protocol's start rest ratio ([`gpmds::evaluation::EvalParams::held_out_start_rest_ratio`]).
    pub held_out_start_rest_ratio: Option<f64>,
    /// Angle-branch rule override.
    pub branch: Option<gpmds::model::AngleBranch>,
    /// Funnel override: `Some(None)` switches it off.
    pub funnel: Option<Option<gpmds::model::FunnelParams>>,
    /// Target-envelope override ([`gpmds::model::ModelSettings::envelope`]).
    pub envelope: Option<gpmds::model::Envelope>,
    /// What the held-out protocol puts into GP-MDS before the held-out demonstration.
    pub held_out_anchors: gpmds::evaluation::Anchors,
    /// Protocols to run.
    pub protocol: Protocol,
    /// Held-out demonstrations (0-based); `None`: all.
    pub held_out: Option<Vec<usize>>,
    /// Learn the direction only.
    pub direction_only: bool,
    /// Run the displaced-start protocol.
    pub displaced: bool,
    /// Ring starts per demonstration start.
    pub ring: usize,
    /// Ring radius, mm.
    pub ring_radius: f64,
    /// Grid nodes per axis.
    pub grid: usize,
    /// Integrate displaced starts with RK4 (else adaptive).
    pub displaced_rk4: bool,
    /// Run the repair pass ([`gpmds::evaluation::EvalParams::repair`]).
    pub repair: bool,
    /// Compaction tolerance ([`gpmds::evaluation::EvalParams::compact`]; `None`: off).
    pub compact: Option<f64>,
}

/// What the command line asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Run the evaluation (boxed: the settings are much larger than the other variant).
    Run(Box<Args>),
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
    let mut horizon = 3.0;
    let mut length_scale = None;
    let mut held_out_length_scale = None;
    let mut start_trim = 0.0;
    let mut rest_ratio = None;
    let mut stroke_rest_ratio = None;
    let mut start_rest_ratio = None;
    let mut held_out_start_rest_ratio = None;
    let mut branch = None;
    let mut funnel = None;
    let mut envelope = None;
    let mut protocol = Protocol::Main;
    let mut held_out: Option<Vec<usize>> = None;
    let mut held_out_anchors = gpmds::evaluation::Anchors::Off;
    let mut direction_only = false;
    let mut displaced = true;
    let mut displaced_rk4 = false;
    let mut repair = true;
    let mut compact = None;
    let (mut ring, mut ring_radius, mut grid) = (8, 10.0, 12);
    let text = |v: std::ffi::OsString, what: &str| {
        v.into_string().map_err(|v| format!("{what} is not valid UTF-8: {}", v.to_string_lossy()))
    };
    let count = |v: String, what: &str| {
        v.parse::<usize>().map_err(|_| format!("{what} expects a whole number >= 0, got `{v}`"))
    };
    let unit = |v: String, what: &str| match v.parse::<f64>() {
        Ok(r) if (0.0..=1.0).contains(&r) => Ok(r),
        _ => Err(format!("{what} expects a number in [0, 1], got `{v}`")),
    };
    let positive = |v: String, what: &str| match v.parse::<f64>() {
        Ok(x) if x > 0.0 && x.is_finite() => Ok(x),
        _ => Err(format!("{what} expects a positive number, got `{v}`")),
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
            Long("compact") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--compact")?;
                compact = match v.parse::<f64>() {
                    Ok(t) if t > 0.0 && t <= 1.0 => Some(t),
                    _ => return Err(format!("--compact expects a tolerance in (0, 1], got `{v}`")),
                };
            }
            Long("length-scale") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--length-scale")?;
                length_scale = Some(positive(v, "--length-scale")?);
            }
            Long("heldout-length-scale") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--heldout-length-scale")?;
                held_out_length_scale = Some(positive(v, "--heldout-length-scale")?);
            }
            Long("start-trim") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--start-trim")?;
                start_trim = match v.parse::<f64>() {
                    Ok(mm) if mm >= 0.0 && mm.is_finite() => mm,
                    _ => return Err(format!("--start-trim expects a length >= 0 in mm, got `{v}`")),
                };
            }
            Long("rest-ratio") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--rest-ratio")?;
                rest_ratio = match v.parse::<f64>() {
                    Ok(r) if (0.0..1.0).contains(&r) => Some(r),
                    _ => return Err(format!("--rest-ratio expects a number in [0, 1), got `{v}`")),
                };
            }
            Long("stroke-rest-ratio") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--stroke-rest-ratio")?;
                stroke_rest_ratio = match v.parse::<f64>() {
                    Ok(r) if (0.0..1.0).contains(&r) => Some(r),
                    _ => return Err(format!("--stroke-rest-ratio expects a number in [0, 1), got `{v}`")),
                };
            }
            Long("start-rest-ratio") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--start-rest-ratio")?;
                start_rest_ratio = Some(unit(v, "--start-rest-ratio")?);
            }
            Long("heldout-start-rest-ratio") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--heldout-start-rest-ratio")?;
                held_out_start_rest_ratio = Some(unit(v, "--heldout-start-rest-ratio")?);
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
            Long("funnel") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--funnel")?;
                funnel = Some(parse_funnel(&v)?);
            }
            Long("envelope") => {
                use gpmds::model::Envelope;
                let v = text(parser.value().map_err(|e| e.to_string())?, "--envelope")?;
                envelope = Some(match v.as_str() {
                    "off" => Envelope::Off,
                    "slowdown" => Envelope::SlowDown,
                    "speed" => Envelope::Speed,
                    "full" => Envelope::Full,
                    other => {
                        return Err(format!(
                            "unknown envelope `{other}`: expected `off`, `slowdown`, `speed` or `full`"
                        ));
                    }
                });
            }
            Long("horizon") => {
                horizon =
                    positive(text(parser.value().map_err(|e| e.to_string())?, "--horizon")?, "--horizon")?;
            }
            Long("protocol") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--protocol")?;
                protocol = match v.as_str() {
                    "main" => Protocol::Main,
                    "heldout" => Protocol::HeldOut,
                    "all" => Protocol::All,
                    other => {
                        return Err(format!(
                            "unknown protocol `{other}`: expected `main`, `heldout` or `all`"
                        ));
                    }
                };
            }
            Long("heldout-demo") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--heldout-demo")?;
                let k = match v.parse::<usize>() {
                    Ok(k) if (1..=7).contains(&k) => k - 1,
                    _ => return Err(format!("--heldout-demo expects a demonstration 1..7, got `{v}`")),
                };
                held_out.get_or_insert_with(Vec::new).push(k);
            }
            Long("heldout-anchors") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--heldout-anchors")?;
                held_out_anchors = parse_anchors(&v)?;
            }
            Long("direction-only") => direction_only = true,
            Long("no-displaced") => displaced = false,
            Long("displaced-rk4") => displaced_rk4 = true,
            Long("no-repair") => repair = false,
            Long("ring") => {
                ring = count(text(parser.value().map_err(|e| e.to_string())?, "--ring")?, "--ring")?
            }
            Long("ring-radius") => {
                let v = text(parser.value().map_err(|e| e.to_string())?, "--ring-radius")?;
                ring_radius = positive(v, "--ring-radius")?;
            }
            Long("grid") => {
                grid = count(text(parser.value().map_err(|e| e.to_string())?, "--grid")?, "--grid")?;
                if grid == 1 {
                    return Err("--grid expects 0 (no grid) or at least 2 nodes per axis".into());
                }
            }
            Short('h') | Long("help") => return Ok(Command::Help),
            other => return Err(other.unexpected().to_string()),
        }
    }
    let Some(lasa) = lasa else { return Err("missing --lasa DIR".into()) };
    if shapes.is_empty() {
        shapes = SHAPE_NAMES.iter().map(|s| (*s).to_owned()).collect();
    }
    Ok(Command::Run(Box::new(Args {
        lasa,
        shapes,
        base,
        out,
        plots,
        horizon,
        length_scale,
        held_out_length_scale,
        start_trim,
        rest_ratio,
        stroke_rest_ratio,
        start_rest_ratio,
        held_out_start_rest_ratio,
        branch,
        funnel,
        envelope,
        held_out_anchors,
        protocol,
        held_out,
        direction_only,
        displaced,
        ring,
        ring_radius,
        grid,
        displaced_rk4,
        repair,
        compact,
    })))
}

/// `off`, `every:N`, `ends:F` or `offer` ([`gpmds::evaluation::Anchors`]), checked.
fn parse_anchors(v: &str) -> Result<gpmds::evaluation::Anchors, String> {
    use gpmds::evaluation::Anchors;
    let bad = || format!("--heldout-anchors expects `off`, `every:N`, `ends:F` or `offer`, got `{v}`");
    let anchors = match v.split_once(':') {
        None if v == "off" => Anchors::Off,
        None if v == "offer" => Anchors::Offer,
        Some(("every", n)) => Anchors::Every(n.parse().map_err(|_| bad())?),
        Some(("ends", f)) => Anchors::Ends(f.parse().map_err(|_| bad())?),
        _ => return Err(bad()),
    };
    anchors.check().map(|()| anchors).map_err(|e| format!("--heldout-anchors: {e}"))
}

/// `off`, or `OFFSET,DEGREES[,MAX_DEVIATION_DEGREES]` checked by
/// [`gpmds::model::FunnelParams::check`] (without the third value, the default deviation bound).
fn parse_funnel(v: &str) -> Result<Option<gpmds::model::FunnelParams>, String> {
    if v == "off" {
        return Ok(None);
    }
    let bad = || format!("--funnel expects `off` or OFFSET,DEGREES[,MAXDEG] (e.g. 0.3,35), got `{v}`");
    let parts: Vec<f64> =
        v.split(',').map(|p| p.trim().parse::<f64>().map_err(|_| bad())).collect::<Result<_, _>>()?;
    let defaults = gpmds::model::FunnelParams::default();
    let (offset, angle, max_deviation) = match parts[..] {
        [offset, degrees] => (offset, degrees.to_radians(), defaults.max_deviation),
        [offset, degrees, max] => (offset, degrees.to_radians(), max.to_radians()),
        _ => return Err(bad()),
    };
    gpmds::model::FunnelParams { offset, angle, max_deviation }
        .check()
        .map(Some)
        .map_err(|e| format!("--funnel: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpmds::evaluation::Anchors;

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
        assert_eq!(
            (a.protocol, a.direction_only, a.displaced, a.horizon),
            (Protocol::Main, false, true, 3.0)
        );
        let Ok(Command::Run(a)) = run(&[
            "--lasa",
            "x",
            "--protocol",
            "all",
            "--heldout-demo",
            "7",
            "--heldout-demo",
            "2",
            "--direction-only",
            "--no-displaced",
            "--ring",
            "4",
            "--grid",
            "0",
        ]) else {
            panic!("should parse")
        };
        assert_eq!(a.protocol, Protocol::All);
        assert!(a.protocol.main() && a.protocol.held_out());
        assert_eq!(a.held_out, Some(vec![6, 1]));
        assert!(a.direction_only && !a.displaced);
        assert_eq!((a.ring, a.grid), (4, 0));
        assert_eq!(a.held_out_anchors, Anchors::Off);
        for (text, anchors) in
            [("every:5", Anchors::Every(5)), ("ends:0.15", Anchors::Ends(0.15)), ("offer", Anchors::Offer)]
        {
            let Ok(Command::Run(a)) = run(&["--lasa", "x", "--heldout-anchors", text]) else {
                panic!("should parse {text}")
            };
            assert_eq!(a.held_out_anchors, anchors);
        }
        assert_eq!(a.envelope, None);
        assert_eq!((a.held_out_length_scale, a.start_trim), (None, 0.0));
        assert!(a.repair, "the repair pass is on by default");
        assert_eq!(a.compact, None, "compaction is off by default");
        let Ok(Command::Run(a)) = run(&["--lasa", "x", "--no-repair", "--compact", "0.5"]) else {
            panic!("should parse")
        };
        assert!(!a.repair);
        assert_eq!(a.compact, Some(0.5));
        for bad in ["0", "1.5", "x"] {
            assert!(run(&["--lasa", "x", "--compact", bad]).is_err(), "{bad}");
        }
        let Ok(Command::Run(a)) = run(&["--lasa", "x", "--heldout-length-scale", "0.2", "--start-trim", "5"])
        else {
            panic!("should parse")
        };
        assert_eq!((a.held_out_length_scale, a.start_trim), (Some(0.2), 5.0));
        assert_eq!((a.start_rest_ratio, a.held_out_start_rest_ratio), (None, None));
        let Ok(Command::Run(a)) =
            run(&["--lasa", "x", "--start-rest-ratio", "0.5", "--heldout-start-rest-ratio", "0"])
        else {
            panic!("should parse")
        };
        assert_eq!((a.start_rest_ratio, a.held_out_start_rest_ratio), (Some(0.5), Some(0.0)));
        for bad in ["1.5", "-0.1", "NaN", "x"] {
            assert!(run(&["--lasa", "x", "--heldout-start-rest-ratio", bad]).is_err(), "{bad}");
        }
        let Ok(Command::Run(a)) = run(&["--lasa", "x", "--envelope", "speed"]) else {
            panic!("should parse")
        };
        assert_eq!(a.envelope, Some(gpmds::model::Envelope::Speed));
        let Ok(Command::Run(a)) = run(&["--lasa", "x", "--funnel", "off"]) else { panic!("should parse") };
        assert_eq!(a.funnel, Some(None));
        let Ok(Command::Run(a)) = run(&["--lasa", "x", "--funnel", "0.5,30"]) else { panic!("should parse") };
        let f = a.funnel.flatten().map(|f| (f.offset, f.angle.to_degrees().round()));
        assert_eq!(f, Some((0.5, 30.0)));
        let default_bound = a.funnel.flatten().map(|f| f.max_deviation);
        assert_eq!(default_bound, Some(gpmds::model::FunnelParams::default().max_deviation));
        let Ok(Command::Run(a)) = run(&["--lasa", "x", "--funnel", "0.3,35,180"]) else {
            panic!("should parse")
        };
        let bound = a.funnel.flatten().map(|f| f.max_deviation.to_degrees().round());
        assert_eq!(bound, Some(180.0));
        assert!(run(&["--lasa", "x", "--funnel", "0.3,35,60,1"]).unwrap_err().contains("OFFSET,DEGREES"));
        assert!(run(&["--lasa", "x", "--funnel", "0.3,35,200"]).unwrap_err().contains("max_deviation"));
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
        assert!(run(&["--lasa", "x", "--funnel", "0.3"]).unwrap_err().contains("OFFSET,DEGREES"));
        assert!(run(&["--lasa", "x", "--funnel", "0.3,95"]).unwrap_err().contains("angle"));
        assert!(run(&["--lasa", "x", "--envelope", "all"]).unwrap_err().contains("unknown envelope"));
        assert!(run(&["--lasa", "x", "--protocol", "fig3"]).unwrap_err().contains("unknown protocol"));
        assert!(run(&["--lasa", "x", "--heldout-demo", "8"]).unwrap_err().contains("1..7"));
        assert!(run(&["--lasa", "x", "--heldout-anchors", "every:0"]).unwrap_err().contains("anchor step"));
        assert!(run(&["--lasa", "x", "--heldout-anchors", "ends:0.7"]).unwrap_err().contains("fraction"));
        assert!(run(&["--lasa", "x", "--heldout-anchors", "all"]).unwrap_err().contains("every:N"));
        assert!(run(&["--lasa", "x", "--grid", "1"]).is_err());
        assert!(run(&["--lasa", "x", "--heldout-length-scale", "0"]).unwrap_err().contains("positive"));
        assert!(run(&["--lasa", "x", "--start-trim", "-1"]).unwrap_err().contains(">= 0"));
        assert!(run(&["--lasa", "x", "--start-trim", "NaN"]).unwrap_err().contains(">= 0"));
        assert!(run(&["--lasa", "x", "--ring", "-2"]).is_err());
        assert_eq!(run(&["-h"]), Ok(Command::Help));
    }
}
