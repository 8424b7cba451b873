//! `lafm dataset validate`: every file and index of a dataset folder, all problems listed.

use std::collections::BTreeSet;
use std::path::Path;

use super::{LeRobotDataset, TOLERANCE_S, table, video};

/// Problems found in the dataset at `root` (empty: valid). Opening checks the metadata, the index
/// columns and timestamps of every data file; then every PNG is decoded and every video is
/// decoded and checked to hold each episode's frames at their timestamps.
pub fn validate(root: &Path) -> Vec<String> {
    let ds = match LeRobotDataset::open(root) {
        Ok(ds) => ds,
        Err(e) => return vec![format!("{e:#}")],
    };
    let mut problems = Vec::new();
    for f in &ds.features {
        if !f.is_camera() && !super::INDEX_COLUMNS.contains(&f.name.as_str()) && ds.columns.numeric.contains_key(&f.name) {
            let has = ds.root.join("meta/stats.json").exists() || ds.root.join("meta/episodes_stats.jsonl").exists();
            if !has {
                problems
                    .push(format!("{}: no meta/stats.json (nor episodes_stats.jsonl): statistics are computed at load", ds.root.display()));
                break;
            }
        }
    }
    let files: BTreeSet<_> = ds.episodes.iter().map(|e| e.data_file.clone()).collect();
    for f in ds.features.iter().filter(|f| f.dtype == "image") {
        for file in &files {
            match table::read(file, Some(&[&f.name])).and_then(|b| table::image_bytes(&b, &f.name, file)) {
                Ok(all) => {
                    for (row, bytes) in all.iter().enumerate() {
                        if let Err(e) = super::frames::decode_png(bytes) {
                            problems.push(format!("{}: row {row} of '{}': {e:#}", file.display(), f.name));
                        }
                    }
                }
                Err(e) => problems.push(format!("{e:#}")),
            }
        }
    }
    for f in ds.features.iter().filter(|f| f.dtype == "video") {
        let mut by_file: std::collections::BTreeMap<std::path::PathBuf, Vec<&super::Episode>> = Default::default();
        for e in &ds.episodes {
            by_file.entry(e.videos[&f.name].file.clone()).or_default().push(e);
        }
        for (file, eps) in by_file {
            let times = match video::frame_times(&file) {
                Ok(t) => t,
                Err(e) => {
                    problems.push(format!("{e:#}"));
                    continue;
                }
            };
            for e in eps {
                let from = e.videos[&f.name].from_timestamp;
                let missing: Vec<usize> = (e.from..e.to)
                    .filter(|&g| {
                        let t = from + ds.columns.timestamp[g] as f64;
                        !times.iter().any(|&x| (x - t).abs() <= TOLERANCE_S)
                    })
                    .collect();
                if let Some(&g) = missing.first() {
                    problems.push(format!(
                        "{}: episode {} of '{}': {} of {} frames have no video frame within {TOLERANCE_S} s of their timestamp (first: frame {g}, {:.4} s)",
                        file.display(), e.index, f.name, missing.len(), e.to - e.from, from + ds.columns.timestamp[g] as f64
                    ));
                }
            }
        }
    }
    problems
}
