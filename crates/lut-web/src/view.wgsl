// The corrected view, drawn by the GPU: every fragment is an output pixel of the view
// (perspective, cylindrical, equirectangular or an ideal fisheye, with lut-core's formulas);
// its ray is turned into the azimuthal plane, the table's grid gives the photo position
// (bilinear between grid nodes) and the photo is sampled there with the chosen method.
// Nothing is filtered by the hardware (textureLoad only), so nearest, bilinear and bicubic
// mean what they mean in lut-core's remap.

struct Params {
    rot_x: vec4<f32>,       // columns of the view's rotation
    rot_y: vec4<f32>,
    rot_z: vec4<f32>,
    centre: vec2<f32>,      // optical centre, canvas pixels
    canvas: vec2<f32>,      // canvas width, height
    scale: vec2<f32>,       // perspective, fisheye: (f, -); cylindrical: (longitude per
                            // pixel, pixels per unit tan(latitude)); equirectangular:
                            // (longitude, latitude per pixel)
    radius: f32,            // W, pixels
    kind: u32,              // 0 perspective, 1 cylindrical, 2 equirectangular,
                            // 3 equidistant fisheye, 4 equisolid fisheye
    circle_mask: u32,       // 1: only the disc of radius W
    interpolation: u32,     // 0 nearest, 1 bilinear, 2 bicubic
    grid_min: f32,          // azimuthal plane coordinate of grid node 0, radians
    grid_step: f32,         // node spacing, radians
    grid_side: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    fill: vec4<f32>,
};

const PI: f32 = 3.14159265358979;

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var grid: texture_2d<f32>;
@group(0) @binding(2) var photo: texture_2d<f32>;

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

fn node(i: i32, j: i32) -> vec4<f32> {
    return textureLoad(grid, vec2<i32>(i, j), 0);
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

// The view's direction (x right, y down, z ahead, not normalised) of the pixel `offset` from
// the optical centre; w = 0 where the view shows nothing.
fn view_direction(offset: vec2<f32>) -> vec4<f32> {
    let none = vec4<f32>(0.0);
    if params.circle_mask == 1u && length(offset) > params.radius {
        return none;
    }
    switch params.kind {
        case 0u: {
            return vec4<f32>(offset, params.scale.x, 1.0);
        }
        case 1u, 2u: {
            let lon = offset.x * params.scale.x;
            var lat = atan(-offset.y / params.scale.y);
            if params.kind == 2u {
                lat = -offset.y * params.scale.y;
            }
            if abs(lat) > 0.5 * PI {
                return none;
            }
            return vec4<f32>(cos(lat) * sin(lon), -sin(lat), cos(lat) * cos(lon), 1.0);
        }
        default: {
            let rho = length(offset);
            let r = rho / params.scale.x;
            var phi = r;
            if params.kind == 4u {
                if r > 2.0 {
                    return none;
                }
                phi = 2.0 * asin(0.5 * r);
            }
            if phi > PI {
                return none;
            }
            if rho == 0.0 {
                return vec4<f32>(0.0, 0.0, 1.0, 1.0);
            }
            return vec4<f32>(sin(phi) * offset / rho, cos(phi), 1.0);
        }
    }
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let pixel = in.uv * params.canvas - 0.5;
    let v = view_direction(pixel - params.centre);
    if v.w == 0.0 {
        return params.fill;
    }
    let d = params.rot_x.xyz * v.x + params.rot_y.xyz * v.y + params.rot_z.xyz * v.z;
    let sideways = length(d.xy);
    let phi = atan2(sideways, d.z);
    var plane = vec2<f32>(0.0);
    if sideways > 0.0 {
        plane = phi * vec2<f32>(d.x, -d.y) / sideways;
    }
    let g = (plane - params.grid_min) / params.grid_step;
    let last = f32(params.grid_side - 1u);
    if g.x < 0.0 || g.y < 0.0 || g.x > last || g.y > last {
        return params.fill;
    }
    let cell = min(vec2<i32>(floor(g)), vec2<i32>(i32(params.grid_side) - 2));
    let f = g - vec2<f32>(cell);
    let a = node(cell.x, cell.y);
    let b = node(cell.x + 1, cell.y);
    let c = node(cell.x, cell.y + 1);
    let e = node(cell.x + 1, cell.y + 1);
    if a.z * b.z * c.z * e.z == 0.0 {
        return params.fill;
    }
    let normalised = mix(mix(a.xy, b.xy, f.x), mix(c.xy, e.xy, f.x), f.y);
    let p = normalised * vec2<f32>(textureDimensions(photo)) - 0.5;
    return vec4<f32>(sample_photo(p).rgb, 1.0);
}
