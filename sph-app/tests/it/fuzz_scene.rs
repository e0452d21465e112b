//! Hostile scene input: arbitrary bytes and mutated valid scenes, parsed, checked and — when
//! they pass the checks and are small — set up as `sph check` does, never panic, hang or
//! allocate without bound: every outcome is a scene or a located error.
//!
//! A long proptest stands in for cargo-fuzz (which needs a nightly toolchain): a fixed budget
//! of cases per property, from a fixed seed, so CI runs the same inputs every time. The
//! corpus is the shipped scenes plus the hostile seeds in `tests/data/fuzz/` (tiny spacing,
//! deep nesting, NaN and infinities, counts at the edge of u64, names escaping the run
//! folder, devices as point files, bad UTF-8); mutations of it start from each. Proptest keeps
//! any failing input in `fuzz_scene.proptest-regressions` beside this file, which then
//! replays first.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use sph_app::build::{lattice_particles, parse_scene};

/// Cases per property: ≈ 10 s for all three in `--release` on 2 cores.
const CASES: u32 = 5000;

/// The corpus: every shipped scene and every hostile seed.
fn corpus() -> Vec<(String, Vec<u8>)> {
    let mut seeds: Vec<(String, Vec<u8>)> = sph_app::commands::scene::EXAMPLES
        .iter()
        .map(|(name, _, text)| (name.to_string(), text.as_bytes().to_vec()))
        .collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for f in files {
        seeds.push((f.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&f).unwrap()));
    }
    assert!(seeds.len() >= 16, "the corpus lost files: {}", seeds.len());
    seeds
}

/// Parses and checks `bytes` as a scene; one that passes and creates at most 20 000 lattice
/// particles is set up too (particles, search, first rates). Returns whether it passed.
fn exercise(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    let Ok(scene) = parse_scene(&text, "fuzz.ron") else { return false };
    let n = lattice_particles(&scene);
    if n.is_nan() || n > 20_000.0 {
        return true;
    }
    // an error is fine; a panic fails the test
    let _ = sph_app::commands::check::set_up(&scene, "fuzz.ron");
    true
}

/// One edit of a scene's bytes.
#[derive(Clone, Debug)]
enum Mutation {
    /// Remove `len` bytes at `at`.
    Delete { at: usize, len: usize },
    /// Insert bytes at `at`.
    Insert { at: usize, bytes: Vec<u8> },
    /// Put a hostile token (an extreme number, a bracket, a keyword) at `at`.
    Token { at: usize, token: &'static str },
    /// Replace the `k`-th number in the text by a hostile one.
    Number { k: usize, value: &'static str },
    /// Copy `len` bytes from `from` to `at`.
    Duplicate { from: usize, len: usize, at: usize },
    /// Flip one bit.
    Flip { at: usize, bit: u8 },
}

const TOKENS: &[&str] = &[
    "(", ")", "[", "]", ",", ":", "Some(", "None", "\"", "//", "/*", "Scene(", "Block(", "NaN", "inf", "-", "r#\"", "'",
];
const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "NaN",
    "inf",
    "-inf",
    "18446744073709551615",
    "4294967296",
    "1e9",
    "1e-9",
    "3",
    "2",
    "1",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<prop::sample::Index>();
    // number swaps keep the syntax and so reach the checks behind the parser: most weight
    prop_oneof![
        6 => (0usize..200, prop::sample::select(NUMBERS)).prop_map(|(k, value)| Mutation::Number { k, value }),
        1 => (at.clone(), 1usize..64).prop_map(|(a, len)| Mutation::Delete { at: a.index(1 << 20), len }),
        1 => (at.clone(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(a, bytes)| Mutation::Insert { at: a.index(1 << 20), bytes }),
        1 => (at.clone(), prop::sample::select(TOKENS)).prop_map(|(a, token)| Mutation::Token { at: a.index(1 << 20), token }),
        1 => (at.clone(), 1usize..200, any::<prop::sample::Index>())
            .prop_map(|(f, len, a)| Mutation::Duplicate { from: f.index(1 << 20), len, at: a.index(1 << 20) }),
        1 => (at, 0u8..8).prop_map(|(a, bit)| Mutation::Flip { at: a.index(1 << 20), bit }),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let n = bytes.len();
    let pos = |p: usize| if n == 0 { 0 } else { p % (n + 1) };
    match m {
        Mutation::Delete { at, len } => {
            let a = pos(*at).min(n);
            bytes.drain(a..(a + len).min(n));
        }
        Mutation::Insert { at, bytes: b } => {
            let a = pos(*at);
            bytes.splice(a..a, b.iter().copied());
        }
        Mutation::Token { at, token } => {
            let a = pos(*at);
            bytes.splice(a..a, token.bytes());
        }
        Mutation::Number { k, value } => {
            // the k-th maximal run of digits, '.', 'e', '-' that starts with a digit
            let text = bytes.clone();
            let mut starts = Vec::new();
            let mut i = 0;
            while i < text.len() {
                if text[i].is_ascii_digit() && (i == 0 || !text[i - 1].is_ascii_alphanumeric()) {
                    let s = i;
                    while i < text.len() && (text[i].is_ascii_digit() || b".e-+".contains(&text[i])) {
                        i += 1;
                    }
                    starts.push((s, i));
                } else {
                    i += 1;
                }
            }
            if !starts.is_empty() {
                let (s, e) = starts[k % starts.len()];
                bytes.splice(s..e, value.bytes());
            }
        }
        Mutation::Duplicate { from, len, at } => {
            if n > 0 {
                let f = from % n;
                let chunk = bytes[f..(f + len).min(n)].to_vec();
                let a = pos(*at);
                bytes.splice(a..a, chunk);
            }
        }
        Mutation::Flip { at, bit } => {
            if n > 0 {
                bytes[at % n] ^= 1 << bit;
            }
        }
    }
}

fn runner() -> TestRunner {
    let config = Config { cases: CASES, failure_persistence: None, max_shrink_iters: 2000, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]))
}

/// Every seed of the corpus is a scene or an error, and the hostile seeds are errors.
#[test]
fn every_corpus_seed_parses_or_fails_cleanly() {
    for (name, bytes) in corpus() {
        let passed = exercise(&bytes);
        let shipped = sph_app::commands::scene::EXAMPLES.iter().any(|(n, _, _)| *n == name);
        assert_eq!(passed, shipped, "{name}: a shipped scene must pass, a hostile seed must fail");
    }
}

/// Arbitrary bytes: errors only.
#[test]
fn arbitrary_bytes_never_panic() {
    runner()
        .run(&prop::collection::vec(any::<u8>(), 0..2048), |bytes| {
            exercise(&bytes);
            Ok(())
        })
        .unwrap();
}

/// Each corpus seed under 1–4 random edits: a scene or an error, never a panic; and a fair
/// share of the mutants still parse, so the checks behind the parser are exercised too.
#[test]
fn mutated_scenes_never_panic() {
    let seeds = corpus();
    let passed = std::cell::Cell::new(0u32);
    let strategy = (0..seeds.len(), prop::collection::vec(mutation(), 1..5));
    runner()
        .run(&strategy, |(k, edits)| {
            let mut bytes = seeds[k].1.clone();
            for m in &edits {
                apply(&mut bytes, m);
            }
            if exercise(&bytes) {
                passed.set(passed.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    println!("{} of {CASES} mutants parsed and passed the checks", passed.get());
    assert!(passed.get() >= CASES / 20, "only {} of {CASES} mutants parsed: the mutations are too blunt", passed.get());
}

/// A point "file" that is a device (here `/dev/zero` behind a `.csv` name) is refused before
/// it is read, instead of filling the memory.
#[cfg(unix)]
#[test]
fn a_device_as_point_file_is_refused_unread() {
    let dir = std::env::temp_dir().join(format!("sph-fuzz-dev-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("zero.csv");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let err = sph_app::points::read_points(link.to_str().unwrap(), 2).unwrap_err();
    assert!(err.contains("not a regular file"), "{err}");
    let err = sph_app::points::read_points(dir.to_str().unwrap(), 2).unwrap_err();
    assert!(err.contains("unknown point-file type"), "{err}");
}
