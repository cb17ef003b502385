//! The committed sample in `fixtures/synth` is exactly what the generator
//! makes today: regenerate it and compare the bytes. If a deliberate change
//! of the generator breaks this, bump `GENERATOR_VERSION` and rewrite the
//! sample with `sag synth --sample --out fixtures/synth`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use sag_skeleton::format;
use sag_synth::{SynthConfig, sample};

#[test]
fn committed_sample_regenerates_byte_for_byte() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/synth");
    let seqs = sample(&SynthConfig::default()).unwrap();
    assert_eq!(seqs.len(), 14);
    let mut total = 0;
    for seq in &seqs {
        let path = dir.join(format!("{}.{}", seq.meta.name, format::EXTENSION));
        let committed = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let fresh = format::to_string(seq).unwrap();
        total += committed.len();
        assert!(
            committed == fresh.as_bytes(),
            "{} differs from the generator's output",
            path.display()
        );
        // And it reads back to the same sequence.
        assert_eq!(&format::read_file(&path).unwrap(), seq);
    }
    assert!(
        total < 4 << 20,
        "the sample should stay a few MB, is {total} bytes"
    );
}
