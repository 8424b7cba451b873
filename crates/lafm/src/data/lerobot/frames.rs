//! Camera frames: PNG image features and mp4 video features as RGB, a decoded-frame cache, and the
//! bilinear crop-and-resize to the model's CHW f32 input.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

use anyhow::Context;

use super::{LeRobotDataset, table};

/// An RGB image, HWC u8.
#[derive(Clone, Debug)]
pub struct Rgb {
    pub width: usize,
    pub height: usize,
    pub data: Vec<u8>,
}

impl Rgb {
    /// The image as PNG bytes (RGB, 8 bits).
    pub fn to_png(&self) -> anyhow::Result<Vec<u8>> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header()?;
        w.write_image_data(&self.data)?;
        w.finish()?;
        Ok(out)
    }

    /// Frames side by side in a grid of `cols` columns (the first frame's size, black gaps of 2 px).
    pub fn sheet(frames: &[Rgb], cols: usize) -> Rgb {
        let (w, h) = frames.first().map_or((0, 0), |f| (f.width, f.height));
        let cols = cols.clamp(1, frames.len().max(1));
        let rows = frames.len().div_ceil(cols);
        let (sw, sh) = (cols * (w + 2) - 2, (rows * (h + 2)).max(2) - 2);
        let mut data = vec![0u8; sw * sh * 3];
        for (i, f) in frames.iter().enumerate() {
            let (x0, y0) = ((i % cols) * (w + 2), (i / cols) * (h + 2));
            for y in 0..h.min(f.height) {
                let src = &f.data[y * f.width * 3..][..w.min(f.width) * 3];
                data[((y0 + y) * sw + x0) * 3..][..src.len()].copy_from_slice(src);
            }
        }
        Rgb { width: sw, height: sh, data }
    }

    /// Bilinear resample of the crop (x0, y0, w, h) to `size` x `size`, as CHW f32 in [0, 1]
    /// (pixel centres aligned, like `align_corners=False`).
    pub fn to_chw(&self, size: usize, crop: Option<(f32, f32, f32, f32)>) -> Vec<f32> {
        let plane = size * size;
        if crop.is_none() && (self.width, self.height) == (size, size) {
            // Already the model's size: the bilinear weights are 0, a plain HWC → CHW conversion.
            let mut out = vec![0f32; 3 * plane];
            for (i, px) in self.data.chunks_exact(3).enumerate() {
                for (c, &v) in px.iter().enumerate() {
                    out[c * plane + i] = v as f32 / 255.0;
                }
            }
            return out;
        }
        let (x0, y0, cw, ch) = crop.unwrap_or((0.0, 0.0, self.width as f32, self.height as f32));
        let (sx, sy) = (cw / size as f32, ch / size as f32);
        let mut out = vec![0f32; 3 * plane];
        let axis = |o: usize, s: f32, start: f32, n: usize| {
            let p = (start + (o as f32 + 0.5) * s - 0.5).clamp(0.0, (n - 1) as f32);
            let i = p.floor() as usize;
            (i, (i + 1).min(n - 1), p - i as f32)
        };
        let xs: Vec<_> = (0..size).map(|x| axis(x, sx, x0, self.width)).collect();
        for y in 0..size {
            let (y0i, y1i, fy) = axis(y, sy, y0, self.height);
            let (r0, r1) = (y0i * self.width * 3, y1i * self.width * 3);
            for (x, &(x0i, x1i, fx)) in xs.iter().enumerate() {
                for c in 0..3 {
                    let p = |r: usize, xi: usize| self.data[r + xi * 3 + c] as f32;
                    let top = p(r0, x0i) * (1.0 - fx) + p(r0, x1i) * fx;
                    let bot = p(r1, x0i) * (1.0 - fx) + p(r1, x1i) * fx;
                    out[c * plane + y * size + x] = (top * (1.0 - fy) + bot * fy) / 255.0;
                }
            }
        }
        out
    }
}

/// Decodes a PNG to RGB (gray, palette, alpha and 16-bit are converted).
pub fn decode_png(bytes: &[u8]) -> anyhow::Result<Rgb> {
    let mut d = png::Decoder::new(std::io::Cursor::new(bytes));
    d.set_transformations(png::Transformations::normalize_to_color8());
    let mut r = d.read_info().context("not a PNG image")?;
    let mut buf = vec![0u8; r.output_buffer_size().context("PNG too large")?];
    let info = r.next_frame(&mut buf).context("corrupt PNG image")?;
    let (w, h) = (info.width as usize, info.height as usize);
    let px = w * h;
    let data = match info.color_type {
        png::ColorType::Rgb => buf[..px * 3].to_vec(),
        png::ColorType::Rgba => buf[..px * 4].chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect(),
        png::ColorType::Grayscale => buf[..px].iter().flat_map(|&g| [g, g, g]).collect(),
        png::ColorType::GrayscaleAlpha => buf[..px * 2].chunks(2).flat_map(|p| [p[0], p[0], p[0]]).collect(),
        png::ColorType::Indexed => anyhow::bail!("PNG palette was not expanded"),
    };
    Ok(Rgb { width: w, height: h, data })
}

/// Data files whose PNG columns are kept in memory (compressed), per dataset.
const PNG_FILES: usize = 4;

/// PNG columns read, most recent last.
pub type PngFiles = Mutex<VecDeque<((std::path::PathBuf, String), Arc<Vec<Vec<u8>>>)>>;

/// Decoded frames by (camera, global index), evicted first-in first-out beyond a byte budget.
pub struct FrameCache {
    budget: usize,
    inner: Mutex<CacheInner>,
}

type FrameKey = (String, usize);

#[derive(Default)]
struct CacheInner {
    frames: HashMap<FrameKey, Arc<Rgb>>,
    order: VecDeque<FrameKey>,
    bytes: usize,
}

impl FrameCache {
    pub fn new(budget: usize) -> Self {
        Self { budget, inner: Mutex::new(CacheInner::default()) }
    }

    fn get(&self, key: &str, g: usize) -> Option<Arc<Rgb>> {
        if self.budget == 0 {
            return None;
        }
        self.inner.lock().expect("cache lock").frames.get(&(key.to_string(), g)).cloned()
    }

    fn put(&self, key: &str, g: usize, img: Arc<Rgb>) {
        if self.budget == 0 || img.data.len() > self.budget {
            return;
        }
        let mut guard = self.inner.lock().expect("cache lock");
        let CacheInner { frames: map, order, bytes } = &mut *guard;
        let k = (key.to_string(), g);
        if map.contains_key(&k) {
            return;
        }
        *bytes += img.data.len();
        map.insert(k.clone(), img);
        order.push_back(k);
        while *bytes > self.budget {
            let Some(old) = order.pop_front() else { break };
            if let Some(v) = map.remove(&old) {
                *bytes -= v.data.len();
            }
        }
    }
}

impl LeRobotDataset {
    /// Frame `g` of camera `key` at native resolution.
    pub fn frame_rgb(&self, key: &str, g: usize) -> anyhow::Result<Arc<Rgb>> {
        if let Some(img) = self.cache.get(key, g) {
            return Ok(img);
        }
        let f = self
            .feature(key)
            .with_context(|| format!("{}: no camera '{key}' (cameras: {})", self.root.display(), self.camera_keys().join(", ")))?;
        let ep = self.episode_of(g).with_context(|| format!("{}: frame {g} out of range 0..{}", self.root.display(), self.num_frames()))?;
        match f.dtype.as_str() {
            "video" => {
                let v = &ep.videos[key];
                let ts = v.from_timestamp + self.columns.timestamp[g] as f64;
                let decoded = self.videos.decode_at(&v.file, ts, super::TOLERANCE_S)?;
                let mut hit = None;
                for (t, img) in decoded {
                    let local = ((t - v.from_timestamp) * self.fps).round();
                    if local < 0.0 || ((local / self.fps) - (t - v.from_timestamp)).abs() > super::TOLERANCE_S {
                        continue;
                    }
                    let gi = ep.from + local as usize;
                    let img = Arc::new(img);
                    if gi == g {
                        hit = Some(img.clone());
                    }
                    if gi < ep.to {
                        self.cache.put(key, gi, img);
                    }
                }
                hit.with_context(|| {
                    format!("{}: no frame within {} s of {ts:.4} s (frame {g}, episode {})", v.file.display(), super::TOLERANCE_S, ep.index)
                })
            }
            "image" => {
                let first = self.file_first_frame(&ep.data_file);
                let bytes = self.png_column(&ep.data_file, key)?;
                let b = bytes.get(g - first).with_context(|| format!("{}: row for frame {g} missing", ep.data_file.display()))?;
                let img = Arc::new(decode_png(b).with_context(|| format!("{}: frame {g} of '{key}'", ep.data_file.display()))?);
                self.cache.put(key, g, img.clone());
                Ok(img)
            }
            other => anyhow::bail!("{}: feature '{key}' is {other}, not a camera", self.root.display()),
        }
    }

    /// All PNG bytes of one image column of one data file; the last few files read stay in memory.
    fn png_column(&self, file: &std::path::Path, key: &str) -> anyhow::Result<Arc<Vec<Vec<u8>>>> {
        let k = (file.to_path_buf(), key.to_string());
        if let Some(v) = self.png_files.lock().expect("png cache lock").iter().find(|(x, _)| *x == k) {
            return Ok(v.1.clone());
        }
        let col = Arc::new(table::image_bytes(&table::read(file, Some(&[key]))?, key, file)?);
        let mut cache = self.png_files.lock().expect("png cache lock");
        if !cache.iter().any(|(x, _)| *x == k) {
            cache.push_back((k, col.clone()));
            if cache.len() > PNG_FILES {
                cache.pop_front();
            }
        }
        Ok(col)
    }

    /// Global index of the first row of a data file.
    fn file_first_frame(&self, file: &std::path::Path) -> usize {
        self.episodes.iter().find(|e| e.data_file == file).map_or(0, |e| e.from)
    }
}

/// One camera of a dataset: the [`crate::data::FrameSource`] the LAM reads frame pairs from.
pub struct Camera {
    ds: Arc<LeRobotDataset>,
    key: String,
}

impl Camera {
    pub fn new(ds: Arc<LeRobotDataset>, key: &str) -> anyhow::Result<Self> {
        let keys = ds.camera_keys();
        anyhow::ensure!(keys.iter().any(|k| k == key), "{}: no camera '{key}' (cameras: {})", ds.root.display(), keys.join(", "));
        Ok(Self { ds, key: key.into() })
    }
}

impl crate::data::FrameSource for Camera {
    fn fps(&self) -> f64 {
        self.ds.fps
    }

    fn episodes(&self) -> Vec<std::ops::Range<usize>> {
        self.ds.episodes.iter().map(|e| e.from..e.to).collect()
    }

    fn frame(&self, index: usize, size: usize) -> anyhow::Result<Vec<f32>> {
        Ok(self.ds.frame_rgb(&self.key, index)?.to_chw(size, None))
    }
}

/// What `lafm dataset frames` wrote.
#[derive(serde::Serialize)]
pub struct FramesExport {
    pub files: Vec<std::path::PathBuf>,
    pub sheet: std::path::PathBuf,
    pub width: usize,
    pub height: usize,
}

impl std::fmt::Display for FramesExport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "wrote {} frames ({}x{}) and {}", self.files.len(), self.width, self.height, self.sheet.display())
    }
}

impl LeRobotDataset {
    /// Writes every `every`-th frame of episode `episode` of camera `key` as `frame_NNNNNN.png`
    /// (index within the episode) plus the contact sheet `sheet.png`, decoded as training decodes them.
    pub fn export_frames(&self, key: &str, episode: usize, every: usize, out: &std::path::Path) -> anyhow::Result<FramesExport> {
        anyhow::ensure!(every >= 1, "--every must be at least 1");
        let ep = self.episodes.iter().find(|e| e.index == episode).with_context(|| {
            let (lo, hi) = (self.episodes.first().map_or(0, |e| e.index), self.episodes.last().map_or(0, |e| e.index));
            format!("{}: no episode {episode} (episodes {lo}..={hi})", self.root.display())
        })?;
        let cameras = self.camera_keys();
        anyhow::ensure!(cameras.iter().any(|c| c == key), "{}: no camera '{key}' (cameras: {})", self.root.display(), cameras.join(", "));
        let sheet = out.join("sheet.png");
        anyhow::ensure!(!sheet.exists(), "{}: exists; choose another --out or remove it", sheet.display());
        std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
        let (mut frames, mut files) = (Vec::new(), Vec::new());
        for g in (ep.from..ep.to).step_by(every) {
            let img = self.frame_rgb(key, g)?;
            let file = out.join(format!("frame_{:06}.png", g - ep.from));
            std::fs::write(&file, img.to_png()?).with_context(|| format!("{}: cannot write", file.display()))?;
            files.push(file);
            frames.push((*img).clone());
        }
        let cols = (frames.len() as f64).sqrt().ceil() as usize;
        std::fs::write(&sheet, Rgb::sheet(&frames, cols).to_png()?).with_context(|| format!("{}: cannot write", sheet.display()))?;
        let (width, height) = frames.first().map_or((0, 0), |f| (f.width, f.height));
        Ok(FramesExport { files, sheet, width, height })
    }
}

#[cfg(test)]
mod tests {
    use super::Rgb;

    #[test]
    fn an_image_at_the_model_size_converts_as_the_bilinear_path_does() {
        let (w, h) = (5, 5);
        let img = Rgb { width: w, height: h, data: (0..w * h * 3).map(|i| (i * 37 % 256) as u8).collect() };
        let full = Some((0.0, 0.0, w as f32, h as f32));
        assert_eq!(img.to_chw(5, None), img.to_chw(5, full));
        assert_eq!(img.to_chw(5, None)[w * h + 1], img.data[4] as f32 / 255.0);
    }
}
