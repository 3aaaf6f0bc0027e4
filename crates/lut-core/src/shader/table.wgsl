// A table and a view as the shaders evaluate them (lut-core's `shader` module): the view's
// pixel -> ray formula and the stored table (base model + cubic B-spline residual: a coarse grid
// and its refinement's tiles), with the CPU's formulas in f32. A shader that includes this
// declares
//     var<uniform> table: Table;
//     var table_grid: texture_2d<f32>;   // the stored residual (`ShaderTable`'s texture)
// and calls `view_plane` and `table_position`.

struct Table {
    base_x: array<vec4<f32>, 5>,  // the base model's 20 coefficients for x, zero-padded
    base_y: array<vec4<f32>, 5>,
    grid_origin: f32,             // azimuthal coordinate of grid node 0, radians
    grid_scale: f32,              // grid nodes per radian
    grid_side: u32,               // nodes per side
    max_phi: f32,                 // the coverage limit, radians
    image: vec2<f32>,             // the samples' image size; (0, 0) when not declared
    scale: vec2<f32>,             // photo pixels per samples' pixel
    refinement: vec4<u32>,        // depth, root tiles per side, tiles per atlas row, atlas row
    tree: vec4<u32>,              // the tree's first row, the texture's width, root records
    phi_limit: array<vec4<f32>, 90>, // the phi limit at theta = 0, 1, ..., 359 degrees
};

struct View {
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
                            // 3 equidistant, 4 equisolid, 5 stereographic and
                            // 6 orthographic fisheye
    circle_mask: u32,       // 1: only the disc of radius W
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
};

const TABLE_PI: f32 = 3.14159265358979;

// The view's direction (x right, y down, z ahead, not normalised) of the pixel `offset` from
// the optical centre; w = 0 where the view shows nothing.
fn view_direction(view: View, offset: vec2<f32>) -> vec4<f32> {
    let none = vec4<f32>(0.0);
    if view.circle_mask == 1u && length(offset) > view.radius {
        return none;
    }
    switch view.kind {
        case 0u: {
            return vec4<f32>(offset, view.scale.x, 1.0);
        }
        case 1u, 2u: {
            let lon = offset.x * view.scale.x;
            var lat = atan(-offset.y / view.scale.y);
            if view.kind == 2u {
                lat = -offset.y * view.scale.y;
            }
            if abs(lat) > 0.5 * TABLE_PI {
                return none;
            }
            return vec4<f32>(cos(lat) * sin(lon), -sin(lat), cos(lat) * cos(lon), 1.0);
        }
        default: {
            let rho = length(offset);
            let r = rho / view.scale.x;
            var phi = r;
            if view.kind == 4u {
                if r > 2.0 {
                    return none;
                }
                // 2 asin(r / 2), through atan2: some drivers' asin is good to 1e-4 only.
                let s = 0.5 * r;
                phi = 2.0 * atan2(s, sqrt(max(1.0 - s * s, 0.0)));
            } else if view.kind == 5u {
                phi = 2.0 * atan(0.5 * r);
            } else if view.kind == 6u {
                if r > 1.0 {
                    return none;
                }
                // asin(r), through atan2 as above.
                phi = atan2(r, sqrt(max(1.0 - r * r, 0.0)));
            }
            if phi > TABLE_PI {
                return none;
            }
            if rho == 0.0 {
                return vec4<f32>(0.0, 0.0, 1.0, 1.0);
            }
            return vec4<f32>(sin(phi) * offset / rho, cos(phi), 1.0);
        }
    }
}

// The azimuthal-plane point (phi cos theta, phi sin theta) of the ray that canvas pixel
// `pixel` shows, and 1 in z (0 where the view shows nothing there).
fn view_plane(view: View, pixel: vec2<f32>) -> vec3<f32> {
    let v = view_direction(view, pixel - view.centre);
    if v.w == 0.0 {
        return vec3<f32>(0.0);
    }
    let d = view.rot_x.xyz * v.x + view.rot_y.xyz * v.y + view.rot_z.xyz * v.z;
    let sideways = length(d.xy);
    let phi = atan2(sideways, d.z);
    if sideways == 0.0 {
        return vec3<f32>(0.0, 0.0, 1.0);
    }
    return vec3<f32>(phi * vec2<f32>(d.x, -d.y) / sideways, 1.0);
}

// The base model's 20 terms (base_model.rs) at an azimuthal-plane point.
fn table_base(p: vec2<f32>) -> vec2<f32> {
    let u = p.x;
    let v = p.y;
    let r2 = u * u + v * v;
    let c2 = u * u - v * v;
    let s2 = 2.0 * u * v;
    let r4 = r2 * r2;
    let r6 = r4 * r2;
    let r8 = r4 * r4;
    let t = array<vec4<f32>, 5>(
        vec4<f32>(1.0, u, v, r2 * u),
        vec4<f32>(r2 * v, r2, c2, s2),
        vec4<f32>(r4 * u, r4 * v, r4, r2 * c2),
        vec4<f32>(r2 * s2, r6 * u, r6 * v, r6),
        vec4<f32>(r4 * c2, r4 * s2, r8 * u, r8 * v),
    );
    var sum = vec2<f32>(0.0);
    for (var k = 0; k < 5; k++) {
        sum += vec2<f32>(dot(table.base_x[k], t[k]), dot(table.base_y[k], t[k]));
    }
    return sum;
}

// The uniform cubic B-spline's weights for taps -1, 0, 1, 2 of a point t past tap 0.
fn table_bspline(t: f32) -> vec4<f32> {
    let s = 1.0 - t;
    let t2 = t * t;
    let t3 = t2 * t;
    return vec4<f32>(
        s * s * s,
        3.0 * t3 - 6.0 * t2 + 4.0,
        -3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0,
        t3,
    ) / 6.0;
}

// The cubic B-spline at `x` (taps' coordinates) of the 4 x 4 coefficients from texel `first`.
fn table_spline(first: vec2<i32>, x: vec2<f32>) -> vec2<f32> {
    let wu = table_bspline(x.x);
    let wv = table_bspline(x.y);
    var sum = vec2<f32>(0.0);
    for (var b = 0; b < 4; b++) {
        var row = vec2<f32>(0.0);
        for (var a = 0; a < 4; a++) {
            row += wu[a] * textureLoad(table_grid, first + vec2<i32>(a, b), 0).xy;
        }
        sum += wv[b] * row;
    }
    return sum;
}

// Child `q` (0 to 3) of tree record `record`: a tile's number, or -1.
fn table_child(record: u32, q: u32) -> i32 {
    let texel = table.tree.x * table.tree.y + 2u * record + q / 2u;
    let t = textureLoad(table_grid, vec2<i32>(vec2<u32>(texel % table.tree.y, texel / table.tree.y)), 0);
    return i32(select(t.x, t.y, q % 2u == 1u));
}

// The stored residual at an azimuthal-plane point (stored.rs): the coarse grid's spline, then
// down the refinement's tree (tiles.rs) each level's correction until a level has no tile there.
fn table_residual(p: vec2<f32>) -> vec2<f32> {
    let last = f32(table.grid_side) - 3.0;
    let x0 = (p - table.grid_origin) * table.grid_scale;
    let g = clamp(x0, vec2<f32>(1.0), vec2<f32>(last));
    let cell = floor(g);
    var sum = table_spline(vec2<i32>(cell) - 1, g - cell);
    let roots = table.refinement.y;
    if table.refinement.x == 0u || any(x0 < vec2<f32>(0.0)) {
        return sum;
    }
    let root = vec2<u32>(x0) / 8u;
    if any(root >= vec2<u32>(roots)) {
        return sum;
    }
    var record = root.y * roots + root.x;
    var x = x0;
    for (var level = 1u; level <= table.refinement.x; level++) {
        x *= 2.0;
        let c = vec2<u32>(x);
        let t = c / 8u;
        let tile = table_child(record, (t.x & 1u) + 2u * (t.y & 1u));
        if tile < 0 {
            break;
        }
        let k = u32(tile);
        let per_row = table.refinement.z;
        let origin = vec2<u32>((k % per_row) * 11u, table.refinement.w + (k / per_row) * 11u);
        sum += table_spline(vec2<i32>(origin + c - t * 8u), x - vec2<f32>(c));
        record = table.tree.z + k;
    }
    return sum;
}

// The phi limit at the azimuth of the azimuthal-plane point `p`: linear between whole degrees.
fn table_phi_limit(p: vec2<f32>) -> f32 {
    var t = atan2(p.y, p.x) * (180.0 / TABLE_PI);
    if t < 0.0 {
        t += 360.0;
    }
    let k = min(u32(floor(t)), 359u);
    let next = (k + 1u) % 360u;
    let a = table.phi_limit[k / 4u][k % 4u];
    let b = table.phi_limit[next / 4u][next % 4u];
    return mix(a, b, t - f32(k));
}

// Where the ray at azimuthal-plane point `p` lands in the photo, and 1 in z where the table
// covers it (phi up to the limit, on the samples' image), 0 elsewhere.
fn table_position(p: vec2<f32>) -> vec3<f32> {
    if dot(p, p) > table.max_phi * table.max_phi || length(p) > table_phi_limit(p) {
        return vec3<f32>(0.0);
    }
    let s = table_base(p) + table_residual(p);
    if table.image.x > 0.0 {
        if any(s < vec2<f32>(-0.5)) || any(s > table.image - 0.5) {
            return vec3<f32>(0.0);
        }
    }
    return vec3<f32>((s + 0.5) * table.scale - 0.5, 1.0);
}
