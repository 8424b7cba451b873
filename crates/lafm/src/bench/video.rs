//! `lafm bench video FILE...`: decoding every frame of mp4 files to RGB with the built-in decoders
//! (demux + AV1/H.264 + colour conversion) and, in a `--features ffmpeg` build, with ffmpeg on the
//! same files in the same run (interleaved), as frames/s.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Stats, repeat, seconds};
use crate::data::lerobot::video::{self, mp4::Track};

#[derive(Serialize)]
pub struct VideoRow {
    pub file: PathBuf,
    pub codec: String,
    pub frames: usize,
    pub builtin_frames_per_s: f64,
    /// ffmpeg on the same file (`--features ffmpeg` builds only).
    pub ffmpeg_frames_per_s: Option<f64>,
}

#[derive(Serialize)]
pub struct VideoReport {
    pub iterations: usize,
    pub rows: Vec<VideoRow>,
}

fn frames_per_s(iterations: usize, mut decode: impl FnMut() -> anyhow::Result<usize>) -> anyhow::Result<(usize, f64)> {
    let mut frames = 0;
    let times = repeat(iterations, || seconds(|| decode().map(|n| frames = n)))?;
    Ok((frames, frames as f64 / Stats::new(times).median()))
}

pub fn video(files: &[PathBuf], iterations: usize) -> anyhow::Result<VideoReport> {
    anyhow::ensure!(!files.is_empty(), "give at least one mp4 file");
    let rows = files
        .iter()
        .map(|file| {
            let codec = Track::open(file)?.codec.name().to_string();
            let (frames, builtin) = frames_per_s(iterations, || Ok(video::decode_all(Track::open(file)?)?.len()))?;
            Ok(VideoRow {
                file: file.clone(),
                codec,
                frames,
                builtin_frames_per_s: builtin,
                ffmpeg_frames_per_s: ffmpeg(file, iterations)?,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(VideoReport { iterations, rows })
}

#[cfg(feature = "ffmpeg")]
fn ffmpeg(file: &Path, iterations: usize) -> anyhow::Result<Option<f64>> {
    Ok(Some(frames_per_s(iterations, || Ok(video::decode_all_ffmpeg(file)?.len()))?.1))
}

#[cfg(not(feature = "ffmpeg"))]
fn ffmpeg(_: &Path, _: usize) -> anyhow::Result<Option<f64>> {
    Ok(None)
}

impl fmt::Display for VideoReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(f, "bench video ({} timed decodes per file, median)", self.iterations)?;
        for r in &self.rows {
            write!(f, "  {} ({}, {} frames): built-in {:.0} frames/s", r.file.display(), r.codec, r.frames, r.builtin_frames_per_s)?;
            if let Some(ff) = r.ffmpeg_frames_per_s {
                write!(f, ", ffmpeg {ff:.0} frames/s (built-in / ffmpeg {:.2})", r.builtin_frames_per_s / ff)?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}
