//! A CPU rasteriser of egui's tessellated output: the same pixels on every machine, no GPU.
//!
//! egui turns every shape into triangle meshes ([`egui::ClippedPrimitive`]); anti-aliasing is
//! already in the meshes (a feathered fringe of vertices whose alpha fades to zero), so one
//! sample per pixel at its centre is what egui's own GPU renderers do, and what this does:
//!
//! - **Coverage.** A pixel `(x, y)` (integers) is covered by a triangle when its centre
//!   `(x + 0.5, y + 0.5)` is inside. Each edge `a -> b` is the line function
//!   `E(p) = A p.x + B p.y + C` with `A = a.y - b.y`, `B = b.x - a.x`, `C = a.x b.y - a.y b.x`,
//!   signed so that the interior is `E > 0`. Per row, each edge bounds the covered span at
//!   `x* = -(B p.y + C) / A`, so a row is filled as one span instead of testing every pixel of
//!   the bounding box. A centre exactly on an edge belongs to the triangle only if the edge is
//!   a "top-left" one (`A > 0`, or `A = 0` and `B > 0`): two triangles sharing an edge see it
//!   with exactly negated `(A, B, C)` (the formulas are exact under negation in IEEE
//!   arithmetic) and the same `x*`, so every pixel on it is drawn exactly once and a
//!   translucent quad has no doubled diagonal. Edge sums are in f64: with f32, `C` for screen
//!   coordinates of ~2000 px would carry rounding errors of a quarter pixel.
//! - **Attributes.** Vertex colour and UV are interpolated affinely (a 2D mesh has no
//!   perspective): each is a plane `f(p) = f0 + fx (p.x - x0) + fy (p.y - y0)` over the
//!   triangle.
//! - **Texture.** The texel at the UV, bilinear (egui's `Linear`, what text uses) or nearest,
//!   with the texture's wrap mode; minification or magnification filter chosen per triangle
//!   from its texel-to-pixel scale, like a GPU sampler without mipmaps.
//! - **Colour.** egui's colours and textures are sRGB-encoded with premultiplied alpha; the
//!   source is `vertex colour × texel / 255` per channel, composited with premultiplied
//!   "over" in gamma space, as egui's reference renderers do on a non-sRGB framebuffer:
//!   `out = src + dst (1 - src.a / 255)`, rounded to the nearest 8-bit value.
//! - **Clip.** The clip rectangle in points times `pixels_per_point`, rounded to whole pixels
//!   (as egui_glow sets its scissor), limits the rows and spans.
//!
//! Paint callbacks (custom GPU drawing) have no CPU meaning and are skipped: the workbench
//! draws only egui shapes.

use egui::epaint::{ImageDelta, Primitive, TextureId, Vertex};
use egui::TexturesDelta;
use egui::{ClippedPrimitive, Color32, ImageData, TextureFilter, TextureOptions, TextureWrapMode};
use std::collections::HashMap;

/// One texture: premultiplied sRGBA texels, row-major, and how egui asked to sample it.
#[derive(Debug, Clone)]
struct Texture {
    width: usize,
    height: usize,
    texels: Vec<[u8; 4]>,
    options: TextureOptions,
}

/// The textures egui manages (the font atlas and user images), kept up to date from each
/// frame's [`TexturesDelta`].
#[derive(Debug, Clone, Default)]
pub struct TextureStore {
    textures: HashMap<TextureId, Texture>,
}

impl TextureStore {
    /// An empty store.
    pub fn new() -> TextureStore {
        TextureStore::default()
    }

    /// Applies the `set` half of a frame's delta (before painting it).
    pub fn apply_set(&mut self, delta: &TexturesDelta) {
        for (id, image_deltas) in &delta.set {
            for image_delta in image_deltas {
                self.set(*id, image_delta);
            }
        }
    }

    /// Applies the `free` half of a frame's delta (after painting it).
    pub fn apply_free(&mut self, delta: &TexturesDelta) {
        for id in &delta.free {
            self.free(*id);
        }
    }

    /// Creates or replaces a whole texture (`pos` none) or patches a region of it at `pos`.
    /// A patch of a texture that does not exist, or that does not fit, is ignored (egui never
    /// sends one).
    pub fn set(&mut self, id: TextureId, delta: &ImageDelta) {
        let ImageData::Color(image) = &delta.image;
        let [width, height] = image.size;
        let texels = image
            .pixels
            .iter()
            .map(|c| c.to_array())
            .collect::<Vec<_>>();
        match delta.pos {
            None => {
                self.textures.insert(
                    id,
                    Texture {
                        width,
                        height,
                        texels,
                        options: delta.options,
                    },
                );
            }
            Some([x0, y0]) => {
                let Some(texture) = self.textures.get_mut(&id) else {
                    return;
                };
                if x0 + width > texture.width || y0 + height > texture.height {
                    return;
                }
                texture.options = delta.options;
                for row in 0..height {
                    let start = (y0 + row) * texture.width + x0;
                    texture.texels[start..start + width]
                        .copy_from_slice(&texels[row * width..(row + 1) * width]);
                }
            }
        }
    }

    /// Forgets a texture.
    pub fn free(&mut self, id: TextureId) {
        self.textures.remove(&id);
    }

    /// The size (width, height) of a texture, if it is known.
    pub fn size(&self, id: TextureId) -> Option<[usize; 2]> {
        self.textures.get(&id).map(|t| [t.width, t.height])
    }

    /// How many textures are held.
    pub fn len(&self) -> usize {
        self.textures.len()
    }

    /// Whether no texture is held.
    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }
}

/// A pixel buffer being drawn into: premultiplied sRGBA, row-major, top row first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<[u8; 4]>,
}

impl Canvas {
    /// A canvas of `size_px` (width, height) filled with `background`.
    pub fn new(size_px: [u32; 2], background: Color32) -> Canvas {
        let (width, height) = (size_px[0] as usize, size_px[1] as usize);
        Canvas {
            width,
            height,
            pixels: vec![background.to_array(); width * height],
        }
    }

    /// The size in pixels (width, height).
    pub fn size_px(&self) -> [u32; 2] {
        [self.width as u32, self.height as u32]
    }

    /// The premultiplied colour at pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> Color32 {
        let [r, g, b, a] = self.pixels[y as usize * self.width + x as usize];
        Color32::from_rgba_premultiplied(r, g, b, a)
    }

    /// Fills the whole canvas with `colour`.
    pub fn clear(&mut self, colour: Color32) {
        self.pixels.fill(colour.to_array());
    }

    /// The canvas as an RGBA image with straight (not premultiplied) alpha, as PNG expects.
    pub fn to_image(&self) -> image::RgbaImage {
        let mut bytes = Vec::with_capacity(self.pixels.len() * 4);
        for &[r, g, b, a] in &self.pixels {
            let straight = match a {
                255 => [r, g, b, a],
                0 => [0, 0, 0, 0],
                _ => {
                    let unmultiply =
                        |c: u8| ((c as u32 * 255 + a as u32 / 2) / a as u32).min(255) as u8;
                    [unmultiply(r), unmultiply(g), unmultiply(b), a]
                }
            };
            bytes.extend_from_slice(&straight);
        }
        image::RgbaImage::from_raw(self.width as u32, self.height as u32, bytes)
            .expect("buffer size matches the canvas")
    }

    /// Draws egui's tessellated output at `pixels_per_point`, in order (later over earlier).
    /// Meshes whose texture is not in `textures` are skipped.
    pub fn draw(
        &mut self,
        primitives: &[ClippedPrimitive],
        textures: &TextureStore,
        pixels_per_point: f32,
    ) {
        for clipped in primitives {
            let Primitive::Mesh(mesh) = &clipped.primitive else {
                continue;
            };
            let Some(texture) = textures.textures.get(&mesh.texture_id) else {
                continue;
            };
            if texture.width == 0 || texture.height == 0 {
                continue;
            }
            let Some(clip) = self.clip_px(clipped.clip_rect, pixels_per_point) else {
                continue;
            };
            for triangle in mesh.indices.chunks_exact(3) {
                let vertex = |i: u32| mesh.vertices.get(i as usize);
                if let (Some(a), Some(b), Some(c)) = (
                    vertex(triangle[0]),
                    vertex(triangle[1]),
                    vertex(triangle[2]),
                ) {
                    self.fill_triangle([a, b, c], texture, pixels_per_point, clip);
                }
            }
        }
    }

    /// The clip rectangle as pixel ranges `[x0, x1) x [y0, y1)` within the canvas; `None` when
    /// empty.
    fn clip_px(&self, clip: egui::Rect, pixels_per_point: f32) -> Option<ClipPx> {
        let to_px =
            |v: f32, max: usize| ((v * pixels_per_point).round().max(0.0) as usize).min(max);
        let clip = ClipPx {
            x0: to_px(clip.min.x, self.width),
            x1: to_px(clip.max.x, self.width),
            y0: to_px(clip.min.y, self.height),
            y1: to_px(clip.max.y, self.height),
        };
        (clip.x0 < clip.x1 && clip.y0 < clip.y1).then_some(clip)
    }

    fn fill_triangle(
        &mut self,
        vertices: [&Vertex; 3],
        texture: &Texture,
        pixels_per_point: f32,
        clip: ClipPx,
    ) {
        let p = vertices.map(|v| {
            [
                v.pos.x as f64 * pixels_per_point as f64,
                v.pos.y as f64 * pixels_per_point as f64,
            ]
        });
        let doubled_area =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if doubled_area == 0.0 || !doubled_area.is_finite() {
            return;
        }
        let orientation = doubled_area.signum();
        // Edge opposite each vertex, interior positive.
        let edges = [(1, 2), (2, 0), (0, 1)].map(|(i, j)| Edge::new(p[i], p[j], orientation));

        let min_y = p.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
        let max_y = p.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max);
        let min_x = p.iter().map(|q| q[0]).fold(f64::INFINITY, f64::min);
        let max_x = p.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
        // Rows whose centre can lie within [min_y, max_y], inside the clip.
        let row_first = ((min_y - 0.5).ceil().max(clip.y0 as f64)) as usize;
        let row_end = ((max_y - 0.5).floor() + 1.0).clamp(0.0, clip.y1 as f64) as usize;
        let col_first = ((min_x - 0.5).ceil().max(clip.x0 as f64)) as usize;
        let col_end = ((max_x - 0.5).floor() + 1.0).clamp(0.0, clip.x1 as f64) as usize;
        if row_first >= row_end || col_first >= col_end {
            return;
        }

        let shader = Shader::new(vertices, p, doubled_area, texture);
        for y in row_first..row_end {
            let py = y as f64 + 0.5;
            let mut first = col_first as f64;
            let mut end = col_end as f64;
            for edge in &edges {
                match edge.span_on_row(py) {
                    RowSpan::All => {}
                    RowSpan::None => {
                        end = first;
                        break;
                    }
                    RowSpan::From(i) => first = first.max(i),
                    RowSpan::Until(i) => end = end.min(i),
                }
            }
            if first >= end {
                continue;
            }
            let row = &mut self.pixels[y * self.width..(y + 1) * self.width];
            shader.shade_span(
                &mut row[first as usize..end as usize],
                first as usize,
                py as f32,
            );
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct ClipPx {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

/// `E(p) = a p.x + b p.y + c`, positive inside the triangle.
struct Edge {
    a: f64,
    b: f64,
    c: f64,
    /// Whether centres exactly on the edge are inside (the top-left rule).
    inclusive: bool,
}

/// The pixel columns of a row that one edge admits.
enum RowSpan {
    All,
    None,
    /// Columns `i >= value`.
    From(f64),
    /// Columns `i < value`.
    Until(f64),
}

impl Edge {
    fn new(from: [f64; 2], to: [f64; 2], orientation: f64) -> Edge {
        let a = (from[1] - to[1]) * orientation;
        let b = (to[0] - from[0]) * orientation;
        let c = (from[0] * to[1] - from[1] * to[0]) * orientation;
        Edge {
            a,
            b,
            c,
            inclusive: a > 0.0 || (a == 0.0 && b > 0.0),
        }
    }

    fn span_on_row(&self, py: f64) -> RowSpan {
        let row_value = self.b * py + self.c;
        if self.a == 0.0 {
            let inside = row_value > 0.0 || (row_value == 0.0 && self.inclusive);
            return if inside { RowSpan::All } else { RowSpan::None };
        }
        // Centres x + 0.5 against the boundary x* = -row_value / a.
        let boundary = -row_value / self.a - 0.5;
        if self.a > 0.0 {
            // x + 0.5 >= x* (inclusive) or > x*.
            let first = if self.inclusive {
                boundary.ceil()
            } else {
                boundary.floor() + 1.0
            };
            RowSpan::From(first)
        } else {
            // x + 0.5 <= x* (inclusive) or < x*; `Until` is exclusive.
            let last = if self.inclusive {
                boundary.floor()
            } else {
                boundary.ceil() - 1.0
            };
            RowSpan::Until(last + 1.0)
        }
    }
}

/// A value linear over the triangle: `f(p) = at_origin + dx p.x + dy p.y` (pixels).
#[derive(Debug, Clone, Copy)]
struct Plane {
    at_origin: f32,
    dx: f32,
    dy: f32,
}

impl Plane {
    fn new(values: [f32; 3], p: [[f64; 2]; 3], doubled_area: f64) -> Plane {
        let [f0, f1, f2] = values.map(|v| v as f64);
        let (ex1, ey1) = (p[1][0] - p[0][0], p[1][1] - p[0][1]);
        let (ex2, ey2) = (p[2][0] - p[0][0], p[2][1] - p[0][1]);
        let dx = ((f1 - f0) * ey2 - (f2 - f0) * ey1) / doubled_area;
        let dy = ((f2 - f0) * ex1 - (f1 - f0) * ex2) / doubled_area;
        Plane {
            at_origin: (f0 - dx * p[0][0] - dy * p[0][1]) as f32,
            dx: dx as f32,
            dy: dy as f32,
        }
    }

    fn is_constant(&self) -> bool {
        self.dx == 0.0 && self.dy == 0.0
    }
}

/// What one triangle paints at a pixel centre.
struct Shader<'t> {
    /// Premultiplied vertex colour channels, 0..=255.
    colour: [Plane; 4],
    /// Texel coordinates (UV times the texture size).
    texel: [Plane; 2],
    /// When colour and texel are the same over the whole triangle (most untextured shapes
    /// sample the font atlas's white texel): the premultiplied source, computed once.
    constant_source: Option<[f32; 4]>,
    texture: &'t Texture,
    filter: TextureFilter,
}

impl<'t> Shader<'t> {
    fn new(
        vertices: [&Vertex; 3],
        p: [[f64; 2]; 3],
        doubled_area: f64,
        texture: &'t Texture,
    ) -> Shader<'t> {
        let channel = |k: usize| {
            Plane::new(
                vertices.map(|v| v.color.to_array()[k] as f32),
                p,
                doubled_area,
            )
        };
        let colour = [channel(0), channel(1), channel(2), channel(3)];
        let u = Plane::new(
            vertices.map(|v| v.uv.x * texture.width as f32),
            p,
            doubled_area,
        );
        let v = Plane::new(
            vertices.map(|v| v.uv.y * texture.height as f32),
            p,
            doubled_area,
        );
        // Texels per pixel along the larger screen axis: above one, the texture is minified.
        let scale = (u.dx.hypot(v.dx)).max(u.dy.hypot(v.dy));
        let filter = if scale > 1.0 {
            texture.options.minification
        } else {
            texture.options.magnification
        };
        let mut shader = Shader {
            colour,
            texel: [u, v],
            constant_source: None,
            texture,
            filter,
        };
        if colour.iter().all(Plane::is_constant) && u.is_constant() && v.is_constant() {
            shader.constant_source = Some(shader.source_at(0.0, 0.0));
        }
        shader
    }

    /// The premultiplied source colour at pixel centre `(px, py)`, channels 0..=255.
    #[inline]
    fn source_at(&self, px: f32, py: f32) -> [f32; 4] {
        let at = |plane: &Plane| plane.at_origin + plane.dx * px + plane.dy * py;
        let texel = self
            .texture
            .sample(at(&self.texel[0]), at(&self.texel[1]), self.filter);
        let mut source = [0.0; 4];
        for k in 0..4 {
            source[k] = at(&self.colour[k]).clamp(0.0, 255.0) * texel[k] * (1.0 / 255.0);
        }
        source
    }

    /// Composites the span `pixels` of a row, whose first pixel is column `first_x`.
    fn shade_span(&self, pixels: &mut [[u8; 4]], first_x: usize, py: f32) {
        if let Some(source) = self.constant_source {
            if source[3] == 255.0 {
                // "over" with an opaque source keeps nothing of the destination.
                pixels.fill(source.map(round_channel));
            } else {
                for pixel in pixels {
                    *pixel = over(source, *pixel);
                }
            }
            return;
        }
        for (i, pixel) in pixels.iter_mut().enumerate() {
            let px = (first_x + i) as f32 + 0.5;
            *pixel = over(self.source_at(px, py), *pixel);
        }
    }
}

/// Premultiplied "over": `src + dst (1 - src.a / 255)`.
#[inline]
fn over(source: [f32; 4], destination: [u8; 4]) -> [u8; 4] {
    let keep = 1.0 - source[3] * (1.0 / 255.0);
    let mut out = [0; 4];
    for k in 0..4 {
        out[k] = round_channel(source[k] + destination[k] as f32 * keep);
    }
    out
}

#[inline]
fn round_channel(value: f32) -> u8 {
    (value + 0.5).clamp(0.0, 255.0) as u8
}

impl Texture {
    /// The premultiplied texel at texel coordinates `(u, v)` (texel centres at half
    /// integers), channels 0..=255.
    #[inline]
    fn sample(&self, u: f32, v: f32, filter: TextureFilter) -> [f32; 4] {
        match filter {
            TextureFilter::Nearest => {
                let x = wrap(u.floor() as i64, self.width, self.options.wrap_mode);
                let y = wrap(v.floor() as i64, self.height, self.options.wrap_mode);
                self.texels[y * self.width + x].map(|c| c as f32)
            }
            TextureFilter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (fu, fv) = (u.floor(), v.floor());
                let (tu, tv) = (u - fu, v - fv);
                let mode = self.options.wrap_mode;
                let x0 = wrap(fu as i64, self.width, mode);
                let x1 = wrap(fu as i64 + 1, self.width, mode);
                let y0 = wrap(fv as i64, self.height, mode);
                let y1 = wrap(fv as i64 + 1, self.height, mode);
                let t00 = self.texels[y0 * self.width + x0];
                let t10 = self.texels[y0 * self.width + x1];
                let t01 = self.texels[y1 * self.width + x0];
                let t11 = self.texels[y1 * self.width + x1];
                let mut out = [0.0; 4];
                for k in 0..4 {
                    let top = t00[k] as f32 + (t10[k] as f32 - t00[k] as f32) * tu;
                    let bottom = t01[k] as f32 + (t11[k] as f32 - t01[k] as f32) * tu;
                    out[k] = top + (bottom - top) * tv;
                }
                out
            }
        }
    }
}

/// A texel index in `0..size` for any integer index, per the wrap mode.
#[inline]
fn wrap(i: i64, size: usize, mode: TextureWrapMode) -> usize {
    let n = size as i64;
    let wrapped = match mode {
        TextureWrapMode::ClampToEdge => i.clamp(0, n - 1),
        TextureWrapMode::Repeat => i.rem_euclid(n),
        TextureWrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
    };
    wrapped as usize
}
