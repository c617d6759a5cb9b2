//! Scripted native runs that close themselves: with `GPMDS_EXIT_AFTER_FRAMES=N` (read by
//! `app/src/main.rs`) the app closes its window once it has drawn `N` frames and the drawing bench
//! (`GPMDS_BENCH=draw`), if running, is done. It then prints the final [`StatusReport`] as one JSON
//! line on stderr, after [`STATUS_PREFIX`], so a script can check what the app did
//! (`scripts/smoke-native`). Until then it requests a repaint every frame, so a still scene keeps
//! counting. The web entry never sets it.

use super::status::StatusReport;

/// The environment variable the native entry reads.
pub const EXIT_ENV: &str = "GPMDS_EXIT_AFTER_FRAMES";

/// Start of the stderr line that carries the final status as JSON.
pub const STATUS_PREFIX: &str = "gpmds status: ";

/// [`EXIT_ENV`] set to something other than a positive frame count (the value, quoted).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{EXIT_ENV}={0} is not a positive frame count")]
pub struct BadFrameCount(pub String);

/// When a scripted run closes the window: after this many frames (at least 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExitAfter {
    frames: u64,
}

impl ExitAfter {
    /// A positive frame count from text (surrounding spaces allowed). The error names the value.
    pub fn parse(value: &str) -> Result<Self, BadFrameCount> {
        match value.trim().parse::<u64>() {
            Ok(frames) if frames > 0 => Ok(Self { frames }),
            _ => Err(BadFrameCount(format!("{value:?}"))),
        }
    }

    /// From [`EXIT_ENV`]: `Ok(None)` when it is unset, an error when it is not a positive count.
    pub fn from_env() -> Result<Option<Self>, BadFrameCount> {
        match std::env::var(EXIT_ENV) {
            Ok(value) => Self::parse(&value).map(Some),
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(std::env::VarError::NotUnicode(value)) => Err(BadFrameCount(format!("{value:?}"))),
        }
    }

    /// The frame count.
    pub fn frames(self) -> u64 {
        self.frames
    }

    /// True once `drawn` frames reach the count and no bench is still running.
    pub fn due(self, drawn: u64, bench_running: bool) -> bool {
        drawn >= self.frames && !bench_running
    }
}

/// The stderr line for the final status: [`STATUS_PREFIX`] then the status as JSON.
pub fn status_line(status: &StatusReport) -> String {
    match serde_json::to_string(status) {
        Ok(json) => format!("{STATUS_PREFIX}{json}"),
        Err(e) => format!("{STATUS_PREFIX}{{\"error\":{:?}}}", e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_takes_positive_counts_and_names_bad_values() {
        assert_eq!(ExitAfter::parse(" 120 ").map(ExitAfter::frames), Ok(120));
        for bad in ["0", "-3", "ten", ""] {
            let Err(message) = ExitAfter::parse(bad).map_err(|e| e.to_string()) else {
                panic!("{bad:?} accepted");
            };
            assert!(message.contains(EXIT_ENV) && message.contains(&format!("{bad:?}")), "{message}");
        }
    }

    #[test]
    fn due_waits_for_the_count_and_the_bench() {
        let exit = ExitAfter { frames: 3 };
        assert!(!exit.due(2, false));
        assert!(exit.due(3, false));
        assert!(!exit.due(10, true));
    }

    #[test]
    fn the_status_line_is_prefixed_json() {
        let status = StatusReport { frames: 7, ..StatusReport::default() };
        let line = status_line(&status);
        let json = line.strip_prefix(STATUS_PREFIX).unwrap_or_default();
        let value: serde_json::Value = serde_json::from_str(json).unwrap_or_default();
        assert_eq!(value["frames"], 7);
    }
}
