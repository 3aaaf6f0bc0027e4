// The corrected view, drawn by the GPU: every fragment is an output pixel of the view
// (perspective, cylindrical, equirectangular or an ideal fisheye); lut-core's table.wgsl,
// prepended, turns it into a ray and the ray into the photo position through the stored
// table (base model + B-spline residual, as the CPU evaluates it), and the photo is sampled
// there with the chosen method. Nothing is filtered by the hardware (textureLoad only), so
// nearest, bilinear and bicubic mean what they mean in lut-core's remap.

struct Params {
    view: View,             // the view (lut-core's table.wgsl)
    photo: vec2<f32>,       // the photo's size, pixels (the texture may be a smaller copy)
    interpolation: u32,     // 0 nearest, 1 bilinear, 2 bicubic
    _pad: u32,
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
    if params.interpolation == 1u {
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

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let pixel = in.uv * params.view.canvas - 0.5;
    let plane = view_plane(params.view, pixel);
    if plane.z == 0.0 {
        return params.fill;
    }
    let p = table_position(plane.xy);
    if p.z == 0.0 || any(p.xy < vec2<f32>(-0.5)) || any(p.xy > params.photo - 0.5) {
        return params.fill;
    }
    // The photo's position in the texture, which may be a smaller copy of it.
    let texture = vec2<f32>(textureDimensions(photo));
    let q = (p.xy + 0.5) * texture / params.photo - 0.5;
    return vec4<f32>(sample_photo(q).rgb, 1.0);
}
