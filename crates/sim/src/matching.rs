//! The report's response-matched protocol (§6.2, `[response_match]`): a linear GPC
//! controller's control weight R1 chosen at one road and speed so that its closed-loop J_y
//! matches a reference controller's.
//!
//! The search works on `x = ln R1` with `f(x) = ln(J_y(R1) / J_y,target)`. J_y rises with
//! R1 (a dearer command does less), so it first walks one decade at a time from the
//! configured R1 towards the target until `f` changes sign or a bound of
//! `[r1_min, r1_max]` is reached, then closes the bracket by the Illinois variant of
//! regula falsi (Dowell & Jarratt 1971), which keeps regula falsi's guaranteed bracket and
//! converges superlinearly. Each evaluation is a full closed-loop run.

use crate::config::ControllerKind;
use crate::error::SimError;
use crate::metrics::RunMetrics;
use crate::run::{RunSpec, run_with};
use crate::setup::Setup;
use crate::trace::Trace;
use crate::trace::trace_metrics;
use serde::{Deserialize, Serialize};

/// How a response match ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MatchStatus {
    /// J_y within the tolerance of the target.
    Matched,
    /// The target lies beyond `r1_min` or `r1_max`: the run at that bound is kept.
    BoundReached,
    /// `max_runs` runs were spent without meeting the tolerance: the closest run is kept.
    RunsExhausted,
}

/// The outcome of one response match.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResponseMatch {
    /// The reference controller.
    pub to: ControllerKind,
    /// The chosen control weight R1, per N².
    pub r1: f64,
    /// J_y of the kept run (sensor units squared).
    pub j_y: f64,
    /// J_y of the reference controller at the same road and speed.
    pub target_j_y: f64,
    /// Closed-loop runs the search used.
    pub runs: usize,
    /// How it ended.
    pub status: MatchStatus,
}

impl ResponseMatch {
    /// `J_y / J_y,target`.
    #[must_use]
    pub fn ratio(&self) -> f64 {
        self.j_y / self.target_j_y
    }
}

/// One evaluated weight: the run and its metrics.
struct Evaluated {
    x: f64,
    f: f64,
    trace: Trace,
    metrics: RunMetrics,
}

/// Runs `spec.controller` with R1 chosen so that its J_y matches `target_j_y` (the
/// reference controller's at the same road and speed), within the experiment's
/// `[response_match]` tolerance and bounds. Returns the kept run, its metrics and what the
/// search did.
///
/// # Errors
/// `spec.controller` has no scalar control weight, `target_j_y` is not finite and > 0, or
/// a run fails.
pub fn match_response(
    setup: &Setup,
    spec: &RunSpec,
    to: ControllerKind,
    target_j_y: f64,
) -> Result<(Trace, RunMetrics, ResponseMatch), SimError> {
    let e = &setup.experiment;
    let s = &e.response_match;
    let c = spec.controller;
    if !(target_j_y.is_finite() && target_j_y > 0.0) {
        return Err(SimError::Metrics {
            run: spec.label(),
            message: format!(
                "cannot match the response of `{}`: its J_y is {target_j_y:e}",
                to.name()
            ),
        });
    }
    let (lo, hi) = (s.r1_min.ln(), s.r1_max.ln());
    let runs = std::cell::Cell::new(0usize);
    let eval = |x: f64| -> Result<Evaluated, SimError> {
        runs.set(runs.get() + 1);
        let design = setup.design_with_r1(c, x.exp())?;
        let trace = run_with(setup, spec, &design)?;
        let metrics = trace_metrics(setup, &trace)?;
        let f = (metrics.j_y / target_j_y).ln();
        if !f.is_finite() {
            return Err(SimError::Metrics {
                run: spec.label(),
                message: format!("J_y = {:e} at R1 = {:e}", metrics.j_y, x.exp()),
            });
        }
        Ok(Evaluated {
            x,
            f,
            trace,
            metrics,
        })
    };
    // |J/J_t − 1| ≤ tol on the log scale, both sides.
    let tol = |f: f64| f.exp_m1().abs() <= s.tolerance;
    let x0 = e.gpc_for(c).r1.ln().clamp(lo, hi);
    let mut a = eval(x0)?;
    let finish = |kept: Evaluated, status: MatchStatus| {
        let m = ResponseMatch {
            to,
            r1: kept.x.exp(),
            j_y: kept.metrics.j_y,
            target_j_y,
            runs: runs.get(),
            status,
        };
        Ok((kept.trace, kept.metrics, m))
    };
    if tol(a.f) {
        return finish(a, MatchStatus::Matched);
    }
    // Bracket: one decade at a time towards the target.
    let step = if a.f < 0.0 {
        std::f64::consts::LN_10
    } else {
        -std::f64::consts::LN_10
    };
    let mut b = loop {
        let at_bound = if step > 0.0 { a.x >= hi } else { a.x <= lo };
        if at_bound {
            return finish(a, MatchStatus::BoundReached);
        }
        if runs.get() >= s.max_runs {
            return finish(a, MatchStatus::RunsExhausted);
        }
        let next = eval((a.x + step).clamp(lo, hi))?;
        if tol(next.f) {
            return finish(next, MatchStatus::Matched);
        }
        if next.f.signum() != a.f.signum() {
            break next;
        }
        a = next;
    };
    // Illinois regula falsi on [a, b], f(a)·f(b) < 0.
    let (mut fa, mut fb) = (a.f, b.f);
    let mut last_side = 0i8;
    while runs.get() < s.max_runs {
        let x = (a.x * fb - b.x * fa) / (fb - fa);
        let x = if x.is_finite() && x > a.x.min(b.x) && x < a.x.max(b.x) {
            x
        } else {
            0.5 * (a.x + b.x)
        };
        let mid = eval(x)?;
        if tol(mid.f) {
            return finish(mid, MatchStatus::Matched);
        }
        if mid.f.signum() == fb.signum() {
            fb = mid.f;
            b = mid;
            if last_side == -1 {
                fa *= 0.5;
            }
            last_side = -1;
        } else {
            fa = mid.f;
            a = mid;
            if last_side == 1 {
                fb *= 0.5;
            }
            last_side = 1;
        }
    }
    let kept = if a.f.abs() <= b.f.abs() { a } else { b };
    finish(kept, MatchStatus::RunsExhausted)
}
