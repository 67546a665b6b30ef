//! Properties of the line drawings against independent `f64` geometry and oracles.

mod chain;
mod classify;
mod raster;
mod visibility;
