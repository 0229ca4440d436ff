//! The few colours the figures share, and a perceptually ordered colour map for the heat map.

use plotters::style::RGBColor;

/// Finger 1 (the paper's F, contact `s`).
pub(crate) const FINGER: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
/// The object's outline.
pub(crate) const OBJECT: RGBColor = RGBColor(40, 40, 40);
/// The object's fill.
pub(crate) const OBJECT_FILL: RGBColor = RGBColor(225, 225, 225);
/// Reference (true) configurations drawn dashed under an estimate.
pub(crate) const REFERENCE: RGBColor = RGBColor(110, 110, 110);
/// A grasp condition that holds.
pub(crate) const GOOD: RGBColor = RGBColor(44, 160, 44);
/// A grasp condition that fails.
pub(crate) const BAD: RGBColor = RGBColor(214, 39, 40);
/// The spokes that show how far a body has turned.
pub(crate) const SPOKE: RGBColor = RGBColor(148, 148, 148);
/// Target lines and markers.
pub(crate) const TARGET: RGBColor = RGBColor(148, 103, 189);

/// Viridis sampled at nine evenly spaced points, interpolated linearly in between.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour map at `x` in `[0, 1]` (clamped; NaN maps to 0).
pub(crate) fn viridis(x: f64) -> RGBColor {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    let f = x * (VIRIDIS.len() - 1) as f64;
    let i = (f.floor() as usize).min(VIRIDIS.len() - 2);
    let w = f - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + w * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
        // Brightness (green channel) increases along the map, as a reader expects.
        let g: Vec<u8> = (0..=20).map(|i| viridis(i as f64 / 20.0).1).collect();
        assert!(g.windows(2).all(|w| w[0] <= w[1]), "{g:?}");
    }
}
