//! RGBA to YUV 4:2:0 (I420), the pixel format every H.264 player decodes.
//!
//! BT.709 matrix, limited ("TV") range, as HD video is and as the stream's VUI says:
//! with R', G', B' the sRGB-encoded channels in [0, 1] (screen content is already gamma
//! encoded, and BT.709's transfer is close enough that players treat them alike),
//!
//! - `Y' = 0.2126 R' + 0.7152 G' + 0.0722 B'`
//! - `Cb = (B' - Y') / 1.8556`, `Cr = (R' - Y') / 1.5748` (each in [-0.5, 0.5])
//! - `Y = 16 + 219 Y'`, `U = 128 + 224 Cb`, `V = 128 + 224 Cr`, rounded.
//!
//! Chroma is taken from the mean R'G'B' of each 2x2 block (centred siting). A translucent
//! pixel is first composited over black (video has no alpha).

/// Luma weights of BT.709.
const KR: f32 = 0.2126;
const KB: f32 = 0.0722;
const KG: f32 = 1.0 - KR - KB;

/// The I420 planes of `rgba` (straight alpha, `width * height * 4` bytes): `Y` (width x
/// height), then `U` and `V` (each width/2 x height/2). Width and height must be even.
pub fn rgba_to_i420(rgba: &[u8], width: usize, height: usize) -> Vec<u8> {
    assert!(
        width.is_multiple_of(2) && height.is_multiple_of(2),
        "4:2:0 needs even dimensions"
    );
    assert_eq!(rgba.len(), width * height * 4, "RGBA buffer size");
    let (half_w, half_h) = (width / 2, height / 2);
    let mut out = vec![0u8; width * height + 2 * half_w * half_h];
    let (luma, chroma) = out.split_at_mut(width * height);
    let (u_plane, v_plane) = chroma.split_at_mut(half_w * half_h);
    let rgb_at = |x: usize, y: usize| -> [f32; 3] {
        let i = (y * width + x) * 4;
        let alpha = rgba[i + 3] as f32 * (1.0 / (255.0 * 255.0));
        [
            rgba[i] as f32 * alpha,
            rgba[i + 1] as f32 * alpha,
            rgba[i + 2] as f32 * alpha,
        ]
    };
    let to_byte = |v: f32| (v + 0.5).clamp(0.0, 255.0) as u8;
    for by in 0..half_h {
        for bx in 0..half_w {
            let mut mean = [0.0f32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (x, y) = (2 * bx + dx, 2 * by + dy);
                let [r, g, b] = rgb_at(x, y);
                luma[y * width + x] = to_byte(16.0 + 219.0 * (KR * r + KG * g + KB * b));
                mean[0] += r * 0.25;
                mean[1] += g * 0.25;
                mean[2] += b * 0.25;
            }
            let [r, g, b] = mean;
            let y = KR * r + KG * g + KB * b;
            let cb = (b - y) / (2.0 * (1.0 - KB));
            let cr = (r - y) / (2.0 * (1.0 - KR));
            u_plane[by * half_w + bx] = to_byte(128.0 + 224.0 * cb);
            v_plane[by * half_w + bx] = to_byte(128.0 + 224.0 * cr);
        }
    }
    out
}
