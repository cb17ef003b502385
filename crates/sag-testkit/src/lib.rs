//! # sag-testkit: helpers for the workspace's robustness tests
//!
//! - [`cases`]: how many generated cases a robustness test runs: its
//!   default (what `cargo test` runs in CI), or `SAG_FUZZ_CASES` when set
//!   (`cargo xtask fuzz` sets 100 000 for every reader and loader).
//! - [`mutate`] and [`mutations`]: damage a valid file the ways real files
//!   get damaged (a character lost, text inserted, truncation, a line
//!   doubled or lost, a number turned into `NaN`), for the reader tests.
//! - [`error_names_position`]: whether an error message names the file and
//!   a line within the text, as the readers promise.
//!
//! - [`ros`]: a `roscore` of a test's own on a free port, and the rospy
//!   stand-ins of Baxter and a Kinect, for the tests against real ROS.
//!
//! Depends on: `proptest`. Used only as a dev-dependency; nothing of the
//! libraries may depend on it.

pub mod ros;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// The variable `cargo xtask fuzz` sets.
pub const CASES_VAR: &str = "SAG_FUZZ_CASES";

/// A deterministic stream of uniform numbers in [0, 1) from `seed` (a
/// 64-bit LCG, the top 53 bits): for tests that search for a case without
/// pulling in a generator.
pub fn uniform_stream(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `default`, or the count in `SAG_FUZZ_CASES`.
pub fn cases(default: u32) -> u32 {
    std::env::var(CASES_VAR)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A proptest configuration with [`cases`] cases from a fixed seed (so CI
/// is deterministic), no failure persistence, and no shrinking time limit
/// beyond proptest's default.
pub fn config(default_cases: u32, seed: u64) -> Config {
    Config {
        cases: cases(default_cases),
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..Config::default()
    }
}

/// One mutation: where (an index into the text), which kind, what to insert.
pub type Mutation = (prop::sample::Index, u8, String);

/// 1 to 3 mutations, inserting text of the characters in `alphabet`
/// (a regex character class body, e.g. `" a-z0-9.,\\n-"`).
pub fn mutations(alphabet: &str) -> impl Strategy<Value = Vec<Mutation>> {
    proptest::collection::vec(
        (
            any::<prop::sample::Index>(),
            0u8..6,
            match proptest::string::string_regex(&format!("[{alphabet}]{{0,4}}")) {
                Ok(s) => s.boxed(),
                // A bad alphabet is the test's own mistake: insert nothing.
                Err(_) => Just(String::new()).boxed(),
            },
        ),
        1..4,
    )
}

/// Applies mutations: delete a character, insert text, truncate, duplicate a
/// line, delete a line, replace a number-ish token with `NaN`.
pub fn mutate(text: &str, muts: &[Mutation]) -> String {
    let mut t = text.to_owned();
    for (idx, kind, ins) in muts {
        if t.is_empty() {
            break;
        }
        let mut at = idx.index(t.len());
        while !t.is_char_boundary(at) {
            at -= 1;
        }
        match kind {
            0 => {
                let end = t[at..].chars().next().map_or(at, |c| at + c.len_utf8());
                t.replace_range(at..end, "");
            }
            1 => t.insert_str(at, ins),
            2 => t.truncate(at),
            3 | 4 => {
                let lines: Vec<&str> = t.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = idx.index(lines.len());
                let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                if *kind == 3 {
                    v.insert(k, lines[k].to_owned());
                } else {
                    v.remove(k);
                }
                t = v.join("\n");
            }
            _ => {
                let start = t[..at].rfind([' ', ',', '"', '>']).map_or(0, |i| i + 1);
                let end = t[at..]
                    .find([' ', ',', '\n', '"', '<'])
                    .map_or(t.len(), |i| at + i);
                if start <= end {
                    t.replace_range(start..end, "NaN");
                }
            }
        }
    }
    t
}

/// Whether `message` starts with `origin:LINE` for a line within `text`
/// (1 to the number of lines + 1; 0 stands for the file as a whole).
pub fn error_names_position(message: &str, origin: &str, text: &str) -> bool {
    let Some(rest) = message.strip_prefix(origin) else {
        return false;
    };
    let Some(rest) = rest.strip_prefix(':') else {
        return false;
    };
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    match digits.parse::<usize>() {
        Ok(line) => line <= text.lines().count() + 1,
        Err(_) => false,
    }
}
