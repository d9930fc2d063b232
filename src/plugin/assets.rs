//! The fitting inputs as Bevy assets: a template ([`CharacterTemplate`], read from glTF by
//! [`crate::core::template`]), correspondences in RON ([`CorrespondenceSet`]) and
//! AnimatedDrawings joints ([`AnnotatedJoints`], from `char_cfg.yaml`).
//!
//! Their loaders claim no file extension, so they never take a file from Bevy's own loaders
//! (a `.glb` still loads as a glTF scene): they are chosen by the asset type asked for,
//! `asset_server.load::<CharacterTemplate>("templates/mannequin.glb")`.

use crate::core::{
    Correspondence,
    annotation::{Annotation, AnnotationError, BodyPoints},
    correspondence_file::{CorrespondenceFileError, parse_correspondences},
    template::{TemplateError, TemplateModel, TemplateOptions, template_from_slice},
};
use bevy::asset::{AssetLoader, LoadContext, io::Reader};
use bevy::prelude::*;
use std::marker::PhantomData;
use thiserror::Error;

/// A template character or rigid object, ready to fit.
#[derive(Asset, TypePath, Clone, Debug)]
pub struct CharacterTemplate(pub TemplateModel);

/// Correspondences kept in a file (see [`crate::core::correspondence_file`]).
#[derive(Asset, TypePath, Clone, Debug)]
pub struct CorrespondenceSet(pub Vec<Correspondence>);

/// A picture's hand-placed joints, as AnimatedDrawings writes them.
#[derive(Asset, TypePath, Clone, Debug)]
pub struct AnnotatedJoints(pub BodyPoints);

/// Why an input asset could not be loaded.
#[derive(Debug, Error)]
pub enum InputAssetError {
    #[error("could not read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Template(#[from] TemplateError),
    #[error(transparent)]
    Correspondences(#[from] CorrespondenceFileError),
    #[error(transparent)]
    Joints(#[from] AnnotationError),
    #[error("the file is not UTF-8 text")]
    NotText,
}

async fn read_all(reader: &mut dyn Reader) -> Result<Vec<u8>, InputAssetError> {
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes).await?;
    Ok(bytes)
}

/// Reads `.glb` files (and self-contained `.gltf`) into [`CharacterTemplate`]s.
#[derive(Default, TypePath)]
pub struct TemplateLoader;

impl AssetLoader for TemplateLoader {
    type Asset = CharacterTemplate;
    type Settings = TemplateOptions;
    type Error = InputAssetError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &TemplateOptions,
        load_context: &mut LoadContext<'_>,
    ) -> Result<CharacterTemplate, InputAssetError> {
        let bytes = read_all(reader).await?;
        let name = load_context.path().to_string();
        Ok(CharacterTemplate(template_from_slice(
            &name, &bytes, settings,
        )?))
    }
}

/// An input asset kept as text.
pub trait TextAsset: Asset + Sized {
    /// The asset in `text`; `name` is how errors refer to the file.
    fn parse(text: &str, name: &str) -> Result<Self, InputAssetError>;
}

impl TextAsset for CorrespondenceSet {
    fn parse(text: &str, name: &str) -> Result<Self, InputAssetError> {
        Ok(CorrespondenceSet(parse_correspondences(text, name)?))
    }
}

impl TextAsset for AnnotatedJoints {
    fn parse(text: &str, _: &str) -> Result<Self, InputAssetError> {
        Ok(AnnotatedJoints(Annotation::parse(text)?.body_points()?))
    }
}

/// Reads UTF-8 files into [`TextAsset`]s.
#[derive(TypePath)]
pub struct TextLoader<A: TextAsset>(PhantomData<fn() -> A>);

impl<A: TextAsset> Default for TextLoader<A> {
    fn default() -> Self {
        TextLoader(PhantomData)
    }
}

impl<A: TextAsset> AssetLoader for TextLoader<A> {
    type Asset = A;
    type Settings = ();
    type Error = InputAssetError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<A, InputAssetError> {
        let text =
            String::from_utf8(read_all(reader).await?).map_err(|_| InputAssetError::NotText)?;
        A::parse(&text, &load_context.path().to_string())
    }
}

/// Registers the input assets and their loaders.
#[derive(Default)]
pub struct InputAssetPlugin;

impl Plugin for InputAssetPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<CharacterTemplate>()
            .init_asset::<CorrespondenceSet>()
            .init_asset::<AnnotatedJoints>()
            .init_asset_loader::<TemplateLoader>()
            .init_asset_loader::<TextLoader<CorrespondenceSet>>()
            .init_asset_loader::<TextLoader<AnnotatedJoints>>();
    }
}
