//! What the fuzz targets share: byte mutations of a valid input (the
//! structure-aware start every target makes), extreme numbers, and the
//! allocator that refuses absurd requests.

// Each target uses a different subset of these helpers.
#![allow(dead_code)]

pub mod alloc;

use std::sync::atomic::{AtomicU64, Ordering};

/// Counts one input checked by a target.
pub fn count(checked: &AtomicU64) {
    checked.fetch_add(1, Ordering::Relaxed);
}

/// Says how many inputs the target `name` checked (for the fuzz runs' record).
pub fn say_checked(name: &str, checked: &AtomicU64) {
    eprintln!("{name}: {} inputs checked", checked.load(Ordering::Relaxed));
}

use bolero::TypeGenerator;
use std::path::{Path, PathBuf};

/// The folder of the seed inputs (recordings, data files), beside `tests/`.
pub fn seeds_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("seeds")
}

/// The files of `seeds/<kind>/`, sorted by name.
pub fn seed_files(kind: &str) -> Vec<(String, Vec<u8>)> {
    let dir = seeds_dir().join(kind);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("seed folder {}: {e}", dir.display()))
        .map(|entry| entry.expect("seed folder entry").path())
        .filter(|path| path.is_file())
        .map(|path| {
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .expect("seed file name")
                .to_owned();
            (name, std::fs::read(&path).expect("seed file"))
        })
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no seeds in {}", dir.display());
    files
}

/// An unsigned number chosen where parsers break: lengths and counts that
/// overflow a multiplication, an allocation or a cast.
#[derive(Clone, Copy, Debug, TypeGenerator)]
pub enum Extreme {
    /// 0.
    Zero,
    /// 1.
    One,
    /// `u64::MAX`.
    Max,
    /// 2^63.
    Pow63,
    /// 2^62.
    Pow62,
    /// 2^32 (and 2^32 - 1 as a u32).
    Pow32,
    /// 2^31.
    Pow31,
    /// 256 MiB + 1, one past the recorder's record length limit.
    PastRecordLimit,
    /// Just below 256 MiB.
    UnderRecordLimit,
    /// Any other value.
    Value(u64),
}

impl Extreme {
    /// The number.
    pub fn get(self) -> u64 {
        match self {
            Self::Zero => 0,
            Self::One => 1,
            Self::Max => u64::MAX,
            Self::Pow63 => 1 << 63,
            Self::Pow62 => 1 << 62,
            Self::Pow32 => 1 << 32,
            Self::Pow31 => 1 << 31,
            Self::PastRecordLimit => (256 << 20) + 1,
            Self::UnderRecordLimit => (256 << 20) - 64,
            Self::Value(v) => v,
        }
    }

    /// The number as a u32 (saturating: 2^32 and above give `u32::MAX`).
    pub fn get_u32(self) -> u32 {
        u32::try_from(self.get()).unwrap_or(u32::MAX)
    }
}

/// A change to a byte string. Offsets are taken modulo the string's length
/// (plus one where the end itself is a place), so every mutation applies.
#[derive(Clone, Debug, TypeGenerator)]
pub enum Mutation {
    /// Overwrites one byte.
    Byte {
        /// Where.
        at: u32,
        /// The new byte.
        value: u8,
    },
    /// Flips one bit.
    Bit {
        /// Where.
        at: u32,
        /// Which bit (mod 8).
        bit: u8,
    },
    /// Overwrites 8 bytes with a little-endian u64 (as far as they fit).
    U64 {
        /// Where.
        at: u32,
        /// The number.
        value: Extreme,
    },
    /// Overwrites 4 bytes with a little-endian u32 (as far as they fit).
    U32 {
        /// Where.
        at: u32,
        /// The number.
        value: Extreme,
    },
    /// Cuts the string at `at`.
    Truncate {
        /// The new length (mod length + 1).
        at: u32,
    },
    /// Removes up to `len` bytes at `at`.
    Remove {
        /// Where.
        at: u32,
        /// How many.
        len: u8,
    },
    /// Inserts bytes at `at`.
    Insert {
        /// Where.
        at: u32,
        /// What (at most 32 bytes).
        #[generator(bolero::produce::<Vec<u8>>().with().len(0usize..=32))]
        bytes: Vec<u8>,
    },
    /// Repeats up to `len` bytes at `at` right after themselves.
    Duplicate {
        /// Where.
        at: u32,
        /// How many.
        len: u8,
    },
}

impl Mutation {
    /// Applies the mutation to `bytes`.
    pub fn apply(&self, bytes: &mut Vec<u8>) {
        let place = |at: u32, n: usize| (at as usize) % (n + 1);
        let n = bytes.len();
        match self {
            Self::Byte { at, value } if n > 0 => bytes[*at as usize % n] = *value,
            Self::Bit { at, bit } if n > 0 => bytes[*at as usize % n] ^= 1 << (bit % 8),
            Self::U64 { at, value } => put(bytes, place(*at, n), &value.get().to_le_bytes()),
            Self::U32 { at, value } => put(bytes, place(*at, n), &value.get_u32().to_le_bytes()),
            Self::Truncate { at } => bytes.truncate(place(*at, n)),
            Self::Remove { at, len } => {
                let from = place(*at, n);
                let to = (from + usize::from(*len)).min(n);
                bytes.drain(from..to);
            }
            Self::Insert { at, bytes: new } => {
                let at = place(*at, n);
                bytes.splice(at..at, new.iter().copied());
            }
            Self::Duplicate { at, len } => {
                let from = place(*at, n);
                let to = (from + usize::from(*len)).min(n);
                let copy = bytes[from..to].to_vec();
                bytes.splice(to..to, copy);
            }
            Self::Byte { .. } | Self::Bit { .. } => {}
        }
    }
}

/// Overwrites `bytes` from `at` with `value`, as far as it fits.
pub fn put(bytes: &mut [u8], at: usize, value: &[u8]) {
    let end = (at + value.len()).min(bytes.len());
    if at < end {
        bytes[at..end].copy_from_slice(&value[..end - at]);
    }
}

/// Applies every mutation in order.
pub fn mutate(bytes: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for m in mutations {
        m.apply(&mut out);
    }
    out
}

/// A float chosen where checks break: NaN (any payload), the infinities, the
/// signed zeros, subnormals, the extremes and the values next to a limit.
#[derive(Clone, Copy, Debug, TypeGenerator)]
pub enum Float {
    /// Any bit pattern at all (every NaN payload included).
    Bits(u64),
    /// A small value: an integer over 8.
    Small(i16),
    /// NaN, negative NaN, +inf, -inf, 0, -0, the smallest subnormal, `f64::MAX`, `f64::MIN`.
    Special(u8),
    /// `limit` itself, scaled by `±(1 + k ulp)` (k from -2 to 2): the values on
    /// both sides of a bound.
    AtLimit(i8),
}

impl Float {
    /// The value, with `limit` the bound [`Float::AtLimit`] lies next to.
    pub fn get(self, limit: f64) -> f64 {
        match self {
            Self::Bits(bits) => f64::from_bits(bits),
            Self::Small(v) => f64::from(v) / 8.0,
            Self::Special(k) => [
                f64::NAN,
                -f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                0.0,
                -0.0,
                f64::from_bits(1),
                f64::MAX,
                f64::MIN,
            ][usize::from(k) % 9],
            Self::AtLimit(k) => {
                let steps = i64::from(k % 3);
                let sign = if k < 0 { -1.0 } else { 1.0 };
                let bits = limit.abs().to_bits() as i64 + steps;
                sign * f64::from_bits(bits as u64)
            }
        }
    }
}
