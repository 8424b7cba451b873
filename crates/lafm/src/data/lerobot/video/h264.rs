//! H.264 decoding with OpenH264 (crate `openh264`, which compiles Cisco's bundled C++ source).
//! MP4 samples carry length-prefixed NAL units; OpenH264 reads Annex B (start codes), with the
//! avcC parameter sets in front of every keyframe so that decoding can start at any of them.

use openh264::OpenH264API;
use openh264::decoder::{Decoder, DecoderConfig, Flush};
use openh264::formats::YUVSource;

use super::yuv::{Matrix, Yuv};

pub struct H264 {
    dec: Decoder,
    parameter_sets: Vec<Vec<u8>>,
    length_size: usize,
}

fn decoder() -> anyhow::Result<Decoder> {
    // No flush per packet: frames come out in display order, B-frames included.
    let config = DecoderConfig::new().flush_after_decode(Flush::NoFlush);
    Decoder::with_api_config(OpenH264API::from_source(), config).map_err(|e| anyhow::anyhow!("openh264: cannot open a decoder: {e}"))
}

const START: [u8; 4] = [0, 0, 0, 1];

impl H264 {
    /// `immediate` (a track without B-frames): the High-profile SPS is given to OpenH264 as
    /// Scalable Baseline (83, the same SPS syntax; CABAC and 8x8 transforms still follow the PPS),
    /// since OpenH264 holds back one picture per stream outside Baseline, costing a decode per seek.
    pub fn new(mut parameter_sets: Vec<Vec<u8>>, length_size: usize, immediate: bool) -> anyhow::Result<Self> {
        for ps in parameter_sets.iter_mut().filter(|ps| immediate && ps.len() > 1 && ps[0] & 0x1f == 7 && ps[1] == 100) {
            ps[1] = 83;
        }
        Ok(Self { dec: decoder()?, parameter_sets, length_size })
    }

    /// A fresh decoder (before a seek: no reference frames survive).
    pub fn reset(&mut self) -> anyhow::Result<()> {
        self.dec = decoder()?;
        Ok(())
    }

    /// Decodes one sample (`keyframe`: an IDR access unit); pushes the picture it completes.
    pub fn send(&mut self, data: &[u8], keyframe: bool, out: &mut Vec<Yuv>) -> anyhow::Result<()> {
        let mut annexb = Vec::with_capacity(data.len() + 64);
        if keyframe {
            for ps in &self.parameter_sets {
                annexb.extend_from_slice(&START);
                annexb.extend_from_slice(ps);
            }
        }
        let mut rest = data;
        while !rest.is_empty() {
            anyhow::ensure!(rest.len() >= self.length_size, "corrupt H.264 data (truncated NAL length)");
            let n = rest[..self.length_size].iter().fold(0usize, |a, &b| (a << 8) | b as usize);
            rest = &rest[self.length_size..];
            anyhow::ensure!(n <= rest.len(), "corrupt H.264 data (a NAL unit of {n} bytes in {} left)", rest.len());
            annexb.extend_from_slice(&START);
            annexb.extend_from_slice(&rest[..n]);
            rest = &rest[n..];
        }
        match self.dec.decode(&annexb) {
            Ok(Some(p)) => out.push(to_yuv(&p)?),
            Ok(None) => {}
            Err(e) => anyhow::bail!("corrupt H.264 data ({e})"),
        }
        Ok(())
    }

    /// The pictures still inside the decoder (at the end of the stream).
    pub fn drain(&mut self, out: &mut Vec<Yuv>) -> anyhow::Result<()> {
        let frames = self.dec.flush_remaining().map_err(|e| anyhow::anyhow!("corrupt H.264 data ({e})"))?;
        for p in frames {
            out.push(to_yuv(&p)?);
        }
        Ok(())
    }
}

fn to_yuv(p: &impl YUVSource) -> anyhow::Result<Yuv> {
    let (w, h) = p.dimensions();
    let (sy, su, sv) = p.strides();
    let yuv = Yuv {
        width: w,
        height: h,
        planes: [p.y().to_vec(), p.u().to_vec(), p.v().to_vec()],
        strides: [sy, su, sv],
        shift: (1, 1), // OpenH264 decodes 4:2:0 only
        matrix: Matrix::Bt601,
        full_range: false,
    };
    yuv.check()?;
    Ok(yuv)
}
