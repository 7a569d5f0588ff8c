//! The words of a C3D file: the block size, the processor types and their byte codecs, and
//! character data. Below the header, parameter, data and writer modules, which all read or
//! write these words (issue 33 took them out of `header` and `params`, which used each other).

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

/// Trims trailing spaces and NULs of character data (lossy UTF-8).
pub fn trim_str(raw: &[u8]) -> String {
    let end = raw
        .iter()
        .rposition(|&c| c != b' ' && c != 0)
        .map_or(0, |p| p + 1);
    String::from_utf8_lossy(&raw[..end]).into_owned()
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
