//! The one integration-test binary (each `tests/*.rs` file would link Bevy again).

mod cli;
mod common;
mod core_background;
mod core_contour;
mod core_depth;
mod core_drag;
mod core_drawings;
mod core_fit;
mod core_inpaint;
mod core_landmarks;
mod core_parts;
mod core_properties;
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
mod motion_bvh;
mod motion_play;
mod motion_retarget;
mod plugin_fit;
mod render_compose;
mod render_mannequin;
mod render_playback;
mod render_texture;
