//! The one integration-test binary (each `tests/*.rs` file would link Bevy again).

mod common;
mod default_assets;
mod render_mannequin;
