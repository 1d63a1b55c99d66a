//! `sph run --plots`: the pictures and the animation, end to end at coarse resolution.

mod common;

use std::collections::HashSet;
use std::fs::File;
use std::path::Path;

use common::{sph, tmp};

/// Frames the animation holds when the run has a step between any two frame times.
const FRAMES: usize = 80;

/// Distinct RGBA colours in an image buffer.
fn colours(rgba: &[u8]) -> usize {
    rgba.chunks_exact(4).collect::<HashSet<_>>().len()
}

/// Decodes a PNG: (width, height, distinct colours).
fn png(path: &Path) -> (u32, u32, usize) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{}: not a PNG", path.display());
    let mut decoder = png::Decoder::new(bytes.as_slice());
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::ALPHA);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba, "{}", path.display());
    (info.width, info.height, colours(&buf[..info.buffer_size()]))
}

/// Decodes a GIF: (width, height, RGBA frames).
fn gif(path: &Path) -> (u16, u16, Vec<Vec<u8>>) {
    let mut head = [0u8; 6];
    std::io::Read::read_exact(&mut File::open(path).unwrap(), &mut head).unwrap();
    assert_eq!(&head, b"GIF89a", "{}: not a GIF", path.display());
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(File::open(path).unwrap()).unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height), (w, h));
        frames.push(frame.buffer.to_vec());
    }
    (w, h, frames)
}

/// Runs `case` with `--plots` and `set`, returning the plots folder.
fn run_with_plots(name: &str, case: &str, set: &[&str]) -> std::path::PathBuf {
    let out = tmp(name);
    let mut cmd = sph();
    cmd.args(["run", case, "--quiet", "--plots", "--out"]).arg(&out);
    for s in set {
        cmd.args(["--set", s]);
    }
    let status = cmd.status().unwrap();
    assert!(status.success());
    out.join("plots")
}

/// Each picture decodes, has some size and is not one flat colour.
fn assert_pictures(dir: &Path, names: &[&str]) {
    for name in names {
        let (w, h, n) = png(&dir.join(name));
        assert!(w >= 200 && h >= 200, "{name}: {w} x {h}");
        assert!(n >= 8, "{name}: only {n} colours");
    }
}

/// The animation: `FRAMES` frames under 800 px wide, not all alike, under `max_bytes`.
fn assert_animation(dir: &Path, max_bytes: u64) {
    let path = dir.join("particles.gif");
    let bytes = std::fs::metadata(&path).unwrap().len();
    assert!(bytes < max_bytes, "particles.gif: {bytes} bytes");
    let (w, _, frames) = gif(&path);
    assert_eq!(frames.len(), FRAMES);
    assert!(w <= 800, "particles.gif: {w} px wide");
    assert!(colours(&frames[FRAMES - 1]) >= 8);
    assert_ne!(frames[0], frames[FRAMES - 1], "the first and last frames are the same");
}

#[test]
fn couette_plots() {
    let dir = run_with_plots(
        "plots-couette",
        "cases/couette.toml",
        &[
            "particles.spacing=0.05",
            "time.t_end=0.5",
            "reference.times=[0.1, 0.25, 0.5]",
            "averaging.t_start=0.25",
        ],
    );
    assert_pictures(
        &dir,
        &["profiles.png", "errors.png", "particles_speed.png", "particles_pressure.png"],
    );
    assert!(!dir.join("dam_break.png").exists());
    assert_animation(&dir, 10_000_000);
}

#[test]
fn dam_break_plots() {
    let dir = run_with_plots(
        "plots-dam-break",
        "cases/dam_break.toml",
        &["particles.spacing=0.005715", "time.t_end=0.1"],
    );
    assert_pictures(&dir, &["dam_break.png", "particles_speed.png", "particles_pressure.png"]);
    assert!(!dir.join("profiles.png").exists() && !dir.join("errors.png").exists());
    assert_animation(&dir, 10_000_000);
}

#[test]
fn no_plots_without_the_flag() {
    let out = tmp("no-plots");
    let status = sph()
        .args(["run", "cases/couette.toml", "--quiet", "--max-steps", "5", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    assert!(out.join("summary.json").exists());
    assert!(!out.join("plots").exists());
}
