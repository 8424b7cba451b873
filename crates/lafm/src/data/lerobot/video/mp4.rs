//! MP4 demuxing (crate `re_mp4`): the video track's samples in decode order, their presentation
//! times, keyframes and the codec's configuration record.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use anyhow::Context;
use re_mp4::{StsdBoxContent, TrackKind};

/// The codec of a video track, with what its decoder needs from the sample entry.
pub enum Codec {
    /// AV1: the av1C box's configOBUs (sequence header), fed again after every seek.
    Av1 { config_obus: Vec<u8> },
    /// H.264: SPS/PPS from avcC (prepended to keyframes as Annex B) and the NAL length size.
    H264 { parameter_sets: Vec<Vec<u8>>, length_size: usize },
    /// Any other codec (its MP4 sample-entry name), decodable only with the `ffmpeg` feature.
    Other(String),
}

impl Codec {
    pub fn name(&self) -> &str {
        match self {
            Codec::Av1 { .. } => "av1",
            Codec::H264 { .. } => "h264",
            Codec::Other(n) => n,
        }
    }
}

/// One coded frame: where its bytes are and when it is shown.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub offset: u64,
    pub size: usize,
    /// Presentation time in seconds.
    pub time: f64,
    pub keyframe: bool,
}

/// The bytes of an MP4 file: the file itself or (tests, fuzzing) a buffer.
pub enum Source {
    File(BufReader<File>),
    Bytes(std::io::Cursor<Vec<u8>>),
}

impl Source {
    fn size(&mut self) -> std::io::Result<u64> {
        match self {
            Source::File(f) => f.get_ref().metadata().map(|m| m.len()),
            Source::Bytes(b) => Ok(b.get_ref().len() as u64),
        }
    }

    fn reader(&mut self) -> &mut dyn ReadSeek {
        match self {
            Source::File(f) => f,
            Source::Bytes(b) => b,
        }
    }
}

trait ReadSeek: Read + Seek {}
impl<T: Read + Seek> ReadSeek for T {}

/// The reader `re_mp4` parses through, with a budget of bytes read and seeks: on some damaged box
/// sizes (a child box of size 0 re-reads its own header) its parse loops forever; a sound file is
/// read about once, so the budget (16 x the file + 1 MiB, a seek costing 8) only ends such loops.
struct Bounded<'a> {
    inner: &'a mut dyn ReadSeek,
    budget: u64,
}

impl Bounded<'_> {
    fn spend(&mut self, n: u64) -> std::io::Result<()> {
        self.budget = self.budget.checked_sub(n).ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidData, "the demuxer read far more than the file holds (damaged box sizes)")
        })?;
        Ok(())
    }
}

impl Read for Bounded<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.spend(buf.len().max(1) as u64)?;
        self.inner.read(buf)
    }
}

impl Seek for Bounded<'_> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.spend(8)?;
        self.inner.seek(pos)
    }
}

/// Largest frame side accepted (a damaged or hostile header must not make a decoder allocate gigapixels).
pub const MAX_SIDE: usize = 8192;

/// The video track of an MP4 file.
pub struct Track {
    pub path: PathBuf,
    pub codec: Codec,
    /// Frame size the sample entry declares; every decoded picture must have it.
    pub width: usize,
    pub height: usize,
    /// In decode order.
    pub samples: Vec<Sample>,
    source: Source,
    size: u64,
}

impl Track {
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        anyhow::ensure!(path.exists(), "{}: video file missing", path.display());
        let file = File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
        Self::read(path, Source::File(BufReader::new(file)))
    }

    /// Parses `source`; `path` only names it in errors.
    pub fn read(path: &Path, mut source: Source) -> anyhow::Result<Self> {
        let bad = || format!("{}: not a readable MP4 file", path.display());
        let size = source.size().with_context(bad)?;
        let reader = Bounded { inner: source.reader(), budget: size.saturating_mul(16).saturating_add(1 << 20) };
        // re_mp4 also panics on some damaged sizes (an unchecked subtraction in avcC): an error here.
        let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| re_mp4::Mp4::read(reader, size)));
        let mp4 = parsed.map_err(|_| anyhow::anyhow!("the MP4 parser failed on a damaged box")).with_context(bad)?.with_context(bad)?;
        let (_, track) = mp4
            .tracks()
            .iter()
            .find(|(_, t)| t.kind == Some(TrackKind::Video) || t.trak(&mp4).mdia.hdlr.handler_type == re_mp4::FourCC::from(*b"vide"))
            .with_context(|| format!("{}: no video track", path.display()))?;
        let (width, height) = (track.width as usize, track.height as usize);
        anyhow::ensure!(
            (1..=MAX_SIDE).contains(&width) && (1..=MAX_SIDE).contains(&height),
            "{}: video frame size {width}x{height} in the sample entry (supported: 1..={MAX_SIDE} per side)",
            path.display()
        );
        let codec = match &track.trak(&mp4).mdia.minf.stbl.stsd.contents {
            StsdBoxContent::Av01(b) => Codec::Av1 { config_obus: b.av1c.config_obus.clone() },
            StsdBoxContent::Avc1(b) => {
                let c = &b.avcc;
                let parameter_sets = c.sequence_parameter_sets.iter().chain(&c.picture_parameter_sets).map(|n| n.bytes.clone()).collect();
                Codec::H264 { parameter_sets, length_size: c.length_size_minus_one as usize % 4 + 1 }
            }
            StsdBoxContent::Hev1(_) | StsdBoxContent::Hvc1(_) => Codec::Other("hevc".into()),
            StsdBoxContent::Vp08(_) => Codec::Other("vp8".into()),
            StsdBoxContent::Vp09(_) => Codec::Other("vp9".into()),
            StsdBoxContent::Unknown(fourcc) => Codec::Other(fourcc.to_string()),
            StsdBoxContent::Mp4a(_) | StsdBoxContent::Tx3g(_) => anyhow::bail!("{}: the video track carries audio or text", path.display()),
        };
        anyhow::ensure!(track.timescale > 0, "{}: video track with timescale 0", path.display());
        let scale = track.timescale as f64;
        let samples = track
            .samples
            .iter()
            .map(|s| {
                anyhow::ensure!(
                    s.offset.checked_add(s.size).is_some_and(|end| end <= size) && s.size <= u32::MAX as u64,
                    "{}: sample {} lies outside the file",
                    path.display(),
                    s.id
                );
                Ok(Sample { offset: s.offset, size: s.size as usize, time: s.composition_timestamp as f64 / scale, keyframe: s.is_sync })
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(Self { path: path.to_path_buf(), codec, width, height, samples, source, size })
    }

    /// Whether some sample is shown before one decoded ahead of it (B-frames).
    pub fn reorders(&self) -> bool {
        self.samples.windows(2).any(|w| w[1].time < w[0].time)
    }

    /// The bytes of sample `i`.
    pub fn sample(&mut self, i: usize) -> anyhow::Result<Vec<u8>> {
        let s = self.samples[i];
        debug_assert!(s.offset + s.size as u64 <= self.size);
        let r = self.source.reader();
        let mut buf = vec![0; s.size];
        r.seek(SeekFrom::Start(s.offset))
            .and_then(|_| r.read_exact(&mut buf))
            .with_context(|| format!("{}: reading sample {i}", self.path.display()))?;
        Ok(buf)
    }
}
