//! PNG files whose ICC profile inflates to any size from a few bytes a kilobyte (made here,
//! without a compressor), for the bomb tests and the fuzzer's seeds.

/// Bits written least significant first, as deflate packs them.
#[derive(Default)]
struct Bits {
    bytes: Vec<u8>,
    used: u32,
}

impl Bits {
    /// Appends the low `n` bits of `value`, least significant first.
    fn put(&mut self, value: u32, n: u32) {
        for i in 0..n {
            if self.used == 0 {
                self.bytes.push(0);
            }
            *self.bytes.last_mut().unwrap() |= (((value >> i) & 1) as u8) << self.used;
            self.used = (self.used + 1) % 8;
        }
    }

    /// Appends a Huffman code of `n` bits, most significant first.
    fn code(&mut self, code: u32, n: u32) {
        self.put(code.reverse_bits() >> (32 - n), n);
    }
}

/// The Adler-32 checksum zlib ends with.
fn adler32(data: impl IntoIterator<Item = u8>) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for byte in data {
        a = (a + u32::from(byte)) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

/// A zlib stream that inflates to `1 + 258 * matches` zero bytes: one fixed-Huffman block of a
/// literal zero and then matches of 258 bytes at distance 1, 13 bits each.
fn zeros_zlib(matches: usize) -> Vec<u8> {
    let mut bits = Bits::default();
    bits.put(1, 1); // the final block
    bits.put(1, 2); // fixed Huffman codes
    bits.code(0x30, 8); // literal 0
    for _ in 0..matches {
        bits.code(0xC5, 8); // length code 285: 258 bytes
        bits.code(0, 5); // distance code 0: 1 byte back
    }
    bits.code(0, 7); // end of block
    let length = 1 + 258 * matches as u64;
    // Adler-32 of zeros: a stays 1, b gains 1 a byte.
    let adler = ((length % 65521) as u32) << 16 | 1;
    let mut out = vec![0x78, 0x01];
    out.extend(bits.bytes);
    out.extend(adler.to_be_bytes());
    out
}

/// A zlib stream of `data` in stored (uncompressed) blocks.
fn stored_zlib(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = data.chunks(65535).collect();
    for (i, block) in blocks.iter().enumerate() {
        out.push(u8::from(i + 1 == blocks.len()));
        let n = block.len() as u16;
        out.extend(n.to_le_bytes());
        out.extend((!n).to_le_bytes());
        out.extend(*block);
    }
    out.extend(adler32(data.iter().copied()).to_be_bytes());
    out
}

/// A PNG chunk.
fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    out.extend(kind);
    out.extend(data);
    let mut crc = crc32fast::Hasher::new();
    crc.update(kind);
    crc.update(data);
    out.extend(crc.finalize().to_be_bytes());
    out
}

/// A `width` x `height` RGB PNG of a gradient whose ICC profile (iCCP) inflates to
/// `profile_bytes`.
pub fn png_with_profile(width: u32, height: u32, profile_bytes: u64) -> Vec<u8> {
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    let mut iccp = b"bomb\0\0".to_vec();
    iccp.extend(zeros_zlib(((profile_bytes - 1) / 258) as usize));
    let mut raw = Vec::new();
    for y in 0..height {
        raw.push(0);
        for x in 0..width {
            raw.extend([(x * 255 / width) as u8, (y * 255 / height) as u8, 128]);
        }
    }
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    png.extend(chunk(b"iCCP", &iccp));
    png.extend(chunk(b"IDAT", &stored_zlib(&raw)));
    png.extend(chunk(b"IEND", &[]));
    png
}
