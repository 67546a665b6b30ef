//! imsynth-kernel: the pure math of the imsynth image-synthesis pipeline.

pub mod raster;
