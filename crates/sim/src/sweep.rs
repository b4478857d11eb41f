//! Speed sweeps: roads × speeds × controllers with the open loop beside each
//! (`docs/design.md` §14), in parallel with rayon and byte-identical whatever the thread count.
//!
//! The unit of work is a *group*: one road at one speed, every controller of the
//! experiment run on it (the open loop first, since the others are normalised by it).
//! Results are collected in grid order (roads, then speeds, as given; controllers in
//! experiment order), never in completion order. Each finished group is written to
//! `points/` in the output directory, atomically, so an interrupted sweep can be resumed
//! and a sharded one merged.

use crate::config::ControllerKind;
use crate::error::SimError;
use crate::matching::{ResponseMatch, match_response};
use crate::metrics::RunMetrics;
use crate::run::{RunSpec, run};
use crate::setup::Setup;
use crate::summary::{SummaryRow, fmt_speed};
use crate::trace::Trace;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// One road at one speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Group {
    /// Road name.
    pub road: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
}

impl Group {
    /// File stem of the group's point file, e.g. `sine_50kmh`.
    #[must_use]
    pub fn stem(&self) -> String {
        format!("{}_{}kmh", self.road, fmt_speed(self.speed_kmh))
    }
}

/// The results of one group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupResult {
    /// The group.
    pub group: Group,
    /// One row per controller, open loop first.
    pub rows: Vec<SummaryRow>,
    /// Time histories (only for logged speeds), open loop first.
    #[serde(skip)]
    pub traces: Vec<Trace>,
}

/// Which part of the grid to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based index K of this shard.
    pub index: usize,
    /// Number of shards N.
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` (1 ≤ K ≤ N).
    #[must_use]
    pub fn parse(s: &str) -> Option<Self> {
        let (k, n) = s.split_once('/')?;
        let (index, count) = (k.trim().parse().ok()?, n.trim().parse().ok()?);
        (index >= 1 && index <= count).then_some(Self { index, count })
    }

    /// Whether group number `g` (0-based, grid order) belongs to this shard: groups are
    /// dealt round-robin so every shard gets low and high speeds alike.
    #[must_use]
    pub fn owns(&self, g: usize) -> bool {
        g % self.count == self.index - 1
    }
}

/// Sweep options.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Worker threads (0 = one per core).
    pub threads: usize,
    /// Run only this shard of the grid.
    pub shard: Option<Shard>,
    /// Skip groups already in this directory's `points/` (and reuse their rows).
    pub resume_from: Option<PathBuf>,
    /// Write each finished group to this directory's `points/`.
    pub points_dir: Option<PathBuf>,
}

/// The grid of groups in order.
#[must_use]
pub fn plan(setup: &Setup) -> Vec<Group> {
    let e = &setup.experiment;
    let mut g = Vec::new();
    for road in &e.sweep.roads {
        for &v in &e.sweep.speeds_kmh {
            g.push(Group {
                road: road.clone(),
                speed_kmh: v,
            });
        }
    }
    g
}

/// Whether the time histories at this speed are kept (for the log and plots).
#[must_use]
pub fn is_logged(setup: &Setup, speed_kmh: f64) -> bool {
    setup
        .experiment
        .sweep
        .log_speeds_kmh
        .iter()
        .any(|&s| fmt_speed(s) == fmt_speed(speed_kmh))
}

pub use crate::trace::trace_metrics;

/// The most worker threads a sweep takes: 4 per core (at least 4). More only add memory
/// and contention; a request above it is clamped (the CLI warns).
#[must_use]
pub fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}

/// One finished run of a group: what its summary row needs, and its time history only
/// when the group is logged (a long run's trace is megabytes).
struct Done {
    steps: usize,
    law: crate::laws::LawStats,
    metrics: RunMetrics,
    matched: Option<ResponseMatch>,
    trace: Option<Trace>,
}

impl Done {
    fn new(t: Trace, metrics: RunMetrics, matched: Option<ResponseMatch>, keep: bool) -> Self {
        Self {
            steps: t.len(),
            law: t.law,
            metrics,
            matched,
            trace: keep.then_some(t),
        }
    }
}

/// Runs every controller on one group.
///
/// # Errors
/// A run fails.
pub fn run_group(setup: &Setup, group: &Group, keep_traces: bool) -> Result<GroupResult, SimError> {
    let road = setup
        .roads
        .get(&group.road)
        .ok_or_else(|| SimError::Metrics {
            run: group.stem(),
            message: format!("road `{}` was not prepared", group.road),
        })?;
    let controllers = setup.experiment.controllers();
    let spec = |c| RunSpec {
        road_name: group.road.clone(),
        road: road.clone(),
        speed_kmh: group.speed_kmh,
        controller: c,
    };
    // With `[response_match]`, the matched controllers run after the others, once the
    // reference controller's J_y at this road and speed is known.
    let to = setup.experiment.response_match.to;
    let matched = |c: ControllerKind| to.is_some_and(|t| c != t && c.has_scalar_r1());
    let mut done: Vec<Option<Done>> = Vec::with_capacity(controllers.len());
    for &c in &controllers {
        done.push(if matched(c) {
            None
        } else {
            let t = run(setup, &spec(c))?;
            let m = trace_metrics(setup, &t)?;
            Some(Done::new(t, m, None, keep_traces))
        });
    }
    if let Some(t) = to {
        let target = controllers
            .iter()
            .zip(&done)
            .find(|(c, _)| **c == t)
            .and_then(|(_, d)| d.as_ref())
            .map(|d| d.metrics.j_y)
            .ok_or_else(|| SimError::Metrics {
                run: group.stem(),
                message: format!("response_match.to `{}` was not run", t.name()),
            })?;
        for (&c, slot) in controllers.iter().zip(done.iter_mut()) {
            if slot.is_none() {
                let (trace, m, r) = match_response(setup, &spec(c), t, target)?;
                *slot = Some(Done::new(trace, m, Some(r), keep_traces));
            }
        }
    }
    let done: Vec<Done> = done.into_iter().flatten().collect();
    let open = done[0].metrics.clone();
    let rows = controllers
        .iter()
        .zip(&done)
        .map(|(c, d)| {
            let mut row = SummaryRow::new(
                &group.road,
                group.speed_kmh,
                c.name(),
                d.steps,
                &d.metrics,
                &open,
            )?;
            row.law = (d.law.steps > 0).then_some(d.law);
            row.response_match = d.matched;
            Ok::<_, SimError>(row)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let traces = done.into_iter().filter_map(|d| d.trace).collect();
    Ok(GroupResult {
        group: group.clone(),
        rows,
        traces,
    })
}

/// Point file of a group in `dir`.
#[must_use]
pub fn point_path(dir: &Path, g: &Group) -> PathBuf {
    dir.join("points").join(format!("{}.json", g.stem()))
}

/// Reads a group's point file if it exists and matches the experiment's controllers.
#[must_use]
pub fn read_point(dir: &Path, g: &Group, controllers: &[ControllerKind]) -> Option<GroupResult> {
    let text = std::fs::read_to_string(point_path(dir, g)).ok()?;
    let r: GroupResult = serde_json::from_str(&text).ok()?;
    let names: Vec<&str> = r.rows.iter().map(|row| row.controller.as_str()).collect();
    let want: Vec<&str> = controllers.iter().map(|c| c.name()).collect();
    (r.group == *g && names == want).then_some(r)
}

/// Runs the sweep (or its shard), calling `progress(done, total)` after each group.
///
/// # Errors
/// The thread pool cannot be built, or a run fails (the first failure in grid order).
pub fn sweep(
    setup: &Setup,
    opts: &SweepOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<GroupResult>, SimError> {
    let groups: Vec<(usize, Group)> = plan(setup)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| opts.shard.is_none_or(|s| s.owns(*i)))
        .collect();
    let total = groups.len();
    let done = AtomicUsize::new(0);
    let controllers = setup.experiment.controllers();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.min(max_threads()))
        .build()
        .map_err(|e| SimError::Output {
            path: PathBuf::from("<thread pool>"),
            message: e.to_string(),
        })?;
    let results: Vec<Result<GroupResult, SimError>> = pool.install(|| {
        groups
            .par_iter()
            .map(|(_, g)| {
                let logged = is_logged(setup, g.speed_kmh);
                let resumed = if logged {
                    None
                } else {
                    opts.resume_from
                        .as_deref()
                        .and_then(|d| read_point(d, g, &controllers))
                };
                let r = match resumed {
                    Some(r) => r,
                    None => {
                        let r = run_group(setup, g, logged)?;
                        if let Some(dir) = &opts.points_dir {
                            let json =
                                serde_json::to_string_pretty(&r).map_err(|e| SimError::Output {
                                    path: point_path(dir, g),
                                    message: e.to_string(),
                                })?;
                            crate::output::write_atomic(&point_path(dir, g), json.as_bytes())?;
                        }
                        r
                    }
                };
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok(r)
            })
            .collect()
    });
    results.into_iter().collect()
}

/// All rows of group results, in grid order.
#[must_use]
pub fn rows(results: &[GroupResult]) -> Vec<SummaryRow> {
    results
        .iter()
        .flat_map(|r| r.rows.iter().cloned())
        .collect()
}
