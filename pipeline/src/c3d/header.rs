//! The 512-byte C3D header and the byte codecs of the three processor types.

use super::Ctx;
use crate::Result;

/// Size of one C3D block, bytes.
pub const BLOCK: usize = 512;

/// Processor type of a C3D file (byte 4 of the parameter section: 84, 85 or 86).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// Intel: little-endian integers, IEEE-754 floats.
    Intel,
    /// DEC (VAX): little-endian integers, VAX F-floating floats.
    Dec,
    /// SGI/MIPS: big-endian integers and IEEE-754 floats.
    Sgi,
}

impl Processor {
    /// From the processor byte of the parameter section (83 + n).
    pub fn from_byte(b: u8) -> Option<Self> {
        match b {
            84 => Some(Self::Intel),
            85 => Some(Self::Dec),
            86 => Some(Self::Sgi),
            _ => None,
        }
    }

    /// Lower-case name, as recorded in [`crate::Recording::extra`].
    pub fn name(self) -> &'static str {
        match self {
            Self::Intel => "intel",
            Self::Dec => "dec",
            Self::Sgi => "sgi",
        }
    }

    /// Decodes an unsigned 16-bit word.
    #[inline]
    pub fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Self::Sgi => Sgi::u16(b),
            _ => Intel::u16(b),
        }
    }

    /// Decodes a signed 16-bit word.
    #[inline]
    pub fn i16(self, b: [u8; 2]) -> i16 {
        self.u16(b) as i16
    }

    /// Decodes a 32-bit float.
    #[inline]
    pub fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Self::Intel => Intel::f32(b),
            Self::Dec => Dec::f32(b),
            Self::Sgi => Sgi::f32(b),
        }
    }
}

/// Static byte codec, so the hot data loops are monomorphised per processor type.
pub trait Codec: Copy {
    /// Decodes an unsigned 16-bit word.
    fn u16(b: [u8; 2]) -> u16;
    /// Decodes a 32-bit float.
    fn f32(b: [u8; 4]) -> f32;
}

/// Intel codec.
#[derive(Clone, Copy)]
pub struct Intel;
/// DEC codec.
#[derive(Clone, Copy)]
pub struct Dec;
/// SGI/MIPS codec.
#[derive(Clone, Copy)]
pub struct Sgi;

impl Codec for Intel {
    #[inline]
    fn u16(b: [u8; 2]) -> u16 {
        u16::from_le_bytes(b)
    }
    #[inline]
    fn f32(b: [u8; 4]) -> f32 {
        f32::from_le_bytes(b)
    }
}

impl Codec for Dec {
    #[inline]
    fn u16(b: [u8; 2]) -> u16 {
        u16::from_le_bytes(b)
    }
    /// VAX F-floating: two little-endian 16-bit words, the first holding sign, 8-bit exponent
    /// (bias 128) and the top 7 mantissa bits, with a hidden leading 0.1 (binary). Swapping
    /// the words gives the IEEE bit layout of 4 × the value.
    #[inline]
    fn f32(b: [u8; 4]) -> f32 {
        let bits = u32::from_le_bytes([b[2], b[3], b[0], b[1]]);
        let exp = (bits >> 23) & 0xff;
        if exp == 0 {
            // VAX: exponent 0 is zero (sign 0) or a reserved operand; both read as 0.
            return 0.0;
        }
        if exp <= 2 {
            // The IEEE value would be subnormal after the division; go through f64.
            return (f64::from(f32::from_bits(bits)) / 4.0) as f32;
        }
        // Subtract 2 from the exponent: exact division by 4 (no overflow: VAX range is smaller).
        f32::from_bits(bits - (2 << 23))
    }
}

impl Codec for Sgi {
    #[inline]
    fn u16(b: [u8; 2]) -> u16 {
        u16::from_be_bytes(b)
    }
    #[inline]
    fn f32(b: [u8; 4]) -> f32 {
        f32::from_be_bytes(b)
    }
}

/// One event stored in the header's event table.
#[derive(Debug, Clone, PartialEq)]
pub struct HeaderEvent {
    /// Label (up to 4 characters, trimmed).
    pub label: String,
    /// Time, seconds.
    pub time_s: f32,
    /// Display flag (1 = on).
    pub display: bool,
}

/// The fields of the C3D header this reader uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// 1-based block number of the parameter section.
    pub param_block: u8,
    /// Number of 3D points per frame.
    pub n_points: u16,
    /// Analog measurements per 3D frame (channels × samples per frame).
    pub analog_words: u16,
    /// Number of the first frame (1-based, as stored).
    pub first_frame: u16,
    /// Number of the last frame, as stored.
    pub last_frame: u16,
    /// Scale factor; negative means float storage.
    pub scale: f32,
    /// 1-based block number of the 3D data.
    pub data_block: u16,
    /// Analog samples per 3D frame.
    pub analog_per_frame: u16,
    /// 3D frame rate, Hz.
    pub rate_hz: f32,
    /// Events of the header's event table.
    pub events: Vec<HeaderEvent>,
}

/// Reads the parameter-section pointer and checks the C3D signature (byte 2 = 0x50; bytes
/// numbered from 1 as in the C3D specification). A file with the key but shorter than its
/// header is a truncated C3D, said with the byte offsets; one that starts with another
/// format's signature ([`crate::sniff::FOREIGN_SIGNATURES`]) is not a C3D.
pub(crate) fn param_block(ctx: &Ctx, bytes: &[u8]) -> Result<u8> {
    if let Some((sig, what)) = crate::sniff::foreign_format(bytes) {
        return Err(ctx.malformed(
            "file content",
            crate::error::shown_bytes(bytes),
            format!(
                "not a C3D: bytes 1–{} are the signature of {what}",
                sig.len()
            ),
        ));
    }
    let Some(&key) = bytes.get(1) else {
        return Err(ctx.malformed(
            "file length",
            format!("{} bytes", bytes.len()),
            "truncated C3D: the header is the first 512 bytes",
        ));
    };
    if key != crate::sniff::C3D_KEY {
        return Err(ctx.malformed(
            "header byte 2",
            crate::error::shown_byte(key),
            "not a C3D file: the key byte must be 0x50",
        ));
    }
    if bytes[0] == 0 {
        return Err(ctx.malformed(
            "header byte 1 (parameter block)",
            "0",
            "the parameter section block number is 1-based",
        ));
    }
    if bytes.len() < BLOCK {
        return Err(ctx.malformed(
            "file length",
            format!("{} bytes", bytes.len()),
            format!(
                "truncated C3D: the header is the first {BLOCK} bytes and the parameter section \
                 (block {}, header byte 1) starts at byte offset {}, but the file ends at byte \
                 offset {}",
                bytes[0],
                (usize::from(bytes[0]) - 1) * BLOCK,
                bytes.len()
            ),
        ));
    }
    Ok(bytes[0])
}

impl Header {
    /// Decodes the header (the first 512 bytes; the caller checked the length).
    pub fn parse(bytes: &[u8], proc_: Processor) -> Header {
        let w = |byte: usize| proc_.u16([bytes[byte], bytes[byte + 1]]);
        let f = |byte: usize| {
            proc_.f32([
                bytes[byte],
                bytes[byte + 1],
                bytes[byte + 2],
                bytes[byte + 3],
            ])
        };
        let n_events = usize::from(w(300));
        let mut events = Vec::new();
        if n_events <= 18 {
            for i in 0..n_events {
                let raw = &bytes[396 + 4 * i..400 + 4 * i];
                let label = super::params::trim_str(raw);
                events.push(HeaderEvent {
                    label,
                    time_s: f(304 + 4 * i),
                    display: bytes[376 + i] != 0,
                });
            }
        }
        Header {
            param_block: bytes[0],
            n_points: w(2),
            analog_words: w(4),
            first_frame: w(6),
            last_frame: w(8),
            scale: f(12),
            data_block: w(16),
            analog_per_frame: w(18),
            rate_hz: f(20),
            events,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_float_matches_known_values() {
        // VAX F-float 1.0 = 0x4080_0000 as (word0 = 0x4080, word1 = 0x0000), little-endian words.
        assert_eq!(Dec::f32([0x80, 0x40, 0x00, 0x00]), 1.0);
        // -0.2812 is IEEE 0xbe8f_f972 → VAX exponent + 2: 0xbf8f_f972 → words 0xbf8f, 0xf972.
        let v = Dec::f32([0x8f, 0xbf, 0x72, 0xf9]);
        assert_eq!(v, f32::from_bits(0xbe8f_f972));
        assert_eq!(Dec::f32([0, 0, 0, 0]), 0.0);
    }

    #[test]
    fn sgi_is_big_endian() {
        assert_eq!(Sgi::u16([0x01, 0x02]), 0x0102);
        assert_eq!(Sgi::f32(1.5f32.to_be_bytes()), 1.5);
    }
}
