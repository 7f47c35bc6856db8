//! The viridis colormap: perceptually uniform and readable in grey and by
//! colour-blind readers, so a slice's brightness alone shows the field's
//! height.

/// Viridis at nine evenly spaced stops (matplotlib's values); between
/// stops the colour is interpolated linearly, which stays within a few
/// levels of the full 256-entry table.
const STOPS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x47, 0x2c, 0x7a],
    [0x3b, 0x51, 0x8b],
    [0x2c, 0x71, 0x8e],
    [0x21, 0x90, 0x8d],
    [0x27, 0xad, 0x81],
    [0x5c, 0xc8, 0x63],
    [0xaa, 0xdc, 0x32],
    [0xfd, 0xe7, 0x25],
];

/// The viridis colour of `t` in `[0, 1]` (clamped; NaN gives the low end),
/// dark violet at 0 to yellow at 1.
pub fn viridis(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|k| (a[k] as f64 + f * (b[k] as f64 - a[k] as f64)).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_brightness() {
        assert_eq!(viridis(0.0), STOPS[0]);
        assert_eq!(viridis(1.0), STOPS[8]);
        assert_eq!(viridis(2.0), STOPS[8]);
        assert_eq!(viridis(f64::NAN), STOPS[0]);
        let luma = |c: [u8; 3]| 0.3 * c[0] as f64 + 0.59 * c[1] as f64 + 0.11 * c[2] as f64;
        let mut last = -1.0;
        for k in 0..=100 {
            let l = luma(viridis(k as f64 / 100.0));
            assert!(l >= last - 0.5, "brightness rises with t");
            last = l;
        }
    }
}
