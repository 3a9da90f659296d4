//! Fuzz targets (placeholder; see the tests).
#![forbid(unsafe_code)]
