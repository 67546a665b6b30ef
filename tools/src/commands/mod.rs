//! One module per `imsynth` subcommand.

pub mod deform;
pub mod devices;
pub mod diff;
pub mod dmc;
pub mod image;
pub mod mesh;
pub mod profile;
pub mod reference;
pub mod render;
pub mod view;
