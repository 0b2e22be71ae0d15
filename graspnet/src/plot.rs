//! Pictures: validation accuracy over training (like the paper's figure) and activation-map
//! overlays on a frame (heatmap + the direction the servo would move).

use crate::frame::Frame;
use crate::map::{ActivationMap, Peak};
use crate::model::STRIDE;
use anyhow::Context;
use plotters::prelude::*;
use std::path::Path;

const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// plotters draws text with a font we hand it: the system's DejaVu Sans.
fn register_font() -> anyhow::Result<()> {
    static ONCE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        let bytes = FONT_PATHS
            .iter()
            .find_map(|p| std::fs::read(p).ok())
            .ok_or_else(|| format!("no DejaVu Sans font at {FONT_PATHS:?} (Debian: fonts-dejavu-core)"))?;
        let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, leaked)
            .map_err(|_| "unreadable font".to_string())
    })
    .clone()
    .map_err(anyhow::Error::msg)
}

/// One line per series: (label, [(iteration, accuracy)]).
pub fn curves(path: &Path, title: &str, series: &[(String, Vec<(usize, f64)>)]) -> anyhow::Result<()> {
    let min_acc = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .fold(1.0, f64::min)
        .min(0.5);
    let series: Vec<(String, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(l, s)| (l.clone(), s.iter().map(|&(i, a)| (i as f64, a)).collect()))
        .collect();
    lines(
        path,
        title,
        ("iteration", "validation accuracy"),
        min_acc..1.0,
        &series,
    )
}

/// One line per series: (label, [(x, y)]), y on `y_range`, x from 0 to the largest x.
pub fn lines(
    path: &Path,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    y_range: std::ops::Range<f64>,
    series: &[(String, Vec<(f64, f64)>)],
) -> anyhow::Result<()> {
    register_font()?;
    let max_x = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let (w, h) = (800u32, 500u32);
    let mut buffer = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..max_x, y_range)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 15))
            .draw()?;
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(255, 127, 14),
            RGBColor(44, 160, 44),
            RGBColor(214, 39, 40),
        ];
        for (k, (label, points)) in series.iter().enumerate() {
            let c = colours[k % colours.len()];
            chart
                .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()?;
        root.present()?;
    }
    save(path, w, h, buffer)
}

/// Vertical bars, one per `(label, value, note)`, on a value axis from 0 to `y_max`; the label
/// and the note are written above each bar (for the evaluation: success by bin, histograms).
pub fn bars(
    path: &Path,
    title: &str,
    y_desc: &str,
    y_max: f64,
    bars: &[(String, f64, String)],
) -> anyhow::Result<()> {
    register_font()?;
    // A label's lines stack above its bar, the note last: words one to a line keep names
    // whole ("yellow half cylinder") however many bars share the width.
    let lines = |label: &str| label.split('\n').count();
    let stacked = bars.iter().map(|b| lines(&b.0) + 1).max().unwrap_or(1);
    let (w, h) = ((90 * bars.len() as u32).max(800), 450u32);
    let n = bars.len().max(1) as f64;
    let line = 0.055 * y_max;
    let mut buffer = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(10)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..n, 0.0..y_max + line * (stacked as f64 + 1.0))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_desc(y_desc)
            .label_style(("sans-serif", 15))
            .draw()?;
        let colour = RGBColor(31, 119, 180);
        for (i, (label, value, note)) in bars.iter().enumerate() {
            let x = i as f64;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x + 0.15, 0.0), (x + 0.85, *value)],
                colour.filled(),
            )))?;
            let texts: Vec<&str> = label.split('\n').chain([note.as_str()]).collect();
            for (k, text) in texts.iter().enumerate() {
                let y = value + line * (texts.len() - k) as f64 + 0.3 * line;
                chart.draw_series(std::iter::once(Text::new(
                    text.to_string(),
                    (x + 0.1, y),
                    ("sans-serif", 15).into_font(),
                )))?;
            }
        }
        root.present()?;
    }
    save(path, w, h, buffer)
}

fn save(path: &Path, w: u32, h: u32, buffer: Vec<u8>) -> anyhow::Result<()> {
    let img = image::RgbImage::from_raw(w, h, buffer).expect("buffer of the image's size");
    let tmp = path.with_extension("png.tmp");
    img.save_with_format(&tmp, image::ImageFormat::Png)
        .with_context(|| format!("writing {}", path.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

/// Heat colour for a probability: dark blue through yellow to red.
fn heat(p: f32) -> RGBColor {
    let p = p.clamp(0.0, 1.0);
    let stops = [
        (0.0, (20.0, 20.0, 120.0)),
        (0.5, (240.0, 220.0, 40.0)),
        (1.0, (220.0, 30.0, 20.0)),
    ];
    let (a, b) = if p < 0.5 {
        (stops[0], stops[1])
    } else {
        (stops[1], stops[2])
    };
    let t = (p - a.0) / (b.0 - a.0);
    let mix = |x: f32, y: f32| (x + (y - x) * t) as u8;
    RGBColor(mix(a.1.0, b.1.0), mix(a.1.1, b.1.1), mix(a.1.2, b.1.2))
}

/// A score map over a frame: cell (i, j) is centred on pixel (offset + stride * j,
/// offset + stride * i); values 0..1, row-major.
#[derive(Debug, Clone, Copy)]
pub struct Grid<'a> {
    pub width: usize,
    pub height: usize,
    pub values: &'a [f32],
    pub stride: f32,
    pub offset: f32,
}

/// The frame with GraspNet's activation map laid over it (see [`overlay_grid`]).
pub fn overlay(
    path: &Path,
    frame: &Frame,
    map: &ActivationMap,
    peak: &Peak,
    caption: &str,
) -> anyhow::Result<()> {
    let grid = Grid {
        width: map.width,
        height: map.height,
        values: &map.data,
        stride: STRIDE as f32,
        offset: ActivationMap::cell_centre(0, 0).0,
    };
    overlay_grid(path, &frame.to_rgb8(), &grid, peak, caption)
}

/// The frame with a score map laid over it (each cell above 0.05 a translucent square where
/// its receptive field is centred), the peak marked, and an arrow from the image centre to it:
/// where the servo is heading.
pub fn overlay_grid(
    path: &Path,
    rgb: &image::RgbImage,
    map: &Grid,
    peak: &Peak,
    caption: &str,
) -> anyhow::Result<()> {
    register_font()?;
    let (w, h) = rgb.dimensions();
    let mut buffer = rgb.as_raw().clone();
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        let half = (map.stride / 2.0).max(1.0) as i32;
        for i in 0..map.height {
            for j in 0..map.width {
                let u = (map.offset + map.stride * j as f32) as i32;
                let v = (map.offset + map.stride * i as f32) as i32;
                let p = map.values[i * map.width + j].clamp(0.0, 1.0);
                // Leave the frame itself where the map says nothing: the heat stands out.
                if p < 0.05 {
                    continue;
                }
                root.draw(&Rectangle::new(
                    [(u - half, v - half), (u + half, v + half)],
                    heat(p).mix(0.25 + 0.35 * p as f64).filled(),
                ))?;
            }
        }
        let centre = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
        let (cx, cy) = (centre.0 as i32, centre.1 as i32);
        let (px, py) = (peak.u as i32, peak.v as i32);
        root.draw(&Cross::new((cx, cy), 8, WHITE.stroke_width(2)))?;
        root.draw(&PathElement::new(vec![(cx, cy), (px, py)], WHITE.stroke_width(3)))?;
        // arrow head
        let (dx, dy) = ((peak.u - centre.0), (peak.v - centre.1));
        let len = (dx * dx + dy * dy).sqrt().max(1e-3);
        let (ux, uy) = (dx / len, dy / len);
        let head = |s: f32| {
            (
                (peak.u - 14.0 * ux + s * 7.0 * uy) as i32,
                (peak.v - 14.0 * uy - s * 7.0 * ux) as i32,
            )
        };
        if len > 4.0 {
            root.draw(&Polygon::new(
                vec![(px, py), head(1.0), head(-1.0)],
                WHITE.filled(),
            ))?;
        }
        root.draw(&Circle::new((px, py), 6, RED.stroke_width(3)))?;
        root.draw(&Text::new(
            format!(
                "{caption}  peak {:.2} at ({:.0}, {:.0})",
                peak.value, peak.u, peak.v
            ),
            (8, 8),
            ("sans-serif", 18).into_font().color(&WHITE),
        ))?;
        root.present()?;
    }
    save(path, w, h, buffer)
}
