//! A Bevy app without a window whose cameras render into an image that is read back on the
//! CPU, after Bevy's `externally_driven_headless_renderer` example: the update loop is pumped
//! by hand, and each frame waits for the GPU.

use super::adapter::gpu_adapter;
use crate::core::atomic_file::{Existing, write_atomically};
use crate::draw::CharacterMaterialPlugin;
use crate::export::model::png_bytes;
use bevy::{
    app::SubApps,
    asset::RenderAssetUsages,
    camera::RenderTarget,
    prelude::*,
    render::{
        RenderPlugin,
        render_resource::{Extent3d, PollType, TextureDimension, TextureFormat, TextureUsages},
        renderer::RenderDevice,
        view::screenshot::{Screenshot, ScreenshotCaptured},
    },
    window::ExitCondition,
    winit::WinitPlugin,
};
use image::RgbaImage;
use std::sync::{
    Arc, Mutex,
    atomic::{AtomicBool, Ordering},
};
use thiserror::Error;

/// What the headless app is made with.
#[derive(Clone, Debug)]
pub struct HeadlessSettings {
    /// Size of the rendered pictures, in pixels.
    pub width: u32,
    pub height: u32,
    /// The asset folder, as `AssetPlugin::file_path` takes it.
    pub asset_folder: String,
}

/// The image that the scene's cameras render into. Put `RenderTarget::from(target.0.clone())`
/// on each camera that should draw into the captured picture.
#[derive(Resource, Clone, Debug)]
pub struct HeadlessTarget(pub Handle<Image>);

impl HeadlessTarget {
    pub fn render_target(&self) -> RenderTarget {
        RenderTarget::from(self.0.clone())
    }
}

/// Why nothing could be rendered.
#[derive(Debug, Error)]
pub enum HeadlessError {
    #[error(
        "no GPU adapter was found: install a Vulkan driver (on Debian, `apt-get install mesa-vulkan-drivers` gives lavapipe, which renders on the CPU) and set WGPU_BACKEND=vulkan"
    )]
    NoAdapter,
    #[error("the frame was not captured within {frames} updates")]
    NotCaptured { frames: u32 },
    #[error("the captured frame could not be read as RGBA: {0}")]
    Readback(String),
    #[error("could not write {path}: {source}")]
    Write {
        path: String,
        source: image::ImageError,
    },
}

/// A Bevy app that renders without a window. Build the scene in `configure`, then
/// [`HeadlessRenderer::update`] until it is ready and [`HeadlessRenderer::capture`] a frame.
pub struct HeadlessRenderer {
    sub_apps: SubApps,
    target: Handle<Image>,
}

/// Bevy's log plugin may set the global logger once per process; later apps go without it.
static LOGGER_TAKEN: AtomicBool = AtomicBool::new(false);

impl HeadlessRenderer {
    /// Builds the app with Bevy's default plugins but no window and the character's material
    /// ([`CharacterMaterialPlugin`]), adds the render target as
    /// [`HeadlessTarget`], and lets `configure` add the scene's systems and plugins.
    pub fn new(
        settings: &HeadlessSettings,
        configure: impl FnOnce(&mut App),
    ) -> Result<Self, HeadlessError> {
        if gpu_adapter().is_none() {
            return Err(HeadlessError::NoAdapter);
        }
        let mut plugins = DefaultPlugins
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..default()
            })
            .set(RenderPlugin {
                // Every pipeline is ready in the frame that first needs it.
                synchronous_pipeline_compilation: true,
                ..default()
            })
            .set(AssetPlugin {
                file_path: settings.asset_folder.clone(),
                ..default()
            })
            .disable::<WinitPlugin>();
        if LOGGER_TAKEN.swap(true, Ordering::SeqCst) {
            plugins = plugins.disable::<bevy::log::LogPlugin>();
        }
        let mut app = App::new();
        app.add_plugins((plugins, CharacterMaterialPlugin));

        let mut target = Image::new_uninit(
            Extent3d {
                width: settings.width,
                height: settings.height,
                depth_or_array_layers: 1,
            },
            TextureDimension::D2,
            TextureFormat::Rgba8UnormSrgb,
            RenderAssetUsages::RENDER_WORLD,
        );
        target.texture_descriptor.usage |=
            TextureUsages::RENDER_ATTACHMENT | TextureUsages::COPY_SRC;
        let target = app.world_mut().resource_mut::<Assets<Image>>().add(target);
        app.insert_resource(HeadlessTarget(target.clone()));
        configure(&mut app);

        // The runner is never called: finish the app here and drive its sub-apps by hand.
        app.finish();
        app.cleanup();
        Ok(HeadlessRenderer {
            sub_apps: std::mem::take(app.sub_apps_mut()),
            target,
        })
    }

    /// The main world, to spawn into or inspect.
    pub fn world_mut(&mut self) -> &mut World {
        self.sub_apps.main.world_mut()
    }

    /// Runs one update of every sub-app and waits for the GPU to finish the frame.
    pub fn update(&mut self) {
        self.sub_apps.update();
        // A poll error means the device is lost; the next capture then reports no frame.
        let _ = self
            .sub_apps
            .main
            .world()
            .resource::<RenderDevice>()
            .wgpu_device()
            .poll(PollType::Wait {
                submission_index: None,
                timeout: None,
            });
    }

    /// Updates until `ready` holds (checked after each update), at most `max_frames` times;
    /// returns whether it held.
    pub fn update_until(
        &mut self,
        max_frames: u32,
        mut ready: impl FnMut(&mut World) -> bool,
    ) -> bool {
        for _ in 0..max_frames {
            self.update();
            if ready(self.world_mut()) {
                return true;
            }
        }
        false
    }

    /// Renders one more frame and reads it back.
    pub fn capture(&mut self) -> Result<RgbaImage, HeadlessError> {
        let captured: Arc<Mutex<Option<Image>>> = Arc::default();
        let slot = captured.clone();
        let target = self.target.clone();
        self.world_mut().spawn(Screenshot::image(target)).observe(
            move |event: On<ScreenshotCaptured>| {
                *slot.lock().expect("screenshot slot") = Some(event.image.clone());
            },
        );
        // The copy to the CPU lands a frame or two after the frame is drawn; on a busy
        // machine (lavapipe shares the CPU with everything else) it can take more, so the
        // wait is ten frames or ten seconds, whichever is longer.
        const MAX_FRAMES: u32 = 10;
        let start = std::time::Instant::now();
        let mut frames = 0;
        while frames < MAX_FRAMES || start.elapsed() < std::time::Duration::from_secs(10) {
            frames += 1;
            self.update();
            if let Some(image) = captured.lock().expect("screenshot slot").take() {
                let picture = image
                    .try_into_dynamic()
                    .map_err(|e| HeadlessError::Readback(e.to_string()))?;
                return Ok(picture.to_rgba8());
            }
        }
        Err(HeadlessError::NotCaptured { frames })
    }

    /// Captures a frame and writes it as a PNG at `path` (whole or not at all, replacing
    /// what is there), creating its folder.
    pub fn capture_png(&mut self, path: &std::path::Path) -> Result<RgbaImage, HeadlessError> {
        let picture = self.capture()?;
        if let Some(parent) = path.parent() {
            let _ = std::fs::create_dir_all(parent);
        }
        png_bytes(&picture)
            .and_then(|png| {
                write_atomically(path, &png, Existing::Replace).map_err(image::ImageError::IoError)
            })
            .map_err(|source| HeadlessError::Write {
                path: path.display().to_string(),
                source,
            })?;
        Ok(picture)
    }
}
