//! AVX2 kernels for 8-bit remapping, eight output pixels at a time, chosen at run time on
//! x86-64 CPUs that have AVX2.
//!
//! They compute exactly what the scalar code in `remap/mod.rs` computes (the same rounding, the
//! same fixed-point sums), so the output does not depend on the CPU; a group of eight pixels
//! that is not wholly inside the photo (the photo's edge, the map's NaN) goes to the scalar
//! code. This is the crate's only `unsafe` code: the loads and gathers below read memory
//! through raw pointers, at offsets checked against the slices' lengths first.
#![allow(unsafe_code)]

use super::Interpolation;
use std::arch::x86_64::*;

/// Whether the kernels can run on `data`, a `width x height` photo of `C`-channel pixels: the
/// CPU has AVX2 and every offset they compute fits an `i32`.
fn usable<const C: usize>(data: &[u8], (width, height): (usize, usize)) -> bool {
    (1..=4).contains(&C)
        && width >= 2
        && height >= 2
        && width < 1 << 22
        && height < 1 << 22
        && data.len() == width * height * C
        && data.len() < i32::MAX as usize / 2
        && std::arch::is_x86_feature_detected!("avx2")
}

/// Nearest or bilinear sampling of one output row: `coords` holds its positions and `out` its
/// `C`-channel pixels. Groups of eight pixels wholly inside the photo are sampled here with
/// the scalar code's arithmetic (`Sampler::nearest`, `u8::bilinear_fixed`); every other pixel
/// `i` is left to `fallback(i, pixel)`. Returns `false`, doing nothing, for bicubic, where AVX2
/// is missing, or where the photo is too large or small.
pub(super) fn remap_row<const C: usize, F: FnMut(usize, &mut [u8])>(
    interpolation: Interpolation,
    data: &[u8],
    size: (usize, usize),
    coords: &[[f32; 2]],
    out: &mut [u8],
    fallback: F,
) -> bool {
    if interpolation == Interpolation::Bicubic || !usable::<C>(data, size) {
        return false;
    }
    // SAFETY: the CPU has AVX2 (checked in `usable`).
    unsafe { remap_row_avx2::<C, F>(interpolation, data, size, coords, out, fallback) };
    true
}

#[target_feature(enable = "avx2")]
fn remap_row_avx2<const C: usize, F: FnMut(usize, &mut [u8])>(
    interpolation: Interpolation,
    data: &[u8],
    size: (usize, usize),
    coords: &[[f32; 2]],
    out: &mut [u8],
    fallback: F,
) {
    if interpolation == Interpolation::Nearest {
        for_each_group::<C, F>(coords, out, fallback, |c, dst| {
            nearest_eight::<C>(data, size, c, dst)
        });
    } else if C == 1 {
        for_each_group::<C, F>(coords, out, fallback, |c, dst| {
            bilinear_eight_one(data, size, c, dst)
        });
    } else {
        for_each_group::<C, F>(coords, out, fallback, |c, dst| {
            bilinear_eight::<C>(data, size, c, dst)
        });
    }
}

/// Runs `eight` on every whole group of eight pixels, and `fallback` on each pixel of the
/// groups it declines and of the row's last, partial group.
#[inline]
#[target_feature(enable = "avx2")]
fn for_each_group<const C: usize, F: FnMut(usize, &mut [u8])>(
    coords: &[[f32; 2]],
    out: &mut [u8],
    mut fallback: F,
    mut eight: impl FnMut(&[[f32; 2]; 8], &mut [u8]) -> bool,
) {
    let groups = coords.len() / 8;
    for g in 0..groups {
        // The map streams from memory: ask for its positions a few groups ahead.
        _mm_prefetch::<_MM_HINT_T0>(coords.as_ptr().wrapping_add(g * 8 + 256).cast());
        let c: &[[f32; 2]; 8] = coords[g * 8..g * 8 + 8].try_into().expect("eight");
        let dst = &mut out[g * 8 * C..(g + 1) * 8 * C];
        if !eight(c, dst) {
            for (k, px) in dst.chunks_exact_mut(C).enumerate() {
                fallback(g * 8 + k, px);
            }
        }
    }
    for (k, px) in out[groups * 8 * C..].chunks_exact_mut(C).enumerate() {
        fallback(groups * 8 + k, px);
    }
}

/// The x and y coordinates of eight positions, in pixel order.
#[inline]
#[target_feature(enable = "avx2")]
fn load_positions(c: &[[f32; 2]; 8]) -> (__m256, __m256) {
    // SAFETY: `c` is 16 contiguous f32; unaligned loads.
    let (a, b) = unsafe {
        let p = c.as_ptr().cast::<f32>();
        (_mm256_loadu_ps(p), _mm256_loadu_ps(p.add(8)))
    };
    // a = x0 y0 x1 y1 | x2 y2 x3 y3 and b = x4 y4 x5 y5 | x6 y6 x7 y7, so the even and odd
    // elements of each half are x0 x1 x4 x5 | x2 x3 x6 x7 (and the same for y); swapping the
    // middle 64-bit quarters puts them in order.
    let x = _mm256_shuffle_ps::<0b10_00_10_00>(a, b);
    let y = _mm256_shuffle_ps::<0b11_01_11_01>(a, b);
    let order =
        |v: __m256| _mm256_castpd_ps(_mm256_permute4x64_pd::<0b11_01_10_00>(_mm256_castps_pd(v)));
    (order(x), order(y))
}

/// `v * C` for `C` in 1..=4.
#[inline]
#[target_feature(enable = "avx2")]
fn times_channels<const C: usize>(v: __m256i) -> __m256i {
    match C {
        1 => v,
        2 => _mm256_slli_epi32::<1>(v),
        3 => _mm256_add_epi32(v, _mm256_slli_epi32::<1>(v)),
        _ => _mm256_slli_epi32::<2>(v),
    }
}

/// `lo <= v <= hi` for every lane, as signed 32-bit integers.
#[inline]
#[target_feature(enable = "avx2")]
fn all_within(v: __m256i, lo: i32, hi: i32) -> bool {
    let below = _mm256_cmpgt_epi32(_mm256_set1_epi32(lo), v);
    let above = _mm256_cmpgt_epi32(v, _mm256_set1_epi32(hi));
    _mm256_testz_si256(_mm256_or_si256(below, above), _mm256_set1_epi32(-1)) == 1
}

/// The four bytes at `data[offset..offset + 4]` for each lane's offset, which the caller has
/// checked lie in `data`.
#[inline]
#[target_feature(enable = "avx2")]
fn gather(data: &[u8], offsets: __m256i) -> __m256i {
    // SAFETY: every lane's four bytes lie in `data` (the caller's bounds check).
    unsafe { _mm256_i32gather_epi32::<1>(data.as_ptr().cast::<i32>(), offsets) }
}

/// The `pshufb` indices that pack, within each 128-bit half, the first `C` bytes of each
/// 4-byte lane to the front.
struct Packing<const C: usize>;

impl<const C: usize> Packing<C> {
    const INDICES: [i8; 32] = {
        let mut idx = [-1i8; 32];
        let mut k = 0;
        while k < 8 * C {
            let (half, p, c) = (k / (4 * C), k % (4 * C) / C, k % C);
            idx[half * 16 + p * C + c] = (p * 4 + c) as i8;
            k += 1;
        }
        idx
    };
}

/// Writes the eight pixels' bytes, the first `C` of each lane's four, in order, to
/// `dst[..8 * C]`.
#[inline]
#[target_feature(enable = "avx2")]
fn store_pixels<const C: usize>(v: __m256i, dst: &mut [u8]) {
    let v = if C == 4 {
        v
    } else {
        // SAFETY: 32 bytes into a 32-byte vector.
        let idx = unsafe { _mm256_loadu_si256(Packing::<C>::INDICES.as_ptr().cast()) };
        _mm256_shuffle_epi8(v, idx)
    };
    let mut bytes = [0u8; 32];
    // SAFETY: 32 bytes into a 32-byte array; unaligned store.
    unsafe { _mm256_storeu_si256(bytes.as_mut_ptr().cast(), v) };
    // Half 0 holds pixels 0-3 and half 1 pixels 4-7, 4 * C bytes each.
    dst[..4 * C].copy_from_slice(&bytes[..4 * C]);
    dst[4 * C..8 * C].copy_from_slice(&bytes[16..16 + 4 * C]);
}

/// The positions of eight pixels rounded to 1/256 pixel, and the offset of each one's top-left
/// tap, where all four taps of each lie on the photo (`u8::bilinear_fixed`'s tests); `None`
/// if any does not.
#[inline]
#[target_feature(enable = "avx2")]
fn bilinear_taps<const C: usize>(
    data: &[u8],
    (width, height): (usize, usize),
    c: &[[f32; 2]; 8],
) -> Option<(__m256i, __m256i, __m256i)> {
    let (x, y) = load_positions(c);
    // `bilinear_fixed`'s tests: x >= 0 and y >= 0 (false for NaN), then the position rounded
    // to 1/256 pixel (a multiplication and an addition, each rounded, as in the scalar code)
    // must leave a pixel to its right and below.
    let zero = _mm256_setzero_ps();
    let nonnegative = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_GE_OQ>(x, zero),
        _mm256_cmp_ps::<_CMP_GE_OQ>(y, zero),
    );
    if _mm256_movemask_ps(nonnegative) != 0xff {
        return None;
    }
    let q = |v: __m256| {
        _mm256_cvttps_epi32(_mm256_add_ps(
            _mm256_mul_ps(v, _mm256_set1_ps(256.0)),
            _mm256_set1_ps(0.5),
        ))
    };
    let (xq, yq) = (q(x), q(y));
    // Out-of-range conversions give i32::MIN, which fails these tests too.
    if !all_within(xq, 0, ((width as i32 - 1) << 8) - 1)
        || !all_within(yq, 0, ((height as i32 - 1) << 8) - 1)
    {
        return None;
    }
    let stride = (width * C) as i32;
    let offsets = _mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_srli_epi32::<8>(yq), _mm256_set1_epi32(stride)),
        times_channels::<C>(_mm256_srli_epi32::<8>(xq)),
    );
    // Each tap is read as four bytes, so the last one read ends C bytes past the bottom-right
    // tap's start: stop where that would leave the photo.
    if !all_within(offsets, 0, data.len() as i32 - stride - C as i32 - 4) {
        return None;
    }
    Some((xq, yq, offsets))
}

/// `bilinear_eight` for one-channel photos (the planes of a video frame): each pixel's two
/// pairs of neighbouring taps are read as two 16-bit loads, not four gathers.
#[inline]
#[target_feature(enable = "avx2")]
fn bilinear_eight_one(
    data: &[u8],
    (width, height): (usize, usize),
    c: &[[f32; 2]; 8],
    dst: &mut [u8],
) -> bool {
    let Some((xq, yq, offsets)) = bilinear_taps::<1>(data, (width, height), c) else {
        return false;
    };
    let mut at = [0i32; 8];
    // SAFETY: 32 bytes into a 32-byte array; unaligned store.
    unsafe { _mm256_storeu_si256(at.as_mut_ptr().cast(), offsets) };
    let (mut top, mut bottom) = ([0i32; 8], [0i32; 8]);
    let p = data.as_ptr();
    for k in 0..8 {
        let o = at[k] as usize;
        // SAFETY: `bilinear_taps` checked that o + width + 1 (the bottom-right tap) and more
        // lie in `data`; unaligned 16-bit loads.
        unsafe {
            top[k] = i32::from(p.add(o).cast::<u16>().read_unaligned());
            bottom[k] = i32::from(p.add(o + width).cast::<u16>().read_unaligned());
        }
    }
    // SAFETY: 32-byte loads from 32-byte arrays.
    let (top, bottom) = unsafe {
        (
            _mm256_loadu_si256(top.as_ptr().cast()),
            _mm256_loadu_si256(bottom.as_ptr().cast()),
        )
    };
    let fraction = _mm256_set1_epi32(255);
    let (fx, fy) = (
        _mm256_and_si256(xq, fraction),
        _mm256_and_si256(yq, fraction),
    );
    // Each 16-bit pair is (left, right) in little-endian order: a (256 - fx) + b fx as
    // (a << 8) + (b - a) fx, as in the scalar code.
    let lerp = |pair: __m256i| {
        let a = _mm256_and_si256(pair, fraction);
        let b = _mm256_srli_epi32::<8>(pair);
        _mm256_add_epi32(
            _mm256_slli_epi32::<8>(a),
            _mm256_mullo_epi32(_mm256_sub_epi32(b, a), fx),
        )
    };
    let (t, b) = (lerp(top), lerp(bottom));
    let sum = _mm256_add_epi32(
        _mm256_slli_epi32::<8>(t),
        _mm256_mullo_epi32(_mm256_sub_epi32(b, t), fy),
    );
    let v = _mm256_srli_epi32::<16>(_mm256_add_epi32(sum, _mm256_set1_epi32(1 << 15)));
    // Eight i32 lanes to bytes: pixels 0-3 lead the first 128-bit half, 4-7 the second.
    let words = _mm256_packus_epi32(v, v);
    let bytes = _mm256_packus_epi16(words, words);
    let mut out = [0u8; 32];
    // SAFETY: 32 bytes into a 32-byte array; unaligned store.
    unsafe { _mm256_storeu_si256(out.as_mut_ptr().cast(), bytes) };
    dst[..4].copy_from_slice(&out[..4]);
    dst[4..8].copy_from_slice(&out[16..20]);
    true
}

/// Bilinear sampling of eight pixels, all four taps of each on the photo: `u8::bilinear_fixed`
/// for each, into `dst` (`8 * C` bytes). `false`, writing nothing, if any is not.
#[inline]
#[target_feature(enable = "avx2")]
fn bilinear_eight<const C: usize>(
    data: &[u8],
    (width, height): (usize, usize),
    c: &[[f32; 2]; 8],
    dst: &mut [u8],
) -> bool {
    let Some((xq, yq, offsets)) = bilinear_taps::<C>(data, (width, height), c) else {
        return false;
    };
    let stride = (width * C) as i32;
    let c = _mm256_set1_epi32(C as i32);
    let s = _mm256_set1_epi32(stride);
    let tl = gather(data, offsets);
    let tr = gather(data, _mm256_add_epi32(offsets, c));
    let bl = gather(data, _mm256_add_epi32(offsets, s));
    let br = gather(data, _mm256_add_epi32(offsets, _mm256_add_epi32(s, c)));

    let fraction = _mm256_set1_epi32(255);
    let (fx, fy) = (
        _mm256_and_si256(xq, fraction),
        _mm256_and_si256(yq, fraction),
    );
    // Horizontal weights as i16 pairs (256 - fx, fx), one pair per pixel's 32-bit lane.
    let wx = _mm256_or_si256(
        _mm256_sub_epi32(_mm256_set1_epi32(256), fx),
        _mm256_slli_epi32::<16>(fx),
    );
    // a (256 - fx) + b fx = (a << 8) + (b - a) fx, exactly, for each channel of a row's two
    // taps; the result holds the pixels {p, p + 4} for p = 0..4 (a 128-bit half each), four
    // i32 channels each.
    let z = _mm256_setzero_si256();
    let rows = |left: __m256i, right: __m256i| {
        let (l_lo, l_hi) = (_mm256_unpacklo_epi8(left, z), _mm256_unpackhi_epi8(left, z));
        let (r_lo, r_hi) = (
            _mm256_unpacklo_epi8(right, z),
            _mm256_unpackhi_epi8(right, z),
        );
        [
            _mm256_madd_epi16(
                _mm256_unpacklo_epi16(l_lo, r_lo),
                _mm256_shuffle_epi32::<0x00>(wx),
            ),
            _mm256_madd_epi16(
                _mm256_unpackhi_epi16(l_lo, r_lo),
                _mm256_shuffle_epi32::<0x55>(wx),
            ),
            _mm256_madd_epi16(
                _mm256_unpacklo_epi16(l_hi, r_hi),
                _mm256_shuffle_epi32::<0xaa>(wx),
            ),
            _mm256_madd_epi16(
                _mm256_unpackhi_epi16(l_hi, r_hi),
                _mm256_shuffle_epi32::<0xff>(wx),
            ),
        ]
    };
    let top = rows(tl, tr);
    let bottom = rows(bl, br);
    let fys = [
        _mm256_shuffle_epi32::<0x00>(fy),
        _mm256_shuffle_epi32::<0x55>(fy),
        _mm256_shuffle_epi32::<0xaa>(fy),
        _mm256_shuffle_epi32::<0xff>(fy),
    ];
    // (top << 8) + (bottom - top) fy + 2^15, shifted down by 16: the scalar code's sum.
    let half = _mm256_set1_epi32(1 << 15);
    let v: [__m256i; 4] = std::array::from_fn(|k| {
        let sum = _mm256_add_epi32(
            _mm256_slli_epi32::<8>(top[k]),
            _mm256_mullo_epi32(_mm256_sub_epi32(bottom[k], top[k]), fys[k]),
        );
        _mm256_srli_epi32::<16>(_mm256_add_epi32(sum, half))
    });
    // Pixels {0, 1 | 4, 5} and {2, 3 | 6, 7} as i16, then all eight as bytes in order.
    let packed = _mm256_packus_epi16(
        _mm256_packs_epi32(v[0], v[1]),
        _mm256_packs_epi32(v[2], v[3]),
    );
    store_pixels::<C>(packed, dst);
    true
}

/// Nearest-pixel sampling of eight pixels, each on the photo: `Sampler::nearest` for each,
/// into `dst` (`8 * C` bytes). `false`, writing nothing, if any is not (or is NaN).
#[inline]
#[target_feature(enable = "avx2")]
fn nearest_eight<const C: usize>(
    data: &[u8],
    (width, height): (usize, usize),
    c: &[[f32; 2]; 8],
    dst: &mut [u8],
) -> bool {
    let (x, y) = load_positions(c);
    // `Sampler::nearest` truncates x + 0.5 and clamps it to the photo; here every lane must
    // land on the photo without clamping (NaN and out-of-range conversions give i32::MIN).
    let half = _mm256_set1_ps(0.5);
    let xi = _mm256_cvttps_epi32(_mm256_add_ps(x, half));
    let yi = _mm256_cvttps_epi32(_mm256_add_ps(y, half));
    if !all_within(xi, 0, width as i32 - 1) || !all_within(yi, 0, height as i32 - 1) {
        return false;
    }
    let offsets = _mm256_add_epi32(
        _mm256_mullo_epi32(yi, _mm256_set1_epi32((width * C) as i32)),
        times_channels::<C>(xi),
    );
    if !all_within(offsets, 0, data.len() as i32 - 4) {
        return false;
    }
    store_pixels::<C>(gather(data, offsets), dst);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::remap::{Channel, Sampler};

    /// Pseudo-random bytes.
    fn noise(n: usize, seed: u32) -> Vec<u8> {
        (0..n as u32)
            .map(|i| ((i ^ seed).wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect()
    }

    /// Positions over the whole photo and a pixel past it, on and off the 1/256 grid, with
    /// whole groups of eight inside (most), at the edges and NaN.
    fn positions(n: usize, (w, h): (usize, usize)) -> Vec<[f32; 2]> {
        (0..n)
            .map(|i| {
                let t = i as f32 * 0.618_034;
                let group = i / 8;
                match group % 5 {
                    // Integer and half positions, the last column and row included.
                    0 => [(i % w) as f32, ((i / w) % h) as f32 * 0.5],
                    // Near the bottom-right corner.
                    1 => [w as f32 - 1.0 - (t % 1.5), h as f32 - 1.0 - (t * 3.0 % 1.5)],
                    2 if i % 8 == 3 => [f32::NAN, 0.0],
                    // Wholly inside.
                    3 => [(t * 7.3) % (w as f32 - 1.01), (t * 3.1) % (h as f32 - 1.01)],
                    _ => [
                        (t * 7.3) % (w as f32 + 1.0) - 0.7,
                        (t * 3.1) % (h as f32 + 1.0) - 0.7,
                    ],
                }
            })
            .collect()
    }

    /// What the kernels wrote, with `None` where they left the pixel to the fallback.
    fn run<const C: usize>(
        interpolation: Interpolation,
        data: &[u8],
        size: (usize, usize),
        coords: &[[f32; 2]],
    ) -> Vec<Option<Vec<u8>>> {
        let mut out = vec![0u8; coords.len() * C];
        let mut left = vec![false; coords.len()];
        assert!(remap_row::<C, _>(
            interpolation,
            data,
            size,
            coords,
            &mut out,
            |i, px| {
                assert_eq!(px.len(), C);
                left[i] = true;
            }
        ));
        out.chunks(C)
            .zip(left)
            .map(|(px, left)| (!left).then(|| px.to_vec()))
            .collect()
    }

    fn check<const C: usize>() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        for size in [(37, 23), (2, 2), (9, 3)] {
            let data = noise(size.0 * size.1 * C, C as u32);
            let coords = positions(803, size);
            let sampler = Sampler {
                data: &data,
                width: size.0,
                height: size.1,
                channels: C,
                max: 255.0,
                integer: true,
            };
            let bilinear = run::<C>(Interpolation::Bilinear, &data, size, &coords);
            let nearest = run::<C>(Interpolation::Nearest, &data, size, &coords);
            let (mut simd_bilinear, mut simd_nearest) = (0, 0);
            for (i, &[x, y]) in coords.iter().enumerate() {
                if let Some(px) = &bilinear[i] {
                    let mut scalar = [0u8; C];
                    assert!(u8::bilinear_fixed::<C>(&data, size, x, y, &mut scalar));
                    assert_eq!(px[..], scalar[..], "bilinear at ({x}, {y}), {size:?}");
                    simd_bilinear += 1;
                }
                if let Some(px) = &nearest[i] {
                    assert_eq!(px[..], sampler.nearest(x, y)[..], "nearest at ({x}, {y})");
                    simd_nearest += 1;
                }
            }
            // The kernels must have done much of the work where the photo is not tiny.
            if size == (37, 23) {
                assert!(simd_bilinear > coords.len() / 4, "{simd_bilinear} {size:?}");
                assert!(simd_nearest > coords.len() / 2, "{simd_nearest} {size:?}");
            }
        }
    }

    #[test]
    fn kernels_compute_what_the_scalar_code_computes() {
        check::<1>();
        check::<2>();
        check::<3>();
        check::<4>();
    }
}
