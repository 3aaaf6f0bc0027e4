//! The AVX2 kernel of a map's splined cells: the positions of a run of whole cells, two pixels
//! per instruction, chosen at run time on x86-64 CPUs that have AVX2.
//!
//! It computes exactly what the scalar code in `map/mod.rs` computes (`spline`: the same
//! products, summed in the same order, without fused multiply-adds, then rounded to `f32`), so
//! the map does not depend on the CPU. `unsafe` is needed for the stores into the map's
//! unwritten memory, at offsets checked against its length first.
#![allow(unsafe_code)]

use super::NODE_SPACING;
use std::arch::x86_64::*;

/// Writes the positions of `out.len() / NODE_SPACING` whole cells, cell `k` splined across the
/// four node values `across[k..k + 4]` with the weights of each of its pixels (`weights[p]`
/// for its pixel `p`). Returns `false`, doing nothing, where the CPU lacks AVX2; a piece of
/// `out` shorter than a cell at its end is left to the caller.
pub(super) fn spline_cells(
    across: &[[f64; 2]],
    weights: &[[f64; 4]; NODE_SPACING],
    out: &mut [[f32; 2]],
) -> bool {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return false;
    }
    let cells = out.len() / NODE_SPACING;
    assert!(
        across.len() >= cells + 3,
        "{cells} cells need {} node values, not {}",
        cells + 3,
        across.len()
    );
    // SAFETY: the CPU has AVX2 (checked above).
    unsafe { spline_cells_avx2(across, weights, &mut out[..cells * NODE_SPACING]) };
    true
}

#[target_feature(enable = "avx2")]
fn spline_cells_avx2(
    across: &[[f64; 2]],
    weights: &[[f64; 4]; NODE_SPACING],
    out: &mut [[f32; 2]],
) {
    // For each pair of pixels (2p, 2p + 1) and each of the four taps m, the lanes
    // (x, y, x, y) of the two pixels' weights.
    let pairs: [[__m256d; 4]; NODE_SPACING / 2] = std::array::from_fn(|p| {
        std::array::from_fn(|m| {
            let (a, b) = (weights[2 * p][m], weights[2 * p + 1][m]);
            _mm256_setr_pd(a, a, b, b)
        })
    });
    for (k, cell) in out.chunks_exact_mut(NODE_SPACING).enumerate() {
        let taps: [__m256d; 4] = std::array::from_fn(|m| {
            let [x, y] = across[k + m];
            _mm256_setr_pd(x, y, x, y)
        });
        // spline(): ((w0 a + w1 b) + w2 c) + w3 d, lane by lane.
        let two = pairs.map(|w| {
            let sum = _mm256_add_pd(
                _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(w[0], taps[0]), _mm256_mul_pd(w[1], taps[1])),
                    _mm256_mul_pd(w[2], taps[2]),
                ),
                _mm256_mul_pd(w[3], taps[3]),
            );
            // Rounded to nearest, as `as f32` does (the default MXCSR rounding).
            _mm256_cvtpd_ps(sum)
        });
        let first = _mm256_set_m128(two[1], two[0]);
        let second = _mm256_set_m128(two[3], two[2]);
        let at = cell.as_mut_ptr().cast::<f32>();
        // SAFETY: `cell` is NODE_SPACING = 8 positions of two f32 each, 16 f32 in all: the
        // two unaligned 8-float stores fill it exactly.
        unsafe {
            _mm256_storeu_ps(at, first);
            _mm256_storeu_ps(at.add(8), second);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::catmull_rom;

    #[test]
    fn the_kernel_writes_the_scalar_splines_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let weights: [[f64; 4]; NODE_SPACING] =
            std::array::from_fn(|k| catmull_rom(k as f64 / NODE_SPACING as f64));
        // Node values of every size and sign, with fractions that round differently to f32.
        let across: Vec<[f64; 2]> = (0..40)
            .map(|i| {
                let t = f64::from(i) * 0.618_033_988_749_895;
                [
                    (t * 977.123_456_789).sin() * 4000.0 + 0.123_456_789,
                    (t * 13.7).cos() * 1e-3 - f64::from(i) * 77.7,
                ]
            })
            .collect();
        for cells in [1, 2, 5, 37] {
            // A piece past the whole cells, which the kernel must leave alone.
            let len = cells * NODE_SPACING + 3;
            let mut out = vec![[-7.0f32; 2]; len];
            assert!(spline_cells(&across, &weights, &mut out));
            for (i, got) in out.iter().enumerate() {
                let (k, p) = (i / NODE_SPACING, i % NODE_SPACING);
                let want = if k < cells {
                    let [x, y] = super::super::spline(&across[k..k + 4], &weights[p]);
                    [x as f32, y as f32]
                } else {
                    [-7.0, -7.0]
                };
                assert_eq!(
                    got.map(f32::to_bits),
                    want.map(f32::to_bits),
                    "{cells} cells, pixel {i}"
                );
            }
        }
    }
}
