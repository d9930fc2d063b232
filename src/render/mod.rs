//! Rendering Bevy scenes to pictures without a window or a display.
//!
//! [`HeadlessRenderer`] runs a Bevy app whose cameras draw into an image, pumps its update
//! loop by hand and reads the frames back as RGBA pictures. [`gpu_adapter`] says beforehand
//! whether a GPU (or Mesa's lavapipe, a Vulkan device on the CPU) is there at all.

mod adapter;
mod headless;
mod stage;

pub use adapter::{GpuAdapter, gpu_adapter};
pub use headless::{HeadlessError, HeadlessRenderer, HeadlessSettings, HeadlessTarget};
pub use stage::{Stage, sunlight};
