//! The live viewer's domain (`imsynth view`, docs/viewer.md): the channel shown and its false
//! colours, the actions that keys, mouse and scripts apply, and the view state they change.
//! The window and the swapchain are the CLI's and `imsynth_vk::present`'s.

pub mod channel;
pub mod script;
pub mod state;
