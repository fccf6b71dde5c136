//! Grid presets, the parallel runner and resume.
