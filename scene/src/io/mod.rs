//! Files in and out (DESIGN §7): OBJ meshes, the EXR framebuffer with its channels and header
//! attributes, PNG previews and textures, all written atomically and all read through
//! [`input::read_input`] (regular files of bounded size).

pub mod atomic_write;
pub mod exr;
pub mod histogram_plot;
pub mod image_file;
pub mod input;
pub mod obj;
pub mod obj_deform;
pub mod plot;
pub mod png;
