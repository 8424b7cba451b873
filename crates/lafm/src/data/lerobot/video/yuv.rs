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
    pub fn to_rgb(&self) -> Rgb {
        let (kr, kb) = match self.matrix {
            Matrix::Bt601 => (0.299f32, 0.114f32),
            Matrix::Bt709 => (0.2126, 0.0722),
        };
        let kg = 1.0 - kr - kb;
        let (ys, yo, cs) = if self.full_range { (1.0, 0.0, 1.0) } else { (255.0 / 219.0, 16.0, 255.0 / 224.0) };
        let (rv, gu, gv, bu) =
            (2.0 * (1.0 - kr) * cs, 2.0 * kb * (1.0 - kb) / kg * cs, 2.0 * kr * (1.0 - kr) / kg * cs, 2.0 * (1.0 - kb) * cs);
        let mono = self.planes[1].is_empty();
        let mut data = Vec::with_capacity(self.width * self.height * 3);
        let px = |v: f32| v.round().clamp(0.0, 255.0) as u8;
        for y in 0..self.height {
            let row = &self.planes[0][y * self.strides[0]..];
            let cy = y >> self.shift.1;
            for (x, &luma) in row.iter().take(self.width).enumerate() {
                let l = (luma as f32 - yo) * ys;
                let (u, v) = if mono {
                    (0.0, 0.0)
                } else {
                    let cx = x >> self.shift.0;
                    (self.planes[1][cy * self.strides[1] + cx] as f32 - 128.0, self.planes[2][cy * self.strides[2] + cx] as f32 - 128.0)
                };
                data.extend_from_slice(&[px(l + rv * v), px(l - gu * u - gv * v), px(l + bu * u)]);
            }
        }
        Rgb { width: self.width, height: self.height, data }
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
