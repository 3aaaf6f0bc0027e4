// The corrected view, drawn by the GPU: every fragment is an output pixel of the view
// (perspective, cylindrical, equirectangular or an ideal fisheye); lut-core's table.wgsl,
// prepended, turns it into a ray and the ray into the photo position through the stored
// table (base model + B-spline residual, as the CPU evaluates it), and the photo is sampled
// there with the chosen method. Nothing is filtered by the hardware (textureLoad only), so
// nearest, bilinear, bicubic and area mean what they mean in lut-core's remap (area reads the
// photo texture's mip levels, lut-core's `area_pyramid`, and takes each screen pixel's
// footprint from the positions of its neighbours on the screen; the plan is lut-core's
// AREA_WGSL).

struct Params {
    view: View,             // the view (lut-core's table.wgsl)
    photo: vec2<f32>,       // the photo's size, pixels (the texture may be a smaller copy)
    interpolation: u32,     // 0 nearest, 1 bilinear, 2 bicubic, 3 area
    levels: u32,            // the photo texture's mip levels (textureNumLevels needs more than WebGL2)
    fill: vec4<f32>,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var table_grid: texture_2d<f32>;
@group(0) @binding(2) var photo: texture_2d<f32>;
@group(0) @binding(3) var<uniform> table: Table;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

// One triangle that covers the callback's viewport.
@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> VertexOut {
    let x = f32(i32(index & 1u) * 4 - 1);
    let y = f32(i32(index >> 1u) * 4 - 1);
    var out: VertexOut;
    out.position = vec4<f32>(x, y, 0.0, 1.0);
    out.uv = vec2<f32>((x + 1.0) * 0.5, (1.0 - y) * 0.5);
    return out;
}

fn texel(p: vec2<i32>) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(photo));
    return textureLoad(photo, clamp(p, vec2<i32>(0), size - 1), 0);
}

fn cubic_weights(t: f32) -> vec4<f32> {
    // Catmull-Rom (a = -0.5), the taps at -1, 0, 1, 2.
    let t2 = t * t;
    let t3 = t2 * t;
    return vec4<f32>(
        -0.5 * t3 + t2 - 0.5 * t,
        1.5 * t3 - 2.5 * t2 + 1.0,
        -1.5 * t3 + 2.0 * t2 + 0.5 * t,
        0.5 * t3 - 0.5 * t2,
    );
}

fn sample_photo(p: vec2<f32>) -> vec4<f32> {
    if params.interpolation == 0u {
        return texel(vec2<i32>(floor(p + 0.5)));
    }
    let base = floor(p);
    let f = p - base;
    let b = vec2<i32>(base);
    // Bilinear, and area's pixels whose footprint needs no more (see `area`).
    if params.interpolation == 1u || params.interpolation == 3u {
        let top = mix(texel(b), texel(b + vec2<i32>(1, 0)), f.x);
        let bottom = mix(texel(b + vec2<i32>(0, 1)), texel(b + vec2<i32>(1, 1)), f.x);
        return mix(top, bottom, f.y);
    }
    let wx = cubic_weights(f.x);
    let wy = cubic_weights(f.y);
    var sum = vec4<f32>(0.0);
    for (var j = 0; j < 4; j++) {
        var row = vec4<f32>(0.0);
        for (var i = 0; i < 4; i++) {
            row += wx[i] * texel(b + vec2<i32>(i - 1, j - 1));
        }
        sum += wy[j] * row;
    }
    return clamp(sum, vec4<f32>(0.0), vec4<f32>(1.0));
}

// The position in the photo texture (which may be a smaller copy of the photo) that view
// pixel `pixel` shows; z = 0 where it shows nothing.
fn texture_position(pixel: vec2<f32>) -> vec3<f32> {
    let plane = view_plane(params.view, pixel);
    if plane.z == 0.0 {
        return vec3<f32>(0.0);
    }
    let p = table_position(plane.xy);
    if p.z == 0.0 || any(p.xy < vec2<f32>(-0.5)) || any(p.xy > params.photo - 0.5) {
        return vec3<f32>(0.0);
    }
    let texture = vec2<f32>(textureDimensions(photo));
    return vec3<f32>((p.xy + 0.5) * texture / params.photo - 0.5, 1.0);
}

fn level_texel(p: vec2<i32>, level: u32) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(photo, level));
    return textureLoad(photo, clamp(p, vec2<i32>(0), size - 1), level);
}

fn level_bilinear(p: vec2<f32>, level: u32) -> vec4<f32> {
    let q = (p + 0.5) * exp2(-f32(level)) - 0.5;
    let base = floor(q);
    let f = q - base;
    let b = vec2<i32>(base);
    let top = mix(level_texel(b, level), level_texel(b + vec2<i32>(1, 0), level), f.x);
    let bottom = mix(
        level_texel(b + vec2<i32>(0, 1), level),
        level_texel(b + vec2<i32>(1, 1), level),
        f.x,
    );
    return mix(top, bottom, f.y);
}

// The mean of the photo over the footprint of the screen pixel at `pixel` (which shows q),
// whose neighbours on the screen are `ex` and `ey` away in view pixels; bilinear where the
// footprint's sides are below 1.5 texels.
fn area(pixel: vec2<f32>, q: vec2<f32>, ex: vec2<f32>, ey: vec2<f32>) -> vec4<f32> {
    let du = area_difference(texture_position(pixel - ex), texture_position(pixel + ex), q);
    let dv = area_difference(texture_position(pixel - ey), texture_position(pixel + ey), q);
    let plan = area_plan(du, dv, params.levels - 1u);
    if !plan.filtered {
        return sample_photo(q);
    }
    var sum = vec4<f32>(0.0);
    for (var j = 0u; j < plan.nv; j++) {
        for (var i = 0u; i < plan.nu; i++) {
            sum += level_bilinear(area_tap(plan, q, i, j), plan.level);
        }
    }
    return sum / f32(plan.nu * plan.nv);
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let pixel = in.uv * params.view.canvas - 0.5;
    // One screen pixel across and down, in view pixels (the view may be drawn smaller or
    // larger than its canvas); taken here, in uniform control flow.
    let ex = vec2<f32>(dpdx(pixel).x, 0.0);
    let ey = vec2<f32>(0.0, dpdy(pixel).y);
    let q = texture_position(pixel);
    if q.z == 0.0 {
        return params.fill;
    }
    if params.interpolation == 3u {
        return vec4<f32>(area(pixel, q.xy, ex, ey).rgb, 1.0);
    }
    return vec4<f32>(sample_photo(q.xy).rgb, 1.0);
}
