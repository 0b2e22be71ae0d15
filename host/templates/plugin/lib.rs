//! {{name}}: a vision plugin for cellhost (docs/plugins.md).
//!
//! As `cellhost plugin new` wrote it, it finds the taught object by its colour: configure gets
//! the demonstration frame, whose centre is the object as it was taught, and keeps its
//! colour; each step finds the pixels of that colour and tells the servo where their centroid
//! is. It does not measure a turn: the tool keeps the taught one. Replace `find` with your own
//! perception; the rest is the contract (wit/vision.wit).

wit_bindgen::generate!({ path: "wit", world: "vision-plugin" });

use std::cell::RefCell;

/// What a step's `config` may set; plugin.yaml's schema says the same to `cellhost check`.
#[derive(serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Settings {
    tolerance: f32,
    min_pixels: u32,
    tolerance_px: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            tolerance: 60.0,
            min_pixels: 300,
            tolerance_px: 4.0,
        }
    }
}

struct State {
    colour: [f32; 3],
    settings: Settings,
}

thread_local! {
    // One instance runs on one thread: its state lives here between calls.
    static STATE: RefCell<Option<State>> = const { RefCell::new(None) };
}

/// The mean colour of the disc of radius 12 px at the centre of the demonstration frame.
fn taught_colour(png_bytes: &[u8]) -> Result<[f32; 3], String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| format!("the demonstration is not a PNG: {e}"))?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or("the demonstration is too large")?];
    let info = reader.next_frame(&mut buf).map_err(|e| format!("bad PNG: {e}"))?;
    let (w, h, n) = (info.width as i64, info.height as i64, info.color_type.samples());
    if n < 3 {
        return Err("the demonstration frame is not in colour".into());
    }
    let (cu, cv) = (w / 2, h / 2);
    let (mut sum, mut count) = ([0.0f32; 3], 0.0f32);
    for v in (cv - 12).max(0)..(cv + 12).min(h) {
        for u in (cu - 12).max(0)..(cu + 12).min(w) {
            if (u - cu).pow(2) + (v - cv).pow(2) <= 144 {
                let p = &buf[((v * w + u) as usize) * n..][..3];
                for c in 0..3 {
                    sum[c] += p[c] as f32;
                }
                count += 1.0;
            }
        }
    }
    Ok(sum.map(|s| s / count.max(1.0)))
}

fn near(p: &[u8], colour: [f32; 3], tolerance: f32) -> bool {
    let d: f32 = (0..3).map(|c| (p[c] as f32 - colour[c]).powi(2)).sum();
    d <= tolerance * tolerance
}

/// Where the pixels of the taught colour are: their centroid (u, v) and how many there are.
fn find(frame: &Frame, s: &State) -> (f32, f32, u32) {
    let (mut su, mut sv, mut n) = (0.0f64, 0.0f64, 0u32);
    for (i, p) in frame.rgb.chunks_exact(3).enumerate() {
        if near(p, s.colour, s.settings.tolerance) {
            su += (i as u32 % frame.width) as f64;
            sv += (i as u32 / frame.width) as f64;
            n += 1;
        }
    }
    let n_f = n.max(1) as f64;
    ((su / n_f) as f32, (sv / n_f) as f32, n)
}

fn check(frame: &Frame) -> Result<(), String> {
    match frame.rgb.len() as u64 == frame.width as u64 * frame.height as u64 * 3 {
        true => Ok(()),
        false => Err("the frame's bytes do not match its size".into()),
    }
}

struct Plugin;

impl Guest for Plugin {
    fn configure(model: Vec<u8>, config: String) -> Result<(), String> {
        let settings: Settings = match config.trim().is_empty() {
            true => Settings::default(),
            false => serde_yaml::from_str(&config).map_err(|e| format!("config: {e}"))?,
        };
        let colour = taught_colour(&model)?;
        log(Level::Info, &format!("looking for colour {colour:.0?}"));
        STATE.with(|s| *s.borrow_mut() = Some(State { colour, settings }));
        Ok(())
    }

    fn step(frame: Frame) -> Result<Action, String> {
        check(&frame)?;
        STATE.with(|s| {
            let s = s.borrow();
            let s = s.as_ref().ok_or("step before configure")?;
            let (u, v, n) = find(&frame, s);
            let seen = n >= s.settings.min_pixels;
            // From the image centre, pixel (0, 0) being the centre of the top-left pixel.
            let (du, dv) = match seen {
                true => (u - (frame.width as f32 - 1.0) / 2.0, v - (frame.height as f32 - 1.0) / 2.0),
                false => (0.0, 0.0),
            };
            let t = s.settings.tolerance_px;
            Ok(Action {
                seen,
                du,
                dv,
                yaw_deg: 0.0,
                aligned: seen && du.abs() <= t && dv.abs() <= t,
                score: if seen { 1.0 } else { 0.0 },
                // No rotation search: the turn, were it measured, goes in yaw_deg directly.
                search: None,
            })
        })
    }

    fn activation(frame: Frame) -> Result<Heatmap, String> {
        check(&frame)?;
        STATE.with(|s| {
            let s = s.borrow();
            let s = s.as_ref().ok_or("activation before configure")?;
            // The share of each 8 x 8 cell's pixels that are of the colour.
            let (w, h) = (frame.width / 8, frame.height / 8);
            let mut values = vec![0.0f32; (w * h) as usize];
            for j in 0..h {
                for i in 0..w {
                    let mut hits = 0;
                    for v in j * 8..j * 8 + 8 {
                        for u in i * 8..i * 8 + 8 {
                            let at = ((v * frame.width + u) * 3) as usize;
                            hits += near(&frame.rgb[at..at + 3], s.colour, s.settings.tolerance) as u32;
                        }
                    }
                    values[(j * w + i) as usize] = hits as f32 / 64.0;
                }
            }
            Ok(Heatmap { width: w, height: h, values, stride: 8.0, offset: 3.5 })
        })
    }
}

export!(Plugin);
