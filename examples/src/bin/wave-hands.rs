//! wave-hands: learns the grammar of this interaction from the training split of
//! the synthetic corpus (3/4 of scenario 1; scenario 2 for Wave Hands), runs
//! Alg. 1 against a held-out test recording in the simulated Baxter behind
//! the safety decorators, prints the outcome and writes the recording, the
//! summary, a still and a GIF.
//!
//! ```text
//! cargo run --release -p sag-examples --bin wave-hands -- [--test K] [--out DIR] [--seed N]
//! ```
#![allow(clippy::print_stdout, clippy::print_stderr)]

sag_examples::interaction_main!(sag_synth::Category::WaveHands);
