//! AV1 decoding with rav1d (crate `re_rav1d`, the Rust port of dav1d; no assembly, no system library).

use anyhow::Context;
use re_rav1d::{Decoder, PixelLayout, PlanarImageComponent, Settings, pixel::MatrixCoefficients, pixel::YUVRange};

use super::yuv::{Matrix, Yuv};

pub struct Av1 {
    dec: Decoder,
    config_obus: Vec<u8>,
}

fn settings(max_pixels: usize) -> Settings {
    let mut s = Settings::new();
    s.set_frame_size_limit(max_pixels as u32); // larger frames (a damaged header) are an error, not a huge allocation
    s.set_n_threads(1); // the loader decodes several files at once, one per worker
    s.set_max_frame_delay(1); // every frame out as soon as it is decoded
    s
}

impl Av1 {
    /// A decoder for frames of at most `max_pixels` pixels.
    pub fn new(config_obus: Vec<u8>, max_pixels: usize) -> anyhow::Result<Self> {
        let dec = Decoder::with_settings(&settings(max_pixels)).map_err(|e| anyhow::anyhow!("rav1d: cannot open a decoder: {e}"))?;
        let mut me = Self { dec, config_obus };
        me.reset()?;
        Ok(me)
    }

    /// Forgets every reference frame (before a seek) and feeds the sequence header again.
    pub fn reset(&mut self) -> anyhow::Result<()> {
        self.dec.flush();
        while self.dec.get_picture().is_ok() {}
        if !self.config_obus.is_empty() {
            let mut out = Vec::new();
            self.send(self.config_obus.clone(), &mut out)?;
        }
        Ok(())
    }

    /// Decodes one temporal unit; pushes the pictures it completes.
    pub fn send(&mut self, data: Vec<u8>, out: &mut Vec<Yuv>) -> anyhow::Result<()> {
        let mut r = self.dec.send_data(data, None, None, None);
        loop {
            match r {
                Ok(()) => break,
                Err(e) if e.is_again() => {
                    self.drain(out)?;
                    r = self.dec.send_pending_data();
                }
                Err(e) => return Err(anyhow::anyhow!("corrupt AV1 data ({e})")),
            }
        }
        self.drain(out)
    }

    /// Pushes the pictures the decoder has ready (at the end of the stream: all it still holds).
    pub fn drain(&mut self, out: &mut Vec<Yuv>) -> anyhow::Result<()> {
        loop {
            match self.dec.get_picture() {
                Ok(p) => out.push(to_yuv(&p)?),
                Err(e) if e.is_again() => return Ok(()),
                Err(e) => return Err(anyhow::anyhow!("corrupt AV1 data ({e})")),
            }
        }
    }
}

fn to_yuv(p: &re_rav1d::Picture) -> anyhow::Result<Yuv> {
    anyhow::ensure!(
        p.bit_depth() == 8,
        "AV1 at {} bits per sample (only 8-bit is supported; the `ffmpeg` feature decodes more)",
        p.bit_depth()
    );
    let shift = match p.pixel_layout() {
        PixelLayout::I420 => (1, 1),
        PixelLayout::I422 => (1, 0),
        PixelLayout::I444 | PixelLayout::I400 => (0, 0),
    };
    let plane = |c| {
        let (stride, rows) = p.plane_data_geometry(c);
        let data: &[u8] = &p.plane(c);
        data.get(..stride as usize * rows as usize).context("rav1d returned a short plane").map(|d| (d.to_vec(), stride as usize))
    };
    let (y, ys) = plane(PlanarImageComponent::Y)?;
    let ((u, us), (v, vs)) = if p.pixel_layout() == PixelLayout::I400 {
        ((Vec::new(), 0), (Vec::new(), 0))
    } else {
        (plane(PlanarImageComponent::U)?, plane(PlanarImageComponent::V)?)
    };
    let matrix = if p.matrix_coefficients() == MatrixCoefficients::BT709 { Matrix::Bt709 } else { Matrix::Bt601 };
    let yuv = Yuv {
        width: p.width() as usize,
        height: p.height() as usize,
        planes: [y, u, v],
        strides: [ys, us, vs],
        shift,
        matrix,
        full_range: p.color_range() == YUVRange::Full,
    };
    yuv.check()?;
    Ok(yuv)
}
