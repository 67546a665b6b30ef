//! CPU reference of the compute z-buffer (DESIGN §3), one module per GPU stage, mirroring
//! `shaders/zbuffer/*.comp` (STYLE: a CPU twin for every GPU kernel).

pub mod vertex;
