//! Colour maps for heights and ids.

/// Turbo-like colour for `t` in `[0, 1]` (clamped): blue (low) to red (high).
pub fn height_color(t: f32) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    // A piecewise-linear approximation of turbo through 5 stops.
    const STOPS: [[f32; 3]; 5] = [
        [48.0, 18.0, 59.0],
        [40.0, 188.0, 235.0],
        [164.0, 252.0, 60.0],
        [251.0, 128.0, 34.0],
        [122.0, 4.0, 3.0],
    ];
    let x = t * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| (STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f) as u8;
    [c(0), c(1), c(2)]
}

/// A distinct colour per id (golden-angle hues).
pub fn id_color(id: u32) -> [u8; 3] {
    let hue = (id as f32 * 0.618_034).fract() * 6.0;
    let sector = hue.floor() as u32 % 6;
    let f = hue.fract();
    let (hi, lo) = (230.0, 60.0);
    let up = lo + (hi - lo) * f;
    let down = hi - (hi - lo) * f;
    let [r, g, b] = match sector {
        0 => [hi, up, lo],
        1 => [down, hi, lo],
        2 => [lo, hi, up],
        3 => [lo, down, hi],
        4 => [up, lo, hi],
        _ => [hi, lo, down],
    };
    [r as u8, g as u8, b as u8]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_defined_for_any_input() {
        assert_eq!(height_color(f32::NAN), height_color(0.0));
        assert_ne!(height_color(0.0), height_color(1.0));
        assert_ne!(id_color(1), id_color(2));
    }
}
