//! Turning-point segmentation (being written).
