//! Decoded YUV pictures and their conversion to RGB (BT.601 or BT.709, limited or full range,
//! chroma upsampled by repetition, as swscale's unscaled path does).

use super::super::frames::Rgb;

/// Which YUV → RGB matrix a stream signals (BT.601 unless it says BT.709).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Matrix {
    Bt601,
    Bt709,
}

/// One 8-bit picture: luma and (unless monochrome) two chroma planes subsampled by 2^`shift`.
pub struct Yuv {
    pub width: usize,
    pub height: usize,
    /// Y, U, V planes (U and V empty for monochrome) and their strides in bytes.
    pub planes: [Vec<u8>; 3],
    pub strides: [usize; 3],
    /// Chroma subsampling as (x, y) shifts: (1, 1) for 4:2:0, (1, 0) for 4:2:2, (0, 0) for 4:4:4.
    pub shift: (usize, usize),
    pub matrix: Matrix,
    pub full_range: bool,
}

impl Yuv {
    /// RGB by `yuvutils-rs` (SIMD, chosen at run time): 4:2:0, 4:2:2, 4:4:4 or monochrome.
    pub fn to_rgb(&self) -> anyhow::Result<Rgb> {
        use yuvutils_rs as yu;
        let range = if self.full_range { yu::YuvRange::Full } else { yu::YuvRange::Limited };
        let matrix = match self.matrix {
            Matrix::Bt601 => yu::YuvStandardMatrix::Bt601,
            Matrix::Bt709 => yu::YuvStandardMatrix::Bt709,
        };
        let (w, h) = (self.width as u32, self.height as u32);
        let mut data = vec![0u8; self.width * self.height * 3];
        let stride = |p: usize| self.strides[p] as u32;
        let done = if self.planes[1].is_empty() {
            let gray = yu::YuvGrayImage { y_plane: &self.planes[0], y_stride: stride(0), width: w, height: h };
            yu::yuv400_to_rgb(&gray, &mut data, w * 3, range, matrix)
        } else {
            let img = yu::YuvPlanarImage {
                y_plane: &self.planes[0],
                y_stride: stride(0),
                u_plane: &self.planes[1],
                u_stride: stride(1),
                v_plane: &self.planes[2],
                v_stride: stride(2),
                width: w,
                height: h,
            };
            match self.shift {
                (1, 1) => yu::yuv420_to_rgb(&img, &mut data, w * 3, range, matrix),
                (1, 0) => yu::yuv422_to_rgb(&img, &mut data, w * 3, range, matrix),
                (0, 0) => yu::yuv444_to_rgb(&img, &mut data, w * 3, range, matrix),
                other => anyhow::bail!("chroma subsampling {other:?} is not supported (4:2:0, 4:2:2, 4:4:4 and monochrome are)"),
            }
        };
        done.map_err(|e| anyhow::anyhow!("converting a {w}x{h} picture to RGB: {e}"))?;
        Ok(Rgb { width: self.width, height: self.height, data })
    }

    /// Checks that the planes hold `width` x `height` pixels at their strides.
    pub fn check(&self) -> anyhow::Result<()> {
        let rows = |p: usize, h: usize, w: usize| h == 0 || (self.strides[p] >= w && self.planes[p].len() >= (h - 1) * self.strides[p] + w);
        let (cw, ch) = ((self.width + (1 << self.shift.0) - 1) >> self.shift.0, (self.height + (1 << self.shift.1) - 1) >> self.shift.1);
        let ok = rows(0, self.height, self.width) && (self.planes[1].is_empty() || (rows(1, ch, cw) && rows(2, ch, cw)));
        anyhow::ensure!(ok && self.width > 0 && self.height > 0, "decoder returned a malformed {}x{} picture", self.width, self.height);
        Ok(())
    }
}
