//! What can go wrong in the page, with lut-core's errors kept whole inside: the page names the
//! file or the control, lut-core says what is wrong with it. The page shows them as text.

/// An error the page shows.
#[derive(Debug, thiserror::Error)]
pub enum PageError {
    /// The browser (or the native file dialog) could not read a file.
    #[error("cannot read {name}: {message}")]
    Read {
        /// The file's name.
        name: String,
        /// What the platform said.
        message: String,
    },
    /// A file the page read is not a valid table, samples file or photo.
    #[error("{name}: {source}")]
    File {
        /// The file's name.
        name: String,
        /// What is wrong in it.
        source: lut_core::Error,
    },
    /// A photo has more pixels than the page opens.
    #[error(
        "{name}: the photo is {width}x{height}, more than the {megapixels} million pixels the \
         page opens"
    )]
    TooLarge {
        /// The file's name.
        name: String,
        /// Its width, pixels.
        width: u32,
        /// Its height, pixels.
        height: u32,
        /// The most the page opens, millions of pixels.
        megapixels: u64,
    },
    /// A file that is none of the kinds the page opens.
    #[error("{name} is neither a photo (PNG, JPEG), a samples CSV nor a .lut table")]
    Unknown {
        /// The file's name.
        name: String,
    },
    /// Samples that make no table.
    #[error("cannot build a table from {name}: {source}")]
    Table {
        /// Where the samples came from.
        name: String,
        /// Why.
        source: lut_core::Error,
    },
    /// A table made for photos of another size or shape.
    #[error("{table} does not fit {photo}: {source}")]
    Fit {
        /// The table's name.
        table: String,
        /// The photo's name.
        photo: String,
        /// Why.
        source: lut_core::Error,
    },
    /// A control's setting makes no view or target.
    #[error("{control}: {source}")]
    Control {
        /// The control, as the page labels it.
        control: &'static str,
        /// What is wrong with its value.
        source: lut_core::Error,
    },
    /// The download needs a photo and a table that fits it.
    #[error("no photo with a table that fits it is loaded")]
    NothingToCorrect,
    /// lut-core refused the view, the map or the remap.
    #[error(transparent)]
    Core(#[from] lut_core::Error),
    /// The corrected picture could not be encoded.
    #[error("cannot encode the PNG: {0}")]
    Encode(image::ImageError),
    /// The download could not be written (natively).
    #[error("cannot write {path}: {source}")]
    Write {
        /// Where.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The browser could not offer the download.
    #[error("cannot offer the download: {0}")]
    Download(&'static str),
}
