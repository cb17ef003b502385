//! Benches: reading, writing, cleaning and grounding a two-person sequence,
//! as frames per second of throughput.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::datasets::sbu;
use sag_skeleton::format;
use sag_skeleton::grounding::{GroundingConfig, ground};
use sag_skeleton::{Meta, Sequence};

fn fixtures() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// A 300-frame, 25-joint two-person sequence: the committed synthetic Wave
/// Hands sample, cut or repeated to 300 frames.
fn sequence300() -> Sequence {
    let base = format::read_file(&fixtures().join("synth/wave-hands-s4-000.sagseq")).unwrap();
    let mut s = Sequence {
        meta: base.meta.clone(),
        fps: base.fps,
        object: None,
        labels: None,
        ..Sequence::default()
    };
    for f in 0..300 {
        let k = f % base.len();
        s.timestamps.push(f as f64 / base.fps);
        s.agent1.push(base.agent1[k]);
        s.agent2.push(base.agent2[k]);
    }
    s
}

fn bench(c: &mut Criterion) {
    let seq = sequence300();
    let text = format::to_string(&seq).unwrap();
    let mut cleaned = seq.clone();
    clean(&mut cleaned, &CleanConfig::default()).unwrap();
    let gcfg = GroundingConfig::default();

    let mut g = c.benchmark_group("sequence_300_frames");
    g.throughput(Throughput::Elements(300));
    g.bench_function("read_sagseq", |b| {
        b.iter(|| format::from_str(black_box(&text), Path::new("bench")).unwrap())
    });
    g.bench_function("write_sagseq", |b| {
        b.iter(|| format::to_string(black_box(&seq)).unwrap())
    });
    g.bench_function("clean", |b| {
        b.iter(|| {
            let mut s = seq.clone();
            clean(&mut s, &CleanConfig::default()).unwrap();
            s
        })
    });
    g.bench_function("ground", |b| {
        b.iter(|| ground(black_box(&cleaned), &gcfg).unwrap())
    });
    g.finish();

    let sbu_path = fixtures().join("sbu/s01s02/07/003/skeleton_pos.txt");
    let sbu_text = std::fs::read_to_string(&sbu_path).unwrap();
    let frames = sbu_text.lines().filter(|l| !l.trim().is_empty()).count() as u64;
    let mut g = c.benchmark_group("sbu");
    g.throughput(Throughput::Elements(frames));
    g.bench_function("read_skeleton_pos", |b| {
        b.iter(|| sbu::from_str(black_box(&sbu_text), &sbu_path, Meta::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
