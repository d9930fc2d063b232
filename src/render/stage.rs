//! A lit stage to look at characters on: a ground plane, a sun that casts shadows, soft
//! ambient light, a sky colour and a camera. Tests predict where the character and its shadow
//! fall from the same numbers that place them.

use bevy::{camera::RenderTarget, light::CascadeShadowConfigBuilder, prelude::*};

/// Where the camera and the sun are, and how the ground looks.
#[derive(Clone, Debug)]
pub struct Stage {
    /// Camera position and the point it looks at (metres).
    pub camera_position: Vec3,
    pub camera_target: Vec3,
    /// Vertical field of view (radians).
    pub camera_fov: f32,
    /// The direction sunlight travels (need not be normalised).
    pub sun_direction: Vec3,
    pub sun_illuminance: f32,
    /// Brightness of the ambient light (cd/m²), which keeps shadows from going black.
    pub ambient_brightness: f32,
    /// Half the side of the square ground plane at y = 0.
    pub ground_half_size: f32,
    pub ground_colour: Color,
    pub sky_colour: Color,
}

impl Default for Stage {
    fn default() -> Self {
        Stage {
            camera_position: Vec3::new(1.1, 1.45, 3.9),
            camera_target: Vec3::new(0.15, 0.8, 0.0),
            camera_fov: std::f32::consts::FRAC_PI_4,
            sun_direction: Vec3::new(0.85, -1.0, -0.55),
            sun_illuminance: 9_000.0,
            ambient_brightness: 1_400.0,
            ground_half_size: 15.0,
            ground_colour: Color::srgb(0.52, 0.58, 0.62),
            sky_colour: Color::srgb(0.62, 0.74, 0.88),
        }
    }
}

impl Stage {
    /// The camera's transform.
    pub fn camera_transform(&self) -> Transform {
        Transform::from_translation(self.camera_position).looking_at(self.camera_target, Vec3::Y)
    }

    /// The camera's projection.
    pub fn projection(&self) -> PerspectiveProjection {
        PerspectiveProjection {
            fov: self.camera_fov,
            ..default()
        }
    }

    /// Spawns the ground, the lights and a camera drawing into `target` (or the window).
    pub fn spawn(
        &self,
        commands: &mut Commands,
        meshes: &mut Assets<Mesh>,
        materials: &mut Assets<StandardMaterial>,
        target: Option<RenderTarget>,
    ) {
        let mut camera = commands.spawn((
            Camera3d::default(),
            Camera {
                clear_color: ClearColorConfig::Custom(self.sky_colour),
                ..default()
            },
            Projection::Perspective(self.projection()),
            self.camera_transform(),
        ));
        if let Some(target) = target {
            camera.insert(target);
        }
        commands.insert_resource(GlobalAmbientLight {
            brightness: self.ambient_brightness,
            ..default()
        });
        commands.spawn(sunlight(self.sun_direction, self.sun_illuminance, 12.0));
        commands.spawn((
            Mesh3d(meshes.add(Plane3d::new(Vec3::Y, Vec2::splat(self.ground_half_size)))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: self.ground_colour,
                perceptual_roughness: 0.9,
                ..default()
            })),
        ));
    }
}

/// A sun whose light travels along `direction` (need not be normalised), casting shadows up
/// to `shadow_distance` metres from the camera in one cascade.
pub fn sunlight(direction: Vec3, illuminance: f32, shadow_distance: f32) -> impl Bundle {
    (
        DirectionalLight {
            illuminance,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::default().looking_to(direction, Vec3::Y),
        CascadeShadowConfigBuilder {
            num_cascades: 1,
            maximum_distance: shadow_distance,
            ..default()
        }
        .build(),
    )
}
