//! The one integration-test binary (each `tests/*.rs` file would link Bevy again).

/// Counts what the fuzzed readers allocate and stops one that asks for too much
/// ([`reader_fuzz`]); on every other thread it is the system's allocator, unchanged.
#[global_allocator]
static ALLOCATOR: bevy_picture_character::fuzz::BoundedAllocator =
    bevy_picture_character::fuzz::BoundedAllocator;

mod cli;
mod common;
mod core_background;
mod core_companions;
mod core_contour;
mod core_depth;
mod core_drag;
mod core_drawings;
mod core_fit;
mod core_inpaint;
mod core_landmarks;
mod core_parts;
mod core_properties;
mod core_room;
mod core_silhouette;
mod core_stick_figure;
mod core_template;
mod core_texture;
mod default_assets;
#[cfg(feature = "editor")]
mod editor;
#[cfg(feature = "editor")]
mod editor_files;
#[cfg(feature = "editor")]
mod editor_parts;
#[cfg(feature = "editor")]
mod editor_window;
mod export_character;
mod input_limits;
mod motion_bvh;
mod motion_live;
mod motion_play;
mod motion_retarget;
mod motion_stream;
mod motion_vmc;
mod plugin_faults;
mod plugin_fit;
mod reader_fuzz;
mod render_compose;
mod render_mannequin;
mod render_playback;
mod render_texture;
