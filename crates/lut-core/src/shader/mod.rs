//! The table and the views as shaders evaluate them: [`TABLE_WGSL`], the WGSL that turns a
//! view's pixel into a ray and a ray into the table's photo position, with the CPU's formulas in
//! `f32`, and the uniforms it reads, as plain data ([`TableUniforms`] from
//! [`Table::shader_table`], [`ViewUniforms`] from
//! [`View::shader_view`](crate::View::shader_view)). The `gpu` feature's
//! [`GpuCorrector`](crate::GpuCorrector) and the web page both draw with it.

use crate::phi_limit::PHI_LIMIT_AZIMUTHS;
use crate::table::{NO_TILE, TILE_BLOCK, Table};
use nalgebra::Rotation3;

/// WGSL declaring `Table`, `View`, `view_plane(view, pixel)` and `table_position(plane)`. The
/// shader that includes it declares `var<uniform> table: Table;` and
/// `var table_grid: texture_2d<f32>;` (an `Rg32Float` texture of [`ShaderTable::texels`]).
pub const TABLE_WGSL: &str = include_str!("table.wgsl");

/// The WGSL of antialiased sampling's plan for one pixel ([`Interpolation::Area`](crate::Interpolation::Area)):
/// the footprint from the neighbours' photo positions, whether it needs filtering, the
/// pyramid level and the taps; a shader that includes it reads the photo its own way.
pub const AREA_WGSL: &str = include_str!("area.wgsl");

/// `Table` in [`TABLE_WGSL`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TableUniforms {
    base_x: [f32; 20],
    base_y: [f32; 20],
    grid_origin_rad: f32,
    grid_per_rad: f32,
    grid_side: u32,
    max_phi_rad: f32,
    image: [f32; 2],
    scale: [f32; 2],
    /// The refinement: its depth, root tiles per side, tiles per row of the texture's atlas and
    /// the atlas' first row.
    refinement: [u32; 4],
    /// The refinement's tree: its first row in the texture, the texture's width, the root
    /// records' count; padding.
    tree: [u32; 4],
    /// The coverage's `phi` limit at each whole degree of azimuth (the table's [`PhiLimit`],
    /// else `max_phi_rad` all round).
    ///
    /// [`PhiLimit`]: crate::PhiLimit
    phi_limit_rad: [f32; PHI_LIMIT_AZIMUTHS],
}

/// A table ready for a shader: its uniforms, and its stored residual as the `table_grid`
/// texture.
///
/// The texture holds, row-major: the coarse grid's cubic B-spline coefficients `(dx, dy)` in its
/// first rows (`u` along a row); below them the refinement's tiles, each its block of 11 x 11
/// coefficients, side by side in rows of tiles; and below those its tree, two texels a record,
/// each record its four children's tile numbers as floats (-1 for none): first the roots', then
/// each tile's (`table.wgsl`, `table_residual`).
#[derive(Debug, Clone)]
pub struct ShaderTable {
    /// The uniforms.
    pub uniforms: TableUniforms,
    /// The texture's width and height, texels.
    pub texture_size: (u32, u32),
    /// The texture's texels, row-major.
    pub texels: Vec<[f32; 2]>,
}

/// The least width of [`ShaderTable`]'s texture (wider where a coarse grid is), texels.
const TEXTURE_WIDTH: usize = 2048;

impl Table {
    /// The table as [`TABLE_WGSL`] reads it, for the photo size it is scaled to
    /// ([`Table::for_image_size`]).
    pub fn shader_table(&self) -> ShaderTable {
        let m = self.model();
        let (cx, cy) = m.base.coefficients();
        let pad = |c: &[f64]| std::array::from_fn(|k| c.get(k).map_or(0.0, |v| *v as f32));
        let grid = &m.residual.grid;
        let half = grid.half_extent_rad();
        let nodes = grid.nodes();
        let tiles = &m.residual.tiles;
        let width = TEXTURE_WIDTH.max(nodes);
        let per_row = width / TILE_BLOCK;
        let atlas_y = nodes;
        let tree_y = atlas_y + tiles.tiles().len().div_ceil(per_row) * TILE_BLOCK;
        let records = tiles.root_children().len() + tiles.tiles().len();
        let height = tree_y + (2 * records).div_ceil(width);
        let mut texels = vec![[0.0f32; 2]; width * height];
        for (j, row) in grid.coefficients().chunks_exact(nodes).enumerate() {
            texels[j * width..j * width + nodes].copy_from_slice(row);
        }
        for (k, block) in tiles
            .blocks()
            .chunks_exact(TILE_BLOCK * TILE_BLOCK)
            .enumerate()
        {
            let (x, y) = (
                (k % per_row) * TILE_BLOCK,
                atlas_y + (k / per_row) * TILE_BLOCK,
            );
            for (b, row) in block.chunks_exact(TILE_BLOCK).enumerate() {
                let at = (y + b) * width + x;
                texels[at..at + TILE_BLOCK].copy_from_slice(row);
            }
        }
        let child = |c: u32| if c == NO_TILE { -1.0 } else { c as f32 };
        let children = tiles
            .root_children()
            .iter()
            .chain(tiles.tiles().iter().map(|t| &t.children));
        for (k, c) in children.enumerate() {
            let at = tree_y * width + 2 * k;
            texels[at] = [child(c[0]), child(c[1])];
            texels[at + 1] = [child(c[2]), child(c[3])];
        }
        let image = m
            .image_size
            .map_or([0.0; 2], |s| [s.width as f32, s.height as f32]);
        let scale = self.scale();
        ShaderTable {
            uniforms: TableUniforms {
                base_x: pad(cx),
                base_y: pad(cy),
                grid_origin_rad: -half as f32,
                grid_per_rad: ((nodes - 1) as f64 / (2.0 * half)) as f32,
                grid_side: nodes as u32,
                max_phi_rad: m.max_phi_rad as f32,
                image,
                scale: [scale[0] as f32, scale[1] as f32],
                refinement: [
                    tiles.depth() as u32,
                    tiles.roots() as u32,
                    per_row as u32,
                    atlas_y as u32,
                ],
                tree: [
                    tree_y as u32,
                    width as u32,
                    tiles.root_children().len() as u32,
                    0,
                ],
                phi_limit_rad: match &m.phi_limit {
                    Some(limit) => limit.radians().map(|v| v as f32),
                    None => [m.max_phi_rad as f32; PHI_LIMIT_AZIMUTHS],
                },
            },
            texture_size: (width as u32, height as u32),
            texels,
        }
    }
}

/// `View` in [`TABLE_WGSL`]: a view's kind, the constants of its pixel -> ray formula, its
/// canvas, mask and rotation.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ViewUniforms {
    rot_x: [f32; 4],
    rot_y: [f32; 4],
    rot_z: [f32; 4],
    centre: [f32; 2],
    canvas: [f32; 2],
    scale: [f32; 2],
    radius: f32,
    kind: u32,
    circle_mask: u32,
    _pad: [u32; 3],
}

/// `kind` in [`TABLE_WGSL`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ShaderViewKind {
    Perspective = 0,
    Cylindrical = 1,
    Equirectangular = 2,
    Equidistant = 3,
    Equisolid = 4,
    Stereographic = 5,
    Orthographic = 6,
}

impl ViewUniforms {
    /// The uniforms of a view of `kind` on a `width x height` canvas; `scale` as `View.scale`
    /// in the shader.
    pub(crate) fn new(
        kind: ShaderViewKind,
        scale: [f64; 2],
        (width, height): (u32, u32),
        radius_px: f64,
        circle_mask: bool,
        rotation: &Rotation3<f64>,
    ) -> Self {
        let col = |i: usize| {
            let c = rotation.matrix().column(i);
            [c[0] as f32, c[1] as f32, c[2] as f32, 0.0]
        };
        let (w, h) = (width as f32, height as f32);
        ViewUniforms {
            rot_x: col(0),
            rot_y: col(1),
            rot_z: col(2),
            centre: [(w - 1.0) / 2.0, (h - 1.0) / 2.0],
            canvas: [w, h],
            scale: scale.map(|s| s as f32),
            radius: radius_px as f32,
            kind: kind as u32,
            circle_mask: u32::from(circle_mask),
            _pad: [0; 3],
        }
    }
}
