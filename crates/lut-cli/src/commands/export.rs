//! `lut export`: the map of a view in the formats of other tools, so that they can apply the
//! correction (or its reverse) themselves.
//!
//! - OpenCV: `map_x`/`map_y` float32 arrays for `cv2.remap(photo, map_x, map_y,
//!   cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)`. Positions are clamped onto the
//!   outermost pixel centres, which samples exactly what `lut` samples at the photo's edge;
//!   pixels that show nothing hold -1, which `BORDER_CONSTANT` fills.
//! - ffmpeg's `remap` filter: 16-bit binary PGM `xmap`/`ymap` of whole pixels (the nearest
//!   pixel, as `lut --interp nearest` takes); pixels that show nothing hold 65535, off every
//!   frame, which the filter fills with black.
//! - Nuke/Natron STMap: an RGBA float OpenEXR image with the normalised source position of
//!   every pixel, `u = (x + 0.5) / width` in R and `v = 1 - (y + 0.5) / height` in G (STMaps
//!   count v from the bottom), 0 in B and 1 in A where the pixel shows something (0 in all four
//!   where it does not).

use anyhow::{Context, Result, bail};
use image::{DynamicImage, ImageBuffer, Luma, Rgba};
use lut_core::Map;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::{ExportArgs, ExportFormat};
use crate::files::{check_output, load_table, parse_size};
use crate::outputs::{Partial, commit};

/// What ffmpeg's maps hold for a pixel that shows nothing.
const PGM_NOTHING: u16 = u16::MAX;

pub fn run(args: &ExportArgs, out: &mut dyn Write) -> Result<()> {
    let (width, height) = parse_size(&args.source, "--for")?;
    let view = crate::view_args::build_view(&args.view)?;
    let formats = if args.to.is_empty() {
        vec![
            ExportFormat::Opencv,
            ExportFormat::Ffmpeg,
            ExportFormat::Stmap,
        ]
    } else {
        // `--to opencv --to opencv` writes the pair once.
        let mut formats = Vec::new();
        for format in &args.to {
            if !formats.contains(format) {
                formats.push(*format);
            }
        }
        formats
    };
    let files: Vec<(ExportFormat, Vec<PathBuf>)> = formats
        .iter()
        .map(|&format| (format, file_names(&args.output, format)))
        .collect();
    for path in files.iter().flat_map(|(_, paths)| paths) {
        check_output(path, &[&args.table])?;
    }
    let table = load_table(&args.table, &args.table_args, out)?;
    let map = if args.redistort {
        Map::redistort(&table, &view, width, height)
    } else {
        Map::new(&table, &view, width, height)
    }
    .with_context(|| {
        format!(
            "cannot map {} onto {width}x{height} photos",
            args.table.display()
        )
    })?;
    if formats.contains(&ExportFormat::Ffmpeg) {
        let (sw, sh) = map.source_size();
        if sw >= u32::from(PGM_NOTHING) || sh >= u32::from(PGM_NOTHING) {
            bail!(
                "ffmpeg's 16-bit maps cannot address an image of {sw}x{sh}: use --to opencv,stmap"
            );
        }
    }
    // Every file is written before any is renamed into place: the set appears whole or not at
    // all (Ctrl-C or a full disk in the middle leaves none of it).
    let mut parts = Vec::new();
    for (format, paths) in &files {
        match format {
            ExportFormat::Opencv => {
                for (path, values) in paths.iter().zip(map.opencv_maps()) {
                    parts.push(npy(path, &map, &values)?);
                }
            }
            ExportFormat::Ffmpeg => {
                for (path, image) in paths.iter().zip(ffmpeg_maps(&map)) {
                    parts.push(Partial::written(path, |w| {
                        use image::codecs::pnm::{GraymapHeader, PnmEncoder, SampleEncoding};
                        // A plain 16-bit P5 graymap (the encoder's own choice would be PAM).
                        let header = GraymapHeader {
                            encoding: SampleEncoding::Binary,
                            width: image.width(),
                            height: image.height(),
                            maxwhite: u32::from(u16::MAX),
                        };
                        let encoder = PnmEncoder::new(w).with_header(header.into());
                        Ok(image.write_with_encoder(encoder)?)
                    })?);
                }
            }
            ExportFormat::Stmap => parts.push(Partial::written(&paths[0], |w| {
                Ok(stmap(&map).write_to(w, image::ImageFormat::OpenExr)?)
            })?),
        }
    }
    commit(parts)?;
    for path in files.iter().flat_map(|(_, paths)| paths) {
        writeln!(out, "wrote {}", path.display())?;
    }
    let (w, h) = map.size();
    let (sw, sh) = map.source_size();
    writeln!(out, "maps of {w}x{h} pixels into {sw}x{sh} images")?;
    Ok(())
}

/// The files a format writes for `prefix`.
fn file_names(prefix: &Path, format: ExportFormat) -> Vec<PathBuf> {
    let with = |suffix: &str| {
        let mut name = prefix.as_os_str().to_os_string();
        name.push(suffix);
        PathBuf::from(name)
    };
    match format {
        ExportFormat::Opencv => vec![with("_map_x.npy"), with("_map_y.npy")],
        ExportFormat::Ffmpeg => vec![with("_xmap.pgm"), with("_ymap.pgm")],
        ExportFormat::Stmap => vec![with("_stmap.exr")],
    }
}

/// ffmpeg's maps: the nearest whole pixel, [`PGM_NOTHING`] where nothing shows.
fn ffmpeg_maps(map: &Map) -> [DynamicImage; 2] {
    let (w, h) = map.size();
    let (sw, sh) = map.source_size();
    let nearest = |v: f32, size: u32| ((v + 0.5).floor().max(0.0) as u32).min(size - 1) as u16;
    let channel = |pick: fn(&[f32; 2]) -> f32, size: u32| {
        let data: Vec<u16> = map
            .positions()
            .iter()
            .map(|p| {
                if p[0].is_nan() {
                    PGM_NOTHING
                } else {
                    nearest(pick(p), size)
                }
            })
            .collect();
        DynamicImage::ImageLuma16(
            ImageBuffer::<Luma<u16>, _>::from_raw(w, h, data).expect("one value per pixel"),
        )
    };
    [channel(|p| p[0], sw), channel(|p| p[1], sh)]
}

/// The STMap: normalised positions (v from the bottom) in R and G, coverage in A.
fn stmap(map: &Map) -> DynamicImage {
    let (w, h) = map.size();
    let (sw, sh) = map.source_size();
    let data: Vec<f32> = map
        .positions()
        .iter()
        .flat_map(|&[x, y]| {
            if x.is_nan() {
                [0.0; 4]
            } else {
                [(x + 0.5) / sw as f32, 1.0 - (y + 0.5) / sh as f32, 0.0, 1.0]
            }
        })
        .collect();
    DynamicImage::ImageRgba32F(
        ImageBuffer::<Rgba<f32>, _>::from_raw(w, h, data).expect("four values per pixel"),
    )
}

/// A `.npy` file of the map's `values`, written and not yet renamed into place.
fn npy(path: &Path, map: &Map, values: &[f32]) -> Result<Partial> {
    let (w, h) = map.size();
    Partial::written(path, |out| {
        use npyz::WriterBuilder;
        let mut writer = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(&[u64::from(h), u64::from(w)])
            .writer(out)
            .begin_nd()?;
        writer.extend(values.iter().copied())?;
        writer.finish()?;
        Ok(())
    })
}
