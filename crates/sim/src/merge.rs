//! Merging the output directories of a sharded sweep (`ridectl sweep --shard K/N`) into
//! one, as if the whole grid had run in one sweep (`ridectl merge`).
//!
//! The experiment comes from the first directory's `summary.json`; every group of its grid
//! is taken from the first directory holding its point file, except the logged groups,
//! which are run again for their time histories (the runs are deterministic, so they are
//! the same). Then the summary tables, the MCAP log and the plots are written afresh.

use crate::config::Experiment;
use crate::error::SimError;
use crate::report::{group_label, write_all};
use crate::setup::Setup;
use crate::sweep::{is_logged, plan, read_point, run_group};
use std::path::{Path, PathBuf};

/// Why shard directories cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No directory given.
    #[error("give at least one shard directory")]
    NoDirectories,
    /// The first directory's `summary.json` cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The reason from the operating system.
        #[source]
        source: std::io::Error,
    },
    /// The first directory's `summary.json` is not JSON.
    #[error("{}: {source}", path.display())]
    Summary {
        /// The file.
        path: PathBuf,
        /// What the JSON parser found.
        #[source]
        source: serde_json::Error,
    },
    /// No directory holds the point file of a group that is not logged.
    #[error("no shard holds {label} (points/{stem}.json); run the missing shard first")]
    Missing {
        /// The group, e.g. `sine 50 km/h`.
        label: String,
        /// The stem of its point file, e.g. `sine_50kmh`.
        stem: String,
    },
    /// The experiment is invalid, a logged group's run failed, or the output cannot be
    /// written.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Merges the shard directories `dirs` into `out`; returns the number of groups merged.
///
/// # Errors
/// See [`MergeError`]: no directory, an unreadable or invalid first summary, a group no
/// shard holds, or a failed run or write.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<usize, MergeError> {
    let first = dirs.first().ok_or(MergeError::NoDirectories)?;
    let summary = first.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|source| MergeError::Read {
        path: summary.clone(),
        source,
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|source| MergeError::Summary {
            path: summary.clone(),
            source,
        })?;
    let toml_text = v["experiment"].as_str().unwrap_or("");
    let base = v["experiment_dir"]
        .as_str()
        .map_or_else(|| PathBuf::from("."), PathBuf::from);
    let e = Experiment::from_toml_str(toml_text, &summary.display().to_string(), &base)
        .map_err(SimError::from)?;
    let setup = Setup::new(e)?;
    let controllers = setup.experiment.controllers();
    let mut results = Vec::new();
    for g in plan(&setup) {
        let logged = is_logged(&setup, g.speed_kmh);
        let found = dirs.iter().find_map(|d| read_point(d, &g, &controllers));
        let r = match (found, logged) {
            // Logged groups are re-run for their time histories (deterministic, so equal).
            (_, true) => run_group(&setup, &g, true)?,
            (Some(r), false) => r,
            (None, false) => {
                return Err(MergeError::Missing {
                    label: group_label(&g.road, g.speed_kmh),
                    stem: g.stem(),
                });
            }
        };
        results.push(r);
    }
    write_all(&setup, &results, out)?;
    Ok(results.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{Shard, SweepOptions, sweep};

    const SMALL: &str = "name = \"small\"\n[sweep]\nroads = [\"sine\"]\nspeeds_kmh = [30, 60, 90]\n\
        controllers = [\"skyhook\"]\nlog_speeds_kmh = [60]\n";

    /// Sweeps `shard` (all: `None`) of the small experiment into `dir`.
    fn run_into(dir: &Path, shard: Option<Shard>) {
        let e = Experiment::from_toml_str(SMALL, "small.toml", Path::new(".")).unwrap();
        let setup = Setup::new(e).unwrap();
        let opts = SweepOptions {
            threads: 1,
            shard,
            resume_from: None,
            points_dir: Some(dir.to_owned()),
        };
        let results = sweep(&setup, &opts, &|_, _| {}).unwrap();
        write_all(&setup, &results, dir).unwrap();
    }

    #[test]
    fn merged_shards_are_the_whole_sweep() {
        let d = tempfile::tempdir().unwrap();
        let (one, s1, s2, merged) = (
            d.path().join("one"),
            d.path().join("s1"),
            d.path().join("s2"),
            d.path().join("merged"),
        );
        run_into(&one, None);
        run_into(&s1, Shard::parse("1/2"));
        run_into(&s2, Shard::parse("2/2"));
        assert_eq!(merge(&[s1.clone(), s2], &merged).unwrap(), 3);
        for f in ["summary.csv", "summary.json"] {
            assert!(
                std::fs::read(one.join(f)).unwrap() == std::fs::read(merged.join(f)).unwrap(),
                "{f} differs"
            );
        }
        // Shard 1 of 2 holds groups 0 and 2; group 1 is logged (run again), so the merge
        // of shard 1 alone has them all, and shard 2 alone lacks group 0.
        assert_eq!(
            merge(std::slice::from_ref(&s1), &d.path().join("p1")).unwrap(),
            3
        );
        let e = merge(&[d.path().join("s2")], &d.path().join("p2")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no shard holds sine 30 km/h (points/sine_30kmh.json); run the missing shard first"
        );
    }

    #[test]
    fn bad_directories_are_refused() {
        assert!(matches!(
            merge(&[], Path::new("unused")),
            Err(MergeError::NoDirectories)
        ));
        let d = tempfile::tempdir().unwrap();
        let e = merge(&[d.path().to_owned()], &d.path().join("out")).unwrap_err();
        assert!(matches!(e, MergeError::Read { .. }), "{e}");
        assert!(e.to_string().starts_with("cannot read "), "{e}");
        std::fs::write(d.path().join("summary.json"), "{not json").unwrap();
        let e = merge(&[d.path().to_owned()], &d.path().join("out")).unwrap_err();
        assert!(matches!(e, MergeError::Summary { .. }), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("{}: ", d.path().join("summary.json").display())),
            "{e}"
        );
        assert!(!d.path().join("out").exists());
    }
}
