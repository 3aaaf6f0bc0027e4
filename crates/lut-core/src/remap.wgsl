// `remap` on the GPU (lut-core's `gpu` feature): one invocation per output pixel samples the
// photo at the map's position with the same arithmetic as the CPU path in remap.rs: nearest,
// 8-bit bilinear in fixed point (1/256 pixel) where all four taps are on the photo and in
// floating point at its edge, and Catmull-Rom bicubic. Pixels are RGBA8 packed in a u32,
// R in the low byte; unused channels are zero.

struct Params {
    source_width: u32,
    source_height: u32,
    width: u32,
    height: u32,
    interpolation: u32,  // 0 nearest, 1 bilinear, 2 bicubic
    fill: u32,           // packed like a pixel
    _pad0: u32,
    _pad1: u32,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> source: array<u32>;
// Source positions; x < -1 marks a pixel that shows nothing (the CPU's NaN).
@group(0) @binding(2) var<storage, read> positions: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> output: array<u32>;

const WEIGHT_BITS: u32 = 8u;
const ONE: i32 = 256;

fn unpack(word: u32) -> vec4<i32> {
    return vec4<i32>(
        i32(word & 255u),
        i32((word >> 8u) & 255u),
        i32((word >> 16u) & 255u),
        i32(word >> 24u),
    );
}

fn pack(v: vec4<u32>) -> u32 {
    return v.x | (v.y << 8u) | (v.z << 16u) | (v.w << 24u);
}

fn texel(x: i32, y: i32) -> vec4<f32> {
    let cx = u32(clamp(x, 0, i32(params.source_width) - 1));
    let cy = u32(clamp(y, 0, i32(params.source_height) - 1));
    return vec4<f32>(unpack(source[cy * params.source_width + cx]));
}

// A channel sum rounded and clamped to 0..255, as the CPU's `store_one`.
fn store(acc: vec4<f32>) -> u32 {
    let v = vec4<u32>(clamp(acc + 0.5, vec4<f32>(0.0), vec4<f32>(255.0)));
    return pack(v);
}

fn nearest(p: vec2<f32>) -> u32 {
    let q = vec2<i32>(p + 0.5);
    let x = u32(clamp(q.x, 0, i32(params.source_width) - 1));
    let y = u32(clamp(q.y, 0, i32(params.source_height) - 1));
    return source[y * params.source_width + x];
}

fn bilinear(p: vec2<f32>) -> u32 {
    if p.x >= 0.0 && p.y >= 0.0 {
        let xq = u32(p.x * 256.0 + 0.5);
        let yq = u32(p.y * 256.0 + 0.5);
        let xi = xq >> WEIGHT_BITS;
        let yi = yq >> WEIGHT_BITS;
        if xi + 1u < params.source_width && yi + 1u < params.source_height {
            let fx = i32(xq & 255u);
            let fy = i32(yq & 255u);
            let i = yi * params.source_width + xi;
            let t0 = unpack(source[i]);
            let t1 = unpack(source[i + 1u]);
            let b0 = unpack(source[i + params.source_width]);
            let b1 = unpack(source[i + params.source_width + 1u]);
            let top = (t0 << vec4<u32>(WEIGHT_BITS)) + (t1 - t0) * fx;
            let bottom = (b0 << vec4<u32>(WEIGHT_BITS)) + (b1 - b0) * fx;
            let sum = (top << vec4<u32>(WEIGHT_BITS)) + (bottom - top) * fy + (1 << 15u);
            return pack(vec4<u32>(sum >> vec4<u32>(16u)));
        }
    }
    // The edge: taps repeated from the border, in floating point.
    let base = floor(p);
    let f = p - base;
    let x0 = i32(base.x);
    let y0 = i32(base.y);
    var acc = vec4<f32>(0.0);
    let wy = vec2<f32>(1.0 - f.y, f.y);
    let wx = vec2<f32>(1.0 - f.x, f.x);
    for (var dy = 0; dy < 2; dy++) {
        for (var dx = 0; dx < 2; dx++) {
            let w = wx[dx] * wy[dy];
            if w != 0.0 {
                acc += w * texel(x0 + dx, y0 + dy);
            }
        }
    }
    return store(acc);
}

fn catmull_rom(t: f32) -> vec4<f32> {
    let t2 = t * t;
    let t3 = t2 * t;
    return vec4<f32>(
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    );
}

fn bicubic(p: vec2<f32>) -> u32 {
    let base = floor(p);
    let wx = catmull_rom(p.x - base.x);
    let wy = catmull_rom(p.y - base.y);
    let x0 = i32(base.x);
    let y0 = i32(base.y);
    var acc = vec4<f32>(0.0);
    for (var j = 0; j < 4; j++) {
        for (var i = 0; i < 4; i++) {
            acc += (wx[i] * wy[j]) * texel(x0 + i - 1, y0 + j - 1);
        }
    }
    return store(acc);
}

@compute @workgroup_size(16, 16)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let k = id.y * params.width + id.x;
    let p = positions[k];
    if p.x < -1.0 {
        output[k] = params.fill;
        return;
    }
    switch params.interpolation {
        case 0u: {
            output[k] = nearest(p);
        }
        case 1u: {
            output[k] = bilinear(p);
        }
        default: {
            output[k] = bicubic(p);
        }
    }
}
