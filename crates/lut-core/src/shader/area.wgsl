// Area sampling's plan for one output pixel (lut-core's remap/area.rs on the CPU), shared by
// lut-core's remap.wgsl and the web page's view.wgsl, which each read the photo their own way:
// the footprint from the neighbours' photo positions, whether it needs more than the bilinear
// sample, the pyramid level and the grid of taps.

// The most taps a footprint side gets on one level.
const AREA_MAX_TAPS: f32 = 8.0;

struct AreaPlan {
    filtered: bool,     // false: the pixel keeps its bilinear sample
    du: vec2<f32>,      // the footprint's sides in the photo: one output pixel across
    dv: vec2<f32>,      // and down
    level: u32,         // the pyramid level the taps read (0: the photo)
    nu: u32,            // taps across and down
    nv: u32,
};

// The photo's displacement between two neighbours of a pixel at `here` (z = 0 for a neighbour
// that shows nothing): central where both are covered, else one-sided; z = 0 where neither is.
fn area_difference(before: vec3<f32>, after: vec3<f32>, here: vec2<f32>) -> vec3<f32> {
    if before.z != 0.0 && after.z != 0.0 {
        return vec3<f32>((after.xy - before.xy) * 0.5, 1.0);
    }
    if before.z != 0.0 {
        return vec3<f32>(here - before.xy, 1.0);
    }
    if after.z != 0.0 {
        return vec3<f32>(after.xy - here, 1.0);
    }
    return vec3<f32>(0.0);
}

fn area_taps(length: f32) -> u32 {
    return u32(clamp(floor(length + 0.5), 1.0, AREA_MAX_TAPS));
}

// The plan for a pixel whose footprint sides are `du` and `dv` (area_difference), with levels
// up to `max_level` in the pyramid: filtered where a side is 1.5 pixels or longer, on the
// finest level where no side is longer than AREA_MAX_TAPS texels.
fn area_plan(du: vec3<f32>, dv: vec3<f32>, max_level: u32) -> AreaPlan {
    var plan = AreaPlan(false, du.xy, dv.xy, 0u, 1u, 1u);
    if du.z == 0.0 || dv.z == 0.0 || max(dot(du.xy, du.xy), dot(dv.xy, dv.xy)) < 2.25 {
        return plan;
    }
    let lu = length(du.xy);
    let lv = length(dv.xy);
    let longest = max(lu, lv) / AREA_MAX_TAPS;
    if longest > 1.0 {
        plan.level = min(u32(ceil(log2(longest))), max_level);
    }
    let texel_size = exp2(f32(plan.level));
    plan.filtered = true;
    plan.nu = area_taps(lu / texel_size);
    plan.nv = area_taps(lv / texel_size);
    return plan;
}

// Where tap (i, j) of `plan` reads, for the pixel at the photo's position p: evenly over the
// footprint parallelogram.
fn area_tap(plan: AreaPlan, p: vec2<f32>, i: u32, j: u32) -> vec2<f32> {
    let s = (f32(i) + 0.5) / f32(plan.nu) - 0.5;
    let t = (f32(j) + 0.5) / f32(plan.nv) - 0.5;
    return p + s * plan.du + t * plan.dv;
}
