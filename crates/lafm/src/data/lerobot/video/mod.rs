//! mp4 video features: demuxed here (`mp4`), decoded by AV1 (rav1d) and H.264 (OpenH264) decoders
//! built from crates alone; other codecs (HEVC, VP9, ...) with the `ffmpeg` cargo feature (system
//! ffmpeg libraries). Frames are found by presentation time: seek to the keyframe before the
//! timestamp, decode forward.

mod av1;
#[cfg(feature = "ffmpeg")]
mod ffmpeg;
mod h264;
pub mod mp4;
mod yuv;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::Context;

use super::frames::Rgb;
use mp4::{Codec, Track};
use yuv::Yuv;

/// Continue decoding forward instead of seeking when the target is at most this far ahead.
const FORWARD_S: f64 = 0.5;

enum Decoder {
    Av1(av1::Av1),
    H264(h264::H264),
}

/// An open video file positioned somewhere in its stream (the built-in decoders).
struct Native {
    track: Track,
    dec: Decoder,
    /// Index (decode order) of the next sample to decode.
    next: usize,
    /// Presentation times of the samples sent and not yet returned as pictures, ascending: the
    /// decoders return pictures in presentation order, so each picture takes the smallest.
    pending: Vec<f64>,
    /// Decoded pictures not yet handed out, with their times.
    ready: std::collections::VecDeque<(f64, Yuv)>,
    drained: bool,
    /// Time of the last frame handed out (the decoder continues after it).
    last: Option<f64>,
    /// Pictures from before the last seek still inside the decoder: the next ones out, dropped.
    stale: usize,
    /// The track has B-frames (see [`Track::reorders`]).
    reorders: bool,
}

impl Native {
    fn new(track: Track) -> anyhow::Result<Self> {
        let path = track.path.display().to_string();
        let dec = match &track.codec {
            Codec::Av1 { config_obus } => {
                Decoder::Av1(av1::Av1::new(config_obus.clone(), track.width * track.height).with_context(|| path.clone())?)
            }
            Codec::H264 { parameter_sets, length_size } => {
                Decoder::H264(h264::H264::new(parameter_sets.clone(), *length_size, !track.reorders())?)
            }
            Codec::Other(name) => anyhow::bail!(
                "{path}: video codec '{name}' is not decodable by this build (built in: av1, h264); rebuild with `--features ffmpeg` \
                 (needs the system ffmpeg libraries) to decode it"
            ),
        };
        let reorders = track.reorders();
        Ok(Self { track, dec, next: 0, pending: Vec::new(), ready: Default::default(), drained: false, last: None, stale: 0, reorders })
    }

    /// Restarts decoding at sample `i` (a keyframe). An H.264 decoder without B-frames is kept, as
    /// opening one costs more than decoding a 128 px frame: the IDR clears every reference (H.264
    /// §8.2.5.1) and the pictures still inside come out first (OpenH264 releases them in decode
    /// order), to be dropped. After a drain, or with B-frames, a fresh decoder.
    fn seek(&mut self, i: usize) -> anyhow::Result<()> {
        match &mut self.dec {
            Decoder::H264(_) if !self.drained && !self.reorders => {
                self.stale += self.pending.len();
                Ok(())
            }
            Decoder::H264(d) => {
                self.stale = 0;
                d.reset()
            }
            Decoder::Av1(d) => d.reset(),
        }
        .with_context(|| self.track.path.display().to_string())?;
        (self.next, self.drained, self.last) = (i, false, None);
        self.pending.clear();
        self.ready.clear();
        Ok(())
    }

    /// The next picture in presentation order, or None at the end of the stream.
    fn next_picture(&mut self) -> anyhow::Result<Option<(f64, Yuv)>> {
        let path = self.track.path.display().to_string();
        while self.ready.is_empty() && !self.drained {
            let mut out = Vec::new();
            if self.next < self.track.samples.len() {
                let s = self.track.samples[self.next];
                let data = self.track.sample(self.next)?;
                match &mut self.dec {
                    Decoder::Av1(d) => d.send(data, &mut out),
                    Decoder::H264(d) => d.send(&data, s.keyframe, &mut out),
                }
                .with_context(|| format!("{path}: sample {} ({:.4} s)", self.next, s.time))?;
                let at = self.pending.partition_point(|&t| t < s.time);
                self.pending.insert(at, s.time);
                self.next += 1;
            } else {
                match &mut self.dec {
                    Decoder::Av1(d) => d.drain(&mut out),
                    Decoder::H264(d) => d.drain(&mut out),
                }
                .with_context(|| path.clone())?;
                self.drained = true;
            }
            let stale = self.stale.min(out.len());
            out.drain(..stale);
            self.stale -= stale;
            if self.drained {
                anyhow::ensure!(
                    out.len() >= self.pending.len(),
                    "{path}: the decoder returned {} pictures fewer than the file has samples",
                    self.pending.len() - out.len()
                );
            }
            for pic in out {
                anyhow::ensure!(!self.pending.is_empty(), "{path}: the decoder returned more pictures than the file has samples");
                anyhow::ensure!(
                    (pic.width, pic.height) == (self.track.width, self.track.height),
                    "{path}: a {}x{} picture in a file that declares {}x{}",
                    pic.width,
                    pic.height,
                    self.track.width,
                    self.track.height
                );
                self.ready.push_back((self.pending.remove(0), pic));
            }
        }
        Ok(self.ready.pop_front())
    }

    /// See [`Reader::decode_at`].
    fn decode_at(&mut self, ts: f64, tol: f64) -> anyhow::Result<Vec<(f64, Rgb)>> {
        let forward = self.last.is_some_and(|l| l < ts - tol && ts - l <= FORWARD_S);
        if !forward {
            let samples = &self.track.samples;
            // The first sample shown at or after ts - tol (else the last), and the keyframe before it in decode order.
            let target = (0..samples.len())
                .filter(|&i| samples[i].time >= ts - tol)
                .min_by(|&a, &b| samples[a].time.total_cmp(&samples[b].time))
                .unwrap_or(samples.len().saturating_sub(1));
            let key = (0..=target).rev().find(|&i| samples.get(i).is_some_and(|s| s.keyframe)).unwrap_or(0);
            self.seek(key)?;
        }
        self.last = None;
        let mut out = Vec::new();
        while let Some((t, pic)) = self.next_picture()? {
            if t < ts - FORWARD_S - tol {
                continue;
            }
            out.push((t, pic.to_rgb().with_context(|| self.track.path.display().to_string())?));
            if t >= ts - tol {
                self.last = Some(t);
                break;
            }
        }
        Ok(out)
    }
}

/// Decode the built-in codecs with ffmpeg too (`lafm bench data --decoder ffmpeg`, to compare them).
#[cfg(feature = "ffmpeg")]
pub static FFMPEG_FOR_ALL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// An open video file: the built-in decoders, or ffmpeg for the codecs they lack (feature `ffmpeg`).
enum Reader {
    Native(Box<Native>),
    #[cfg(feature = "ffmpeg")]
    Ffmpeg(ffmpeg::Reader),
}

impl Reader {
    fn open(path: &Path) -> anyhow::Result<Self> {
        let track = Track::open(path)?;
        #[cfg(feature = "ffmpeg")]
        if matches!(track.codec, Codec::Other(_)) || FFMPEG_FOR_ALL.load(std::sync::atomic::Ordering::Relaxed) {
            return Ok(Reader::Ffmpeg(ffmpeg::Reader::open(path)?));
        }
        Ok(Reader::Native(Box::new(Native::new(track)?)))
    }

    /// Time of the last frame handed out.
    fn last(&self) -> Option<f64> {
        match self {
            Reader::Native(r) => r.last,
            #[cfg(feature = "ffmpeg")]
            Reader::Ffmpeg(r) => r.last,
        }
    }

    /// Decodes from the keyframe at or before `ts` (or onwards from the current position) until a
    /// frame at or past `ts - tol`; returns every decoded frame from `ts - 0.5 s` on, with its time in seconds.
    fn decode_at(&mut self, path: &Path, ts: f64, tol: f64) -> anyhow::Result<Vec<(f64, Rgb)>> {
        match self {
            Reader::Native(r) => r.decode_at(ts, tol),
            #[cfg(feature = "ffmpeg")]
            Reader::Ffmpeg(r) => r.decode_at(path, ts, tol),
        }
        .with_context(|| format!("{}: decoding the frame at {ts:.4} s", path.display()))
    }
}

/// Open readers per video file, each used by one thread at a time.
#[derive(Default)]
pub struct Pool {
    readers: Mutex<HashMap<PathBuf, Vec<Reader>>>,
}

impl Pool {
    /// Frames of `file` decoded up to the one at `ts` seconds (see [`Reader::decode_at`]).
    pub fn decode_at(&self, file: &Path, ts: f64, tol: f64) -> anyhow::Result<Vec<(f64, Rgb)>> {
        let taken = {
            let mut map = self.readers.lock().expect("pool lock");
            let list = map.entry(file.to_path_buf()).or_default();
            let best = list.iter().position(|r| r.last().is_some_and(|l| l < ts - tol && ts - l <= FORWARD_S));
            if let Some(i) = best { Some(list.swap_remove(i)) } else { list.pop() }
        };
        let mut r = taken.map_or_else(|| Reader::open(file), Ok)?;
        let out = r.decode_at(file, ts, tol);
        if out.is_ok() {
            self.readers.lock().expect("pool lock").entry(file.to_path_buf()).or_default().push(r);
        }
        out
    }
}

/// Every frame of an MP4 file in presentation order with its time, decoded by this build.
pub fn decode_all(track: Track) -> anyhow::Result<Vec<(f64, Rgb)>> {
    let path = track.path.clone();
    #[cfg(feature = "ffmpeg")]
    if matches!(track.codec, Codec::Other(_)) {
        return ffmpeg::decode_all(&path);
    }
    let mut r = Native::new(track)?;
    let mut out = Vec::new();
    while let Some((t, pic)) = r.next_picture().with_context(|| path.display().to_string())? {
        out.push((t, pic.to_rgb().with_context(|| path.display().to_string())?));
    }
    Ok(out)
}

/// Every frame decoded by ffmpeg whatever the codec (for `lafm bench video`'s comparison).
#[cfg(feature = "ffmpeg")]
pub fn decode_all_ffmpeg(path: &Path) -> anyhow::Result<Vec<(f64, Rgb)>> {
    ffmpeg::decode_all(path)
}

/// The time of every frame of a video file (decodes every frame: for `validate`).
pub fn frame_times(path: &Path) -> anyhow::Result<Vec<f64>> {
    Ok(decode_all(Track::open(path)?)?.into_iter().map(|(t, _)| t).collect())
}
