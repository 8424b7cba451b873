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
    /// Per-byte tables in 16.16 fixed point (the luma table carries the rounding half), so a pixel
    /// is three table sums and shifts (128 px H.264 decodes 1.9x faster than with the float form).
    pub fn to_rgb(&self) -> Rgb {
        let (kr, kb) = match self.matrix {
            Matrix::Bt601 => (0.299f64, 0.114f64),
            Matrix::Bt709 => (0.2126, 0.0722),
        };
        let kg = 1.0 - kr - kb;
        let (ys, yo, cs) = if self.full_range { (1.0, 0.0, 1.0) } else { (255.0 / 219.0, 16.0, 255.0 / 224.0) };
        let (rv, gu, gv, bu) =
            (2.0 * (1.0 - kr) * cs, 2.0 * kb * (1.0 - kb) / kg * cs, 2.0 * kr * (1.0 - kr) / kg * cs, 2.0 * (1.0 - kb) * cs);
        let table = |f: &dyn Fn(f64) -> f64| -> [i32; 256] { std::array::from_fn(|i| (f(i as f64) * 65536.0).round() as i32) };
        let luma = table(&|y| (y - yo) * ys + 0.5);
        let (rv, gu, gv, bu) =
            (table(&|c| rv * (c - 128.0)), table(&|c| gu * (c - 128.0)), table(&|c| gv * (c - 128.0)), table(&|c| bu * (c - 128.0)));
        // Sums stay within [-384, 640) levels: a clip table instead of two compares per channel.
        let clip: [u8; 1024] = std::array::from_fn(|i| (i as i32 - 384).clamp(0, 255) as u8);
        let px = |v: i32| clip[(((v >> 16) + 384) & 1023) as usize];
        let (w, mono) = (self.width, self.planes[1].is_empty());
        let mut data = vec![0u8; w * self.height * 3];
        for (y, out) in data.chunks_exact_mut(w * 3).enumerate() {
            let row = &self.planes[0][y * self.strides[0]..][..w];
            if mono {
                for (o, &l) in out.chunks_exact_mut(3).zip(row) {
                    o.fill(px(luma[l as usize]));
                }
                continue;
            }
            let cy = y >> self.shift.1;
            let (us, vs) = (&self.planes[1][cy * self.strides[1]..], &self.planes[2][cy * self.strides[2]..]);
            // One chroma sample per run of 2^shift.0 pixels: its three terms once per run.
            let run = 1 << self.shift.0;
            for ((o, l), (&u, &v)) in out.chunks_mut(3 * run).zip(row.chunks(run)).zip(us.iter().zip(vs)) {
                let (r, g, b) = (rv[v as usize], -gu[u as usize] - gv[v as usize], bu[u as usize]);
                for (o, &l) in o.chunks_exact_mut(3).zip(l) {
                    let l = luma[l as usize];
                    o.copy_from_slice(&[px(l + r), px(l + g), px(l + b)]);
                }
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
