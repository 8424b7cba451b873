//! The built-in video decoders (MP4 demux, AV1 by rav1d, H.264 by OpenH264) against PyAV's RGB decode
//! of the same files (tools/datasets/pyav_frames.py), seeking, the error for a codec this build lacks,
//! and a bounded mutation test: damaged files give errors, never a panic or a hang.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lafm::data::lerobot::frames::Rgb;
use lafm::data::lerobot::video::mp4::{Source, Track};
use lafm::data::lerobot::video::{Pool, decode_all};
use rand::{Rng, SeedableRng};

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lerobot")
}

/// Every fixture mp4 that PyAV's reference covers, with that reference: (file, times, frames).
fn references() -> Vec<(PathBuf, Vec<f64>, Vec<Rgb>)> {
    let root = fixtures();
    let mut out = Vec::new();
    let mut stack = vec![root.join("pyav")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "json") {
                let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
                let times: Vec<f64> = meta["times"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
                let (w, h) = (meta["width"].as_u64().unwrap() as usize, meta["height"].as_u64().unwrap() as usize);
                let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p.with_extension("png")).unwrap()));
                let mut reader = dec.read_info().unwrap();
                let mut buf = vec![0; reader.output_buffer_size().unwrap()];
                let info = reader.next_frame(&mut buf).unwrap();
                assert_eq!((info.width as usize, info.height as usize, info.color_type), (w, h * times.len(), png::ColorType::Rgb));
                let frames = buf.chunks(w * h * 3).map(|c| Rgb { width: w, height: h, data: c.to_vec() }).collect();
                let mp4 = root.join(p.strip_prefix(root.join("pyav")).unwrap()).with_extension("mp4");
                out.push((mp4, times, frames));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 11, "PyAV references missing under {}", root.join("pyav").display());
    out
}

fn psnr(a: &Rgb, b: &Rgb) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let se: f64 = a.data.iter().zip(&b.data).map(|(&x, &y)| (x as f64 - y as f64).powi(2)).sum();
    let mse = se / a.data.len() as f64;
    if mse == 0.0 { f64::INFINITY } else { 10.0 * (255f64.powi(2) / mse).log10() }
}

#[test]
fn every_frame_matches_pyav() {
    let mut worst = f64::INFINITY;
    for (file, times, frames) in references() {
        let decoded = decode_all(Track::open(&file).unwrap()).unwrap();
        let got: Vec<f64> = decoded.iter().map(|(t, _)| *t).collect();
        assert_eq!(got.len(), times.len(), "{}: frame count", file.display());
        for (i, ((t, img), (rt, reference))) in decoded.iter().zip(times.iter().zip(&frames)).enumerate() {
            assert!((t - rt).abs() < 1e-6, "{}: frame {i} at {t} s, PyAV {rt} s", file.display());
            let p = psnr(img, reference);
            assert!(p >= 40.0, "{}: frame {i}: PSNR {p:.2} dB against PyAV", file.display());
            worst = worst.min(p);
        }
    }
    eprintln!("lowest PSNR against PyAV: {worst:.2} dB");
}

/// A `--features ffmpeg` build decodes the same AV1 and H.264 files through the system libraries
/// (which must not call into the built-in rav1d's exported dav1d API) to the same pictures.
#[cfg(feature = "ffmpeg")]
#[test]
fn ffmpeg_decodes_what_pyav_decodes() {
    let mut worst = f64::INFINITY;
    for (file, times, frames) in references() {
        let decoded = lafm::data::lerobot::video::decode_all_ffmpeg(&file).unwrap();
        assert_eq!(decoded.len(), times.len(), "{}: frame count", file.display());
        for (i, ((_, img), reference)) in decoded.iter().zip(&frames).enumerate() {
            let p = psnr(img, reference);
            assert!(p >= 40.0, "{}: frame {i}: ffmpeg's PSNR {p:.2} dB against PyAV", file.display());
            worst = worst.min(p);
        }
    }
    eprintln!("lowest PSNR of ffmpeg's decode against PyAV: {worst:.2} dB");
}

#[test]
fn seeking_returns_the_same_frames_as_decoding_in_order() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for (file, times, _) in references() {
        let all = decode_all(Track::open(&file).unwrap()).unwrap();
        let pool = Pool::default();
        let mut order: Vec<usize> = (0..times.len()).collect();
        for i in (1..order.len()).rev() {
            order.swap(i, rng.random_range(0..=i));
        }
        // random order (seeks), then in order (decoding forward), then backwards; H.264 without
        // B-frames keeps its decoder across seeks, with them it opens a fresh one
        for &i in order.iter().chain(&(0..times.len()).collect::<Vec<_>>()).chain(&(0..times.len()).rev().collect::<Vec<_>>()) {
            let out = pool.decode_at(&file, times[i], 1e-4).unwrap();
            let (t, img) = out.last().unwrap();
            assert!((t - times[i]).abs() < 1e-4, "{}: asked {} s, got {t} s", file.display(), times[i]);
            assert_eq!(img.data, all[i].1.data, "{}: frame {i} differs after a seek", file.display());
        }
    }
}

#[test]
fn b_frames_are_told_from_the_sample_times() {
    let reorders = |f: &str| Track::open(&fixtures().join(f)).unwrap().reorders();
    assert!(reorders("video/h264_bframes.mp4"));
    assert!(!reorders("v21_video/videos/chunk-000/observation.images.wrist/episode_000000.mp4"));
}

#[test]
fn a_codec_this_build_lacks_is_one_clear_error() {
    let file = fixtures().join("video/mpeg4.mp4");
    let r = decode_all(Track::open(&file).unwrap());
    if cfg!(feature = "ffmpeg") {
        assert_eq!(r.unwrap().len(), 17);
    } else {
        let e = format!("{:#}", r.expect_err("mpeg4 decoded without the ffmpeg feature"));
        assert!(e.contains("mpeg4.mp4") && e.contains("mp4v") && e.contains("--features ffmpeg"), "{e}");
    }
    let e = format!("{:#}", Track::open(Path::new("/nonexistent/x.mp4")).err().unwrap());
    assert!(e.contains("/nonexistent/x.mp4") && e.contains("missing"), "{e}");
}

/// Seeded byte flips, truncations, zeroed runs and inserted bytes of every fixture mp4: each copy
/// demuxes and decodes to an error or to frames, within the time limit, never panicking.
#[test]
fn damaged_files_give_errors_not_panics() {
    let files: Vec<Vec<u8>> = references()
        .iter()
        .map(|(f, _, _)| std::fs::read(f).unwrap())
        .chain([std::fs::read(fixtures().join("video/mpeg4.mp4")).unwrap()])
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let (start, mut errors, mut decoded, mut slowest) = (Instant::now(), 0, 0, Duration::ZERO);
    // 3000 copies by default (about 2 s in a release build); LAFM_FUZZ_PER_FILE=2000 for 24 000.
    let per_file: usize = std::env::var("LAFM_FUZZ_PER_FILE").ok().and_then(|v| v.parse().ok()).unwrap_or(250);
    for (n, original) in files.iter().enumerate() {
        for k in 0..per_file {
            let mut b = original.clone();
            match k % 4 {
                0 => {
                    for _ in 0..rng.random_range(1..=8) {
                        let i = rng.random_range(0..b.len());
                        b[i] ^= 1 << rng.random_range(0..8);
                    }
                }
                1 => b.truncate(rng.random_range(0..b.len())),
                2 => {
                    let i = rng.random_range(0..b.len());
                    let end = (i + rng.random_range(1..64)).min(b.len());
                    b[i..end].fill(if rng.random_bool(0.5) { 0 } else { 0xff });
                }
                _ => {
                    let i = rng.random_range(0..b.len());
                    let junk: Vec<u8> = (0..rng.random_range(1..16)).map(|_| rng.random()).collect();
                    b.splice(i..i, junk);
                }
            }
            let t = Instant::now();
            let r = std::panic::catch_unwind(|| Track::read(Path::new("mutated.mp4"), Source::Bytes(Cursor::new(b))).and_then(decode_all));
            slowest = slowest.max(t.elapsed());
            assert!(t.elapsed() < Duration::from_secs(20), "file {n}, mutation {k}: took {:?}", t.elapsed());
            match r {
                Ok(Ok(_)) => decoded += 1,
                Ok(Err(_)) => errors += 1,
                Err(_) => panic!("file {n}, mutation {k}: the demuxer or a decoder panicked"),
            }
        }
    }
    eprintln!("{} mutated files: {errors} errors, {decoded} decoded, {:?} (slowest {slowest:?})", files.len() * per_file, start.elapsed());
    assert!(errors > 0 && decoded > 0, "mutations should both break and spare some files ({errors} errors, {decoded} decoded)");
}
