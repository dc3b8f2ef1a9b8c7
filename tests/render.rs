//! The CPU rasteriser of egui's output: shapes land on the expected pixels, blending is
//! premultiplied "over", text and textures are drawn, clip rectangles hold, the result is
//! deterministic, and egui_kittest renders through it.

use egui::{pos2, Color32, ColorImage, Rect, TextureOptions};
use elastoss::render::offscreen::{save_png, Offscreen};
use elastoss::render::raster::Canvas;

#[path = "common/kittest.rs"]
mod kittest;

const BLACK: Color32 = Color32::BLACK;

fn opaque_offscreen() -> Offscreen {
    let mut offscreen = Offscreen::new();
    offscreen.background = BLACK;
    offscreen
}

fn render_canvas(
    offscreen: &mut Offscreen,
    size_px: [u32; 2],
    pixels_per_point: f32,
    ui: impl FnMut(&mut egui::Ui),
) -> Canvas {
    offscreen.render_input(size_px, pixels_per_point, egui::RawInput::default(), ui)
}

fn pixels_in(canvas: &Canvas, xs: std::ops::Range<u32>, ys: std::ops::Range<u32>) -> Vec<Color32> {
    ys.flat_map(|y| xs.clone().map(move |x| (x, y)))
        .map(|(x, y)| canvas.pixel(x, y))
        .collect()
}

/// A filled axis-aligned rectangle on whole pixels: egui feathers its edges by half a pixel
/// each way, so the pixels whose centres are inside get the full colour and those outside
/// none: the exact pixel set, at 1 and at 2 pixels per point.
#[test]
fn filled_rect_lands_on_its_pixels() {
    let colour = Color32::from_rgb(200, 50, 25);
    for pixels_per_point in [1.0_f32, 2.0] {
        let mut offscreen = opaque_offscreen();
        let canvas = render_canvas(&mut offscreen, [128, 96], pixels_per_point, |ui| {
            ui.painter().rect_filled(
                Rect::from_min_max(pos2(10.0, 10.0), pos2(30.0, 20.0)),
                0.0,
                colour,
            );
        });
        let s = pixels_per_point as u32;
        for y in 0..96 {
            for x in 0..128 {
                let inside = (10 * s..30 * s).contains(&x) && (10 * s..20 * s).contains(&y);
                let expected = if inside { colour } else { BLACK };
                assert_eq!(
                    canvas.pixel(x, y),
                    expected,
                    "pixel ({x}, {y}) at {pixels_per_point} px/pt"
                );
            }
        }
    }
}

/// Two translucent rectangles overlapping on black: each alone is its premultiplied colour
/// over black, the overlap is blue over (red over black), by `src + dst (1 - src.a)` per
/// channel. ±1: one rounding of an 8-bit channel per composite.
#[test]
fn translucent_rects_blend_premultiplied_over() {
    let red = Color32::from_rgba_unmultiplied(255, 0, 0, 128);
    let blue = Color32::from_rgba_unmultiplied(0, 0, 255, 96);
    let mut offscreen = opaque_offscreen();
    let canvas = render_canvas(&mut offscreen, [64, 48], 1.0, |ui| {
        let painter = ui.painter();
        painter.rect_filled(
            Rect::from_min_max(pos2(4.0, 4.0), pos2(30.0, 30.0)),
            0.0,
            red,
        );
        painter.rect_filled(
            Rect::from_min_max(pos2(20.0, 20.0), pos2(50.0, 40.0)),
            0.0,
            blue,
        );
    });
    let over = |src: Color32, dst: [f64; 4]| -> [f64; 4] {
        let s = src.to_array().map(f64::from);
        let keep = 1.0 - s[3] / 255.0;
        [0, 1, 2, 3].map(|k| s[k] + dst[k] * keep)
    };
    let black = [0.0, 0.0, 0.0, 255.0];
    let red_only = over(red, black);
    let blue_only = over(blue, black);
    let both = over(blue, over(red, black));
    let check = |x: u32, y: u32, expected: [f64; 4], what: &str| {
        let got = canvas.pixel(x, y).to_array();
        for k in 0..4 {
            assert!(
                (got[k] as f64 - expected[k]).abs() <= 1.0,
                "{what} at ({x}, {y}): got {got:?}, expected {expected:?}"
            );
        }
    };
    check(10, 10, red_only, "red alone");
    check(45, 35, blue_only, "blue alone");
    check(25, 25, both, "overlap");
    check(2, 45, black, "background");
    // The overlap really differs from either alone (the test can fail).
    assert_ne!(canvas.pixel(25, 25), canvas.pixel(10, 10));
}

/// A translucent quad made of two triangles covers each pixel of its shared diagonal once:
/// a doubled diagonal would be visibly darker.
#[test]
fn shared_triangle_edges_are_drawn_once() {
    let colour = Color32::from_rgba_unmultiplied(0, 255, 0, 100);
    let mut offscreen = opaque_offscreen();
    let canvas = render_canvas(&mut offscreen, [64, 64], 1.0, |ui| {
        ui.painter().rect_filled(
            Rect::from_min_max(pos2(8.0, 8.0), pos2(56.0, 56.0)),
            0.0,
            colour,
        );
    });
    let interior = pixels_in(&canvas, 9..55, 9..55);
    assert!(
        interior.iter().all(|&p| p == interior[0]),
        "interior pixels differ: {:?}",
        interior.iter().find(|&&p| p != interior[0])
    );
}

/// Text: the label's rectangle gets glyph pixels (bilinear samples of the font atlas) and
/// nothing is drawn outside it.
#[test]
fn text_is_drawn_inside_its_label() {
    let mut offscreen = opaque_offscreen();
    let mut label_rect = Rect::NOTHING;
    let canvas = render_canvas(&mut offscreen, [200, 60], 1.0, |ui| {
        label_rect = ui
            .label(
                egui::RichText::new("Throw 42")
                    .color(Color32::WHITE)
                    .size(20.0),
            )
            .rect;
    });
    assert!(label_rect.width() > 20.0, "label rect {label_rect:?}");
    let mut inside_lit = 0;
    let mut inside_full = 0;
    for y in 0..60 {
        for x in 0..200 {
            let lit = canvas.pixel(x, y) != BLACK;
            let centre = pos2(x as f32 + 0.5, y as f32 + 0.5);
            if label_rect.expand(1.0).contains(centre) {
                inside_lit += lit as usize;
                inside_full += (canvas.pixel(x, y).r() > 200) as usize;
            } else {
                assert!(
                    !lit,
                    "pixel ({x}, {y}) outside the label {label_rect:?} is lit"
                );
            }
        }
    }
    // "Throw 42" at 20 pt: far more than a hundred lit pixels, some of them near white
    // (glyph stems), the rest anti-aliased edges.
    assert!(
        inside_lit > 100,
        "only {inside_lit} lit pixels in the label"
    );
    assert!(
        inside_full > 10,
        "only {inside_full} near-white pixels in the label"
    );
}

/// A clip rectangle cuts a shape: only the part inside it is drawn.
#[test]
fn clip_rect_is_respected() {
    let colour = Color32::from_rgb(10, 200, 90);
    let mut offscreen = opaque_offscreen();
    let canvas = render_canvas(&mut offscreen, [64, 48], 1.0, |ui| {
        ui.painter()
            .with_clip_rect(Rect::from_min_max(pos2(0.0, 0.0), pos2(20.0, 48.0)))
            .rect_filled(
                Rect::from_min_max(pos2(10.0, 10.0), pos2(30.0, 20.0)),
                0.0,
                colour,
            );
    });
    assert!(pixels_in(&canvas, 10..20, 10..20)
        .iter()
        .all(|&p| p == colour));
    assert!(pixels_in(&canvas, 20..64, 0..48)
        .iter()
        .all(|&p| p == BLACK));
}

/// A user texture (nearest sampling) lands texel by texel, and a partial update at a
/// position changes only that texel in the next frame.
#[test]
fn user_texture_and_partial_update() {
    let texels = [Color32::RED, Color32::GREEN, Color32::BLUE, Color32::WHITE];
    let mut offscreen = opaque_offscreen();
    let mut handle = offscreen.context().load_texture(
        "checker",
        ColorImage::new([2, 2], texels.to_vec()),
        TextureOptions::NEAREST,
    );
    let id = handle.id();
    let draw = |ui: &mut egui::Ui| {
        ui.painter().image(
            id,
            Rect::from_min_max(pos2(0.0, 0.0), pos2(40.0, 40.0)),
            Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
            Color32::WHITE,
        );
    };
    let first = render_canvas(&mut offscreen, [48, 48], 1.0, draw);
    let quadrant = |canvas: &Canvas, qx: u32, qy: u32| {
        pixels_in(canvas, qx * 20 + 1..qx * 20 + 19, qy * 20 + 1..qy * 20 + 19)
    };
    for (i, &texel) in texels.iter().enumerate() {
        let (qx, qy) = (i as u32 % 2, i as u32 / 2);
        assert!(
            quadrant(&first, qx, qy).iter().all(|&p| p == texel),
            "quadrant ({qx}, {qy}) is not {texel:?}"
        );
    }
    handle.set_partial(
        [1, 0],
        ColorImage::new([1, 1], vec![Color32::YELLOW]),
        TextureOptions::NEAREST,
    );
    let second = render_canvas(&mut offscreen, [48, 48], 1.0, draw);
    assert!(quadrant(&second, 1, 0)
        .iter()
        .all(|&p| p == Color32::YELLOW));
    assert_eq!(quadrant(&second, 0, 0), quadrant(&first, 0, 0));
    assert_eq!(quadrant(&second, 1, 1), quadrant(&first, 1, 1));
    drop(handle);
    // Freed after the next frame: the store forgets it.
    let before = offscreen.textures().len();
    render_canvas(&mut offscreen, [48, 48], 1.0, |_| {});
    assert_eq!(offscreen.textures().len(), before - 1);
}

fn widgets(ui: &mut egui::Ui) {
    egui::CentralPanel::default().show(ui, |ui| {
        ui.heading("elastoss");
        ui.label("A soft arm throws onto a target.");
        let _ = ui.button("Throw");
        let mut value = 0.3_f64;
        ui.add(egui::Slider::new(&mut value, 0.0..=1.0).text("tau a1"));
        let (rect, _) = ui.allocate_exact_size(egui::vec2(120.0, 60.0), egui::Sense::hover());
        ui.painter()
            .circle_filled(rect.center(), 25.0, Color32::from_rgb(230, 120, 40));
        ui.painter().line_segment(
            [rect.left_top(), rect.right_bottom()],
            egui::Stroke::new(2.0, Color32::LIGHT_BLUE),
        );
    });
}

/// The same UI drawn twice, in two contexts, gives the same bytes.
#[test]
fn rendering_is_deterministic() {
    let a = Offscreen::new().render([320, 240], 1.5, vec![], widgets);
    let b = Offscreen::new().render([320, 240], 1.5, vec![], widgets);
    assert_eq!(a.dimensions(), (320, 240));
    assert!(a.as_raw() == b.as_raw(), "two renders of one UI differ");
    // A panel fills the screen: the image is opaque and not a single colour.
    assert!(a.pixels().all(|p| p.0[3] == 255));
    assert!(a.pixels().any(|p| p != a.get_pixel(0, 0)));
}

/// A PNG written by `save_png` reads back as the same pixels.
#[test]
fn png_round_trip() {
    let image = Offscreen::new().render([96, 64], 1.0, vec![], widgets);
    let dir = std::env::temp_dir().join(format!("elastoss-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("widgets.png");
    save_png(&image, &path).unwrap();
    let back = image::open(&path).unwrap().to_rgba8();
    assert_eq!(back, image);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// egui_kittest renders through our rasteriser: the snapshot in tests/snapshots was made by
/// it, the image has the harness's size, and a changed UI gives another image.
#[test]
fn kittest_harness_renders_with_the_rasteriser() {
    let mut harness = egui_kittest::Harness::builder()
        .with_size(egui::vec2(240.0, 160.0))
        .renderer(kittest::Raster::new())
        .build_ui(widgets);
    harness.run();
    let image = harness.render().expect("rasteriser renders");
    assert_eq!(image.dimensions(), (240, 160));
    // Threshold: kittest's default per-pixel distance; the rasteriser is deterministic, so a
    // mismatch means a real change in drawing.
    harness.snapshot("render_widgets");

    let mut changed = egui_kittest::Harness::builder()
        .with_size(egui::vec2(240.0, 160.0))
        .renderer(kittest::Raster::new())
        .build_ui(|ui| {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.heading("something else");
            });
        });
    changed.run();
    assert_ne!(changed.render().expect("rasteriser renders"), image);
}

/// Targets off the ground in the workbench's scene: a box's walls and a standing wall are
/// painted over the ground where the camera sees them, and nothing changes elsewhere.
#[test]
fn boxes_and_walls_are_drawn_in_the_scene() {
    use elastoss::render::scene::{draw_scene, Camera, SceneAt};
    use elastoss::scenario::Scenario;
    use elastoss::target::{OpenBox, Target, Wall};
    let scenario = Scenario::paper();
    let camera = Camera::orbit();
    let size = [480, 320];
    let draw = |scene: SceneAt| {
        let mut offscreen = opaque_offscreen();
        render_canvas(&mut offscreen, size, 1.0, move |ui| {
            let rect = ui.max_rect();
            draw_scene(ui.painter(), rect, &camera, &scene);
        })
    };
    let plain = SceneAt::idle(&scenario, None);
    let mut placed = plain.clone();
    let floor = [0.9, 0.2, -1.35];
    placed.placed = Some(Target::Box(OpenBox {
        floor_m: floor,
        width_m: 0.3,
        depth_m: 0.3,
        wall_height_m: 0.2,
    }));
    placed.walls = vec![Wall {
        from: [-0.8, -0.8],
        to: [-0.8, 0.8],
        height_m: 0.4,
    }];
    let (a, b) = (draw(plain), draw(placed));
    let rect = Rect::from_min_size(pos2(0.0, 0.0), egui::vec2(size[0] as f32, size[1] as f32));
    let at = |p: [f64; 3]| {
        let s = camera.project(rect, p).unwrap();
        (s.x as u32, s.y as u32)
    };
    // Inside the box's faces (a point between its floor and rim), and on the wall's face.
    for p in [[0.9, 0.2, -1.25], [-0.8, 0.0, -1.3]] {
        let (x, y) = at(p);
        assert_ne!(a.pixel(x, y), b.pixel(x, y), "nothing drawn at {p:?}");
    }
    // Far from both (the ground in front of the base): the same pixels.
    let (x, y) = at([0.3, -1.0, -1.5]);
    assert!(x < size[0] && y < size[1], "in view");
    assert_eq!(a.pixel(x, y), b.pixel(x, y));
}
