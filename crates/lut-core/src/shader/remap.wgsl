// `remap` on the GPU (lut-core's `gpu` feature): the photo and the output are the CPU's own
// bytes (no conversion before or after), and each invocation writes four output pixels (whole
// words), sampling the photo with the same arithmetic as the CPU path in remap.rs: nearest,
// 8-bit bilinear in fixed point (1/256 pixel) where all four taps are on the photo and in
// floating point at its edge, Catmull-Rom bicubic, and area (antialiased: remap/area.rs, the
// same footprints, taps and pyramid; the plan is lut-core's shader/area.wgsl). Where to sample comes from
// `source_position(k)`, which the shader that includes this defines: from a map's positions
// (map_input.wgsl) or from a view and a table (view_input.wgsl).

struct Params {
    source_width: u32,
    source_height: u32,
    pixels: u32,         // output pixels, width x height
    channels: u32,       // 1 to 4, bytes per pixel of photo and output
    interpolation: u32,  // 0 nearest, 1 bilinear, 2 bicubic, 3 area
    fill: u32,           // the fill's channels, byte k at bits 8k
    width: u32,          // output width
    _pad1: u32,
};

@group(0) @binding(0) var<uniform> params: Params;
// The photo's bytes, row-major, `channels` per pixel, four to a word (byte k at bits 8k).
@group(0) @binding(1) var<storage, read> source: array<u32>;
// The output's bytes, like the photo's.
@group(0) @binding(3) var<storage, read_write> output: array<u32>;
// The photo's box-filtered pyramid for area sampling (remap/area.rs, `Pyramid::words`): the
// level count, each level's offset (words), width and height, then the texels' f32 bits.
@group(0) @binding(6) var<storage, read> pyramid: array<u32>;

const WEIGHT_BITS: u32 = 8u;

fn source_byte(k: u32) -> u32 {
    return (source[k >> 2u] >> ((k & 3u) * 8u)) & 255u;
}

// The channels of photo pixel (x, y); unused channels are zero.
fn pixel(x: u32, y: u32) -> vec4<i32> {
    let k = (y * params.source_width + x) * params.channels;
    var v = vec4<i32>(0);
    for (var c = 0u; c < params.channels; c++) {
        v[c] = i32(source_byte(k + c));
    }
    return v;
}

fn texel(x: i32, y: i32) -> vec4<f32> {
    let cx = u32(clamp(x, 0, i32(params.source_width) - 1));
    let cy = u32(clamp(y, 0, i32(params.source_height) - 1));
    return vec4<f32>(pixel(cx, cy));
}

// Channel sums rounded and clamped to 0..255, as the CPU's `store_one`.
fn store(acc: vec4<f32>) -> vec4<u32> {
    return vec4<u32>(clamp(acc + 0.5, vec4<f32>(0.0), vec4<f32>(255.0)));
}

fn nearest(p: vec2<f32>) -> vec4<u32> {
    let q = vec2<i32>(p + 0.5);
    let x = u32(clamp(q.x, 0, i32(params.source_width) - 1));
    let y = u32(clamp(q.y, 0, i32(params.source_height) - 1));
    return vec4<u32>(pixel(x, y));
}

fn bilinear(p: vec2<f32>) -> vec4<u32> {
    if p.x >= 0.0 && p.y >= 0.0 {
        let xq = u32(p.x * 256.0 + 0.5);
        let yq = u32(p.y * 256.0 + 0.5);
        let xi = xq >> WEIGHT_BITS;
        let yi = yq >> WEIGHT_BITS;
        if xi + 1u < params.source_width && yi + 1u < params.source_height {
            let fx = i32(xq & 255u);
            let fy = i32(yq & 255u);
            let t0 = pixel(xi, yi);
            let t1 = pixel(xi + 1u, yi);
            let b0 = pixel(xi, yi + 1u);
            let b1 = pixel(xi + 1u, yi + 1u);
            let top = (t0 << vec4<u32>(WEIGHT_BITS)) + (t1 - t0) * fx;
            let bottom = (b0 << vec4<u32>(WEIGHT_BITS)) + (b1 - b0) * fx;
            let sum = (top << vec4<u32>(WEIGHT_BITS)) + (bottom - top) * fy + (1 << 15u);
            return vec4<u32>(sum >> vec4<u32>(16u));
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

fn bicubic(p: vec2<f32>) -> vec4<u32> {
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

// Bilinear in floating point, the CPU's `bilinear_photo` (taps repeated from the border).
fn bilinear_f32(p: vec2<f32>) -> vec4<f32> {
    let base = floor(p);
    let f = p - base;
    let x0 = i32(base.x);
    let y0 = i32(base.y);
    let t = texel(x0, y0) + f.x * (texel(x0 + 1, y0) - texel(x0, y0));
    let b = texel(x0, y0 + 1) + f.x * (texel(x0 + 1, y0 + 1) - texel(x0, y0 + 1));
    return t + f.y * (b - t);
}

fn level_texel(level: u32, x: i32, y: i32) -> vec4<f32> {
    let info = 1u + 3u * (level - 1u);
    let w = pyramid[info + 1u];
    let h = pyramid[info + 2u];
    let cx = u32(clamp(x, 0, i32(w) - 1));
    let cy = u32(clamp(y, 0, i32(h) - 1));
    let at = pyramid[info] + (cy * w + cx) * params.channels;
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < params.channels; c++) {
        v[c] = bitcast<f32>(pyramid[at + c]);
    }
    return v;
}

// Bilinear on level `level` (from 1) at the photo's position p, as area.rs's `bilinear`.
fn level_bilinear(level: u32, p: vec2<f32>) -> vec4<f32> {
    let q = (p + 0.5) * exp2(-f32(level)) - 0.5;
    let base = floor(q);
    let f = q - base;
    let x0 = i32(base.x);
    let y0 = i32(base.y);
    let top = level_texel(level, x0, y0) * (1.0 - f.x) + level_texel(level, x0 + 1, y0) * f.x;
    let bottom = level_texel(level, x0, y0 + 1) * (1.0 - f.x)
        + level_texel(level, x0 + 1, y0 + 1) * f.x;
    return top * (1.0 - f.y) + bottom * f.y;
}

// Output pixel k at p: the mean of the photo over its footprint where a side of it is 1.5
// pixels or longer, else bilinear (remap/area.rs).
fn area(k: u32, p: vec2<f32>) -> vec4<u32> {
    let c = k % params.width;
    let r = k / params.width;
    let rows = params.pixels / params.width;
    let none = vec3<f32>(0.0);
    var left = none;
    var right = none;
    var up = none;
    var down = none;
    if c > 0u {
        left = source_position(k - 1u);
    }
    if c + 1u < params.width {
        right = source_position(k + 1u);
    }
    if r > 0u {
        up = source_position(k - params.width);
    }
    if r + 1u < rows {
        down = source_position(k + params.width);
    }
    let plan = area_plan(area_difference(left, right, p), area_difference(up, down, p), pyramid[0]);
    if !plan.filtered {
        return bilinear(p);
    }
    var acc = vec4<f32>(0.0);
    for (var j = 0u; j < plan.nv; j++) {
        for (var i = 0u; i < plan.nu; i++) {
            let at = area_tap(plan, p, i, j);
            if plan.level == 0u {
                acc += bilinear_f32(at);
            } else {
                acc += level_bilinear(plan.level, at);
            }
        }
    }
    return store(acc / f32(plan.nu * plan.nv));
}

// The channels of output pixel k.
fn sample(k: u32) -> vec4<u32> {
    let position = source_position(k);
    if position.z == 0.0 {
        return vec4<u32>(
            params.fill & 255u,
            (params.fill >> 8u) & 255u,
            (params.fill >> 16u) & 255u,
            params.fill >> 24u,
        );
    }
    let p = position.xy;
    switch params.interpolation {
        case 0u: {
            return nearest(p);
        }
        case 1u: {
            return bilinear(p);
        }
        case 3u: {
            return area(k, p);
        }
        default: {
            return bicubic(p);
        }
    }
}

// The invocation's index over all workgroups (laid out in rows of at most 65535).
fn invocation(group: vec3<u32>, groups: vec3<u32>, local: u32) -> u32 {
    return (group.y * groups.x + group.x) * 64u + local;
}

// Invocation `quad` writes output pixels 4 quad .. 4 quad + 3, the `channels` words they fill.
@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let quad = invocation(group, groups, local);
    if quad * 4u >= params.pixels {
        return;
    }
    var words = array<u32, 4>(0u, 0u, 0u, 0u);
    for (var p = 0u; p < 4u; p++) {
        let k = quad * 4u + p;
        if k < params.pixels {
            let v = sample(k);
            for (var c = 0u; c < params.channels; c++) {
                let b = p * params.channels + c;
                words[b >> 2u] |= v[c] << ((b & 3u) * 8u);
            }
        }
    }
    for (var w = 0u; w < params.channels; w++) {
        output[quad * params.channels + w] = words[w];
    }
}
