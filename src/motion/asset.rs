//! BVH files as Bevy assets: `asset_server.load("motions/walk.bvh")` gives a
//! `Handle<Motion>`. The loader's settings are the [`MotionOptions`] (units, up axis).

use super::bvh::{Motion, MotionError, MotionOptions};
use bevy::asset::{AssetLoader, LoadContext, io::Reader};
use bevy::prelude::*;
use thiserror::Error;

/// Reads `.bvh` files into [`Motion`] assets.
#[derive(Default, TypePath)]
pub struct MotionLoader;

/// Why a BVH asset could not be loaded.
#[derive(Debug, Error)]
pub enum MotionLoadError {
    #[error("could not read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Motion(#[from] MotionError),
}

impl AssetLoader for MotionLoader {
    type Asset = Motion;
    type Settings = MotionOptions;
    type Error = MotionLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &MotionOptions,
        load_context: &mut LoadContext<'_>,
    ) -> Result<Motion, MotionLoadError> {
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).await?;
        let motion = Motion::parse(&bytes, settings)?;
        for warning in &motion.warnings {
            warn!("{}: {warning}", load_context.path());
        }
        Ok(motion)
    }

    fn extensions(&self) -> &[&str] {
        &["bvh"]
    }
}

/// Registers the [`Motion`] asset and its loader.
#[derive(Default)]
pub struct MotionAssetPlugin;

impl Plugin for MotionAssetPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<Motion>()
            .init_asset_loader::<MotionLoader>();
    }
}
