//! The heatmap's legend, drawn into the picture on the CPU: a colour bar from 0 (bottom) to
//! the full scale (top), framed, with ticks and their values in metres at both ends (a 3 × 5
//! pixel font, scaled).

/// The heatmap ramp (as `heat` in `draw.wgsl`), sRGB bytes of the linear value.
pub fn heat_colour(t: f32) -> [u8; 3] {
    let x = t.clamp(0.0, 1.0) * 4.0;
    let r = (x - 2.0).clamp(0.0, 1.0);
    let g = x.clamp(0.0, 1.0) - (x - 3.0).clamp(0.0, 1.0);
    let b = 1.0 - (x - 1.0).clamp(0.0, 1.0);
    [r, g, b].map(linear_to_srgb)
}

/// The cause view's colour of a trigger code (as `cause_colour` in `bones.wgsl`: 1
/// destruction, 2 explosion, 3 projectile, 4 impact, 5 repair, anything else never moved),
/// sRGB bytes of the linear value.
pub fn cause_colour(code: u32) -> [u8; 3] {
    let linear = match code {
        1 => [0.90, 0.20, 0.15],
        2 => [1.00, 0.62, 0.05],
        3 => [0.20, 0.45, 0.95],
        4 => [0.25, 0.80, 0.30],
        5 => [0.75, 0.35, 0.90],
        _ => [0.55, 0.55, 0.55],
    };
    linear.map(linear_to_srgb)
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

/// Glyphs 5 rows high: width, then rows top first, the left column in the highest of `width`
/// bits.
fn glyph(c: char) -> Option<(i64, [u8; 5])> {
    if c == 'm' {
        return Some((5, [0, 0, 0b11110, 0b10101, 0b10101]));
    }
    let rows = match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        ' ' => [0, 0, 0, 0, 0],
        // The few letters and signs the calibration sheet's labels use (`ou 1 ov 2`, `key
        // (1, 2)`, `mm`).
        'o' => [0, 0, 7, 5, 7],
        'u' => [0, 0, 5, 5, 7],
        'v' => [0, 0, 5, 5, 2],
        'k' => [4, 5, 6, 5, 5],
        'e' => [7, 5, 7, 4, 7],
        'y' => [5, 5, 7, 1, 7],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        ',' => [0, 0, 0, 2, 6],
        '/' => [1, 1, 2, 4, 4],
        '-' => [0, 0, 7, 0, 0],
        _ => return None,
    };
    Some((3, rows))
}

/// How wide `text` draws, in pixels, with glyph pixels `scale` wide (characters the font
/// lacks are left out).
pub fn text_width(text: &str, scale: i64) -> i64 {
    let w: i64 = text.chars().filter_map(glyph).map(|(gw, _)| (gw + 1) * scale).sum();
    (w - scale).max(0)
}

/// Whether the font draws every character of `text`.
pub fn can_draw(text: &str) -> bool {
    text.chars().all(|c| glyph(c).is_some())
}

/// Draws `text` centred on `centre` horizontally and `mid` vertically (see [`draw_text`]).
pub fn draw_text_centred(
    img: &mut image::RgbaImage,
    text: &str,
    centre: i64,
    mid: i64,
    scale: i64,
) {
    draw_text(img, text, centre + text_width(text, scale) / 2, mid, scale);
}

/// Draws `text` with its right edge at `right` and its vertical centre at `mid`, glyph pixels
/// `scale` wide.
pub fn draw_text(img: &mut image::RgbaImage, text: &str, right: i64, mid: i64, scale: i64) {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let glyphs: Vec<(i64, [u8; 5])> = text.chars().filter_map(glyph).collect();
    let width = text_width(text, scale);
    let mut pen = right - width;
    let y0 = mid - 5 * scale / 2;
    let ink = image::Rgba([235, 235, 235, 255]);
    for (gw, rows) in glyphs {
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..gw {
                if bits >> (gw - 1 - col) & 1 == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let x = pen + col * scale + dx;
                        let y = y0 + r as i64 * scale + dy;
                        if x >= 0 && y >= 0 && x < w && y < h {
                            img.put_pixel(x as u32, y as u32, ink);
                        }
                    }
                }
            }
        }
        pen += (gw + 1) * scale;
    }
}

/// A length for the legend: three significant digits at most, in metres.
pub fn format_metres(m: f32) -> String {
    let s = if m >= 10.0 {
        format!("{m:.0}")
    } else if m >= 1.0 {
        format!("{m:.2}")
    } else {
        format!("{m:.3}")
    };
    format!("{s} m")
}

/// Draws the legend into `img`, its top labelled `full_scale_m`.
pub fn draw_heat_legend(img: &mut image::RgbaImage, full_scale_m: f32) {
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
    // Ticks at the minimum (0 m) and the maximum (full scale), pointing left, with values.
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
    let scale = (h as i64 / 240).max(1);
    let right = x0 as i64 - tick as i64 - 2 * scale;
    draw_text(img, &format_metres(full_scale_m), right, y0 as i64, scale);
    draw_text(img, "0 m", right, y1 as i64, scale);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_keep_three_significant_digits() {
        assert_eq!(format_metres(0.4682), "0.468 m");
        assert_eq!(format_metres(1.0), "1.00 m");
        assert_eq!(format_metres(12.3), "12 m");
        assert!(format_metres(0.4682).chars().all(|c| glyph(c).is_some()));
    }

    #[test]
    fn the_sheet_labels_draw_whole_and_centred() {
        assert!(can_draw("ou 1 ov 2"));
        assert!(can_draw("key (1, 2)"));
        assert!(can_draw("470 mm"));
        // 3 glyphs 3 wide and 2 spaces of 1 between them, at scale 2: (3 · 3 + 2) · 2.
        assert_eq!(text_width("ou1", 2), 22);
        let mut img = image::RgbaImage::new(40, 12);
        draw_text_centred(&mut img, "ou1", 20, 6, 2);
        let ink: Vec<u32> =
            img.enumerate_pixels().filter(|(_, _, p)| p.0[3] == 255).map(|(x, _, _)| x).collect();
        // Inked from x = 9 (20 − 11) to x = 30 at most.
        assert_eq!(ink.iter().min(), Some(&9));
        assert!(ink.iter().max().is_some_and(|m| *m <= 30));
    }
}
