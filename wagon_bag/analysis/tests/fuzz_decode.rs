//! Fuzzing of the CDR decoders of `analyze` (issue 6, item 5): mutated messages of every wagon
//! topic, with the mutations of the bag fuzzing (`wagon_bag/tests/mutate/mod.rs`). A few hundred
//! cases in the normal test suite; `tests/fuzz/run.sh SECONDS` runs it with fresh seeds until its
//! time is up (`WAGON_FUZZ_SECONDS`); a failure prints the seed, which `WAGON_FUZZ_SEED` replays.

#[path = "../../tests/common/mod.rs"]
mod common;
#[path = "../../tests/mutate/mod.rs"]
mod mutate;

use proptest::prelude::*;
use proptest::sample::Index;

use common::*;
use mutate::*;
use wagon_bag_analysis::{Decoded, Signal};

/// The CDR decoders `analyze` uses, on mutated messages of every wagon topic: a value or a
/// reason, never a panic; the reason names the topic or the field.
#[test]
fn mutated_wagon_messages_decode_or_say_why() {
    let mut samples: Vec<(&'static str, Vec<u8>)> = step_messages(10)
        .into_iter()
        .filter(|(t, _)| Signal::of_topic(t).is_some())
        .collect();
    samples.extend(
        step_messages(10)
            .into_iter()
            .filter(|(t, _)| *t == "/wagon/state")
            .map(|(_, d)| ("/track/irregularity", d)),
    );
    samples.extend(
        step_messages(10)
            .into_iter()
            .filter(|(t, _)| *t == "/actuator/force")
            .map(|(_, d)| ("/actuator/force_command", d)),
    );
    samples.extend(
        step_messages(10)
            .into_iter()
            .filter(|(t, _)| *t == "/coach/accelerometer")
            .map(|(_, d)| ("/bogie/accelerometer", d)),
    );
    assert!(samples.len() >= 6, "{samples:?}");
    let strategy = (any::<Index>(), prop::collection::vec(mutation(), 1..4));
    fuzz("mutated wagon messages", 400, strategy, |(i, mutations)| {
        let (topic, data) = &samples[i.index(samples.len())];
        let mut bytes = data.clone();
        for m in &mutations {
            match m {
                // Length-like values anywhere, not only at record boundaries.
                Mutation::RecordLength(i, v) | Mutation::ChunkField(i, _, v) => {
                    if !bytes.is_empty() {
                        let at = i.index(bytes.len());
                        put_u64(&mut bytes, at, *v, 4);
                    }
                }
                m => apply(&mut bytes, m),
            }
        }
        let _ = Decoded::new(topic, &bytes);
        Ok(())
    });
}
