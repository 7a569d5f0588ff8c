//! The 512-byte C3D header and the byte codecs of the three processor types.

use super::Ctx;
use super::codec::{BLOCK, Processor};
use crate::Result;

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
                let label = super::codec::trim_str(raw);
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
