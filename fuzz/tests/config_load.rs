//! Fuzz target `config_load`: a run configuration's text and its `--set`
//! overrides (`granhop_config::load_text::<RunConfig>`), from the repository's
//! configs and the defaults, with lines deleted, repeated or inserted, values
//! replaced by ones that break checks (NaN, infinities, huge integers, wrong
//! types, unknown variants, paths), bytes changed, and overrides well or
//! badly formed. The invariants: `load_text` returns `Ok` or a typed
//! `ConfigError`, never panics; a config it accepts passes `validate()` and
//! its file checks again, and written out with `toml::to_string` reads back
//! (from any folder: its paths are resolved) to an equal config.

mod common;

use bolero::TypeGenerator;
use common::{Float, Mutation};
use granhop_config::{load_text, ConfigFile, RunConfig};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The seed configs: the defaults and some of `configs/`.
fn seed_texts() -> Vec<(&'static str, String)> {
    let defaults = toml::to_string(&RunConfig::default()).expect("defaults serialise");
    vec![
        ("defaults.toml", defaults),
        (
            "hop_rft.toml",
            include_str!("../../configs/hop_rft.toml").to_owned(),
        ),
        (
            "hop_rft_thesis_table.toml",
            include_str!("../../configs/hop_rft_thesis_table.toml").to_owned(),
        ),
        (
            "realtime_rft.toml",
            include_str!("../../configs/realtime_rft.toml").to_owned(),
        ),
        (
            "hop_dem_small.toml",
            include_str!("../../configs/hop_dem_small.toml").to_owned(),
        ),
        (
            "demo.toml",
            include_str!("../../configs/demo.toml").to_owned(),
        ),
        ("empty.toml", String::new()),
    ]
}

/// The folder relative paths are taken from (`configs/`, where the RFT table
/// the seeds name lies).
fn base() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs")
        .canonicalize()
        .expect("configs folder")
}

/// Every key of the default config as `section.key` (nested tables too).
fn known_keys() -> Vec<String> {
    fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<String>) {
        for (key, value) in table {
            let path = if prefix.is_empty() {
                key.clone()
            } else {
                format!("{prefix}.{key}")
            };
            match value {
                toml::Value::Table(inner) => walk(&path, inner, out),
                _ => out.push(path),
            }
        }
    }
    let table = toml::Table::try_from(RunConfig::default()).expect("defaults as a table");
    let mut out = Vec::new();
    walk("", &table, &mut out);
    // Keys the defaults leave out (optional paths) and a section name.
    out.extend(["ground.rft_coefficients", "ground.calibration_file", "run"].map(String::from));
    out
}

/// Values that break parsers and checks.
const TOKENS: &[&str] = &[
    "nan",
    "-nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "-1",
    "1e308",
    "1e-320",
    "5e-324",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "4294967296",
    "65536",
    "true",
    "false",
    "\"\"",
    "[]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "\"dem\"",
    "\"rft\"",
    "\"thesis\"",
    "\"rft-file\"",
    "\"calibrated\"",
    "\"ff\"",
    "\"ff+fb\"",
    "\"lockstep\"",
    "\"real-time\"",
    "\"cubic\"",
    "\"hexagonal_layers\"",
    "\"chrono\"",
    "\"material\"",
    "\"thesis_rft_order2.toml\"",
    "\"demo.toml\"",
    "\"/dev/zero\"",
    "\"/\"",
    "\"no/such/file.toml\"",
    "unquoted words",
    "\"",
    "'''",
    "=",
];

/// A value as TOML text.
#[derive(Clone, Debug, TypeGenerator)]
enum Value {
    /// One of [`TOKENS`].
    Token(u8),
    /// A float (written as TOML writes it: `nan`, `inf`, `1e300`).
    Float(Float),
    /// An integer.
    Int(i64),
    /// Any text.
    Text(#[generator(bolero::produce::<String>().with().len(0usize..=24))] String),
}

impl Value {
    fn text(&self) -> String {
        match self {
            Self::Token(k) => TOKENS[usize::from(*k) % TOKENS.len()].to_owned(),
            Self::Float(f) => {
                let v = f.get(1.0);
                if v.is_nan() {
                    "nan".to_owned()
                } else if v.is_infinite() {
                    if v > 0.0 { "inf" } else { "-inf" }.to_owned()
                } else {
                    format!("{v:?}")
                }
            }
            Self::Int(i) => i.to_string(),
            Self::Text(s) => s.clone(),
        }
    }
}

/// A key: one the config has, or any text.
#[derive(Clone, Debug, TypeGenerator)]
enum Key {
    Known(u16),
    Text(#[generator(bolero::produce::<String>().with().len(0usize..=16))] String),
}

impl Key {
    fn text(&self, keys: &[String]) -> String {
        match self {
            Self::Known(k) => keys[usize::from(*k) % keys.len()].clone(),
            Self::Text(s) => s.clone(),
        }
    }
}

/// A change to the config text.
#[derive(Clone, Debug, TypeGenerator)]
enum Edit {
    /// Deletes a line (mod the line count).
    Delete(u16),
    /// Repeats a line after itself (a duplicate key or section).
    Duplicate(u16),
    /// Replaces what follows the `=` of a line.
    SetValue { line: u16, value: Value },
    /// Inserts `leaf = value` before a line (the key's last part, so that it
    /// lands in whatever section is open there).
    Insert { line: u16, key: Key, value: Value },
    /// Inserts a `[section]` header before a line.
    Section { line: u16, key: Key },
    /// A change to the bytes (invalid UTF-8 is replaced).
    Bytes(Mutation),
}

impl Edit {
    fn apply(&self, text: &str, keys: &[String]) -> String {
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        let at = |line: u16, n: usize| usize::from(line) % n.max(1);
        match self {
            Self::Delete(line) if !lines.is_empty() => {
                lines.remove(at(*line, lines.len()));
            }
            Self::Duplicate(line) if !lines.is_empty() => {
                let i = at(*line, lines.len());
                lines.insert(i, lines[i].clone());
            }
            Self::SetValue { line, value } if !lines.is_empty() => {
                let i = at(*line, lines.len());
                if let Some((key, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{key}= {}", value.text());
                }
            }
            Self::Insert { line, key, value } => {
                let key = key.text(keys);
                let leaf = key.rsplit('.').next().unwrap_or_default();
                let i = at(*line, lines.len() + 1);
                lines.insert(i, format!("{leaf} = {}", value.text()));
            }
            Self::Section { line, key } => {
                let key = key.text(keys);
                let section = key.rsplit_once('.').map_or(key.as_str(), |(s, _)| s);
                let i = at(*line, lines.len() + 1);
                lines.insert(i, format!("[{section}]"));
            }
            Self::Bytes(m) => {
                let mut bytes = text.as_bytes().to_vec();
                m.apply(&mut bytes);
                return String::from_utf8_lossy(&bytes).into_owned();
            }
            Self::Delete(_) | Self::Duplicate(_) | Self::SetValue { .. } => {}
        }
        lines.join("\n")
    }
}

/// The form of a `--set` argument.
#[derive(Clone, Debug, TypeGenerator)]
enum Override {
    /// `key=value`.
    Set { key: Key, value: Value },
    /// ` key = value ` (spaces around).
    Spaced { key: Key, value: Value },
    /// `key` without `=`.
    NoEquals(Key),
    /// `key=value` and a newline with a section after it.
    Newline { key: Key, value: Value },
    /// `a..b=value` (an empty path element).
    EmptyPart(Value),
    /// Any text.
    Raw(#[generator(bolero::produce::<String>().with().len(0usize..=32))] String),
}

impl Override {
    fn text(&self, keys: &[String]) -> String {
        match self {
            Self::Set { key, value } => format!("{}={}", key.text(keys), value.text()),
            Self::Spaced { key, value } => format!(" {} = {} ", key.text(keys), value.text()),
            Self::NoEquals(key) => key.text(keys),
            Self::Newline { key, value } => {
                format!("{}={}\n[run]\nseed = 1", key.text(keys), value.text())
            }
            Self::EmptyPart(value) => format!("robot..body_mass_kg={}", value.text()),
            Self::Raw(s) => s.clone(),
        }
    }
}

/// One fuzz input.
#[derive(Clone, Debug, TypeGenerator)]
struct Input {
    /// Which seed config (mod their number).
    seed: u8,
    #[generator(bolero::produce::<Vec<Edit>>().with().len(0usize..=6))]
    edits: Vec<Edit>,
    #[generator(bolero::produce::<Vec<Override>>().with().len(0usize..=4))]
    overrides: Vec<Override>,
}

struct Fixture {
    seeds: Vec<(&'static str, String)>,
    keys: Vec<String>,
    base: PathBuf,
}

fn check(fixture: &Fixture, input: &Input) {
    let (name, seed) = &fixture.seeds[usize::from(input.seed) % fixture.seeds.len()];
    let mut text = seed.clone();
    for edit in &input.edits {
        text = edit.apply(&text, &fixture.keys);
    }
    let overrides: Vec<String> = input
        .overrides
        .iter()
        .map(|o| o.text(&fixture.keys))
        .collect();
    let origin = Path::new(name);
    let Ok(config) = load_text::<RunConfig>(&text, origin, &fixture.base, &overrides) else {
        return;
    };
    ACCEPTED.fetch_add(1, Ordering::Relaxed);
    if let Err(e) = config.validate() {
        panic!("accepted, but validate() refuses it: {e}");
    }
    if let Err(e) = config.check() {
        panic!("accepted, but its checks refuse it: {e}");
    }
    let written = toml::to_string(&config).expect("an accepted config serialises");
    let again = load_text::<RunConfig>(&written, origin, Path::new("/nonexistent"), &[])
        .unwrap_or_else(|e| panic!("an accepted config, written out, is refused: {e}\n{written}"));
    // Equal, or written alike: the DEM sections are checked only when the world
    // is DEM, so on RFT ground they may hold a NaN, which is not equal to itself.
    let again_written = toml::to_string(&again).expect("serialises");
    if again != config && again_written != written {
        let differ: Vec<_> = written
            .lines()
            .zip(again_written.lines())
            .filter(|(a, b)| a != b)
            .collect();
        panic!(
            "an accepted config reads back differently (overrides {overrides:?}): \
             lines written / read back {differ:?}"
        );
    }
}

fn fixture() -> Fixture {
    Fixture {
        seeds: seed_texts(),
        keys: known_keys(),
        base: base(),
    }
}

static CHECKED: AtomicU64 = AtomicU64::new(0);

#[test]
fn config_load() {
    let fixture = fixture();
    bolero::check!(name = "config_load")
        .with_type::<Input>()
        .with_iterations(200_000)
        .for_each(|input| {
            common::count(&CHECKED);
            check(&fixture, input);
        });
    common::say_checked("config_load", &CHECKED);
    let accepted = ACCEPTED.load(Ordering::Relaxed);
    eprintln!("config_load: {accepted} inputs accepted");
    assert!(
        accepted > 0,
        "no input was accepted: the round trip went untested"
    );
}

/// Inputs `load_text` accepted (the round trip is tested on those).
static ACCEPTED: AtomicU64 = AtomicU64::new(0);

/// Every seed config loads as it is, with no override (else the target would
/// test only refusals).
#[test]
fn the_seed_configs_load() {
    let fixture = fixture();
    for (name, text) in &fixture.seeds {
        load_text::<RunConfig>(text, Path::new(name), &fixture.base, &[])
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert!(fixture.keys.len() > 50, "{} keys", fixture.keys.len());
}
