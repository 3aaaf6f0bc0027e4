//! The interpolation kernel that maps (between their nodes) and remaps (between a photo's
//! pixels) share, kept apart so that neither imports the other for it.

/// Catmull-Rom weights for the taps at -1, 0, 1, 2 of a position `t` in [0, 1) (`f32` for
/// sampling photos, `f64` for [`Map`](crate::Map)'s node grid).
pub(crate) fn catmull_rom<T: num_traits::Float>(t: T) -> [T; 4] {
    let c = |v: f64| T::from(v).unwrap_or_else(T::zero);
    let (half, two, three, four, five) = (c(0.5), c(2.0), c(3.0), c(4.0), c(5.0));
    let t2 = t * t;
    let t3 = t2 * t;
    [
        half * (-t3 + two * t2 - t),
        half * (three * t3 - five * t2 + two),
        half * (-three * t3 + four * t2 + t),
        half * (t3 - t2),
    ]
}
