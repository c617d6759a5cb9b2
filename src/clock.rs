//! A monotonic millisecond clock for timings the app reports (GP update, render rebuild, bench) and
//! per-frame work budgets. Nothing numeric depends on it.
//!
//! Native: `std::time::Instant` since the first call. Web: `performance.now()`.

/// Milliseconds since an arbitrary fixed origin; non-decreasing. O(1).
#[cfg(not(target_arch = "wasm32"))]
pub fn now_ms() -> f64 {
    use std::sync::OnceLock;
    use std::time::Instant;
    static START: OnceLock<Instant> = OnceLock::new();
    START.get_or_init(Instant::now).elapsed().as_secs_f64() * 1000.0
}

/// Milliseconds since the page's time origin (`performance.now()`); 0 if unavailable. O(1).
#[cfg(target_arch = "wasm32")]
pub fn now_ms() -> f64 {
    web_sys::window().and_then(|w| w.performance()).map_or(0.0, |p| p.now())
}
