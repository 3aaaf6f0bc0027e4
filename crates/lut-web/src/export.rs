//! The downloaded picture: the CPU path of `lut-core` at the view's full canvas size.

use crate::error::PageError;
use lut_core::{Interpolation, Map, RemapOptions, Table, View};

/// Corrects `photo` through `table` (scaled to the photo) into `view` with `lut-core`'s
/// `Map` and `remap`, as `lut undistort` does, and encodes it as PNG.
pub fn corrected_png(
    table: &Table,
    view: &dyn View,
    photo: &image::RgbImage,
    interpolation: Interpolation,
) -> Result<Vec<u8>, PageError> {
    let map = Map::new(table, view, photo.width(), photo.height())?;
    let options = RemapOptions {
        interpolation,
        fill: image::Rgb([0, 0, 0]),
    };
    let corrected = lut_core::remap(photo, &map, &options)?;
    let mut png = Vec::new();
    corrected
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(PageError::Encode)?;
    Ok(png)
}

/// Offers `bytes` to the user as a download named `name`: a save dialog natively, a
/// Blob behind a clicked link in the browser.
#[cfg(not(target_arch = "wasm32"))]
pub fn save(name: &str, bytes: &[u8]) -> Result<Option<String>, PageError> {
    let Some(path) = rfd::FileDialog::new().set_file_name(name).save_file() else {
        return Ok(None);
    };
    // Write beside the target and rename, so a failed write never leaves half a file.
    let partial = path.with_extension("png.partial");
    std::fs::write(&partial, bytes)
        .and_then(|()| std::fs::rename(&partial, &path))
        .map_err(|source| PageError::Write {
            path: path.display().to_string(),
            source,
        })?;
    Ok(Some(path.display().to_string()))
}

/// Offers `bytes` to the user as a download named `name`: a save dialog natively, a
/// Blob behind a clicked link in the browser.
#[cfg(target_arch = "wasm32")]
pub fn save(name: &str, bytes: &[u8]) -> Result<Option<String>, PageError> {
    use wasm_bindgen::JsCast;
    let fail = PageError::Download;
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::of1(&array);
    let options = web_sys::BlobPropertyBag::new();
    options.set_type("image/png");
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)
        .map_err(|_| fail("no Blob"))?;
    let url =
        web_sys::Url::create_object_url_with_blob(&blob).map_err(|_| fail("no object URL"))?;
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or_else(|| fail("no document"))?;
    let anchor: web_sys::HtmlAnchorElement = document
        .create_element("a")
        .map_err(|_| fail("no link element"))?
        .dyn_into()
        .map_err(|_| fail("no link element"))?;
    anchor.set_href(&url);
    anchor.set_download(name);
    anchor.click();
    let _ = web_sys::Url::revoke_object_url(&url);
    Ok(Some(name.to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use lut_core::{Perspective, Samples, TableOptions};

    #[test]
    fn png_is_the_full_canvas() {
        let samples = Samples::parse(crate::assets::STREET_SAMPLES).unwrap();
        let table = Table::from_samples(&samples, &TableOptions::default()).unwrap();
        let photo = image::load_from_memory(crate::assets::STREET_PHOTO)
            .unwrap()
            .to_rgb8();
        let view = Perspective::new(100.0, 120.0)
            .unwrap()
            .with_size(240, 160)
            .unwrap();
        let png = corrected_png(&table, &view, &photo, Interpolation::Bilinear).unwrap();
        let back = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(back.dimensions(), (240, 160));
        // The centre shows the photo's centre region, not the black fill.
        let centre = back.get_pixel(120, 80);
        assert!(centre.0.iter().any(|&c| c > 20), "{centre:?}");
    }
}
