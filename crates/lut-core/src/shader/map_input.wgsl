// Where remap.wgsl samples: a map's positions, the bits of their f32 coordinates. A NaN
// (checked on the bits, since WGSL may assume floats are never NaN) marks a pixel that shows
// nothing.

@group(0) @binding(2) var<storage, read> positions: array<vec2<u32>>;

fn source_position(k: u32) -> vec3<f32> {
    let bits = positions[k];
    if (bits.x & 0x7f800000u) == 0x7f800000u {
        return vec3<f32>(0.0);
    }
    return vec3<f32>(bitcast<vec2<f32>>(bits), 1.0);
}
