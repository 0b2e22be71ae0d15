//! The samples: positives within 3 px of the centre and turned at most 3 degrees, negatives
//! outside the margins,
//! brightness and contrast in range, and the same seed giving the same samples.

mod common;

use graspnet::model::CROP;
use graspnet::sampler::*;
use graspnet::symmetry::Symmetry;

fn offset(spec: &Spec, centre: (f32, f32)) -> f32 {
    ((spec.centre.0 - centre.0).powi(2) + (spec.centre.1 - centre.1).powi(2)).sqrt()
}

#[test]
fn positives_are_within_the_shift_and_5_degrees() {
    let (target, others) = common::split("green_triangle");
    let frames = others.iter().map(|d| &d.frame).collect();
    let s = Sampler::new(&target.frame, frames, Symmetry::none(), Scheme::Multi, 1);
    let centre = target.frame.centre();
    let mut widest: f32 = 0.0;
    for i in (0..20_000).step_by(2) {
        let spec = s.spec(Stream::Train, i);
        assert_eq!(spec.kind, Kind::Positive);
        let (dx, dy) = (spec.centre.0 - centre.0, spec.centre.1 - centre.1);
        assert!(dx.abs().max(dy.abs()) <= POSITIVE_SHIFT, "{spec:?}");
        assert!(offset(&spec, centre) < POSITION_MARGIN, "{spec:?}");
        widest = widest.max(dx.abs().max(dy.abs()));
        assert!(spec.angle.abs() <= POSITIVE_ROTATION, "{spec:?}");
    }
    assert!(widest > 0.9 * POSITIVE_SHIFT, "the shift is used: {widest}");
}

#[test]
fn negatives_keep_their_margins_and_cover_every_kind() {
    let (target, others) = common::split("red_cube");
    let frames = others.iter().map(|d| &d.frame).collect();
    let sym = Symmetry::detect(&target.frame, graspnet::symmetry::DEFAULT_THRESHOLD).0;
    assert_eq!(sym.angles.len(), 4, "the cube looks the same every 90 degrees");
    let s = Sampler::new(&target.frame, frames, sym.clone(), Scheme::Multi, 2);
    let centre = target.frame.centre();
    let mut kinds = std::collections::HashMap::new();
    for i in (1..40_000).step_by(2) {
        let spec = s.spec(Stream::Train, i);
        *kinds.entry(format!("{:?}", spec.kind)).or_insert(0usize) += 1;
        match spec.kind {
            Kind::Positive => panic!("odd indices are negatives"),
            Kind::Other => assert!(spec.source > 0),
            _ => {
                assert_eq!(spec.source, 0);
                let near = offset(&spec, centre) < POSITION_MARGIN;
                assert!(
                    !near || sym.distance(spec.angle) >= ROTATION_MARGIN,
                    "a negative that is a positive: {spec:?}"
                );
            }
        }
    }
    let n = 20_000.0;
    let share = |k: &str| kinds.get(k).copied().unwrap_or(0) as f64 / n;
    println!("{kinds:?}");
    // The documented mix: 40% other objects, then 35/20/15/15/15 of the rest.
    for (k, want) in [
        ("Other", 0.40),
        ("Far", 0.21),
        ("NearMiss", 0.12),
        ("Partial", 0.09),
        ("Turned", 0.09),
        ("TurnedFar", 0.09),
    ] {
        assert!(
            (share(k) - want).abs() < 0.02,
            "{k}: {:.3} instead of {want}",
            share(k)
        );
    }
    // Hard negatives really are hard: just past the margins.
    let hard: Vec<Spec> = (1..4000)
        .step_by(2)
        .map(|i| s.spec(Stream::Train, i))
        .filter(|s| s.kind == Kind::Turned)
        .collect();
    assert!(hard.iter().all(|h| (8.0..=18.0).contains(&h.angle.abs())));
    // Turned far: turned past the margin wherever it lies, off the centre up to where
    // partly-in-view begins (the parts of a turned block near its centre are negatives too).
    let turned_far: Vec<Spec> = (1..8000)
        .step_by(2)
        .map(|i| s.spec(Stream::Train, i))
        .filter(|s| s.kind == Kind::TurnedFar)
        .collect();
    assert!(
        turned_far
            .iter()
            .all(|t| offset(t, centre) <= 40.0 + 1e-3 && sym.distance(t.angle) >= ROTATION_MARGIN)
    );
    let off_centre = turned_far.iter().filter(|t| offset(t, centre) > 20.0).count();
    assert!(
        off_centre * 3 > turned_far.len(),
        "{off_centre} of {}",
        turned_far.len()
    );
    // Other objects: any part of them, turned any way, the look-alike most often.
    let other: Vec<Spec> = (1..8000)
        .step_by(2)
        .map(|i| s.spec(Stream::Train, i))
        .filter(|s| s.kind == Kind::Other)
        .collect();
    let cuboid = 1 + others.iter().position(|d| d.name() == "red_cuboid").unwrap();
    let of_cuboid = other.iter().filter(|o| o.source == cuboid).count() as f64;
    assert!(
        of_cuboid / other.len() as f64 > 0.4,
        "{of_cuboid} of {}",
        other.len()
    );
    assert!(other.iter().any(|o| o.angle.abs() > 90.0));
    assert!(other.iter().all(|o| offset(o, centre) <= 40.0 + 1e-3));
    let near: Vec<Spec> = (1..4000)
        .step_by(2)
        .map(|i| s.spec(Stream::Train, i))
        .filter(|s| s.kind == Kind::NearMiss)
        .collect();
    assert!(near.iter().all(|h| (8.0..=24.0).contains(&offset(h, centre))));
}

#[test]
fn brightness_and_contrast_are_uniform_in_their_ranges() {
    let (target, _) = common::split("blue_hexagon");
    let s = Sampler::new(&target.frame, vec![], Symmetry::none(), Scheme::Single, 3);
    let specs: Vec<Spec> = (0..20_000).map(|i| s.spec(Stream::Train, i)).collect();
    for (name, get, (lo, hi)) in [
        (
            "brightness",
            (|s: &Spec| s.brightness) as fn(&Spec) -> f32,
            BRIGHTNESS,
        ),
        ("contrast", |s: &Spec| s.contrast, CONTRAST),
    ] {
        let v: Vec<f32> = specs.iter().map(get).collect();
        let (min, max) = v
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        let below = v.iter().filter(|x| **x < (lo + hi) / 2.0).count() as f32 / v.len() as f32;
        assert!(
            min >= lo && max <= hi,
            "{name} outside [{lo}, {hi}]: {min}..{max}"
        );
        assert!(
            min < lo + 0.01 && max > hi - 0.01,
            "{name} does not cover its range"
        );
        assert!((mean - (lo + hi) / 2.0).abs() < 0.01, "{name} mean {mean}");
        assert!((below - 0.5).abs() < 0.02, "{name} is not uniform");
    }
}

#[test]
fn the_same_seed_gives_the_same_samples_on_any_thread_count() {
    let (target, others) = common::split("pink_star");
    let frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let a = Sampler::new(&target.frame, frames.clone(), Symmetry::none(), Scheme::Multi, 7);
    let b = Sampler::new(&target.frame, frames.clone(), Symmetry::none(), Scheme::Multi, 7);
    let c = Sampler::new(&target.frame, frames, Symmetry::none(), Scheme::Multi, 8);
    let (x1, y1) = a.batch(Stream::Train, 640, 32);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (x2, y2) = one.install(|| b.batch(Stream::Train, 640, 32));
    assert_eq!(y1, y2);
    assert!(x1 == x2, "same seed, different pixels");
    let (x3, _) = c.batch(Stream::Train, 640, 32);
    assert!(x1 != x3, "another seed should give other samples");
    // Streams never share samples.
    assert_ne!(a.spec(Stream::Train, 5), a.spec(Stream::Test, 5));
}

#[test]
fn hard_negatives_are_drawn_around_their_places_and_keep_the_margins() {
    let (target, others) = common::split("orange_cross");
    let frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let sym = Symmetry::detect(&target.frame, graspnet::symmetry::DEFAULT_THRESHOLD).0;
    let s = Sampler::new(&target.frame, frames, sym, Scheme::Multi, 9);
    let before: Vec<_> = (0..2000).map(|i| s.spec(Stream::Train, i)).collect();
    let centre = target.frame.centre();
    // One place 20 px below the centre at the demonstrated turn, one at the centre turned
    // 10 degrees: the second lies so close to a positive that some of its draws are not
    // negatives and must be drawn again.
    let places = [((centre.0, centre.1 + 20.0), 0.0), (centre, 10.0)];
    s.set_hard(places.to_vec());
    let mut target_negatives = 0;
    let mut hard = 0;
    for i in 0..20_000u64 {
        let spec = s.spec(Stream::Train, i);
        if spec.kind == Kind::Hard {
            hard += 1;
            assert!(s.is_negative(spec.centre, spec.angle), "{spec:?}");
            let near = places.iter().any(|&((u, v), a)| {
                (spec.centre.0 - u).abs() <= HARD_JITTER
                    && (spec.centre.1 - v).abs() <= HARD_JITTER
                    && graspnet::symmetry::wrap(spec.angle - a).abs() <= HARD_JITTER
            });
            assert!(near, "{spec:?}");
        }
        if spec.label() == 0.0 && spec.kind != Kind::Other {
            target_negatives += 1;
        }
    }
    let share = hard as f32 / target_negatives as f32;
    assert!((share - HARD_SHARE).abs() < 0.02, "hard share {share}");
    // Positives, other objects and the validation stream are as they were.
    for (i, was) in before.iter().enumerate() {
        if matches!(was.kind, Kind::Positive | Kind::Other) {
            assert_eq!(s.spec(Stream::Train, i as u64), *was);
        }
    }
    assert!((0..2000).all(|i| s.spec(Stream::Validation, i).kind != Kind::Hard));
    s.set_hard(vec![]);
    assert!((0..2000).all(|i| s.spec(Stream::Train, i) == before[i as usize]));
}

#[test]
fn symmetric_positives_are_turned_about_the_object_not_the_frame() {
    use graspnet::symmetry::{object_mask, table_chroma};
    let (target, _) = common::split("teal_pentagon");
    let sym = Symmetry::detect(&target.frame, graspnet::symmetry::DEFAULT_THRESHOLD).0;
    assert_eq!(sym.angles.len(), 5);
    assert!(
        sym.offset.1.abs() > 2.0,
        "the fixture's pentagon sits off centre: {:?}",
        sym.offset
    );
    let f = &target.frame;
    let (table, c) = (table_chroma(f), f.centre());
    let demo = object_mask(f, table, c.0, c.1, 0.0);
    let iou = |m: &[bool]| {
        let i = m.iter().zip(&demo).filter(|(a, b)| **a && **b).count() as f32;
        i / m.iter().zip(&demo).filter(|(a, b)| **a || **b).count() as f32
    };
    for &a in &sym.angles[1..] {
        let (u, v) = sym.crop_centre(c, a);
        let about_object = iou(&object_mask(f, table, u, v, a));
        let about_frame = iou(&object_mask(f, table, c.0, c.1, a));
        println!("{a:>6} deg: object {about_object:.3}, frame {about_frame:.3}");
        assert!(
            about_object > 0.93 && about_object > about_frame + 0.03,
            "at {a}: {about_object} vs {about_frame}"
        );
    }
}

#[test]
fn training_samples_near_the_target_turn_the_light_and_keep_the_block() {
    let (target, others) = common::split("red_cube");
    let frames = others.iter().map(|d| &d.frame).collect();
    let plain = Sampler::new(&target.frame, frames, Symmetry::none(), Scheme::Multi, 4);
    let unlit: Vec<Spec> = (0..2_000).map(|i| plain.spec(Stream::Train, i)).collect();
    assert!(unlit.iter().all(|s| s.light == 0.0), "off unless asked for");
    let s = plain.with_relight();
    let train: Vec<Spec> = (0..20_000).map(|i| s.spec(Stream::Train, i)).collect();
    let positives: Vec<&Spec> = train.iter().filter(|s| s.kind == Kind::Positive).collect();
    let relit = positives.iter().filter(|s| s.light != 0.0).count() as f32 / positives.len() as f32;
    assert!(
        (relit - RELIT_SHARE).abs() < 0.02,
        "share of relit positives {relit}"
    );
    assert!(train.iter().all(|s| s.light.abs() <= LIGHT_TURN));
    let far_and_others = train.iter().filter(|s| matches!(s.kind, Kind::Far | Kind::Other));
    assert!(far_and_others.into_iter().all(|s| s.light == 0.0));
    let near = train
        .iter()
        .filter(|s| matches!(s.kind, Kind::Turned | Kind::NearMiss));
    let near: Vec<&Spec> = near.collect();
    let relit = near.iter().filter(|s| s.light != 0.0).count() as f32 / near.len() as f32;
    assert!(
        (relit - RELIT_SHARE).abs() < 0.04,
        "turned and near-miss negatives relit too: {relit}"
    );
    for stream in [Stream::Validation, Stream::Test] {
        assert!(
            (0..2_000).all(|i| s.spec(stream, i).light == 0.0),
            "{stream:?} keeps the paper's scheme"
        );
    }

    // The block's own pixels (the middle of the cube) do not change with the light; the
    // table around it does.
    let spec = Spec {
        angle: 0.0,
        light: 0.0,
        brightness: 1.0,
        contrast: 1.0,
        ..*positives[0]
    };
    let spec = Spec {
        centre: target.frame.centre(),
        ..spec
    };
    let crop = |light| {
        let mut out = vec![0.0; 3 * CROP * CROP];
        s.render(&Spec { light, ..spec }, &mut out);
        out
    };
    let (plain, turned) = (crop(0.0), crop(45.0));
    let at = |v: &[f32], x: usize, y: usize| [0, 1, 2].map(|c| v[c * CROP * CROP + y * CROP + x]);
    for (x, y) in [(64, 64), (58, 70), (70, 58)] {
        assert_eq!(at(&plain, x, y), at(&turned, x, y), "the block at ({x}, {y})");
    }
    let changed = (0..CROP * CROP)
        .filter(|&k| (plain[k] - turned[k]).abs() > 0.05)
        .count();
    assert!(
        changed > CROP * CROP / 10,
        "the table and shadow turn: {changed} pixels changed"
    );
}

#[test]
fn training_samples_are_seen_from_off_to_one_side_and_keep_the_top_face() {
    let (target, others) = common::split("blue_cylinder");
    let frames = others.iter().map(|d| &d.frame).collect();
    let plain = Sampler::new(&target.frame, frames, Symmetry::none(), Scheme::Multi, 5);
    let from_above = |s: &Spec| s.lean == (0.0, 0.0);
    assert!(
        (0..2_000).all(|i| from_above(&plain.spec(Stream::Train, i))),
        "off unless asked for"
    );
    let s = plain.with_parallax();
    let train: Vec<Spec> = (0..20_000).map(|i| s.spec(Stream::Train, i)).collect();
    // Every kind, of every frame, about as often.
    for kind in [Kind::Positive, Kind::Far, Kind::NearMiss, Kind::Other] {
        let of_kind: Vec<&Spec> = train.iter().filter(|s| s.kind == kind).collect();
        let leaning = of_kind.iter().filter(|s| !from_above(s)).count() as f32 / of_kind.len() as f32;
        assert!((leaning - PARALLAX_SHARE).abs() < 0.05, "{kind:?}: {leaning}");
    }
    let most = VIEW_REACH * LEAN.1;
    for spec in train.iter().filter(|s| !from_above(s)) {
        assert!(spec.lean.0.hypot(spec.lean.1) <= most, "{spec:?}");
        assert!((WALL_SHADE.0..WALL_SHADE.1).contains(&spec.shade), "{spec:?}");
    }
    for stream in [Stream::Validation, Stream::Test] {
        assert!(
            (0..2_000).all(|i| from_above(&s.spec(stream, i))),
            "{stream:?} keeps the paper's scheme"
        );
    }

    // Seen with the base 12 px below the top (a view from below the block): the middle of
    // the top face as it was, a band darker than both the top and the table just below it.
    let spec = Spec {
        kind: Kind::Positive,
        source: 0,
        centre: target.frame.centre(),
        angle: 0.0,
        light: 0.0,
        lean: (0.0, 12.0),
        shade: 0.4,
        brightness: 1.0,
        contrast: 1.0,
    };
    let crop = |lean| {
        let mut out = vec![0.0; 3 * CROP * CROP];
        s.render(&Spec { lean, ..spec }, &mut out);
        out
    };
    let (above, leaning) = (crop((0.0, 0.0)), crop((0.0, 12.0)));
    let at = |v: &[f32], x: usize, y: usize| [0, 1, 2].map(|c| v[c * CROP * CROP + y * CROP + x]);
    let sum = |p: [f32; 3]| p.iter().sum::<f32>();
    for (x, y) in [(62, 62), (55, 70), (70, 55)] {
        assert_eq!(at(&above, x, y), at(&leaning, x, y), "the top face at ({x}, {y})");
    }
    // The cylinder's lowest point on the top face, straight down the middle column.
    let column: Vec<f32> = (0..CROP).map(|y| sum(at(&above, 62, y))).collect();
    let blue = |p: [f32; 3]| p[2] > p[0] + 0.2;
    let edge = (62..CROP)
        .take_while(|&y| blue(at(&above, 62, y)))
        .last()
        .unwrap();
    let wall = sum(at(&leaning, 62, edge + 6));
    assert!(
        wall < 0.6 * sum(at(&above, 62, 62)),
        "a dark wall under the top: {wall}"
    );
    assert!(
        blue(at(&leaning, 62, edge + 6)),
        "the wall is the object's colour"
    );
    assert!(wall < 0.6 * column[edge + 20], "darker than the table: {wall}");
}

#[test]
fn the_contact_sheet_frames_positives_green_and_negatives_red() {
    let (target, _) = common::split("purple_l");
    let s = Sampler::new(&target.frame, vec![], Symmetry::none(), Scheme::Single, 0);
    let sheet = graspnet::sheet::samples(&s, 12);
    let cell = CROP as u32 + 6;
    assert_eq!((sheet.width(), sheet.height()), (8 * cell, 2 * cell));
    // Even indices are positives, odd ones negatives (a corner of each frame).
    assert_eq!(sheet.get_pixel(0, 0).0, [0, 170, 0]);
    assert_eq!(sheet.get_pixel(cell, 0).0, [200, 0, 0]);
    // Inside a frame: the sample itself, the centre of a positive on the purple L.
    let p = sheet.get_pixel(3 + CROP as u32 / 2, 3 + CROP as u32 / 2).0;
    assert!(
        p[2] > p[1] + 60 && p[0] > p[1] + 30,
        "purple at a positive's centre: {p:?}"
    );
}
