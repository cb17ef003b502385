//! Segmentation of channels from anywhere (NaN, infinities, mismatched
//! lengths, empty, any configuration): a typed error or a partition, never
//! a panic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use sag_segment::{SegmentConfig, entropy_profile, intervals, turning_points};

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -100.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(sag_testkit::config(512, 20170606))]

    #[test]
    fn arbitrary_channels_and_settings_are_segmented_or_refused(
        channels in proptest::collection::vec(proptest::collection::vec(any_f64(), 0..60), 0..5),
        windows in proptest::collection::vec(0usize..40, 0..5),
        threshold in any_f64(),
        noise_bins in any_f64(),
        min_interval in 0usize..50,
        nms_radius in 0usize..50,
    ) {
        let mut cfg = SegmentConfig::default();
        cfg.windows = windows;
        cfg.threshold = threshold;
        cfg.noise_bins = noise_bins;
        cfg.min_interval = min_interval;
        cfg.nms_radius = nms_radius;
        let refs: Vec<&[f64]> = channels.iter().map(Vec::as_slice).collect();
        let same_len = channels.windows(2).all(|w| w[0].len() == w[1].len());
        if let Ok(iv) = intervals(&refs, &cfg) {
            prop_assert!(same_len);
            let len = channels.first().map_or(0, Vec::len);
            if len > 0 {
                prop_assert_eq!(iv.first().map(|r| r.start), Some(0));
                prop_assert_eq!(iv.last().map(|r| r.end), Some(len));
                prop_assert!(iv.windows(2).all(|w| w[0].end == w[1].start));
            }
        }
        if let Ok(tp) = turning_points(&refs, &cfg) {
            let len = channels.first().map_or(0, Vec::len);
            prop_assert!(tp.iter().all(|&t| t < len.max(1)));
        }
        if let Ok(p) = entropy_profile(&refs, &cfg) {
            prop_assert!(p.iter().all(|x| !x.is_nan()));
        }
    }
}
