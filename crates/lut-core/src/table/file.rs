//! The `.lut` file: a table saved as bytes (the caller reads and writes the file).
//!
//! Layout, little-endian: the 8-byte magic `FISHLUT\x1a`, a `u32` format version, a `u64`
//! payload length, the payload, and the CRC-32 of the payload. The payload (version 4) holds the
//! samples' image size, the coverage limit, the limit by azimuth (a flag, then 360 `f64` values
//! of [`PhiLimit`] if set), the base model's coefficients, the coarse residual grid (nodes per
//! side, half extent, node values as `f32` pairs), its refinement (a tile count, then each tile's
//! level as a `u8`, column and row as `u32` and its 8 x 8 owned B-spline coefficients as `f32`
//! pairs, by level, row and column), whether the samples are a model's exact projections (a
//! `u8`; they may then lie a little beyond the image, [`EXACT_MARGIN`](crate::EXACT_MARGIN)) and
//! the samples (kept, then excluded). A loaded table answers bit for bit as the saved one.
//!
//! Version 3 is version 4 without the refinement and the exact flag (its grid was the whole
//! stored residual, and its samples all on the image), and
//! version 2 is version 3 without the limit by azimuth: both load as they were. Version 1 stored
//! no grid either: its tables are converted on loading by refining the natural-neighbour residual
//! of the kept samples over the stored base model, as `lut build` does.

use super::base_model::BaseModel;
use super::fit::Fit;
use super::grid::ResidualGrid;
use super::refine::Coverage;
use super::stored::StoredResidual;
use super::tiles::{TILE_CELLS, TileAt, Tiles};
use super::{Model, Table};
use crate::error::{Error, Result};
use crate::phi_limit::{PHI_LIMIT_AZIMUTHS, PhiLimit, azimuth_index};
use crate::ray::Ray;
use crate::samples::{ImageSize, Sample, Samples, check_sample};
use nalgebra::Point2;

/// The first bytes of every `.lut` file.
pub const MAGIC: &[u8; 8] = b"FISHLUT\x1a";
/// The format version this crate writes (it reads versions 1 to 3 too).
pub const FORMAT_VERSION: u32 = 4;

/// The bytes of one refinement tile: level, column, row and its owned coefficients.
pub(crate) const TILE_RECORD_LEN: usize = 1 + 4 + 4 + 8 * TILE_CELLS * TILE_CELLS;

const HEADER_LEN: usize = 8 + 4 + 8;

impl Table {
    /// The table as the bytes of a `.lut` file.
    ///
    /// A table saved after [`Table::for_image_size`] is saved for the samples' own image size;
    /// scale it again after loading.
    pub fn to_bytes(&self) -> Vec<u8> {
        let m = self.model();
        let mut p = Writer::default();
        match m.image_size {
            Some(s) => {
                p.u8(1);
                p.f64(s.width);
                p.f64(s.height);
            }
            None => {
                p.u8(0);
                p.f64(0.0);
                p.f64(0.0);
            }
        }
        p.f64(m.max_phi_rad);
        match &m.phi_limit {
            Some(limit) => {
                p.u8(1);
                limit.radians().iter().for_each(|v| p.f64(*v));
            }
            None => p.u8(0),
        }
        let (cx, cy) = m.base.coefficients();
        p.u32(cx.len() as u32);
        cx.iter().chain(cy).for_each(|c| p.f64(*c));
        let grid = &m.residual.grid;
        p.u32(grid.nodes() as u32);
        p.f64(grid.half_extent_rad());
        for v in grid.values() {
            p.f32(v[0]);
            p.f32(v[1]);
        }
        let tiles = &m.residual.tiles;
        p.u32(tiles.tiles().len() as u32);
        for (tile, owned) in tiles
            .tiles()
            .iter()
            .zip(tiles.owned().chunks_exact(TILE_CELLS * TILE_CELLS))
        {
            p.u8(tile.at.level);
            p.u32(tile.at.column);
            p.u32(tile.at.row);
            for c in owned {
                p.f32(c[0]);
                p.f32(c[1]);
            }
        }
        p.u8(u8::from(m.exact));
        for set in [&m.kept, &m.excluded] {
            p.u32(set.len() as u32);
            for s in set.iter() {
                p.f64(s.ray.phi_rad);
                p.f64(s.ray.theta_rad);
                p.f64(s.pixel.x);
                p.f64(s.pixel.y);
                // 0 for a sample not read from text (lines count from 1).
                p.u32(s.line.map_or(0, |l| l as u32));
            }
        }
        let payload = p.0;
        let mut out = Vec::with_capacity(HEADER_LEN + payload.len() + 4);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        out
    }

    /// Reads a table from the bytes of a `.lut` file. A truncated, damaged or foreign file, or
    /// one of another format version, is an error that says which.
    pub fn from_bytes(bytes: &[u8]) -> Result<Table> {
        let bad = |m: String| Error::BadTableFile(m);
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(bad(
                "it does not start with the .lut signature (is it a table written by `lut build`?)"
                    .into(),
            ));
        }
        if bytes.len() < HEADER_LEN {
            return Err(bad(format!(
                "truncated: {} bytes, shorter than the {HEADER_LEN}-byte header",
                bytes.len()
            )));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if !(1..=FORMAT_VERSION).contains(&version) {
            return Err(bad(format!(
                "format version {version}; this build reads versions 1 to {FORMAT_VERSION} \
                 (a newer `lut` wrote it, or it is damaged)"
            )));
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        let expected = (HEADER_LEN as u64).saturating_add(len).saturating_add(4);
        if (bytes.len() as u64) < expected {
            return Err(bad(format!(
                "truncated: the header announces {expected} bytes, the file has {}",
                bytes.len()
            )));
        }
        if (bytes.len() as u64) > expected {
            return Err(bad(format!(
                "{} bytes of trailing data after the announced {expected}",
                bytes.len() as u64 - expected
            )));
        }
        let payload = &bytes[HEADER_LEN..bytes.len() - 4];
        let stored = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().expect("4 bytes"));
        let actual = crc32fast::hash(payload);
        if stored != actual {
            return Err(bad(format!(
                "damaged: checksum {actual:08x} does not match the stored {stored:08x}"
            )));
        }
        decode_payload(payload, version).map_err(|e| match e {
            Error::BadTableFile(m) => Error::BadTableFile(m),
            other => Error::BadTableFile(format!("inconsistent contents: {other}")),
        })
    }
}

fn decode_payload(payload: &[u8], version: u32) -> Result<Table> {
    let mut r = Reader {
        bytes: payload,
        at: 0,
        last: 0,
    };
    let has_size = r.u8()?;
    if has_size > 1 {
        return Err(r.error(format!("image-size flag {has_size}")));
    }
    let size_at = r.at;
    let (w, h) = (r.f64()?, r.f64()?);
    let image_size = (has_size == 1).then_some(ImageSize {
        width: w,
        height: h,
    });
    if let Some(problem) = image_size.and_then(|size| size.problem()) {
        return Err(r.error_at(size_at, problem));
    }
    let max_phi_rad = r.f64()?;
    if !(max_phi_rad > 0.0 && max_phi_rad < std::f64::consts::PI) {
        return Err(r.error(format!(
            "coverage limit {max_phi_rad} rad is outside (0, pi)"
        )));
    }
    let phi_limit = if version >= 3 {
        match r.u8()? {
            0 => None,
            1 => {
                let at = r.at;
                let values = (0..PHI_LIMIT_AZIMUTHS)
                    .map(|_| r.f64())
                    .collect::<Result<Vec<f64>>>()?;
                let limit = PhiLimit::from_fn(|theta| values[azimuth_index(theta)])
                    .map_err(|e| r.error_at(at, e.to_string()))?;
                Some(limit)
            }
            flag => return Err(r.error(format!("phi-limit flag {flag}"))),
        }
    } else {
        None
    };
    let n = r.count(16)?;
    let count_at = r.last;
    let coefficients_at = r.at;
    let cx: Vec<f64> = (0..n).map(|_| r.f64()).collect::<Result<_>>()?;
    let cy: Vec<f64> = (0..n).map(|_| r.f64()).collect::<Result<_>>()?;
    if let Some(k) = cx.iter().chain(&cy).position(|c| !c.is_finite()) {
        return Err(r.error_at(
            coefficients_at + 8 * k,
            "a base-model coefficient is not finite".into(),
        ));
    }
    let base =
        BaseModel::from_coefficients(cx, cy).map_err(|e| r.error_at(count_at, e.to_string()))?;
    let grid = if version >= 2 {
        let nodes_at = r.at;
        let nodes = r.u32()? as usize;
        let half_extent_rad = r.f64()?;
        let count = nodes.saturating_mul(nodes);
        if count.saturating_mul(8) > r.bytes.len() {
            return Err(r.error_at(
                nodes_at,
                format!(
                    "a residual grid of {nodes}x{nodes} nodes does not fit in the {} bytes left",
                    r.bytes.len()
                ),
            ));
        }
        let values_at = r.at;
        let values: Vec<[f32; 2]> = (0..count)
            .map(|_| Ok([r.f32()?, r.f32()?]))
            .collect::<Result<_>>()?;
        let grid = ResidualGrid::new(nodes, half_extent_rad, values)
            .map_err(|e| r.error_at(values_at, e.to_string()))?;
        let tiles = if version >= 4 {
            let tiles_at = r.at;
            let count = r.count(TILE_RECORD_LEN)?;
            let records_at = r.at;
            let mut tiles = Vec::with_capacity(count);
            for _ in 0..count {
                let at = TileAt {
                    level: r.u8()?,
                    column: r.u32()?,
                    row: r.u32()?,
                };
                let owned: Vec<[f32; 2]> = (0..TILE_CELLS * TILE_CELLS)
                    .map(|_| Ok([r.f32()?, r.f32()?]))
                    .collect::<Result<_>>()?;
                tiles.push((at, owned));
            }
            Tiles::new(nodes - 1, tiles).map_err(|e| {
                // At the record of the tile it names.
                let at = e
                    .tile
                    .map_or(tiles_at, |k| records_at + k * TILE_RECORD_LEN);
                r.error_at(at, Error::from(e).to_string())
            })?
        } else {
            Tiles::none(nodes - 1)
        };
        Some(StoredResidual::new(grid, tiles))
    } else {
        None
    };
    let exact = if version >= 4 {
        match r.u8()? {
            flag @ (0 | 1) => flag == 1,
            flag => return Err(r.error(format!("exact-samples flag {flag}"))),
        }
    } else {
        false
    };
    let mut sets = [Vec::new(), Vec::new()];
    let mut sets_at = [0; 2];
    for (set, at) in sets.iter_mut().zip(&mut sets_at) {
        *at = r.at;
        let n = r.count(36)?;
        for _ in 0..n {
            let ray = Ray::from_radians(r.f64()?, r.f64()?);
            let pixel = Point2::new(r.f64()?, r.f64()?);
            let line = Some(r.u32()? as usize).filter(|&l| l > 0);
            set.push(Sample { ray, pixel, line });
        }
    }
    if !r.bytes.is_empty() {
        return Err(r.error_at(
            r.at,
            format!(
                "{} unread bytes at the end of the table data",
                r.bytes.len()
            ),
        ));
    }
    let [kept, excluded] = sets;
    // Validate the samples as any input is validated (ranges, duplicates, geometry).
    let in_set = |k: usize, e: Error| {
        r.error_at(
            sets_at[k],
            format!("the {} samples: {e}", ["kept", "excluded"][k]),
        )
    };
    let kept = if exact {
        Samples::exact_projections(kept, image_size)
    } else {
        Samples::new(kept, image_size)
    }
    .map_err(|e| in_set(0, e))?;
    let kept = match &phi_limit {
        Some(limit) => kept
            .with_phi_limit(limit.clone())
            .map_err(|e| in_set(0, e))?,
        None => kept,
    }
    .as_slice()
    .to_vec();
    for s in &excluded {
        check_sample(s, image_size, exact).map_err(|e| in_set(1, e))?;
    }
    let residual = match grid {
        Some(grid) => grid,
        None => {
            let points: Vec<([f64; 2], Point2<f64>)> =
                kept.iter().map(|s| (s.ray.azimuthal(), s.pixel)).collect();
            let fit = Fit::with_base(base.clone(), &points)?;
            let cover = Coverage {
                max_phi_rad,
                phi_limit: phi_limit.as_ref(),
                image: image_size,
                base: &base,
                within_hull: exact,
                tolerance_px: super::refine::tolerance(exact),
            };
            super::refine::stored_residual(&fit, &cover)?.0
        }
    };
    Ok(Table::from_model(Model {
        kept,
        excluded,
        image_size,
        max_phi_rad,
        phi_limit,
        base,
        residual,
        smoothing: None,
        exact,
    }))
}

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
}

/// The payload, read from the front; `at` counts the bytes read and `last` is where the last
/// field read starts, so errors can say where.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    last: usize,
}

impl Reader<'_> {
    /// An error about the last field read, with its byte offset in the file.
    fn error(&self, message: String) -> Error {
        self.error_at(self.last, message)
    }
    /// An error about the field at `at` bytes into the payload.
    fn error_at(&self, at: usize, message: String) -> Error {
        Error::BadTableFile(format!("at byte {}: {message}", HEADER_LEN + at))
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N]> {
        if self.bytes.len() < N {
            return Err(self.error_at(self.at, "the table data ends early".into()));
        }
        let (head, rest) = self.bytes.split_at(N);
        self.bytes = rest;
        self.last = self.at;
        self.at += N;
        Ok(head.try_into().expect("N bytes"))
    }
    fn f32(&mut self) -> Result<f32> {
        Ok(f32::from_le_bytes(self.take()?))
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    /// A count of records of `record_len` bytes each, checked against what is left.
    fn count(&mut self, record_len: usize) -> Result<usize> {
        let n = self.u32()? as usize;
        if n.saturating_mul(record_len) > self.bytes.len() {
            return Err(self.error(format!(
                "a count of {n} records does not fit in the {} bytes left",
                self.bytes.len()
            )));
        }
        Ok(n)
    }
}
