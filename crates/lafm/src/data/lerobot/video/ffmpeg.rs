//! Video decoding with the system ffmpeg libraries (feature `ffmpeg`, crate ffmpeg-next), for the
//! codecs the built-in decoders lack (HEVC, VP9, ...).

use std::path::Path;
use std::sync::Once;

use anyhow::Context;
use ffmpeg_next as ff;

use super::super::frames::Rgb;
use super::FORWARD_S;

/// An open video file positioned somewhere in its stream.
pub struct Reader {
    input: ff::format::context::Input,
    decoder: ff::decoder::Video,
    stream: usize,
    time_base: f64,
    /// Time of the last frame handed out (the decoder continues after it).
    pub last: Option<f64>,
}

fn init() {
    static INIT: Once = Once::new();
    INIT.call_once(|| {
        let _ = ff::init();
        ff::util::log::set_level(ff::util::log::Level::Fatal);
    });
}

impl Reader {
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        init();
        anyhow::ensure!(path.exists(), "{}: video file missing", path.display());
        let input = ff::format::input(path).with_context(|| format!("{}: not a readable video file", path.display()))?;
        let st = input.streams().best(ff::media::Type::Video).with_context(|| format!("{}: no video stream", path.display()))?;
        let stream = st.index();
        let tb = st.time_base();
        let ctx = ff::codec::context::Context::from_parameters(st.parameters())
            .with_context(|| format!("{}: bad codec parameters", path.display()))?;
        let decoder =
            ctx.decoder().video().with_context(|| format!("{}: no decoder for this codec in the ffmpeg libraries", path.display()))?;
        Ok(Self { input, decoder, stream, time_base: tb.numerator() as f64 / tb.denominator() as f64, last: None })
    }

    /// Decodes from the keyframe at or before `ts` (or onwards from the current position) until a
    /// frame at or past `ts - tol`; returns every decoded frame with its time in seconds.
    pub fn decode_at(&mut self, path: &Path, ts: f64, tol: f64) -> anyhow::Result<Vec<(f64, Rgb)>> {
        let forward = self.last.is_some_and(|l| l < ts - tol && ts - l <= FORWARD_S);
        if !forward {
            let t = (ts.max(0.0) * ff::ffi::AV_TIME_BASE as f64) as i64;
            self.input.seek(t, ..t).with_context(|| format!("{}: cannot seek to {ts:.4} s", path.display()))?;
            self.decoder.flush();
        }
        self.last = None;
        let mut out = Vec::new();
        let mut frame = ff::frame::Video::empty();
        let mut eof = false;
        loop {
            while self.decoder.receive_frame(&mut frame).is_ok() {
                let pts = frame.timestamp().or(frame.pts()).with_context(|| format!("{}: frame without timestamp", path.display()))?;
                let t = pts as f64 * self.time_base;
                if t < ts - FORWARD_S - tol {
                    continue;
                }
                out.push((t, to_rgb(&frame).with_context(|| format!("{}: converting a frame to RGB", path.display()))?));
                if t >= ts - tol {
                    self.last = Some(t);
                    return Ok(out);
                }
            }
            if eof {
                return Ok(out);
            }
            match self.next_packet() {
                Some(p) => self.decoder.send_packet(&p).with_context(|| format!("{}: corrupt video data", path.display()))?,
                None => {
                    self.decoder.send_eof().ok();
                    eof = true;
                }
            }
        }
    }

    fn next_packet(&mut self) -> Option<ff::Packet> {
        loop {
            let mut p = ff::Packet::empty();
            match p.read(&mut self.input) {
                Ok(()) if p.stream() == self.stream => return Some(p),
                Ok(()) => continue,
                Err(ff::Error::Eof) => return None,
                Err(_) => return None,
            }
        }
    }
}

fn to_rgb(frame: &ff::frame::Video) -> anyhow::Result<Rgb> {
    let (w, h) = (frame.width(), frame.height());
    let mut sws =
        ff::software::scaling::Context::get(frame.format(), w, h, ff::format::Pixel::RGB24, w, h, ff::software::scaling::Flags::BILINEAR)?;
    let mut rgb = ff::frame::Video::empty();
    sws.run(frame, &mut rgb)?;
    let (w, h) = (w as usize, h as usize);
    let stride = rgb.stride(0);
    let src = rgb.data(0);
    let mut data = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        data.extend_from_slice(&src[y * stride..y * stride + w * 3]);
    }
    Ok(Rgb { width: w, height: h, data })
}

/// Every frame of a video file with its time.
pub fn decode_all(path: &Path) -> anyhow::Result<Vec<(f64, Rgb)>> {
    let mut r = Reader::open(path)?;
    let mut out = Vec::new();
    let mut frame = ff::frame::Video::empty();
    let mut eof = false;
    loop {
        while r.decoder.receive_frame(&mut frame).is_ok() {
            let t = frame.timestamp().or(frame.pts()).unwrap_or(0) as f64 * r.time_base;
            out.push((t, to_rgb(&frame).with_context(|| format!("{}: converting a frame to RGB", path.display()))?));
        }
        if eof {
            return Ok(out);
        }
        match r.next_packet() {
            Some(p) => r.decoder.send_packet(&p).with_context(|| format!("{}: corrupt video data", path.display()))?,
            None => {
                r.decoder.send_eof().ok();
                eof = true;
            }
        }
    }
}
