//! A fast check of a JPEG's entropy-coded data, before it is decoded.
//!
//! Decoders such as zune-jpeg accept damaged scans silently: a flipped bit, a zeroed block or a
//! header that promises more rows than the scan holds give an image with garbage below the
//! damage and no error. [`check_entropy_data`] walks the Huffman-coded data of every scan the way
//! libjpeg and ffmpeg decode it, without computing a single pixel, and reports the first place
//! where the data cannot be what an encoder wrote.
//!
//! What is walked: baseline and extended sequential Huffman frames (SOF0, SOF1) and progressive
//! Huffman frames (SOF2), 8-bit and 12-bit, 1 to 4 components with any sampling factors (1 to 4),
//! interleaved and non-interleaved scans, several scans, Huffman tables redefined between scans
//! (and the standard tables of Annex K.3 where a scan uses slot 0 or 1 undefined, as Motion-JPEG
//! frames do), restart intervals and their RST0..RST7 sequence. What is not walked (reported as
//! whole): lossless, hierarchical and arithmetic-coded frames (SOF3, SOF5..SOF7, SOF9..SOF15),
//! frames whose height comes later in a DNL marker, and files whose headers are malformed or
//! absent: naming those is the decoder's business.
//!
//! The walk reads the bits through a 64-bit buffer, looks Huffman codes up 9 bits at a time
//! (longer codes take a slower path), and in sequential scans looks up as many whole AC symbols
//! as 13 bits hold at once; it allocates per file, never per MCU. Its time grows with the
//! compressed bits, a decoder's with the pixels: measured against zune-jpeg's decode of the
//! same file, 11 to 17 % for baseline files of 0.5 to 1 bit a pixel, 15 to 24 % at 3 bits, 28 %
//! at 7; 21 to 28 % for progressive files of 0.7 to 1 bit a pixel and 35 to 40 % at 3 bits,
//! where the refinement scans are the slow part.

use std::fmt;

/// Damage found in a JPEG's entropy-coded data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    /// Offset in the file of the byte where the damage was found.
    pub byte: usize,
    /// Index of the scan (0 for the first SOS of the file).
    pub scan: usize,
    /// Index of the MCU (row-major; a block of the one component in a non-interleaved scan)
    /// being decoded when the damage was found: `mcus` when it was found after the last one.
    pub mcu: usize,
    /// Number of MCUs in the scan.
    pub mcus: usize,
    /// What is wrong.
    pub kind: DamageKind,
}

/// What is wrong with a scan's entropy-coded data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DamageKind {
    /// A bit sequence that is no code of the Huffman table in use.
    InvalidCode,
    /// A run of coefficients that goes past the last coefficient of the block or band
    /// (an AC index past 63, or past the scan's spectral end).
    CoefficientOverflow,
    /// A value of more bits than the sample precision allows (DC differences of at most 11
    /// bits and AC coefficients of at most 10 at 8 bits; 15 and 14 at 12 bits; a new
    /// coefficient of 1 bit in a progressive AC refinement scan).
    ValueTooLarge {
        /// The size the code announces, in bits.
        bits: u8,
        /// The largest size possible there.
        max: u8,
    },
    /// A marker, or the end of the file, before the last MCU of the scan.
    EndsEarly {
        /// MCUs decoded whole before the data ran out.
        decoded_mcus: usize,
        /// MCUs the frame header and scan header call for.
        total_mcus: usize,
    },
    /// Bytes left over after the last MCU of the scan or of a restart interval, before the
    /// next marker, beyond the padding of the final byte (fill bytes of 0xFF are not counted).
    ExtraData {
        /// Data bytes from the first to the last one that is not 0xFF.
        bytes: usize,
    },
    /// Padding bits after the last MCU of a scan or restart interval that are neither all 1s
    /// (as the standard asks) nor all 0s (as some encoders write, and ffmpeg accepts).
    BadPadding,
    /// A restart marker with the wrong number.
    RestartOutOfOrder {
        /// The number due (0 to 7).
        expected: u8,
        /// The number found.
        found: u8,
    },
    /// More data where a restart interval ends, and no restart marker up to the next marker.
    MissingRestart {
        /// The number of the restart marker that was due (0 to 7).
        expected: u8,
    },
}

impl fmt::Display for DamageKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidCode => write!(f, "an invalid Huffman code"),
            Self::CoefficientOverflow => write!(f, "coefficients past the end of a block"),
            Self::ValueTooLarge { bits, max } => {
                write!(f, "a value of {bits} bits where at most {max} are possible")
            }
            Self::EndsEarly {
                decoded_mcus,
                total_mcus,
            } => {
                write!(f, "the data ends after {decoded_mcus} of {total_mcus} MCUs")
            }
            Self::ExtraData { bytes } => write!(f, "{bytes} bytes of data that no MCU uses"),
            Self::BadPadding => write!(f, "padding bits that are neither all 1s nor all 0s"),
            Self::RestartOutOfOrder { expected, found } => {
                write!(f, "restart marker RST{found} where RST{expected} is due")
            }
            Self::MissingRestart { expected } => {
                write!(f, "no restart marker where RST{expected} is due")
            }
        }
    }
}

impl fmt::Display for Damage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "corrupt JPEG data at byte {} (", self.byte)?;
        if self.scan > 0 {
            write!(f, "scan {}, ", self.scan + 1)?;
        }
        write!(f, "MCU {} of {}): {}", self.mcu, self.mcus, self.kind)
    }
}

impl std::error::Error for Damage {}

/// Walks the entropy-coded data of every scan of a JPEG file and returns the first damage.
///
/// `Ok(())` when every scan is whole and consistent: each Huffman code valid, each block within
/// its 64 coefficients, each value within the precision, each restart interval closed by the
/// right RSTn marker, and each scan holding exactly the MCUs its headers call for (up to the
/// padding bits of its last byte and fill bytes of 0xFF). Also `Ok(())` for what this check does
/// not walk: lossless, hierarchical and arithmetic-coded frames (SOF3, SOF5 to SOF15), a height
/// given by a DNL marker, and malformed or missing headers (no SOI, a segment cut short, a scan
/// before its frame, a bad Huffman table, an undefined table in slots 2 or 3, an unknown
/// component, a bad progression): those are the decoder's to name. Nor are progressive frames
/// walked that are too big for the record this walk keeps (a bit per coefficient: more than
/// 2^25 blocks, or more blocks than 8 times the file's bytes), nor their AC scans past 16 visits
/// of every block. What follows the first EOI is not read, and a missing EOI after a whole scan
/// is not reported.
///
/// Never panics, on any input.
///
/// # Errors
///
/// The first [`Damage`] found in the entropy-coded data.
pub fn check_entropy_data(bytes: &[u8]) -> Result<(), Damage> {
    match Walker::new(bytes).run() {
        Err(Stop::Damage(d)) => Err(d),
        Ok(()) | Err(Stop::Skip) => Ok(()),
    }
}

/// Why the walk stopped before the end of the file.
enum Stop {
    /// Damage in the entropy-coded data.
    Damage(Damage),
    /// A file this check does not walk, or a malformed header.
    Skip,
}

/// What went wrong inside one block, before it is placed in the file.
#[derive(Clone, Copy)]
enum Fault {
    /// See [`DamageKind::InvalidCode`].
    InvalidCode,
    /// See [`DamageKind::CoefficientOverflow`].
    Overflow,
    /// See [`DamageKind::ValueTooLarge`].
    TooLarge(u8, u8),
}

/// Set in a lookup entry that the fast paths do not handle: a code longer than
/// [`LUT_BITS`] bits or none, EOB, ZRL, or a value too large.
const SPECIAL: u32 = 1 << 31;
/// Bits looked up at once.
const LUT_BITS: u32 = 9;
/// Bits looked up at once for several AC symbols of a sequential scan (8192 entries of 2
/// bytes: two AC tables fill a 32 KiB L1 cache, and measured faster than 12 bits all the same).
const MULTI_BITS: u32 = 13;
/// A multi-symbol entry that the fast path does not handle: its step, 63, takes any index
/// past the block's end, where the fast path gives way to the symbol-by-symbol one.
const MULTI_SPECIAL: u16 = 63 << 4;
/// Set in a multi-symbol entry whose last symbol is an end of block.
const MULTI_EOB: u16 = 1 << 10;

/// A Huffman table, ready to decode.
///
/// Each lookup entry holds, for the next [`LUT_BITS`] bits: the code's length plus the value
/// bits it announces (bits 0..8), the index step of an AC symbol, run + 1 (bits 8..16), the
/// symbol (bits 16..24), the code's length (bits 24..28, 0 for longer codes or none), and
/// [`SPECIAL`].
struct Table {
    /// The lookup table.
    lut: [u32; 1 << LUT_BITS],
    /// The largest code of each length (index 1 to 16), or -1 where there is none.
    maxcode: [i32; 17],
    /// For each length, what to add to a code to get its index in `vals`.
    valoff: [i32; 17],
    /// The symbols, in code order.
    vals: [u8; 256],
    /// The largest value size allowed, in bits.
    max: u8,
    /// For an AC table, for the next [`MULTI_BITS`] bits: as many whole symbols (code and
    /// value bits) of a sequential scan as they hold: their bits (bits 0..4), the sum of their
    /// index steps (bits 4..10), [`MULTI_EOB`]; [`MULTI_SPECIAL`] where not even one fits.
    multi: [u16; 1 << MULTI_BITS],
}

impl Table {
    /// Builds a table from the code counts per length and the symbols; `None` when the counts
    /// overflow the code space. `max` is the largest value size the precision allows for this
    /// class (DC: categories; AC: the low nibble); `multi`, whether to fill [`Table::multi`]
    /// (for the AC tables of sequential scans).
    fn build(counts: &[u8; 16], vals: &[u8], dc: bool, max: u8, multi: bool) -> Option<Self> {
        let mut t = Self {
            lut: [SPECIAL; 1 << LUT_BITS],
            maxcode: [-1; 17],
            valoff: [0; 17],
            vals: [0; 256],
            max,
            multi: [MULTI_SPECIAL; 1 << MULTI_BITS],
        };
        let n = vals.len().min(256);
        t.vals[..n].copy_from_slice(&vals[..n]);
        let mut code: u32 = 0;
        let mut p: usize = 0;
        for len in 1..=16u32 {
            let count = u32::from(counts[len as usize - 1]);
            if count > 0 {
                t.valoff[len as usize] = p as i32 - code as i32;
            }
            for _ in 0..count {
                if code >= 1 << len || p >= n {
                    return None;
                }
                let sym = t.vals[p];
                if len <= LUT_BITS {
                    let entry = Self::entry(sym, len, dc, max);
                    let shift = LUT_BITS - len;
                    let first = (code << shift) as usize;
                    for e in &mut t.lut[first..first + (1 << shift)] {
                        *e = entry;
                    }
                }
                code += 1;
                p += 1;
            }
            if count > 0 {
                t.maxcode[len as usize] = code as i32 - 1;
            }
            code <<= 1;
        }
        if multi {
            t.build_multi();
        }
        Some(t)
    }

    /// Fills [`Table::multi`] from [`Table::lut`].
    fn build_multi(&mut self) {
        for i in 0..1u32 << MULTI_BITS {
            let window = i << (32 - MULTI_BITS);
            let (mut used, mut step, mut eob) = (0u32, 0u32, false);
            while used < MULTI_BITS {
                let e = self.lut[((window << used) >> (32 - LUT_BITS)) as usize];
                let (sym, len) = ((e >> 16) & 0xFF, (e >> 24) & 15);
                let (bits, inc) = if e & SPECIAL == 0 {
                    (e & 0xFF, (e >> 8) & 0xFF)
                } else if len != 0 && sym == 0xF0 {
                    (len, 16)
                } else if len != 0 && sym & 15 == 0 {
                    eob = true;
                    (len, 0)
                } else {
                    break;
                };
                if used + bits > MULTI_BITS || step + inc > 62 {
                    eob = false;
                    break;
                }
                used += bits;
                step += inc;
                if eob {
                    break;
                }
            }
            if used > 0 {
                self.multi[i as usize] =
                    used as u16 | (step as u16) << 4 | if eob { MULTI_EOB } else { 0 };
            }
        }
    }

    /// The lookup entry of a code of `len` bits for `sym`.
    fn entry(sym: u8, len: u32, dc: bool, max: u8) -> u32 {
        let base = u32::from(sym) << 16 | len << 24;
        let (size, run) = if dc {
            (sym, 0)
        } else {
            (sym & 15, u32::from(sym >> 4))
        };
        let fast = size <= max && (dc || size != 0);
        if fast {
            base | (len + u32::from(size)) | (run + 1) << 8
        } else {
            base | SPECIAL
        }
    }

    /// Decodes the next symbol without consuming it: `(symbol, code length)`.
    #[inline]
    fn decode(&self, r: &Reader<'_>) -> Result<(u8, u32), Fault> {
        let e = self.lut[r.peek(LUT_BITS) as usize];
        let len = (e >> 24) & 15;
        if len != 0 {
            return Ok(((e >> 16) as u8, len));
        }
        self.decode_long(r)
    }

    /// Decodes a code longer than [`LUT_BITS`] bits.
    #[cold]
    fn decode_long(&self, r: &Reader<'_>) -> Result<(u8, u32), Fault> {
        for len in LUT_BITS + 1..=16 {
            let code = r.peek(len) as i32;
            if code <= self.maxcode[len as usize] {
                let idx = code + self.valoff[len as usize];
                return usize::try_from(idx)
                    .ok()
                    .and_then(|i| self.vals.get(i))
                    .map(|&s| (s, len))
                    .ok_or(Fault::InvalidCode);
            }
        }
        Err(Fault::InvalidCode)
    }
}

/// The code counts and symbols of a table as a DHT segment defines it.
#[derive(Clone)]
struct RawTable {
    /// Codes per length, 1 to 16 bits.
    counts: [u8; 16],
    /// The symbols.
    vals: Vec<u8>,
}

/// The standard tables of Annex K.3 (luminance DC, chrominance DC, luminance AC, chrominance AC),
/// which decoders use where a scan needs slot 0 or 1 and no DHT defined it.
const STD_DC_COUNTS: [[u8; 16]; 2] = [
    [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0],
    [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0],
];
/// The symbols of the standard DC tables (the same for both).
const STD_DC_VALS: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
/// The code counts of the standard AC tables.
const STD_AC_COUNTS: [[u8; 16]; 2] = [
    [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d],
    [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77],
];
/// The symbols of the standard luminance AC table.
const STD_AC_LUMA: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7,
    0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5,
    0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];
/// The symbols of the standard chrominance AC table.
const STD_AC_CHROMA: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33, 0x52, 0xf0,
    0x15, 0x62, 0x72, 0xd1, 0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18, 0x19, 0x1a, 0x26,
    0x27, 0x28, 0x29, 0x2a, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5,
    0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3,
    0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda,
    0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

/// Reads the bits of entropy-coded data, MSB first, undoing byte stuffing.
///
/// At a marker (0xFF followed by anything but 0x00) or the end of the file
/// it stops loading and appends zero bits, counting them, so that decoding goes on to the end of
/// the MCU and [`Reader::overrun`] then tells whether it used any.
#[derive(Clone, Copy)]
struct Reader<'a> {
    /// The whole file.
    data: &'a [u8],
    /// The next byte to load.
    pos: usize,
    /// Bits not yet consumed, from the most significant; zero below `nbits`.
    buf: u64,
    /// Number of bits in `buf`.
    nbits: u32,
    /// Whether a marker or the end of the file was reached.
    hit: bool,
    /// Where: the first 0xFF of the marker, or the length of the file.
    mark: usize,
    /// Zero bits appended since.
    fake: u32,
}

impl<'a> Reader<'a> {
    /// A reader of the data that starts at `pos`.
    fn new(data: &'a [u8], pos: usize) -> Self {
        Self {
            data,
            pos,
            buf: 0,
            nbits: 0,
            hit: false,
            mark: 0,
            fake: 0,
        }
    }

    /// Makes sure at least 32 bits are buffered.
    #[inline(always)]
    fn ensure(&mut self) {
        if self.nbits < 32 {
            self.refill();
        }
    }

    /// Loads bytes until at least 57 bits are buffered (zero bits past a marker).
    #[inline(always)]
    fn refill(&mut self) {
        if !self.hit
            && let Some(chunk) = self.data.get(self.pos..self.pos + 8)
            && let Ok(arr) = <[u8; 8]>::try_from(chunk)
        {
            let x = u64::from_be_bytes(arr);
            let y = !x;
            // No byte of `x` is 0xFF: take as many whole bytes as fit.
            if y.wrapping_sub(0x0101_0101_0101_0101) & !y & 0x8080_8080_8080_8080 == 0 {
                let k = (64 - self.nbits) / 8;
                let bits = k * 8;
                self.buf |= (x >> (64 - bits)) << (64 - bits - self.nbits);
                self.nbits += bits;
                self.pos += k as usize;
                return;
            }
        }
        // By value, so that the caller's copy can live in registers.
        *self = self.refill_slow();
    }

    /// [`Reader::refill`] byte by byte, near 0xFF bytes, markers and the end of the file.
    #[cold]
    #[inline(never)]
    fn refill_slow(mut self) -> Self {
        while self.nbits <= 56 {
            let byte = match self.data.get(self.pos) {
                _ if self.hit => break,
                None => {
                    self.stop(self.data.len());
                    break;
                }
                Some(&0xFF) => {
                    if self.data.get(self.pos + 1) == Some(&0) {
                        self.pos += 2;
                        0xFF
                    } else {
                        self.stop(self.pos);
                        break;
                    }
                }
                Some(&b) => {
                    self.pos += 1;
                    b
                }
            };
            self.buf |= u64::from(byte) << (56 - self.nbits);
            self.nbits += 8;
        }
        if self.hit {
            self.fake += 64 - self.nbits;
            self.nbits = 64;
        }
        self
    }

    /// Records a marker or the end of the file at `at`.
    fn stop(&mut self, at: usize) {
        self.hit = true;
        self.mark = at;
    }

    /// The next `n` bits (1 to 32), not consumed.
    #[inline(always)]
    fn peek(&self, n: u32) -> u32 {
        (self.buf >> (64 - n)) as u32
    }

    /// Consumes `n` bits (0 to 32); [`Reader::ensure`] must have been called since at least `n`
    /// bits were last consumed.
    #[inline(always)]
    fn consume(&mut self, n: u32) {
        self.buf <<= n;
        self.nbits -= n;
    }

    /// Reads `n` bits (0 to 16) as a number.
    #[inline]
    fn bits(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        let v = self.peek(n);
        self.consume(n);
        v
    }

    /// Consumes `n` bits, any number.
    #[inline(always)]
    fn skip(&mut self, n: u32) {
        if n < 64 && n <= self.nbits {
            self.buf = if n == 0 { self.buf } else { self.buf << n };
            self.nbits -= n;
        } else {
            // By value, so that the caller's copy can live in registers.
            *self = self.skip_long(n);
        }
    }

    /// [`Reader::skip`] of more bits than are buffered.
    #[cold]
    #[inline(never)]
    fn skip_long(mut self, mut n: u32) -> Self {
        while n > 0 {
            self.ensure();
            let step = n.min(32);
            self.consume(step);
            n -= step;
        }
        self
    }

    /// Whether decoding used bits past the marker or the end of the file.
    #[inline(always)]
    fn overrun(&self) -> bool {
        self.hit && self.fake > self.nbits
    }

    /// Bits buffered that came from the file.
    fn real_bits(&self) -> u32 {
        if self.hit {
            self.nbits.saturating_sub(self.fake)
        } else {
            self.nbits
        }
    }

    /// Offset in the file of the byte that holds the next bit.
    fn byte_offset(&self) -> usize {
        let mut p = if self.hit { self.mark } else { self.pos };
        let mut n = self.real_bits().div_ceil(8);
        while n > 0 && p > 0 {
            if p >= 2 && self.data[p - 1] == 0 && self.data[p - 2] == 0xFF {
                p -= 2;
            } else {
                p -= 1;
            }
            n -= 1;
        }
        p
    }

    /// Starts again at `pos`, after a restart marker.
    fn restart(&mut self, pos: usize) {
        *self = Self::new(self.data, pos);
    }
}

/// What follows the last MCU of a scan or restart interval.
struct Tail {
    /// Where the padding bits are, when they are neither all 1s nor all 0s.
    bad_padding: Option<usize>,
    /// Data bytes from the first to the last one that is not 0xFF.
    extra: usize,
    /// Where the first of them is.
    first: usize,
    /// The next marker: offset of its first 0xFF (after fill bytes) and code; `None` at the end
    /// of the file.
    marker: Option<(usize, u8)>,
}

/// Scans from `p` to the next marker, counting data bytes.
fn scan_to_marker(data: &[u8], mut p: usize) -> Tail {
    let mut t = Tail {
        bad_padding: None,
        extra: 0,
        first: p,
        marker: None,
    };
    let mut count = 0;
    loop {
        match data.get(p) {
            None => return t,
            Some(&0xFF) => match data.get(p + 1) {
                Some(&0) => {
                    count += 1;
                    p += 2;
                }
                Some(&0xFF) => p += 1,
                Some(&m) => {
                    t.marker = Some((p, m));
                    return t;
                }
                None => return t,
            },
            Some(_) => {
                if t.extra == 0 {
                    t.first = p;
                    count = 0;
                }
                count += 1;
                t.extra = count;
                p += 1;
            }
        }
    }
}

/// Where the next segment or marker starts after `t`, or `None` at the end of the file.
fn after(t: &Tail) -> Option<usize> {
    t.marker.map(|(p, _)| p)
}

/// A component of the frame.
#[derive(Clone, Copy)]
struct Component {
    /// Its identifier.
    id: u8,
    /// Horizontal sampling factor.
    h: usize,
    /// Vertical sampling factor.
    v: usize,
    /// Blocks per row in a non-interleaved scan.
    bw: usize,
    /// Block rows in a non-interleaved scan.
    bh: usize,
}

/// The frame header.
struct Frame {
    /// Whether it is progressive (SOF2).
    progressive: bool,
    /// Sample precision, 8 or 12.
    precision: u8,
    /// The components.
    comps: Vec<Component>,
    /// MCUs per row of an interleaved scan.
    mcux: usize,
    /// MCU rows of an interleaved scan.
    mcuy: usize,
}

/// Most blocks of all components a progressive frame may have to be walked: the record of
/// which coefficients are non-zero takes 8 bytes a block (256 MiB here). A frame must also have
/// fewer blocks than 8 times the file's bytes: its DC scans code each block in 1 bit or more.
const MAX_PROGRESSIVE_BLOCKS: usize = 1 << 25;
/// How many times over, at most, the AC scans of a progressive frame may visit its blocks
/// (libjpeg's scripts visit them 4 times; mozjpeg's a few more). Blocks in an end-of-band run
/// take no bits, so a file of many AC scans could otherwise keep the walk busy for long.
const MAX_AC_PASSES: usize = 16;

/// The walk through a file.
struct Walker<'a> {
    /// The whole file.
    data: &'a [u8],
    /// The frame, once read.
    frame: Option<Frame>,
    /// Tables as defined, by class (DC, AC) and slot.
    raw: [[Option<RawTable>; 4]; 2],
    /// Tables ready to decode, built when a scan needs them.
    built: [[Option<Box<Table>>; 4]; 2],
    /// The restart interval in MCUs, 0 for none.
    restart_interval: usize,
    /// Scans walked so far.
    scans: usize,
    /// For a progressive frame, one word a block, one bit a coefficient (zigzag index), for
    /// each component: which coefficients are non-zero so far.
    nonzero: Vec<Vec<u64>>,
    /// Blocks that progressive AC scans may still visit.
    ac_budget: usize,
}

/// Big-endian 16-bit number at `p`.
fn be16(data: &[u8], p: usize) -> Option<usize> {
    Some(usize::from(*data.get(p)?) << 8 | usize::from(*data.get(p + 1)?))
}

impl<'a> Walker<'a> {
    /// A walk through `data`.
    fn new(data: &'a [u8]) -> Self {
        Self {
            data,
            frame: None,
            raw: Default::default(),
            built: Default::default(),
            restart_interval: 0,
            scans: 0,
            nonzero: Vec::new(),
            ac_budget: 0,
        }
    }

    /// Reads the markers and walks each scan.
    fn run(&mut self) -> Result<(), Stop> {
        let data = self.data;
        if data.get(..2) != Some(&[0xFF, 0xD8]) {
            return Err(Stop::Skip);
        }
        let mut p = 2;
        loop {
            if *data.get(p).ok_or(Stop::Skip)? != 0xFF {
                return Err(Stop::Skip);
            }
            while data.get(p + 1) == Some(&0xFF) {
                p += 1;
            }
            let marker = *data.get(p + 1).ok_or(Stop::Skip)?;
            p += 2;
            match marker {
                0xD9 => return Ok(()),
                0xD0..=0xD7 | 0x01 | 0xD8 => continue,
                0x00 => return Err(Stop::Skip),
                _ => {}
            }
            let len = be16(data, p).ok_or(Stop::Skip)?;
            let seg = data
                .get(p + 2..p + len)
                .filter(|_| len >= 2)
                .ok_or(Stop::Skip)?;
            match marker {
                0xC0..=0xC2 => self.read_frame(marker, seg)?,
                0xC3 | 0xC5..=0xC7 | 0xC9..=0xCB | 0xCD..=0xCF | 0xF7 => {
                    return Err(Stop::Skip);
                }
                0xC4 => self.read_tables(seg)?,
                0xDD => {
                    if seg.len() != 2 {
                        return Err(Stop::Skip);
                    }
                    self.restart_interval = be16(seg, 0).ok_or(Stop::Skip)?;
                }
                0xDA => match self.walk_scan(seg, p + len)? {
                    Some(next) => {
                        p = next;
                        continue;
                    }
                    None => return Ok(()),
                },
                _ => {}
            }
            p += len;
        }
    }

    /// Reads a frame header (SOF0, SOF1, SOF2).
    fn read_frame(&mut self, marker: u8, seg: &[u8]) -> Result<(), Stop> {
        if self.frame.is_some() || seg.len() < 6 {
            return Err(Stop::Skip);
        }
        let precision = seg[0];
        let height = be16(seg, 1).ok_or(Stop::Skip)?;
        let width = be16(seg, 3).ok_or(Stop::Skip)?;
        let n = usize::from(seg[5]);
        if !(precision == 8 || precision == 12)
            || height == 0
            || width == 0
            || !(1..=4).contains(&n)
            || seg.len() != 6 + 3 * n
        {
            return Err(Stop::Skip);
        }
        let mut comps = Vec::with_capacity(n);
        for c in seg[6..].chunks_exact(3) {
            let (h, v) = (usize::from(c[1] >> 4), usize::from(c[1] & 15));
            if !(1..=4).contains(&h)
                || !(1..=4).contains(&v)
                || comps.iter().any(|o: &Component| o.id == c[0])
            {
                return Err(Stop::Skip);
            }
            comps.push(Component {
                id: c[0],
                h,
                v,
                bw: 0,
                bh: 0,
            });
        }
        let hmax = comps.iter().map(|c| c.h).max().unwrap_or(1);
        let vmax = comps.iter().map(|c| c.v).max().unwrap_or(1);
        for c in &mut comps {
            c.bw = (width * c.h).div_ceil(hmax).div_ceil(8);
            c.bh = (height * c.v).div_ceil(vmax).div_ceil(8);
        }
        let progressive = marker == 0xC2;
        if progressive {
            let blocks: usize = comps.iter().map(|c| c.bw * c.bh).sum();
            if blocks > MAX_PROGRESSIVE_BLOCKS || blocks / 8 > self.data.len() {
                return Err(Stop::Skip);
            }
            self.ac_budget = MAX_AC_PASSES * blocks;
        }
        self.frame = Some(Frame {
            progressive,
            precision,
            comps,
            mcux: width.div_ceil(8 * hmax),
            mcuy: height.div_ceil(8 * vmax),
        });
        Ok(())
    }

    /// Reads a DHT segment.
    fn read_tables(&mut self, mut seg: &[u8]) -> Result<(), Stop> {
        while let Some((&tc_th, rest)) = seg.split_first() {
            let (class, slot) = (usize::from(tc_th >> 4), usize::from(tc_th & 15));
            if class > 1 || slot > 3 || rest.len() < 16 {
                return Err(Stop::Skip);
            }
            let mut counts = [0u8; 16];
            counts.copy_from_slice(&rest[..16]);
            let total: usize = counts.iter().map(|&c| usize::from(c)).sum();
            let vals = rest
                .get(16..16 + total)
                .filter(|_| total <= 256)
                .ok_or(Stop::Skip)?;
            self.raw[class][slot] = Some(RawTable {
                counts,
                vals: vals.to_vec(),
            });
            self.built[class][slot] = None;
            seg = &rest[16 + total..];
        }
        Ok(())
    }

    /// Builds the table of `class` (0 DC, 1 AC) in `slot` if it is not built yet, for a frame of
    /// `precision` bits, sequential or not.
    fn build_table(
        &mut self,
        class: usize,
        slot: usize,
        precision: u8,
        sequential: bool,
    ) -> Result<(), Stop> {
        if slot > 3 {
            return Err(Stop::Skip);
        }
        if self.built[class][slot].is_some() {
            return Ok(());
        }
        let dc = class == 0;
        let max = if dc { precision + 3 } else { precision + 2 };
        let multi = sequential && !dc;
        let table = match (&self.raw[class][slot], slot) {
            (Some(raw), _) => Table::build(&raw.counts, &raw.vals, dc, max, multi),
            (None, 0 | 1) if dc => Table::build(&STD_DC_COUNTS[slot], &STD_DC_VALS, dc, max, multi),
            (None, 0) => Table::build(&STD_AC_COUNTS[0], &STD_AC_LUMA, dc, max, multi),
            (None, 1) => Table::build(&STD_AC_COUNTS[1], &STD_AC_CHROMA, dc, max, multi),
            (None, _) => None,
        };
        self.built[class][slot] = Some(Box::new(table.ok_or(Stop::Skip)?));
        Ok(())
    }

    /// Walks a scan whose header is `seg` and whose data starts at `start`; returns where the
    /// next marker is, or `None` at the end of the file.
    fn walk_scan(&mut self, seg: &[u8], start: usize) -> Result<Option<usize>, Stop> {
        let frame = self.frame.take().ok_or(Stop::Skip)?;
        let result = self.walk_scan_of(&frame, seg, start);
        self.frame = Some(frame);
        self.scans += 1;
        result
    }

    /// [`Walker::walk_scan`] with the frame at hand.
    fn walk_scan_of(
        &mut self,
        frame: &Frame,
        seg: &[u8],
        start: usize,
    ) -> Result<Option<usize>, Stop> {
        let n = usize::from(*seg.first().ok_or(Stop::Skip)?);
        if !(1..=frame.comps.len()).contains(&n) || seg.len() != 4 + 2 * n {
            return Err(Stop::Skip);
        }
        // (component index, DC slot, AC slot) of each scan component.
        let mut members = Vec::with_capacity(n);
        for s in seg[1..1 + 2 * n].chunks_exact(2) {
            let ci = frame
                .comps
                .iter()
                .position(|c| c.id == s[0])
                .ok_or(Stop::Skip)?;
            if members.iter().any(|&(i, _, _)| i == ci) {
                return Err(Stop::Skip);
            }
            members.push((ci, usize::from(s[1] >> 4), usize::from(s[1] & 15)));
        }
        let (ss, se) = (u32::from(seg[1 + 2 * n]), u32::from(seg[2 + 2 * n]));
        let (ah, al) = (seg[3 + 2 * n] >> 4, seg[3 + 2 * n] & 15);
        let kind = if frame.progressive {
            if ss > se
                || se > 63
                || (ss == 0) != (se == 0)
                || (ss > 0 && n != 1)
                || ah > 13
                || al > 13
            {
                return Err(Stop::Skip);
            }
            match (ss == 0, ah == 0) {
                (true, true) => ScanKind::DcFirst,
                (true, false) => ScanKind::DcRefine,
                (false, true) => ScanKind::AcFirst,
                (false, false) => ScanKind::AcRefine,
            }
        } else {
            ScanKind::Sequential
        };
        let needs_dc = matches!(kind, ScanKind::Sequential | ScanKind::DcFirst);
        let needs_ac = matches!(
            kind,
            ScanKind::Sequential | ScanKind::AcFirst | ScanKind::AcRefine
        );
        for &(_, d, a) in &members {
            if needs_dc {
                self.build_table(0, d, frame.precision, !frame.progressive)?;
            }
            if needs_ac {
                self.build_table(1, a, frame.precision, !frame.progressive)?;
            }
        }
        let (mcus, blocks) = if n == 1 {
            let c = frame.comps[members[0].0];
            (c.bw * c.bh, vec![(members[0].1, members[0].2)])
        } else {
            let mut blocks = Vec::new();
            for &(ci, d, a) in &members {
                let c = frame.comps[ci];
                blocks.extend(std::iter::repeat_n((d, a), c.h * c.v));
            }
            (frame.mcux * frame.mcuy, blocks)
        };
        if matches!(kind, ScanKind::AcFirst | ScanKind::AcRefine) {
            self.ac_budget = self.ac_budget.checked_sub(mcus).ok_or(Stop::Skip)?;
            if self.nonzero.is_empty() {
                self.nonzero = vec![Vec::new(); frame.comps.len()];
            }
            let map = &mut self.nonzero[members[0].0];
            if map.len() != mcus {
                *map = vec![0; mcus];
            }
        }
        let ctx = Ctx {
            data: self.data,
            scan: self.scans,
            mcus,
            interval: self.restart_interval,
        };
        let built = &self.built;
        let get = |class: usize, slot: usize| {
            built[class]
                .get(slot)
                .and_then(|t| t.as_deref())
                .ok_or(Stop::Skip)
        };
        match kind {
            ScanKind::Sequential => {
                let mut list = Vec::with_capacity(blocks.len());
                for &(d, a) in &blocks {
                    list.push((get(0, d)?, get(1, a)?));
                }
                ctx.walk(start, |r, _, _| {
                    for &(dc, ac) in &list {
                        sequential_block(r, dc, ac)?;
                    }
                    Ok(())
                })
            }
            ScanKind::DcFirst => {
                let mut list = Vec::with_capacity(blocks.len());
                for &(d, _) in &blocks {
                    list.push(get(0, d)?);
                }
                ctx.walk(start, |r, _, _| {
                    for &dc in &list {
                        dc_difference(r, dc)?;
                    }
                    Ok(())
                })
            }
            ScanKind::DcRefine => {
                let per_mcu = blocks.len() as u32;
                ctx.walk(start, |r, _, _| {
                    r.skip(per_mcu);
                    Ok(())
                })
            }
            ScanKind::AcFirst | ScanKind::AcRefine => {
                let ac = get(1, members[0].2)?;
                let map = &mut self.nonzero[members[0].0];
                let refine = matches!(kind, ScanKind::AcRefine);
                ctx.walk(start, |r, eob, mcu| {
                    let Some(nz) = map.get_mut(mcu) else {
                        return Ok(());
                    };
                    if refine {
                        ac_refine(r, ac, eob, nz, ss, se)
                    } else {
                        ac_first(r, ac, eob, nz, ss, se)
                    }
                })
            }
        }
    }
}

/// What a scan codes.
#[derive(Clone, Copy)]
enum ScanKind {
    /// All 64 coefficients of each block, in one pass (SOF0, SOF1).
    Sequential,
    /// Progressive: the first bits of the DC coefficients.
    DcFirst,
    /// Progressive: one more bit of each DC coefficient.
    DcRefine,
    /// Progressive: the first bits of a band of AC coefficients.
    AcFirst,
    /// Progressive: one more bit of a band of AC coefficients.
    AcRefine,
}

/// What the walk of one scan's data needs to know.
struct Ctx<'a> {
    /// The whole file.
    data: &'a [u8],
    /// Index of the scan.
    scan: usize,
    /// MCUs in the scan.
    mcus: usize,
    /// Restart interval in MCUs, 0 for none.
    interval: usize,
}

impl Ctx<'_> {
    /// Damage of `kind` at `byte`, in MCU `mcu`.
    fn damage(&self, byte: usize, mcu: usize, kind: DamageKind) -> Stop {
        Stop::Damage(Damage {
            byte,
            scan: self.scan,
            mcu,
            mcus: self.mcus,
            kind,
        })
    }

    /// The data ran out after `decoded` MCUs.
    fn ends_early(&self, r: &Reader<'_>, decoded: usize) -> Stop {
        let kind = DamageKind::EndsEarly {
            decoded_mcus: decoded,
            total_mcus: self.mcus,
        };
        self.damage(r.mark, decoded, kind)
    }

    /// Walks the scan's data from `start`, calling `mcu` for each MCU with the reader, the
    /// end-of-band run (progressive AC scans) and the MCU's index; returns where the next marker
    /// is, or `None` at the end of the file.
    fn walk<F>(&self, start: usize, mut mcu: F) -> Result<Option<usize>, Stop>
    where
        F: FnMut(&mut Reader<'_>, &mut u32, usize) -> Result<(), Fault>,
    {
        let mut r = Reader::new(self.data, start);
        let mut eob = 0u32;
        let mut left = self.interval;
        let mut expected = 0u8;
        for i in 0..self.mcus {
            if let Err(fault) = mcu(&mut r, &mut eob, i) {
                // A fault that may have been read from the zero bits past the end is the end's.
                if r.overrun() || (r.hit && r.real_bits() < 32) {
                    return Err(self.ends_early(&{ r }, i));
                }
                let kind = match fault {
                    Fault::InvalidCode => DamageKind::InvalidCode,
                    Fault::Overflow => DamageKind::CoefficientOverflow,
                    Fault::TooLarge(bits, max) => DamageKind::ValueTooLarge { bits, max },
                };
                return Err(self.damage({ r }.byte_offset(), i, kind));
            }
            if r.hit && r.overrun() {
                return Err(self.ends_early(&{ r }, i));
            }
            if self.interval != 0 {
                left -= 1;
                if left == 0 && i + 1 < self.mcus {
                    left = self.interval;
                    // On a copy, so that `r` itself can live in registers.
                    let mut copy = r;
                    self.restart(&mut copy, expected, i + 1)?;
                    r = copy;
                    expected = (expected + 1) & 7;
                    eob = 0;
                }
            }
        }
        let t = self.tail(&{ r });
        if t.extra > 0 {
            return Err(self.damage(t.first, self.mcus, DamageKind::ExtraData { bytes: t.extra }));
        }
        if let Some(p) = t.bad_padding {
            return Err(self.damage(p, self.mcus, DamageKind::BadPadding));
        }
        match t.marker {
            // A restart marker after the last MCU is allowed.
            Some((p, 0xD0..=0xD7)) => {
                let t = scan_to_marker(self.data, p + 2);
                if t.extra > 0 {
                    let kind = DamageKind::ExtraData { bytes: t.extra };
                    return Err(self.damage(t.first, self.mcus, kind));
                }
                Ok(after(&t))
            }
            _ => Ok(after(&t)),
        }
    }

    /// What follows the bits consumed so far, once the padding of the current byte is skipped.
    fn tail(&self, r: &Reader<'_>) -> Tail {
        let mut p = r.byte_offset();
        let pad = r.real_bits() % 8;
        let mut bad_padding = None;
        if pad != 0 {
            let bits = r.peek(pad);
            if bits != 0 && bits != (1 << pad) - 1 {
                bad_padding = Some(p);
            }
            p += if self.data.get(p) == Some(&0xFF) {
                2
            } else {
                1
            };
        }
        Tail {
            bad_padding,
            ..scan_to_marker(self.data, p)
        }
    }

    /// Ends a restart interval before MCU `next`: checks what follows and moves past RSTn.
    fn restart(&self, r: &mut Reader<'_>, expected: u8, next: usize) -> Result<(), Stop> {
        let t = self.tail(r);
        match t.marker {
            Some((p, m @ 0xD0..=0xD7)) => {
                if t.extra > 0 {
                    return Err(self.damage(
                        t.first,
                        next,
                        DamageKind::ExtraData { bytes: t.extra },
                    ));
                }
                if let Some(at) = t.bad_padding {
                    return Err(self.damage(at, next, DamageKind::BadPadding));
                }
                if m - 0xD0 != expected {
                    let kind = DamageKind::RestartOutOfOrder {
                        expected,
                        found: m - 0xD0,
                    };
                    return Err(self.damage(p, next, kind));
                }
                r.restart(p + 2);
                Ok(())
            }
            marker => {
                if t.extra > 0 {
                    return Err(self.damage(
                        t.first,
                        next,
                        DamageKind::MissingRestart { expected },
                    ));
                }
                let at = marker.map_or(self.data.len(), |(p, _)| p);
                let kind = DamageKind::EndsEarly {
                    decoded_mcus: next,
                    total_mcus: self.mcus,
                };
                Err(self.damage(at, next, kind))
            }
        }
    }
}

/// Skips one DC difference.
#[inline(always)]
fn dc_difference(r: &mut Reader<'_>, dc: &Table) -> Result<(), Fault> {
    r.ensure();
    let e = dc.lut[r.peek(LUT_BITS) as usize];
    if e & SPECIAL == 0 {
        r.consume(e & 0xFF);
        return Ok(());
    }
    let (size, len) = dc.decode(r)?;
    if size > dc.max {
        return Err(Fault::TooLarge(size, dc.max));
    }
    r.consume(len + u32::from(size));
    Ok(())
}

/// Skips one block of a sequential scan.
#[inline(always)]
fn sequential_block(r: &mut Reader<'_>, dc: &Table, ac: &Table) -> Result<(), Fault> {
    dc_difference(r, dc)?;
    // The index of the next coefficient.
    let mut k = 1u32;
    loop {
        r.ensure();
        let m = ac.multi[r.peek(MULTI_BITS) as usize];
        let step = u32::from((m >> 4) & 63);
        if k + step < 64 {
            r.consume(u32::from(m & 15));
            k += step;
            if m & MULTI_EOB != 0 {
                return Ok(());
            }
            continue;
        }
        let e = ac.lut[r.peek(LUT_BITS) as usize];
        if e & SPECIAL == 0 {
            r.consume(e & 0xFF);
            k += (e >> 8) & 0xFF;
        } else {
            let (sym, len) = ac.decode(r)?;
            let (run, size) = (u32::from(sym >> 4), sym & 15);
            if size == 0 {
                r.consume(len);
                if run != 15 {
                    return Ok(());
                }
                k += 16;
            } else {
                if size > ac.max {
                    return Err(Fault::TooLarge(size, ac.max));
                }
                r.consume(len + u32::from(size));
                k += run + 1;
            }
        }
        if k >= 64 {
            return if k == 64 {
                Ok(())
            } else {
                Err(Fault::Overflow)
            };
        }
    }
}

/// Where the set bits of each byte value are: `SELECT_IN_BYTE[b][n]` is the position of the
/// `n`-th set bit of `b` (counting from 0), 8 where there is none.
const SELECT_IN_BYTE: [[u8; 8]; 256] = {
    let mut t = [[8u8; 8]; 256];
    let mut b = 0;
    while b < 256 {
        let (mut bit, mut n) = (0, 0);
        while bit < 8 {
            if b >> bit & 1 == 1 {
                t[b][n] = bit as u8;
                n += 1;
            }
            bit += 1;
        }
        b += 1;
    }
    t
};

/// The position of the `n`-th set bit of `x` (counting from 0), 64 or more where there is none.
fn select(x: u64, n: u32) -> u32 {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    // Set bits in each byte, then up to and including each byte.
    let mut c = x - ((x >> 1) & 0x5555_5555_5555_5555);
    c = (c & 0x3333_3333_3333_3333) + ((c >> 2) & 0x3333_3333_3333_3333);
    c = (c + (c >> 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    let upto = c.wrapping_mul(ONES);
    // The bytes where more than `n` bits are set up to there (no borrow: each count is <= 64).
    let past = ((upto | HIGH) - u64::from(n + 1) * ONES) & HIGH;
    if past == 0 {
        return 64;
    }
    let byte = past.trailing_zeros() / 8;
    let before = if byte == 0 {
        0
    } else {
        (upto >> (8 * byte - 8)) as u32 & 0xFF
    };
    let bits = (x >> (8 * byte)) as usize & 0xFF;
    8 * byte + u32::from(SELECT_IN_BYTE[bits][(n - before) as usize & 7])
}

/// Bits `lo..=hi` of a word (none when `lo > hi`).
fn band(lo: u32, hi: u32) -> u64 {
    if lo > hi || hi > 63 {
        0
    } else {
        (u64::MAX >> (63 - hi)) & (u64::MAX << lo)
    }
}

/// Skips one block of a progressive AC first scan over the band `ss..=se`.
fn ac_first(
    r: &mut Reader<'_>,
    ac: &Table,
    eob: &mut u32,
    nz: &mut u64,
    ss: u32,
    se: u32,
) -> Result<(), Fault> {
    if *eob > 0 {
        *eob -= 1;
        return Ok(());
    }
    let mut k = ss;
    loop {
        r.ensure();
        let e = ac.lut[r.peek(LUT_BITS) as usize];
        if e & SPECIAL == 0 {
            let at = k + ((e >> 8) & 0xFF) - 1;
            if at > se {
                return Err(Fault::Overflow);
            }
            r.consume(e & 0xFF);
            *nz |= 1 << at;
            k = at + 1;
            if k > se {
                return Ok(());
            }
            continue;
        }
        let (sym, len) = ac.decode(r)?;
        let (run, size) = (u32::from(sym >> 4), sym & 15);
        if size == 0 {
            r.consume(len);
            if run != 15 {
                *eob = (1 << run) + r.bits(run) - 1;
                return Ok(());
            }
            k += 16;
            if k > se + 1 {
                return Err(Fault::Overflow);
            }
        } else {
            if size > ac.max {
                return Err(Fault::TooLarge(size, ac.max));
            }
            let at = k + run;
            if at > se {
                return Err(Fault::Overflow);
            }
            r.consume(len + u32::from(size));
            *nz |= 1 << at;
            k = at + 1;
        }
        if k > se {
            return Ok(());
        }
    }
}

/// Skips one block of a progressive AC refinement scan over the band `ss..=se`, as libjpeg's
/// `decode_mcu_AC_refine` reads it: one correction bit for each coefficient already non-zero
/// that a run passes or that an end of band leaves.
fn ac_refine(
    r: &mut Reader<'_>,
    ac: &Table,
    eob: &mut u32,
    nz: &mut u64,
    ss: u32,
    se: u32,
) -> Result<(), Fault> {
    let mut k = ss;
    if *eob == 0 {
        while k <= se {
            r.ensure();
            let (sym, len) = ac.decode(r)?;
            let (run, size) = (u32::from(sym >> 4), sym & 15);
            r.consume(len);
            if size == 0 && run != 15 {
                *eob = (1 << run) + r.bits(run);
                break;
            }
            if size > 1 {
                return Err(Fault::TooLarge(size, 1));
            }
            // The run counts coefficients still zero; the new one, if any, is the next.
            let zero = !*nz & band(k, se);
            let at = if run == 0 {
                zero.trailing_zeros()
            } else {
                select(zero, run)
            };
            if at > 63 {
                return Err(Fault::Overflow);
            }
            // Between `k` and `at`, `run` coefficients are still zero: the others take a
            // correction bit each.
            r.skip(at - k - run + u32::from(size));
            if size == 1 {
                *nz |= 1 << at;
            }
            k = at + 1;
        }
    }
    if *eob > 0 {
        r.skip((*nz & band(k, se)).count_ones());
        *eob -= 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The project's sample photo: 722x482, baseline, 4:2:2, one scan of 2806 MCUs.
    const STREET: &[u8] = include_bytes!("../../../../assets/samyang-12mm/street.jpg");

    /// A crop of street.jpg, 48x32, 4:4:4, a restart interval of 1 MCU (24 MCUs: RST0..RST7 wrap around), from `cjpeg -quality 50 -optimize -sample 1x1 -restart 1B`.
    const TINY_RESTART: &str = concat!(
        "ffd8ffe000104a46494600010100000100010000ffdb004300100b0c0e0c0a100e0d0e1211101318281a1816",
        "16183123251d283a333d3c3933383740485c4e404457453738506d51575f626768673e4d71797064785c6567",
        "63ffdb0043011112121815182f1a1a2f63423842636363636363636363636363636363636363636363636363",
        "6363636363636363636363636363636363636363636363636363ffc000110800200030030111000211010311",
        "01ffc4001800010101010100000000000000000000000605040203ffc4003010000201030203060309000000",
        "0000000001020300041105211222311341516171810691b11423253362a2c1d1f0ffc4001701010101010000",
        "0000000000000000000001020003ffc4001b11010101000301010000000000000000000001110221311251ff",
        "dd00040001ffda000c03010002110311003f008372126be609f752062bc4bdfbf7d1e17fffd03f2396531dd2",
        "6546c1d46df2eea0bfffd1e34020e8ee3f591fb4545a5fffd2276edc19f4fa1cd0cfffd3f7b3904fa646c063",
        "8949f993e55cb7baab3a8fffd4cdac4af0db69b321c1e1fe8d442fffd53efcbaa36e3f34f5f5a298ffd68372",
        "418660078d4453ffd7cbf0f4bf869883282d21d8f8708f3ae7cbd547ffd021075f66fa1accffd1cfa15d2c96",
        "223381d972efee7f9ae3ca655eec7fffd29fadc80e95a68cf305071ec2a38faa7fffd332eb772ce65fb3be58",
        "e76438a71b5fffd436d0dfc808303f375e5adf31b5ffd5396f67a8c1289218dd18743915b20d7fffd6369a55",
        "ea907b303c798521ffd73d1cd369b1cd13c455a4e99e9fede8bc74cb8fffd03325ccd716512c849588f0afa7",
        "854c994bffd130757b8230d29c631d054f61ffd238357ba60009b1e882a7687fffd39164d717cac57516057a",
        "8ecd456943ffd48973706c265e2bc92761d53a0f7a2dfc0fffd5313ea4f70195f7527201eef2a9da1fffd62e",
        "8d6ad6acb965986e3c0d1acfffd9",
    );
    /// A crop of street.jpg, 48x32, 4:2:0, progressive (libjpeg's 10 scans: DC and AC, first and refinement), a restart interval of 1 MCU, from `cjpeg -quality 50 -optimize -sample 2x2 -progressive -restart 1B`.
    const TINY_PROGRESSIVE: &str = concat!(
        "ffd8ffe000104a46494600010100000100010000ffdb004300100b0c0e0c0a100e0d0e1211101318281a1816",
        "16183123251d283a333d3c3933383740485c4e404457453738506d51575f626768673e4d71797064785c6567",
        "63ffdb0043011112121815182f1a1a2f63423842636363636363636363636363636363636363636363636363",
        "6363636363636363636363636363636363636363636363636363ffc200110800200030030122000211010311",
        "01ffc400190000030101010000000000000000000000010205000304ffc40016010101010000000000000000",
        "0000000000010002ffdd00040001ffda000c03010002100310000001f00c4bffd059746617ffd17f39e797ff",
        "d298558bffd39bbb2c7fffd49ca317ffc4002110000202020104030000000000000000000102000311121304",
        "212223313343ffda00080101000105026eefffd033ffd1a3e9ffd259ffd3439aff00ffd4b8e17fffd5fd7fff",
        "d66f8fffd7e9cfafffd013ffd1a1b29fffd2b8fabfffd3f227ffd4c399ffd554b01fffd6e279ffd704d63fff",
        "d02c593fffd1e569ffd2e569ffd34d9e7fffd466d0ff00ffd5366d3fffd6f1d7ffc400141101000000000000",
        "00000000000000000000ffda0008010301013f017fffd07fffd17fffd27fffd37fffd47fffc4001411010000",
        "0000000000000000000000000000ffda0008010201013f017fffd07fffd17fffd27fffd37fffd47fffc40021",
        "100100020103040300000000000000000000011131035161021232334181a1ffda0008010100063f02da5fff",
        "d0aea7ffd17fffd27fffd387ffd4d397ffd5fb7fffd697ffd7ae5fffd07fffd1ad9fffd2d37fffd3bed7ffd4",
        "c3ffd5b887ffd6c3ffd798acbfffd08bf87fffd1cbffd2cbffd3f67e3fffd4f3997fffd57fffd6e5ffc40020",
        "100002020201050100000000000000000000011121315161417181c1e1d1ffda0008010100013f2183e3244a",
        "3fffd06950d6d1ffd1cddfd1ffd2683fffd3936d1fffd462bd1fffd574c3ffd61fffd7ea4afd0fffd0fd9fff",
        "d14f843fffd2ef307fffd36ae97c1fffd47d76f83fffd59124cfffd648fa3fffd76ea0c7ffd04461447fffd1",
        "dc3fffd29fe4ffd364b86ae07fffd48396747fffd57c93c1ffd64ddd5a3fffda000c03010002000300000010",
        "07ffd097ffd1c3ffd23bffd3b7ffd4abffc400161101010100000000000000000000000000001101ffda0008",
        "010301013f107fffd07fffd1d7ffd2afffd37fffd4afffc40018110003010100000000000000000000000000",
        "01112131ffda0008010201013f103fffd05d67ffd15d87ffd2a8ffd3c3ffd4ca7fffc4002310010002020104",
        "020301000000000000000100112131514161718191b1a1c1e1f0ffda0008010100013f1024632e467acfffd0",
        "54b230163e3a4fffd1623de7e13fffd2c9f1f4dcffd3030ab1f95ed3ffd45a69fe19ffd5eb06fbf33fffd662",
        "01ccffd7ce20a61e29de7fffd0dfd7d19fffd120a8e6f6fee7ffd224af00d7a27fffd36f9aaf0ea7ffd4091e",
        "747fffd50e0da6c9ffd678687384ffd740fa17aff667ffd053157d1c4fffd158a5aaad13ffd208053c19ffd3",
        "6013b144ffd46a82dea7b9ffd52b25360f4ed3ffd6b800c9c33fffd9",
    );

    /// Bytes from hexadecimal digits.
    fn hex(s: &str) -> Vec<u8> {
        (0..s.len() / 2)
            .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).unwrap())
            .collect()
    }

    /// The markers of a file up to EOI: (code, offset of its 0xFF); scans' data skipped.
    fn markers(d: &[u8]) -> Vec<(u8, usize)> {
        let mut out = vec![(0xD8, 0)];
        let mut p = 2;
        while p + 1 < d.len() {
            let m = d[p + 1];
            out.push((m, p));
            if m == 0xD9 || p + 3 >= d.len() {
                break;
            }
            p += 2 + (usize::from(d[p + 2]) << 8 | usize::from(d[p + 3]));
            if m == 0xDA {
                while !(d[p] == 0xFF && d[p + 1] != 0 && !(0xD0..=0xD7).contains(&d[p + 1])) {
                    p += 1;
                }
            }
        }
        out
    }

    /// Offset of the first marker `code`.
    fn find(d: &[u8], code: u8) -> usize {
        markers(d).iter().find(|m| m.0 == code).unwrap().1
    }

    /// The first scan's data: from after its header to the marker that ends it.
    fn first_scan(d: &[u8]) -> (usize, usize) {
        let sos = find(d, 0xDA);
        let start = sos + 2 + (usize::from(d[sos + 2]) << 8 | usize::from(d[sos + 3]));
        let list = markers(d);
        let i = list.iter().position(|m| m.1 == sos).unwrap();
        (start, list[i + 1].1)
    }

    /// The damage found in `d`, which must be there.
    fn damage(d: &[u8]) -> Damage {
        check_entropy_data(d).expect_err("damage not found")
    }

    /// Xorshift64.
    fn next(s: &mut u64) -> u64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        *s
    }

    /// Of `n` deterministic single-bit flips in the entropy-coded data from `start` to `end`
    /// (none that makes or touches a 0xFF byte), how many are found.
    fn flips_found(d: &[u8], start: usize, end: usize, n: usize) -> usize {
        let mut s = 0x9E37_79B9_7F4A_7C15;
        let (mut tried, mut found) = (0, 0);
        let mut copy = d.to_vec();
        for _ in 0..100 * n {
            if tried == n {
                break;
            }
            let r = next(&mut s);
            let pos = start + (r % (end - start) as u64) as usize;
            let flipped = d[pos] ^ (1 << ((r >> 40) % 8));
            if d[pos] == 0xFF || flipped == 0xFF || d[pos - 1] == 0xFF || d[pos + 1] == 0xFF {
                continue;
            }
            copy[pos] = flipped;
            found += usize::from(check_entropy_data(&copy).is_err());
            copy[pos] = d[pos];
            tried += 1;
        }
        found
    }

    #[test]
    fn whole_files_pass() {
        assert_eq!(check_entropy_data(STREET), Ok(()));
        assert_eq!(check_entropy_data(&hex(TINY_RESTART)), Ok(()));
        assert_eq!(check_entropy_data(&hex(TINY_PROGRESSIVE)), Ok(()));
    }

    #[test]
    fn a_zeroed_block_is_found() {
        let (start, end) = first_scan(STREET);
        let mid = (start + end) / 2;
        let mut d = STREET.to_vec();
        d[mid..mid + 8192].fill(0);
        let e = damage(&d);
        assert!(e.byte >= mid && e.mcu > 1000 && e.mcu < 2806, "{e}");
    }

    #[test]
    fn a_header_taller_than_the_scan_ends_early() {
        let sof = find(STREET, 0xC0);
        let mut d = STREET.to_vec();
        let height = u16::from_be_bytes([d[sof + 5], d[sof + 6]]);
        d[sof + 5..sof + 7].copy_from_slice(&(height * 2).to_be_bytes());
        let e = damage(&d);
        let kind = DamageKind::EndsEarly {
            decoded_mcus: 2806,
            total_mcus: 5566,
        };
        assert_eq!(
            e,
            Damage {
                byte: first_scan(STREET).1,
                scan: 0,
                mcu: 2806,
                mcus: 5566,
                kind
            }
        );
        assert_eq!(
            e.to_string(),
            "corrupt JPEG data at byte 294095 (MCU 2806 of 5566): the data ends after 2806 of \
             5566 MCUs"
        );
    }

    #[test]
    fn a_header_shorter_than_the_scan_leaves_extra_data() {
        let sof = find(STREET, 0xC0);
        let mut d = STREET.to_vec();
        let height = u16::from_be_bytes([d[sof + 5], d[sof + 6]]);
        d[sof + 5..sof + 7].copy_from_slice(&(height / 2).to_be_bytes());
        let e = damage(&d);
        assert!(
            matches!(e.kind, DamageKind::ExtraData { bytes } if bytes > 50_000),
            "{e}"
        );
        assert_eq!(e.mcu, e.mcus);
    }

    #[test]
    fn a_cut_file_ends_early() {
        let (start, end) = first_scan(STREET);
        let mid = (start + end) / 2;
        for tail in [&[][..], &[0xFF, 0xD9]] {
            let d = [&STREET[..mid], tail].concat();
            let e = damage(&d);
            assert_eq!(e.byte, mid, "{e}");
            assert!(
                matches!(e.kind, DamageKind::EndsEarly { decoded_mcus, total_mcus: 2806 }
                    if decoded_mcus > 1000 && decoded_mcus < 2806),
                "{e}"
            );
        }
    }

    #[test]
    fn bit_flips_are_found() {
        // Measured: 49 of these 200 flips are found; ffmpeg 5.1 finds 42, all among them, and
        // libjpeg-turbo 2.1 warns of 31. Most of the others change a coefficient's value bits,
        // which no check of the structure can see.
        let (start, end) = first_scan(STREET);
        assert!(flips_found(STREET, start, end, 200) >= 49);
    }

    #[test]
    fn restart_markers_are_checked() {
        let good = hex(TINY_RESTART);
        let rst: Vec<usize> = (0..good.len() - 1)
            .filter(|&i| good[i] == 0xFF && (0xD0..=0xD7).contains(&good[i + 1]))
            .collect();
        assert_eq!(rst.len(), 23);
        // RST3 as RST4.
        let mut d = good.clone();
        d[rst[3] + 1] = 0xD4;
        let e = damage(&d);
        assert_eq!(
            e.kind,
            DamageKind::RestartOutOfOrder {
                expected: 3,
                found: 4
            }
        );
        assert_eq!((e.byte, e.mcu), (rst[3], 4));
        // No restart markers at all, the interval still declared.
        let mut d = good.clone();
        for &p in rst.iter().rev() {
            d.drain(p..p + 2);
        }
        assert_eq!(damage(&d).kind, DamageKind::MissingRestart { expected: 0 });
        // Markers, but no interval declared.
        let dri = find(&good, 0xDD);
        let d = [&good[..dri], &good[dri + 6..]].concat();
        let e = damage(&d);
        assert_eq!(
            e.kind,
            DamageKind::EndsEarly {
                decoded_mcus: 1,
                total_mcus: 24
            }
        );
        assert_eq!(e.byte, rst[0] - 6);
        // A restart marker after the last MCU is allowed.
        let eoi = good.len() - 2;
        let d = [&good[..eoi], &[0xFF, 0xD7, 0xFF, 0xD9]].concat();
        assert_eq!(check_entropy_data(&d), Ok(()));
        // Fill bytes before a marker are allowed.
        let d = [&good[..rst[5]], &[0xFF, 0xFF][..], &good[rst[5]..]].concat();
        assert_eq!(check_entropy_data(&d), Ok(()));
        // Flips in the entropy-coded data. Measured: 81 of these 200 are found; ffmpeg 5.1
        // finds 74, all among them.
        let (start, end) = first_scan(&good);
        assert!(flips_found(&good, start, end, 200) >= 81);
    }

    #[test]
    fn progressive_scans_are_checked() {
        let good = hex(TINY_PROGRESSIVE);
        let list = markers(&good);
        let scans: Vec<usize> = list.iter().filter(|m| m.0 == 0xDA).map(|m| m.1).collect();
        assert_eq!(scans.len(), 10);
        // Cut in the last scan (an AC refinement).
        let d = &good[..good.len() - 40];
        let e = damage(d);
        assert_eq!((e.scan, e.byte), (9, d.len()), "{e}");
        assert!(matches!(e.kind, DamageKind::EndsEarly { .. }), "{e}");
        // Flips in the entropy-coded data of every scan (120 in all). Measured: 72 are found;
        // ffmpeg 5.1 finds 67, all among them.
        let mut found = 0;
        for &sos in &scans {
            let start = sos + 2 + (usize::from(good[sos + 2]) << 8 | usize::from(good[sos + 3]));
            let end = list
                .iter()
                .find(|m| m.1 > start && !(0xD0..=0xD7).contains(&m.0))
                .unwrap()
                .1;
            if end - start > 8 {
                found += flips_found(&good, start, end, 20);
            }
        }
        assert!(found >= 72, "{found}");
    }

    #[test]
    fn kinds_not_walked_pass() {
        // Arithmetic coding (SOF9) and lossless (SOF3): not walked, whatever the data.
        let sof = find(STREET, 0xC0);
        for code in [0xC9, 0xC3] {
            let mut d = STREET.to_vec();
            d[sof + 1] = code;
            d[200_000..210_000].fill(0);
            assert_eq!(check_entropy_data(&d), Ok(()));
        }
        // Not a JPEG, or headers cut short: the decoder's to name.
        assert_eq!(check_entropy_data(b""), Ok(()));
        assert_eq!(check_entropy_data(b"GIF89a"), Ok(()));
        assert_eq!(check_entropy_data(&STREET[..1000]), Ok(()));
        // A height to come in a DNL marker.
        let mut d = STREET.to_vec();
        d[sof + 5..sof + 7].fill(0);
        assert_eq!(check_entropy_data(&d), Ok(()));
    }

    #[test]
    fn standard_tables_stand_in_for_missing_ones() {
        // The tiny file's tables are its own: without them it is read with Annex K's, and
        // found damaged, rather than skipped.
        let good = hex(TINY_RESTART);
        let d: Vec<u8> = {
            let list = markers(&good);
            let mut out = good[..2].to_vec();
            for w in list.windows(2).skip(1) {
                if w[0].0 != 0xC4 {
                    out.extend_from_slice(&good[w[0].1..w[1].1]);
                }
            }
            out.extend_from_slice(&good[list.last().unwrap().1..]);
            out
        };
        assert!(check_entropy_data(&d).is_err());
    }

    #[test]
    fn never_panics() {
        let files = [STREET.to_vec(), hex(TINY_RESTART), hex(TINY_PROGRESSIVE)];
        let mut s = 0x2545_F491_4F6C_DD1D;
        for case in 0..5000 {
            let mut d = files[case % 3].clone();
            for _ in 0..=next(&mut s) % 4 {
                let r = next(&mut s);
                let at = (r >> 8) as usize % d.len();
                match r % 6 {
                    0 => d[at] ^= 1 << ((r >> 60) % 8),
                    1 => d[at] = (r >> 32) as u8,
                    2 => d.truncate(at.max(1)),
                    3 => d.splice(at..at, [0xFF, (r >> 32) as u8]).for_each(drop),
                    4 => d[at] = 0xFF,
                    _ => {
                        // A header byte: the first 1000 bytes hold them all.
                        let at = at % d.len().min(1000);
                        d[at] = (r >> 32) as u8;
                    }
                }
            }
            let _ = check_entropy_data(&d);
        }
    }

    #[test]
    fn select_finds_the_nth_set_bit() {
        let mut s = 0x1234_5678_9ABC_DEF1;
        for _ in 0..10_000 {
            let x = next(&mut s) & next(&mut s);
            for n in 0..64 {
                let naive = (0..64)
                    .filter(|&b| x >> b & 1 == 1)
                    .nth(n as usize)
                    .unwrap_or(64);
                assert_eq!(select(x, n).min(64), naive, "{x:#x} {n}");
            }
        }
        assert_eq!(band(3, 5), 0b11_1000);
        assert_eq!(band(0, 63), u64::MAX);
        assert_eq!(band(6, 5), 0);
    }
}
