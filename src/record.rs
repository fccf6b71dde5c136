//! The step budget and the learning-curve recorder.
