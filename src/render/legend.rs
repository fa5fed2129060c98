//! The heatmap's legend, drawn into the picture on the CPU: a colour bar from 0 (bottom) to
//! the full scale (top), framed, with ticks at both ends.

/// The heatmap ramp (as `heat` in `draw.wgsl`), sRGB bytes of the linear value.
pub fn heat_colour(t: f32) -> [u8; 3] {
    let x = t.clamp(0.0, 1.0) * 4.0;
    let r = (x - 2.0).clamp(0.0, 1.0);
    let g = x.clamp(0.0, 1.0) - (x - 3.0).clamp(0.0, 1.0);
    let b = 1.0 - (x - 1.0).clamp(0.0, 1.0);
    [r, g, b].map(linear_to_srgb)
}

/// sRGB encoding of a linear value in 0..1.
#[allow(clippy::disallowed_methods)] // rendering only: no simulated state here
pub fn linear_to_srgb(v: f32) -> u8 {
    let s = if v <= 0.0031308 { v * 12.92 } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Where the bar goes in a picture of `w × h`: `(x0, y0, x1, y1)`, exclusive ends.
pub fn legend_rect(w: u32, h: u32) -> (u32, u32, u32, u32) {
    let bw = (w / 60).max(6);
    let x1 = w.saturating_sub(w / 40 + 8);
    let x0 = x1.saturating_sub(bw);
    let y0 = h / 5;
    let y1 = h - h / 5;
    (x0, y0, x1, y1)
}

/// Draws the legend into `img`.
pub fn draw_heat_legend(img: &mut image::RgbaImage) {
    let (w, h) = img.dimensions();
    let (x0, y0, x1, y1) = legend_rect(w, h);
    if x1 <= x0 + 2 || y1 <= y0 + 2 {
        return;
    }
    let frame = image::Rgba([235, 235, 235, 255]);
    for y in y0.saturating_sub(1)..=y1.min(h - 1) {
        for x in x0.saturating_sub(1)..=x1.min(w - 1) {
            let edge = y + 1 == y0 || y == y1 || x + 1 == x0 || x == x1;
            let px = if edge {
                frame
            } else {
                let t = (y1 - 1 - y) as f32 / (y1 - y0 - 1) as f32;
                let [r, g, b] = heat_colour(t);
                image::Rgba([r, g, b, 255])
            };
            img.put_pixel(x, y, px);
        }
    }
    // Ticks at the minimum (0 m) and the maximum (full scale), pointing left.
    let tick = (x1 - x0).max(6);
    for y in [y0.saturating_sub(1), y1] {
        for x in x0.saturating_sub(tick)..x0 {
            for dy in 0..2 {
                if y + dy < h {
                    img.put_pixel(x, y + dy, frame);
                }
            }
        }
    }
}
