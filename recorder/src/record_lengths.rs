//! The lengths inside an MCAP record, checked before `mcap` parses it.
//!
//! A record's own length is bounded by the reader
//! ([`crate::reader::RECORD_LENGTH_LIMIT`]), but the strings, byte arrays and
//! maps inside it carry lengths of their own, and `mcap` reserves a string's
//! length before reading it: a 30-byte header can ask for 4 GiB. In a chunk
//! without compression, `mcap` also trusts an inner record's length to fit in
//! the chunk. [`check_fields`] and [`first_malformed_record`] refuse both
//! before anything is allocated: every length must fit in the bytes that hold it.

use mcap::MAGIC;

/// One field of a record's layout (the MCAP specification's types).
#[derive(Clone, Copy)]
enum Field {
    /// A fixed-width integer of this many bytes.
    Fixed(usize),
    /// A string or byte array with a u32 length.
    Bytes32,
    /// A map or array with a u32 length in bytes, of fixed-size entries.
    Entries32,
    /// A map of strings to strings with a u32 length in bytes.
    StringMap,
    /// A byte array with a u64 length.
    Bytes64,
}

use Field::{Bytes32, Bytes64, Entries32, Fixed, StringMap};

const U8: Field = Fixed(1);
const U16: Field = Fixed(2);
const U32: Field = Fixed(4);
const U64: Field = Fixed(8);

/// The fields of each record kind that has lengths inside it, in order; what
/// follows the last field (a message's data) is not looked at.
fn layout(opcode: u8) -> Option<&'static [Field]> {
    Some(match opcode {
        0x01 => &[Bytes32, Bytes32],                      // header
        0x02 => &[U64, U64, U32],                         // footer
        0x03 => &[U16, Bytes32, Bytes32, Bytes32],        // schema
        0x04 => &[U16, U16, Bytes32, Bytes32, StringMap], // channel
        0x05 => &[U16, U32, U64, U64],                    // message
        0x06 => &[U64, U64, U64, U32, Bytes32, Bytes64],  // chunk
        0x07 => &[U16, Entries32],                        // message index
        0x08 => &[U64, U64, U64, U64, Entries32, U64, Bytes32, U64, U64], // chunk index
        0x09 => &[U64, U64, Bytes32, Bytes32, Bytes64, U32], // attachment
        0x0A => &[U64, U64, U64, U64, U64, Bytes32, Bytes32], // attachment index
        0x0B => &[U64, U16, U32, U32, U32, U32, U64, U64, Entries32], // statistics
        0x0C => &[Bytes32, StringMap],                    // metadata
        0x0D => &[U64, U64, Bytes32],                     // metadata index
        0x0E => &[U8, U64, U64],                          // summary offset
        0x0F => &[U32],                                   // data end
        _ => return None,
    })
}

/// The little-endian integer of `width` bytes at `at` of `bytes`, if there.
fn uint_at(bytes: &[u8], at: usize, width: usize) -> Option<u64> {
    let raw = bytes.get(at..at.checked_add(width)?)?;
    let mut full = [0u8; 8];
    full[..width].copy_from_slice(raw);
    Some(u64::from_le_bytes(full))
}

/// Reads a length of `width` bytes at `*at` and steps over it and the `len`
/// bytes it announces, which must lie within `bytes`; returns where they start.
fn take_sized(bytes: &[u8], at: &mut usize, width: usize, what: &str) -> Result<usize, String> {
    let len = uint_at(bytes, *at, width).ok_or_else(|| format!("{what}: length cut off"))?;
    let start = *at + width;
    let left = bytes.len() - start;
    if len > left as u64 {
        return Err(format!("{what}: length {len} with {left} bytes left"));
    }
    *at = start + len as usize;
    Ok(start)
}

/// Checks that every length inside the record body `body` of kind `opcode`
/// fits in the body: strings, arrays, maps and the strings inside maps.
/// Unknown record kinds pass (the reader skips them).
pub fn check_fields(opcode: u8, body: &[u8]) -> Result<(), String> {
    let Some(fields) = layout(opcode) else {
        return Ok(());
    };
    let mut at = 0;
    for (i, field) in fields.iter().enumerate() {
        let what = format!("record {opcode:#04x} field {i}");
        match *field {
            Fixed(width) => {
                uint_at(body, at, width).ok_or_else(|| format!("{what}: cut off"))?;
                at += width;
            }
            Bytes32 | Entries32 => {
                take_sized(body, &mut at, 4, &what)?;
            }
            Bytes64 => {
                take_sized(body, &mut at, 8, &what)?;
            }
            StringMap => {
                let start = take_sized(body, &mut at, 4, &what)?;
                let map = &body[start..at];
                let mut inner = 0;
                while inner < map.len() {
                    take_sized(map, &mut inner, 4, &format!("{what} key"))?;
                    take_sized(map, &mut inner, 4, &format!("{what} value"))?;
                }
            }
        }
    }
    Ok(())
}

/// Checks that the records of an uncompressed chunk's record bytes each fit.
fn check_inner_records(records: &[u8]) -> Result<(), String> {
    let mut at = 0;
    while at < records.len() {
        let opcode = records[at];
        at += 1;
        let start = take_sized(
            records,
            &mut at,
            8,
            &format!("record {opcode:#04x} in a chunk"),
        )?;
        check_fields(opcode, &records[start..at])?;
    }
    Ok(())
}

/// The first top-level record of the recording `bytes` that is cut off by the
/// end of `bytes` or whose inner lengths do not fit ([`check_fields`], and for
/// a chunk without compression each record inside it): its offset and what is
/// wrong. The walk ends at the footer. A cut-off record is where a truncated
/// file ends (nothing in it is usable: chunks are used only whole and
/// CRC-checked); in a complete file it is damage (`mcap` would otherwise read
/// an uncompressed chunk that claims more than the file holds into the records
/// that follow it).
pub fn first_malformed_record(bytes: &[u8]) -> Option<(usize, String)> {
    let mut at = MAGIC.len();
    while at < bytes.len() {
        let opcode = bytes[at];
        let cut = || {
            Some((
                at,
                format!("record {opcode:#04x} runs past the end of the file"),
            ))
        };
        let Some(len) = uint_at(bytes, at + 1, 8).and_then(|l| usize::try_from(l).ok()) else {
            return cut();
        };
        let start = at + 9;
        let Some(end) = start.checked_add(len).filter(|end| *end <= bytes.len()) else {
            return cut();
        };
        let body = &bytes[start..end];
        let checked = check_fields(opcode, body).and_then(|()| match opcode {
            0x06 => chunk_records_if_uncompressed(body).map_or(Ok(()), check_inner_records),
            _ => Ok(()),
        });
        if let Err(detail) = checked {
            return Some((at, detail));
        }
        if opcode == 0x02 {
            return None;
        }
        at = end;
    }
    None
}

/// The record bytes of a chunk body (already checked by [`check_fields`]) when
/// it has no compression.
fn chunk_records_if_uncompressed(body: &[u8]) -> Option<&[u8]> {
    let compression_at = 8 + 8 + 8 + 4;
    let compression_len = uint_at(body, compression_at, 4)? as usize;
    if compression_len != 0 {
        return None;
    }
    let records_at = compression_at + 4;
    let len = uint_at(body, records_at, 8)? as usize;
    body.get(records_at + 8..records_at + 8 + len)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &[u8]) -> Vec<u8> {
        let mut out = (s.len() as u32).to_le_bytes().to_vec();
        out.extend_from_slice(s);
        out
    }

    #[test]
    fn a_header_whose_strings_fit_passes_and_one_past_the_body_is_refused() {
        let mut header = string(b"granhop");
        header.extend(string(b"lib"));
        assert_eq!(check_fields(0x01, &header), Ok(()));
        header[0..4].copy_from_slice(&(1u32 << 31).to_le_bytes());
        let err = check_fields(0x01, &header).expect_err("a string past the body");
        assert!(err.contains("length 2147483648"), "{err}");
    }

    #[test]
    fn a_string_inside_a_map_is_checked_against_the_map() {
        let mut pair = string(b"k");
        pair.extend(string(b"v"));
        let mut metadata = string(b"name");
        metadata.extend((pair.len() as u32).to_le_bytes());
        metadata.extend(&pair);
        assert_eq!(check_fields(0x0C, &metadata), Ok(()));
        // The value's length reaches past the map (but not past the record).
        let value_len_at = metadata.len() - 5;
        metadata[value_len_at..value_len_at + 4].copy_from_slice(&2u32.to_le_bytes());
        metadata.push(0);
        assert!(check_fields(0x0C, &metadata).is_err());
    }

    #[test]
    fn a_cut_fixed_field_and_an_unknown_kind() {
        assert!(check_fields(0x0F, &[0, 0]).is_err());
        assert_eq!(check_fields(0x0F, &[0, 0, 0, 0]), Ok(()));
        assert_eq!(check_fields(0x99, &[0xFF; 3]), Ok(()));
    }
}
