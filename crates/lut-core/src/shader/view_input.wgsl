// Where remap.wgsl samples: the table's photo position of the ray each output pixel of a view
// shows (table.wgsl), kept where it is on the photo, as the CPU's map keeps it. `map_main`
// writes those positions instead of sampling (the bits of their f32 coordinates, NaN for none),
// two words per pixel into `output`.

@group(0) @binding(2) var<uniform> view: View;
@group(0) @binding(4) var<uniform> table: Table;
@group(0) @binding(5) var table_grid: texture_2d<f32>;

fn source_position(k: u32) -> vec3<f32> {
    let pixel = vec2<f32>(f32(k % params.width), f32(k / params.width));
    let plane = view_plane(view, pixel);
    if plane.z == 0.0 {
        return vec3<f32>(0.0);
    }
    let p = table_position(plane.xy);
    let last = vec2<f32>(f32(params.source_width), f32(params.source_height)) - 0.5;
    if p.z == 0.0 || any(p.xy < vec2<f32>(-0.5)) || any(p.xy > last) {
        return vec3<f32>(0.0);
    }
    return p;
}

@compute @workgroup_size(64)
fn map_main(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let k = invocation(group, groups, local);
    if k >= params.pixels {
        return;
    }
    let p = source_position(k);
    var bits = vec2<u32>(0x7fc00000u);
    if p.z != 0.0 {
        bits = bitcast<vec2<u32>>(p.xy);
    }
    output[2u * k] = bits.x;
    output[2u * k + 1u] = bits.y;
}
