//! Fuzz target `lammps_reader`: LAMMPS data files
//! (`granhop_dem::lammps::read_data_from`), plain and gzip-compressed,
//! from the seeds in `seeds/lammps/` with lines deleted, repeated or changed
//! (fields replaced by NaN, infinities, huge or negative numbers, section
//! names), bytes changed, and, for `.gz`, the compressed bytes changed too.
//! The invariants: `Ok` or a typed `DataError`, never a panic; an accepted
//! bed has at least one sphere, no more spheres than lines, and every radius,
//! mass, position, velocity and box bound finite (radius and mass > 0); a
//! file reads the same plain and compressed; nothing is allocated beyond a
//! few times the bytes read (the reader bounds lines and total size).

mod common;

use bolero::TypeGenerator;
use common::{alloc, Float, Mutation};
use granhop_dem::lammps::{read_data_from, DATA_SIZE_LIMIT, LINE_LENGTH_LIMIT};
use granhop_dem::DataBed;
use std::io::{Read, Write};
use std::path::Path;

#[global_allocator]
static ALLOC: alloc::Bounded = alloc::Bounded;

/// Words that change how a line is read.
const WORDS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "0",
    "-0",
    "-1",
    "1e308",
    "1e309",
    "-1e308",
    "1e-320",
    "18446744073709551615",
    "18446744073709551616",
    "-18446744073709551616",
    "0x10",
    "Atoms",
    "Velocities",
    "Atoms # sphere",
    "xlo",
    "ylo",
    "zlo",
    "wlo",
    "xhi",
    "#",
    "",
];

/// A field's new text.
#[derive(Clone, Debug, TypeGenerator)]
enum Word {
    /// One of [`WORDS`].
    Known(u8),
    /// A float, as `{:?}` writes it (`NaN`, `inf`, `1e300`).
    Float(Float),
    /// An integer.
    Int(i64),
    /// Any text.
    Text(#[generator(bolero::produce::<String>().with().len(0usize..=12))] String),
}

impl Word {
    fn text(&self) -> String {
        match self {
            Self::Known(k) => WORDS[usize::from(*k) % WORDS.len()].to_owned(),
            Self::Float(f) => format!("{:?}", f.get(0.006)),
            Self::Int(i) => i.to_string(),
            Self::Text(s) => s.clone(),
        }
    }
}

/// A change to the data file's lines.
#[derive(Clone, Debug, TypeGenerator)]
enum LineEdit {
    /// Deletes a line (mod the line count).
    Delete(u16),
    /// Repeats a line `times` (mod 8) more times.
    Repeat { line: u16, times: u8 },
    /// Replaces one whitespace-separated field of a line (mod its field count,
    /// or appends one).
    Field { line: u16, field: u8, word: Word },
    /// Inserts a line of words.
    Insert {
        line: u16,
        #[generator(bolero::produce::<Vec<Word>>().with().len(0usize..=10))]
        words: Vec<Word>,
    },
}

impl LineEdit {
    fn apply(&self, lines: &mut Vec<String>) {
        let at = |line: u16, n: usize| usize::from(line) % n.max(1);
        match self {
            Self::Delete(line) if !lines.is_empty() => {
                lines.remove(at(*line, lines.len()));
            }
            Self::Repeat { line, times } if !lines.is_empty() => {
                let i = at(*line, lines.len());
                for _ in 0..times % 8 {
                    lines.insert(i, lines[i].clone());
                }
            }
            Self::Field { line, field, word } if !lines.is_empty() => {
                let i = at(*line, lines.len());
                let mut fields: Vec<String> =
                    lines[i].split_whitespace().map(str::to_owned).collect();
                let k = usize::from(*field) % (fields.len() + 1);
                if k == fields.len() {
                    fields.push(word.text());
                } else {
                    fields[k] = word.text();
                }
                lines[i] = fields.join(" ");
            }
            Self::Insert { line, words } => {
                let i = at(*line, lines.len() + 1);
                let text: Vec<String> = words.iter().map(Word::text).collect();
                lines.insert(i, text.join(" "));
            }
            Self::Delete(_) | Self::Repeat { .. } | Self::Field { .. } => {}
        }
    }
}

/// One fuzz input.
#[derive(Clone, Debug, TypeGenerator)]
struct Input {
    /// Which seed (mod their number).
    seed: u8,
    #[generator(bolero::produce::<Vec<LineEdit>>().with().len(0usize..=6))]
    edits: Vec<LineEdit>,
    /// Changes to the text's bytes.
    #[generator(bolero::produce::<Vec<Mutation>>().with().len(0usize..=3))]
    bytes: Vec<Mutation>,
    /// Changes to the gzip-compressed bytes of the text.
    #[generator(bolero::produce::<Vec<Mutation>>().with().len(0usize..=3))]
    compressed: Vec<Mutation>,
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(bytes).expect("compress");
    gz.finish().expect("compress")
}

/// What an accepted bed must be.
fn check_bed(bed: &DataBed, text_len: usize) {
    let p = &bed.particles;
    assert!(!p.is_empty(), "a bed without spheres");
    // Each atom line has at least 7 fields: 13 bytes and its newline.
    assert!(
        p.len() <= (text_len + 1) / 14,
        "{} spheres from {text_len} bytes",
        p.len()
    );
    let finite3 = |v: &nalgebra::Vector3<f64>| v.iter().all(|c| c.is_finite());
    assert!(finite3(&bed.lower) && finite3(&bed.upper), "box {bed:?}");
    for i in 0..p.len() {
        assert!(
            p.radius[i].is_finite() && p.radius[i] > 0.0,
            "radius {}",
            p.radius[i]
        );
        assert!(
            p.mass[i].is_finite() && p.mass[i] > 0.0,
            "mass {}",
            p.mass[i]
        );
        assert!(finite3(&p.position[i]), "position {:?}", p.position[i]);
        assert!(finite3(&p.velocity[i]), "velocity {:?}", p.velocity[i]);
        assert!(
            finite3(&p.angular_velocity[i]),
            "spin {:?}",
            p.angular_velocity[i]
        );
    }
}

/// The largest allocation reading `len` bytes of text may make: the atoms
/// (48 bytes for a line of at least 14) in vectors grown by doubling, or one
/// line at the limit.
fn allocation_bound(len: usize) -> usize {
    8 * len + 2 * LINE_LENGTH_LIMIT + (64 << 10)
}

/// Reads `bytes` named `name`, checking the allocations it makes against
/// `text_len` bytes of text.
fn read(bytes: &[u8], name: &str, text_len: usize) -> Option<DataBed> {
    let (result, largest) = alloc::largest_during(|| read_data_from(bytes, Path::new(name)));
    assert!(
        largest <= allocation_bound(text_len),
        "{name}: {largest} bytes allocated for {text_len} bytes of text"
    );
    let bed = result.ok()?;
    check_bed(&bed, text_len);
    Some(bed)
}

fn check(seeds: &[(String, Vec<u8>)], input: &Input) {
    let (_, seed) = &seeds[usize::from(input.seed) % seeds.len()];
    let text = String::from_utf8_lossy(seed);
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for edit in &input.edits {
        edit.apply(&mut lines);
    }
    let mut bytes = lines.join("\n").into_bytes();
    for m in &input.bytes {
        m.apply(&mut bytes);
    }
    let plain = read(&bytes, "fuzz.data", bytes.len());
    let compressed = gzip(&bytes);
    let unzipped = read(&compressed, "fuzz.data.gz", bytes.len());
    assert_eq!(plain, unzipped, "the file reads differently compressed");
    // Damaged compressed bytes: whatever they decompress to is the text.
    let damaged = common::mutate(&compressed, &input.compressed);
    let mut text = Vec::new();
    let decoded = flate2::read::GzDecoder::new(&damaged[..])
        .take(DATA_SIZE_LIMIT)
        .read_to_end(&mut text);
    let bed = read(&damaged, "damaged.data.gz", text.len());
    if decoded.is_ok() {
        assert_eq!(
            bed,
            read(&text, "damaged.data", text.len()),
            "a gzip stream reads differently from its text"
        );
    }
}

static CHECKED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

#[test]
fn lammps_reader() {
    let seeds = common::seed_files("lammps");
    bolero::check!(name = "lammps_reader")
        .with_type::<Input>()
        .with_iterations(200_000)
        .for_each(|input| {
            common::count(&CHECKED);
            check(&seeds, input);
        });
    common::say_checked("lammps_reader", &CHECKED);
}

/// Every seed reads (else the target would test only refusals).
#[test]
fn the_seed_beds_read() {
    for (name, bytes) in common::seed_files("lammps") {
        let bed = read(&bytes, &name, bytes.len()).unwrap_or_else(|| panic!("{name} is refused"));
        assert!(!bed.particles.is_empty(), "{name}");
    }
}
