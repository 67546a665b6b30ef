//! The compute z-buffer's GPU stages (DESIGN §3). Each mirrors a module of
//! `imsynth_kernel::raster`.

pub mod vertex;
