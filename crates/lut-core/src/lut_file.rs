//! The `.lut` file: a table saved as bytes (the caller reads and writes the file).
//!
//! Layout, little-endian: the 8-byte magic `FISHLUT\x1a`, a `u32` format version, a `u64`
//! payload length, the payload, and the CRC-32 of the payload. The payload holds the samples'
//! image size, the coverage limit, the base model's coefficients and the samples (kept, then
//! excluded); the residual interpolation is rebuilt from them on loading, exactly as it was.

use crate::base_model::BaseModel;
use crate::error::{Error, Result};
use crate::fit::Fit;
use crate::ray::Ray;
use crate::samples::{ImageSize, Sample, Samples, check_sample};
use crate::table::{Model, Table};
use nalgebra::Point2;

/// The first bytes of every `.lut` file.
pub const MAGIC: &[u8; 8] = b"FISHLUT\x1a";
/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;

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
        let (cx, cy) = m.fit.base.coefficients();
        p.u32(cx.len() as u32);
        cx.iter().chain(cy).for_each(|c| p.f64(*c));
        for set in [&m.kept, &m.excluded] {
            p.u32(set.len() as u32);
            for s in set.iter() {
                p.f64(s.ray.phi_rad);
                p.f64(s.ray.theta_rad);
                p.f64(s.pixel.x);
                p.f64(s.pixel.y);
                p.u32(s.line as u32);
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
        if version != FORMAT_VERSION {
            return Err(bad(format!(
                "format version {version}; this build reads version {FORMAT_VERSION}"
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
        decode_payload(payload).map_err(|e| match e {
            Error::BadTableFile(m) => Error::BadTableFile(m),
            other => Error::BadTableFile(format!("inconsistent contents: {other}")),
        })
    }
}

fn decode_payload(payload: &[u8]) -> Result<Table> {
    let mut r = Reader(payload);
    let has_size = r.u8()?;
    let (w, h) = (r.f64()?, r.f64()?);
    let image_size = match has_size {
        0 => None,
        1 => Some(ImageSize {
            width: w,
            height: h,
        }),
        other => return Err(Error::BadTableFile(format!("image-size flag {other}"))),
    };
    let max_phi_rad = r.f64()?;
    if !(max_phi_rad > 0.0 && max_phi_rad < std::f64::consts::PI) {
        return Err(Error::BadTableFile(format!(
            "coverage limit {max_phi_rad} rad is outside (0, pi)"
        )));
    }
    let n = r.count(16)?;
    let cx: Vec<f64> = (0..n).map(|_| r.f64()).collect::<Result<_>>()?;
    let cy: Vec<f64> = (0..n).map(|_| r.f64()).collect::<Result<_>>()?;
    if !cx.iter().chain(&cy).all(|c| c.is_finite()) {
        return Err(Error::BadTableFile(
            "a base-model coefficient is not finite".into(),
        ));
    }
    let base = BaseModel::from_coefficients(cx, cy)?;
    let mut sets = [Vec::new(), Vec::new()];
    for set in &mut sets {
        let n = r.count(36)?;
        for _ in 0..n {
            let ray = Ray::from_radians(r.f64()?, r.f64()?);
            let pixel = Point2::new(r.f64()?, r.f64()?);
            let line = r.u32()? as usize;
            set.push(Sample { ray, pixel, line });
        }
    }
    if !r.0.is_empty() {
        return Err(Error::BadTableFile(format!(
            "{} unread bytes at the end of the table data",
            r.0.len()
        )));
    }
    let [kept, excluded] = sets;
    // Validate the samples as any input is validated (ranges, duplicates, geometry).
    let kept = Samples::new(kept, image_size)?.as_slice().to_vec();
    for s in &excluded {
        check_sample(s, image_size)?;
    }
    let points: Vec<([f64; 2], Point2<f64>)> =
        kept.iter().map(|s| (s.ray.azimuthal(), s.pixel)).collect();
    let fit = Fit::with_base(base, &points)?;
    Ok(Table::from_model(Model {
        kept,
        excluded,
        image_size,
        max_phi_rad,
        fit,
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
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N]> {
        if self.0.len() < N {
            return Err(Error::BadTableFile("the table data ends early".into()));
        }
        let (head, rest) = self.0.split_at(N);
        self.0 = rest;
        Ok(head.try_into().expect("N bytes"))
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
        if n.saturating_mul(record_len) > self.0.len() {
            return Err(Error::BadTableFile(format!(
                "a count of {n} records does not fit in the {} bytes left",
                self.0.len()
            )));
        }
        Ok(n)
    }
}
