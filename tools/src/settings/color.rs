//! Outline colours: linear RGB, written as sRGB `#RRGGBB`, and the sRGB transfer functions
//! between them.

/// An outline colour: linear RGB.
pub type Color = [f32; 3];

/// A linear colour as `#RRGGBB` (sRGB).
pub fn hex_color(color: Color) -> String {
    let srgb = color.map(|c| (linear_to_srgb(c) * 255.0).round() as u8);
    format!("#{:02X}{:02X}{:02X}", srgb[0], srgb[1], srgb[2])
}

/// sRGB transfer function, linear to encoded.
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB transfer function, encoded to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
