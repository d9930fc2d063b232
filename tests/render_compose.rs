//! The composed room scene rendered by Bevy through the plugin: seen through the matching
//! camera the character and the books are drawn where the picture shows them and the
//! backdrop around them is the picture; seen from above, the character's shadow darkens the
//! books and the floor where the sunlight predicts, and its feet are on the books' top.

use crate::common::{RENDER_LOCK, asset_dir, gpu_or_skip, height_under, luminance, output_dir};
use bevy::{
    core_pipeline::tonemapping::Tonemapping, light::NotShadowCaster, prelude::*,
    render::view::Msaa, time::TimeUpdateStrategy, world_serialization::WorldAssetRoot,
};
use bevy_picture_character::{
    core::{inpaint::Hole, mask::CoverageMask, raster::triangle_coverage, texture::masked_psnr},
    defaults::paths,
    draw::{PictureSurfaceMaterial, picture_surface},
    prelude::*,
    render::{HeadlessRenderer, HeadlessSettings, HeadlessTarget, sunlight},
};
use image::RgbaImage;
use std::time::Duration;

/// The direction sunlight travels: from the upper left, a little from the front.
const SUN: Vec3 = Vec3::new(0.6, -1.0, -0.3);

#[derive(Component)]
struct SceneCamera;

/// The picture in `folder` (under the asset folder) and its `project` (an asset path) fitted
/// by the plugin in a headless renderer, with the sunlight and the scene camera: time
/// stands still, so the motions hold their first poses, the same in every frame.
fn fitted_scene(
    folder: &str,
    project: &'static str,
) -> (RgbaImage, HeadlessRenderer, FittedPictureCharacter) {
    let picture = image::open(asset_dir().join(folder).join("picture.png"))
        .unwrap()
        .to_rgba8();
    let settings = HeadlessSettings {
        width: picture.width(),
        height: picture.height(),
        asset_folder: asset_dir().display().to_string(),
    };
    let setup =
        move |mut commands: Commands, assets: Res<AssetServer>, target: Res<HeadlessTarget>| {
            commands.spawn(PictureCharacterProject(assets.load(project)));
            light_and_camera(&mut commands, &target);
        };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_plugins(PictureCharacterPlugins)
            .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::ZERO))
            .add_systems(Startup, setup);
    })
    .expect("start the headless renderer");
    assert!(renderer.update_until(3_000, |world| {
        world
            .query::<&FitStatus>()
            .iter(world)
            .any(FitStatus::is_settled)
    }));
    let scene = {
        let world = renderer.world_mut();
        let status = world.query::<&FitStatus>().single(world).unwrap().clone();
        assert!(matches!(status, FitStatus::Fitted), "{status:?}");
        world
            .query::<&FittedPictureCharacter>()
            .single(world)
            .unwrap()
            .clone()
    };
    (picture, renderer, scene)
}

/// The sunlight, the ambient light and the scene camera (no tone mapping, so that the room
/// shows the picture's own colours).
fn light_and_camera(commands: &mut Commands, target: &HeadlessTarget) {
    commands.spawn(sunlight(SUN, 5_000.0, 30.0));
    commands.insert_resource(GlobalAmbientLight {
        brightness: 700.0,
        ..default()
    });
    commands.spawn((
        SceneCamera,
        Camera3d::default(),
        Tonemapping::None,
        Msaa::Off,
        target.render_target(),
    ));
}

fn place_camera(renderer: &mut HeadlessRenderer, (projection, transform): (Projection, Transform)) {
    let world = renderer.world_mut();
    let camera = world
        .query_filtered::<Entity, With<SceneCamera>>()
        .single(world)
        .unwrap();
    world.entity_mut(camera).insert((projection, transform));
}

/// The scene camera, and where it was in the last rendered frame.
fn scene_camera(renderer: &mut HeadlessRenderer) -> (Camera, GlobalTransform) {
    let world = renderer.world_mut();
    let (camera, at) = world
        .query_filtered::<(&Camera, &GlobalTransform), With<SceneCamera>>()
        .single(world)
        .unwrap();
    (camera.clone(), *at)
}

/// A world point's pixel in the last rendered frame.
fn pixel_of(renderer: &mut HeadlessRenderer, point: Vec3) -> Option<Vec2> {
    let (camera, at) = scene_camera(renderer);
    camera.world_to_viewport(&at, point).ok()
}

/// The first point where the ray from `from` along `direction` meets a triangle of `mesh`.
fn hit(mesh: &Mesh, from: Vec3, direction: Vec3) -> Option<Vec3> {
    let Some(bevy::mesh::VertexAttributeValues::Float32x3(positions)) =
        mesh.attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        return None;
    };
    let indices: Vec<usize> = mesh.indices()?.iter().collect();
    let ray = Ray3d::new(from, Dir3::new(direction).ok()?);
    indices
        .chunks(3)
        .filter_map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i]));
            // Möller–Trumbore.
            let (e1, e2) = (b - a, c - a);
            let p = ray.direction.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-9 {
                return None;
            }
            let s = ray.origin - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = ray.direction.dot(q) / det;
            let t = e2.dot(q) / det;
            (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-4).then_some(t)
        })
        .reduce(f32::min)
        .map(|t| ray.get_point(t))
}

/// The character's vertices as its skin poses them now (the rendered pose), from its joints'
/// global transforms and the fitted rest pose.
fn posed_positions(renderer: &mut HeadlessRenderer, scene: &FittedPictureCharacter) -> Vec<Vec3> {
    let world = renderer.world_mut();
    let model = &scene.fit.model;
    let skeleton = model.skeleton.as_ref().unwrap();
    let skin = model.skin.as_ref().unwrap();
    let bones: Vec<Mat4> = scene
        .joints
        .iter()
        .zip(&skeleton.joints)
        .map(|(&e, joint)| {
            world.get::<GlobalTransform>(e).unwrap().to_matrix() * joint.rest.inverse()
        })
        .collect();
    model
        .mesh
        .positions
        .iter()
        .zip(skin.joints.iter().zip(&skin.weights))
        .map(|(&p, (joints, weights))| {
            joints
                .iter()
                .zip(weights)
                .map(|(&j, &w)| w * bones[j as usize].transform_point3(p))
                .sum()
        })
        .collect()
}

/// Frames read through the matching camera, at most, for the character and props to be
/// drawn.
const MATCHING_TRIES: usize = 30;

/// The least share of a region's pixels that must differ from the backdrop's for the thing
/// in it to count as drawn.
const DRAWN: f64 = 0.8;

/// How far apart two pixels' colours must be (the largest of the channels' differences) to
/// count as different.
const DIFFERENT: u8 = 24;

/// The share of a region's pixels in which `frame` differs from `backdrop`.
fn drawn_over(frame: &RgbaImage, backdrop: &RgbaImage, region: &CoverageMask) -> f64 {
    let (mut inside, mut different) = (0usize, 0usize);
    for (x, y, pixel) in frame.enumerate_pixels() {
        if region.get(x as i64, y as i64) < 1.0 {
            continue;
        }
        inside += 1;
        let under = backdrop.get_pixel(x, y);
        if (0..3).any(|c| pixel.0[c].abs_diff(under.0[c]) > DIFFERENT) {
            different += 1;
        }
    }
    different as f64 / inside.max(1) as f64
}

/// The pixels `margin` or more pixels inside a mask: its anti-aliased edge left out.
fn interior(mask: &CoverageMask, margin: i64) -> CoverageMask {
    let inside = |x: i64, y: i64| {
        (-margin..=margin).all(|dy| (-margin..=margin).all(|dx| mask.get(x + dx, y + dy) >= 1.0))
    };
    mask_of(mask.width, mask.height, |x, y| {
        if inside(x, y) { 1.0 } else { 0.0 }
    })
}

/// The mask's columns within a sixth of its width of its middle: the trunk and legs, which
/// the arms' pose (here the walk's first, not the picture's) leaves where they are.
fn trunk(mask: &CoverageMask) -> CoverageMask {
    let columns: Vec<i64> = (0..mask.width as i64)
        .filter(|&x| (0..mask.height as i64).any(|y| mask.get(x, y) > 0.0))
        .collect();
    let (first, last) = (columns[0], columns[columns.len() - 1]);
    let (middle, reach) = ((first + last) / 2, (last - first) / 6);
    mask_of(mask.width, mask.height, |x, y| {
        if (x - middle).abs() <= reach {
            mask.get(x, y)
        } else {
            0.0
        }
    })
}

/// A mask of the given size with `value(x, y)` at each pixel.
fn mask_of(width: u32, height: u32, value: impl Fn(i64, i64) -> f32) -> CoverageMask {
    let values = (0..height as i64)
        .flat_map(|y| (0..width as i64).map(move |x| (x, y)))
        .map(|(x, y)| value(x, y))
        .collect();
    CoverageMask::from_values(width, height, values)
}

/// The mask `name` of the picture in `folder` (under the asset folder).
fn mask(folder: &str, name: &str) -> CoverageMask {
    let path = asset_dir().join(folder).join(name);
    CoverageMask::from_gray(&image::open(path).unwrap().to_luma8())
}

#[test]
fn the_composed_scene_shows_the_picture_and_the_characters_shadow() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip("the_composed_scene_shows_the_picture_and_the_characters_shadow") {
        return;
    }
    let (picture, mut renderer, scene) = fitted_scene(paths::ROOM_SCENE, paths::ROOM_SCENE_PROJECT);

    // Through the matching camera the character and the books stand where the picture shows
    // them, and the room around them is the picture.
    let body_parts = drawn_by(&mut renderer, scene.body);
    let fitted_parts: Vec<Entity> = body_parts
        .into_iter()
        .chain(scene.props.iter().copied())
        .collect();
    place_camera(&mut renderer, scene.matching_camera());
    let (character, books) = (
        mask(paths::ROOM_SCENE, "character_mask.png"),
        mask(paths::ROOM_SCENE, "books_mask.png"),
    );
    let away = away_from(&[&character, &books]);
    let regions = [
        ("books", interior(&books, 3)),
        ("trunk", trunk(&interior(&character, 3))),
    ];
    let (backdrop, matching) = matching_view(
        &mut renderer,
        &picture,
        &fitted_parts,
        (&away, &regions),
        "compose_matching.png",
    );
    let (width, height) = picture.dimensions();

    // From above, in front and to the right, with and without the character's shadow.
    let (lo, hi) = scene.fit.model.mesh.bounds();
    let focus = ((lo + hi) / 2.0).with_y(lo.y);
    let eye = focus
        + Quat::from_euler(EulerRot::YXZ, 0.5, -0.5, 0.0)
            * Vec3::new(0.0, 0.0, 1.2 * (hi.y - lo.y) * 2.5);
    place_camera(
        &mut renderer,
        (
            Projection::Perspective(default()),
            Transform::from_translation(eye).looking_at(focus, Vec3::Y),
        ),
    );
    let shadowed = renderer
        .capture_png(&output_dir().join("compose_above.png"))
        .unwrap();
    let drawn = drawn_by(&mut renderer, scene.body);
    with::<NotShadowCaster>(&mut renderer, &drawn, true);
    let unshadowed = renderer
        .capture_png(&output_dir().join("compose_above_no_shadow.png"))
        .unwrap();

    // Where the sun predicts the shadow: each vertex's ray toward the sun's travel, to the
    // books or the ground, seen by this camera.
    let books = {
        let world = renderer.world_mut();
        let handle = world.get::<Mesh3d>(scene.props[0]).unwrap().0.clone();
        world
            .resource::<Assets<Mesh>>()
            .get(&handle)
            .unwrap()
            .clone()
    };
    let ground = scene.layout.ground_height;
    let posed = posed_positions(&mut renderer, &scene);
    let mut predicted = vec![false; (width * height) as usize];
    // Shadow maps are filtered and biased: a few pixels of slack.
    let reach = 5i32;
    for &p in posed.iter().step_by(3) {
        let on_ground = p + SUN * ((ground - p.y) / SUN.y);
        let on = hit(&books, p, SUN).unwrap_or(on_ground);
        if let Some(q) = pixel_of(&mut renderer, on) {
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let (x, y) = (q.x as i32 + dx, q.y as i32 + dy);
                    if (0..width as i32).contains(&x) && (0..height as i32).contains(&y) {
                        predicted[(y as u32 * width + x as u32) as usize] = true;
                    }
                }
            }
        }
    }
    // The character shades itself too (the head its shoulder): only what falls on the books
    // and the ground is predicted, so the pixels the character covers are left out.
    let on_screen: Vec<Option<Vec2>> = posed.iter().map(|&p| pixel_of(&mut renderer, p)).collect();
    let drawn_triangles: Vec<[Vec2; 3]> = scene
        .fit
        .model
        .mesh
        .triangles
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|v| on_screen[v as usize]);
            Some([a?, b?, c?])
        })
        .collect();
    let character = triangle_coverage(width, height, &drawn_triangles);
    let (mut darker, mut where_predicted) = (0usize, 0usize);
    for y in 0..height {
        for x in 0..width {
            let (with, without) = (luminance(&shadowed, x, y), luminance(&unshadowed, x, y));
            let on_character = character.get(x as i64, y as i64) > 0.0;
            if with < 0.85 * without && without > 20.0 && !on_character {
                darker += 1;
                if predicted[(y * width + x) as usize] {
                    where_predicted += 1;
                }
            }
        }
    }
    let share = where_predicted as f64 / darker.max(1) as f64;
    eprintln!(
        "from above: {darker} pixels darkened by the character's shadow, {:.1}% where the sun predicts",
        share * 100.0
    );
    assert!(darker > 500, "only {darker} pixels in shadow");
    assert!(
        share > 0.95,
        "{:.1}% of the shadow where predicted",
        share * 100.0
    );

    // The feet on the books: the lowest point and the books' top under it, seen by the
    // camera, a pixel or two apart.
    let lowest = posed
        .iter()
        .copied()
        .reduce(|a, b| if b.y < a.y { b } else { a })
        .unwrap();
    let top = height_under(&books, lowest.x, lowest.z).expect("the books under the feet");
    let (at_feet, at_top) = (
        pixel_of(&mut renderer, lowest).unwrap(),
        pixel_of(&mut renderer, lowest.with_y(top)).unwrap(),
    );
    let gap = (top - lowest.y) * scene.layout.view.scale;
    eprintln!(
        "feet at {at_feet}, the books' top under them at {at_top}: {gap:.1} picture pixels apart"
    );
    assert!(gap.abs() < 5.0 && at_feet.distance(at_top) < 8.0);

    the_room_lies_where_the_picture_shows_it(&mut renderer, &scene, &away);
    drop(renderer);

    let room_alone = room_alone(&matching, &backdrop, &away);
    the_exported_scene_renders_as_the_app_does(
        paths::ROOM_SCENE_PROJECT,
        &picture,
        &matching,
        &room_alone,
    );
}

/// The pixels farther than a few from every one of `masks`.
fn away_from(masks: &[&CoverageMask]) -> CoverageMask {
    let near: Vec<Hole> = masks.iter().map(|m| Hole::around(m, 6)).collect();
    let (width, height) = (masks[0].width, masks[0].height);
    mask_of(width, height, |x, y| {
        let near = near.iter().any(|h| h.contains(x as u32, y as u32));
        if near { 0.0 } else { 1.0 }
    })
}

/// Through the matching camera (placed already), the room alone and the frame with the
/// `models` drawn over it (saved as `name`). Their meshes and textures reach the GPU some
/// frames after the fit, so the room alone is read (the models hidden) until it is the
/// picture `away` from the models, and then the whole frame until most of each of the
/// `regions` is drawn over it; each must be, and `away` from the models the frame is the
/// picture (PSNR above 30 dB).
fn matching_view(
    renderer: &mut HeadlessRenderer,
    picture: &RgbaImage,
    models: &[Entity],
    (away, regions): (&CoverageMask, &[(&str, CoverageMask)]),
    name: &str,
) -> (RgbaImage, RgbaImage) {
    let show = |renderer: &mut HeadlessRenderer, visibility: Visibility| {
        for &part in models {
            renderer.world_mut().entity_mut(part).insert(visibility);
        }
    };
    show(renderer, Visibility::Hidden);
    let mut backdrop = renderer.capture().unwrap();
    for _ in 0..MATCHING_TRIES {
        if masked_psnr(&backdrop, picture, away, |_| true).0 > 25.0 {
            break;
        }
        backdrop = renderer.capture().unwrap();
    }
    show(renderer, Visibility::Inherited);
    let drawn = |frame: &RgbaImage| -> Vec<f64> {
        (regions.iter())
            .map(|(_, r)| drawn_over(frame, &backdrop, r))
            .collect()
    };
    let mut matching = renderer.capture().unwrap();
    for _ in 0..MATCHING_TRIES {
        if drawn(&matching).iter().all(|&share| share > DRAWN) {
            break;
        }
        matching = renderer.capture().unwrap();
    }
    matching.save(output_dir().join(name)).unwrap();
    for ((region, _), share) in regions.iter().zip(drawn(&matching)) {
        eprintln!("{name}: {:.0}% of the {region} drawn", share * 100.0);
        assert!(
            share > DRAWN,
            "{name}: {:.0}% of the {region} drawn",
            share * 100.0
        );
    }
    let (psnr, pixels) = masked_psnr(&matching, picture, away, |_| true);
    eprintln!("{name}: backdrop PSNR {psnr:.1} dB over {pixels} pixels");
    assert!(psnr > 30.0, "{name}: backdrop PSNR {psnr:.1} dB");
    (backdrop, matching)
}

/// The room alone in the app's frame `matching`: away from the models' masks, and where the
/// models as the app poses them (the motions' first poses, not the picture's) draw nothing
/// over the `backdrop`.
fn room_alone(matching: &RgbaImage, backdrop: &RgbaImage, away: &CoverageMask) -> CoverageMask {
    let different = differing(matching, backdrop);
    mask_of(matching.width(), matching.height(), |x, y| {
        if away.get(x, y) >= 1.0 && different.get(x, y) == 0.0 {
            1.0
        } else {
            0.0
        }
    })
}

/// The entities that draw a body (its meshes are children of it; it has no visibility of
/// its own).
fn drawn_by(renderer: &mut HeadlessRenderer, body: Entity) -> Vec<Entity> {
    let world = renderer.world_mut();
    world
        .get::<Children>(body)
        .map(|children| {
            (children.iter())
                .filter(|&e| world.get::<Mesh3d>(e).is_some())
                .collect()
        })
        .unwrap_or_default()
}

/// Gives `entities` the component `add`, or takes it away.
fn with<C: Component + Default>(renderer: &mut HeadlessRenderer, entities: &[Entity], add: bool) {
    for &entity in entities {
        let mut entity = renderer.world_mut().entity_mut(entity);
        if add {
            entity.insert(C::default());
        } else {
            entity.remove::<C>();
        }
    }
}

/// The pixels in which two frames differ.
fn differing(a: &RgbaImage, b: &RgbaImage) -> CoverageMask {
    mask_of(a.width(), a.height(), |x, y| {
        let (p, q) = (
            a.get_pixel(x as u32, y as u32),
            b.get_pixel(x as u32, y as u32),
        );
        if (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > DIFFERENT) {
            1.0
        } else {
            0.0
        }
    })
}

/// The pixels `shadowed` shows darker than `unshadowed` (where that is lit at all), inside
/// `region` where one is given.
fn darkened(shadowed: &RgbaImage, unshadowed: &RgbaImage, region: Option<&CoverageMask>) -> usize {
    let (width, height) = shadowed.dimensions();
    (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .filter(|&(x, y)| region.is_none_or(|r| r.get(x.into(), y.into()) >= 1.0))
        .filter(|&(x, y)| {
            let (with, without) = (luminance(shadowed, x, y), luminance(unshadowed, x, y));
            with < 0.85 * without && without > 20.0
        })
        .count()
}

/// The room with two characters, rendered by Bevy through the plugin: through the matching
/// camera both characters and the books are drawn where the picture shows them and the
/// room around them is the picture; the friend's shadow falls on the floor, and with the
/// sun low behind the friend, on the first character; the tool's scene of it renders as
/// the app's.
#[test]
fn two_characters_of_one_picture_are_drawn_as_it_shows_them_and_shadow_each_other() {
    let _lock = RENDER_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !gpu_or_skip(
        "two_characters_of_one_picture_are_drawn_as_it_shows_them_and_shadow_each_other",
    ) {
        return;
    }
    let folder = paths::ROOM_PAIR;
    let (picture, mut renderer, scene) = fitted_scene(folder, paths::ROOM_PAIR_PROJECT);
    let [friend] = &scene.companions[..] else {
        panic!("{} companions spawned", scene.companions.len());
    };
    assert!(!friend.joints.is_empty() && !friend.clips.is_empty());
    let (main_drawn, friend_drawn) = (
        drawn_by(&mut renderer, scene.body),
        drawn_by(&mut renderer, friend.body),
    );
    let models: Vec<Entity> = (main_drawn.iter().chain(&friend_drawn).copied())
        .chain(scene.props.iter().copied())
        .collect();

    // Through the matching camera both characters and the books stand where the picture
    // shows them, and the room around them is the picture.
    place_camera(&mut renderer, scene.matching_camera());
    let (width, height) = picture.dimensions();
    let masks =
        ["character_mask.png", "friend_mask.png", "books_mask.png"].map(|m| mask(folder, m));
    let away = away_from(&masks.each_ref());
    let regions = [
        ("first character's trunk", trunk(&interior(&masks[0], 3))),
        ("friend's trunk", trunk(&interior(&masks[1], 3))),
        ("books", interior(&masks[2], 3)),
    ];
    let (backdrop, matching) = matching_view(
        &mut renderer,
        &picture,
        &models,
        (&away, &regions),
        "compose_pair_matching.png",
    );

    // The friend's shadow: the frame with it casting one, without, and with the friend
    // hidden (which differs from the second where the friend itself is drawn).
    let friend_shadow = |renderer: &mut HeadlessRenderer, name: &str| {
        let shadowed = renderer
            .capture_png(&output_dir().join(format!("compose_pair_{name}.png")))
            .unwrap();
        with::<NotShadowCaster>(renderer, &friend_drawn, true);
        let unshadowed = renderer.capture().unwrap();
        for &part in &friend_drawn {
            renderer
                .world_mut()
                .entity_mut(part)
                .insert(Visibility::Hidden);
        }
        let hidden = renderer.capture().unwrap();
        for &part in &friend_drawn {
            renderer
                .world_mut()
                .entity_mut(part)
                .insert(Visibility::Inherited);
        }
        with::<NotShadowCaster>(renderer, &friend_drawn, false);
        let off_friend = differing(&unshadowed, &hidden);
        let off_friend = mask_of(width, height, |x, y| 1.0 - off_friend.get(x, y));
        (shadowed, unshadowed, off_friend)
    };
    // From above, in front and to the left, in the sunlight from the upper left: on the
    // floor.
    let (lo, hi) = scene.fit.model.mesh.bounds();
    let focus = ((lo + hi) / 2.0).with_y(scene.layout.ground_height);
    let eye = focus
        + Quat::from_euler(EulerRot::YXZ, -0.3, -0.6, 0.0)
            * Vec3::new(0.0, 0.0, 1.2 * (hi.y - lo.y) * 3.0);
    place_camera(
        &mut renderer,
        (
            Projection::Perspective(default()),
            Transform::from_translation(eye).looking_at(focus, Vec3::Y),
        ),
    );
    let (shadowed, unshadowed, off_friend) = friend_shadow(&mut renderer, "above");
    let on_floor = darkened(&shadowed, &unshadowed, Some(&off_friend));
    eprintln!("from above: {on_floor} pixels darkened by the friend's shadow");
    assert!(on_floor > 500, "{on_floor} pixels in the friend's shadow");

    // The sun low behind the friend, toward the first character's chest: the friend's
    // shadow on it, seen through the matching camera.
    let friend_top = {
        let world = renderer.world_mut();
        (friend.joints.iter())
            .map(|&joint| world.get::<GlobalTransform>(joint).unwrap().translation())
            .reduce(|a, b| if b.y > a.y { b } else { a })
            .unwrap()
    };
    let posed = posed_positions(&mut renderer, &scene);
    let chest = posed.iter().sum::<Vec3>() / posed.len() as f32;
    {
        let world = renderer.world_mut();
        let mut suns = world.query_filtered::<&mut Transform, With<DirectionalLight>>();
        for mut sun in suns.iter_mut(world) {
            *sun = Transform::default().looking_to(chest - friend_top, Vec3::Y);
        }
    }
    place_camera(&mut renderer, scene.matching_camera());
    let (shadowed, unshadowed, _) = friend_shadow(&mut renderer, "friend_shadow_on_first");
    let on_screen: Vec<Option<Vec2>> = posed.iter().map(|&p| pixel_of(&mut renderer, p)).collect();
    let triangles: Vec<[Vec2; 3]> = (scene.fit.model.mesh.triangles.iter())
        .filter_map(|t| {
            let [a, b, c] = t.map(|v| on_screen[v as usize]);
            Some([a?, b?, c?])
        })
        .collect();
    let first = triangle_coverage(width, height, &triangles);
    let first = interior(&mask_of(width, height, |x, y| first.get(x, y).floor()), 1);
    let on_first = darkened(&shadowed, &unshadowed, Some(&first));
    eprintln!("the friend's shadow darkens {on_first} pixels of the first character");
    assert!(
        on_first > 200,
        "{on_first} pixels of the first character in the friend's shadow"
    );
    drop(renderer);

    let room_alone = room_alone(&matching, &backdrop, &away);
    the_exported_scene_renders_as_the_app_does(
        paths::ROOM_PAIR_PROJECT,
        &picture,
        &matching,
        &room_alone,
    );
}

/// The tool's `compose` of the room scene's `project` (an asset path), loaded by Bevy's glTF
/// loader and rendered through the camera in the file: where the app's frame shows the room
/// alone, the file's frame shows the picture as closely as the app's does (within 1 dB) and
/// is the app's, and the books are drawn where the app draws them.
fn the_exported_scene_renders_as_the_app_does(
    project: &str,
    picture: &RgbaImage,
    in_app: &RgbaImage,
    room_alone: &CoverageMask,
) {
    let folder = output_dir().join("cli");
    std::fs::create_dir_all(&folder).unwrap();
    let name = std::path::Path::new(project)
        .file_name()
        .unwrap()
        .to_string_lossy()
        .replace(".picchar.ron", "");
    let glb = format!("{name}.glb");
    let out = folder.join(&glb);
    let folder_of_project = std::path::Path::new(project).parent().unwrap();
    let project = asset_dir().join(project);
    let composed = std::process::Command::new(env!("CARGO_BIN_EXE_picture-character"))
        .args(["compose", project.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--force")
        .output()
        .unwrap();
    assert!(
        composed.status.success(),
        "{}",
        String::from_utf8_lossy(&composed.stderr)
    );

    let settings = HeadlessSettings {
        width: picture.width(),
        height: picture.height(),
        asset_folder: folder.display().to_string(),
    };
    let mut renderer = HeadlessRenderer::new(&settings, |app| {
        app.add_systems(
            Startup,
            move |mut commands: Commands, assets: Res<AssetServer>, target: Res<HeadlessTarget>| {
                commands.spawn(WorldAssetRoot(
                    assets.load(GltfAssetLabel::Scene(0).from_asset(glb.clone())),
                ));
                light_and_camera(&mut commands, &target);
            },
        );
    })
    .expect("start the headless renderer");
    // The file and its textures loaded, and its camera spawned; the frame is seen as that
    // camera sees it (its lens and its place), which then stands down.
    let in_file = |world: &mut World| {
        world
            .query_filtered::<(Entity, &Projection, &GlobalTransform), Without<SceneCamera>>()
            .iter(world)
            .next()
            .map(|(entity, projection, at)| (entity, projection.clone(), at.compute_transform()))
    };
    assert!(renderer.update_until(3_000, |world| {
        let loaded = world.query::<&WorldAssetRoot>().iter(world).all(|root| {
            world
                .resource::<AssetServer>()
                .is_loaded_with_dependencies(&root.0)
        });
        loaded && in_file(world).is_some_and(|(_, _, at)| at != Transform::IDENTITY)
    }));
    let (camera, projection, transform) = in_file(renderer.world_mut()).unwrap();
    renderer.world_mut().entity_mut(camera).despawn();
    place_camera(&mut renderer, (projection, transform));
    let psnr_of = |frame: &RgbaImage| masked_psnr(frame, picture, room_alone, |_| true).0;
    let mut exported = renderer.capture().unwrap();
    for _ in 0..MATCHING_TRIES {
        if drawn_over(&exported, in_app, room_alone) < 0.01 {
            break;
        }
        exported = renderer.capture().unwrap();
    }
    exported
        .save(output_dir().join(format!("compose_{name}_exported.png")))
        .unwrap();
    let (app_psnr, file_psnr) = (psnr_of(in_app), psnr_of(&exported));
    let (between, _) = masked_psnr(&exported, in_app, room_alone, |_| true);
    eprintln!(
        "the exported scene through its camera: the room {file_psnr:.1} dB from the picture, the app's {app_psnr:.1} dB; the two {between:.1} dB apart"
    );
    assert!(
        file_psnr >= app_psnr - 1.0 && between > 40.0,
        "file {file_psnr:.1} dB, app {app_psnr:.1} dB, {between:.1} dB apart"
    );
    // The books, drawn by both, in the same place.
    let books = interior(
        &mask(folder_of_project.to_str().unwrap(), "books_mask.png"),
        3,
    );
    let (books_psnr, _) = masked_psnr(&exported, in_app, &books, |_| true);
    eprintln!("the exported scene: the books {books_psnr:.1} dB from the app's");
    assert!(
        books_psnr > 20.0,
        "the books {books_psnr:.1} dB from the app's"
    );
}

/// The floor's and the wall's probe colours, and whether a frame's pixel shows either.
const FLOOR_PROBE: Color = Color::srgb(1.0, 0.0, 0.0);
const WALL_PROBE: Color = Color::srgb(0.0, 1.0, 0.0);

fn is_floor_probe(p: &image::Rgba<u8>) -> bool {
    p.0[0] > 200 && p.0[1] < 60 && p.0[2] < 60
}

fn is_wall_probe(p: &image::Rgba<u8>) -> bool {
    p.0[1] > 200 && p.0[0] < 60 && p.0[2] < 60
}

/// With the floor and the wall drawn in probe colours: through the matching camera the
/// floor is the picture below the seam and the wall the picture above it; from a low view
/// at the side and from above, every floor pixel shows a point of the floor lying on the
/// ground (its ray goes down to the floor's plane and meets it inside the floor), so no
/// painted floor stands upright.
fn the_room_lies_where_the_picture_shows_it(
    renderer: &mut HeadlessRenderer,
    scene: &FittedPictureCharacter,
    away: &CoverageMask,
) {
    let room = scene.room.expect("the room");
    let world = renderer.world_mut();
    let mut materials = world.resource_mut::<Assets<PictureSurfaceMaterial>>();
    let mut probe = |colour| {
        let mut material = picture_surface(None, colour);
        material.extension.darkness = 0.0;
        MeshMaterial3d(materials.add(material))
    };
    let (floor_probe, wall_probe) = (probe(FLOOR_PROBE), probe(WALL_PROBE));
    world.entity_mut(room.floor).insert(floor_probe);
    world.entity_mut(room.wall).insert(wall_probe);

    place_camera(renderer, scene.matching_camera());
    let matching = renderer
        .capture_png(&output_dir().join("compose_probes_matching.png"))
        .unwrap();
    let seam = room.layout.seam_row;
    let (mut right, mut seen) = (0usize, 0usize);
    for (x, y, pixel) in matching.enumerate_pixels() {
        let row = y as f32 + 0.5;
        if away.get(x as i64, y as i64) < 1.0 || (row - seam).abs() < 1.5 {
            continue;
        }
        seen += 1;
        let floor = row > seam;
        if (floor && is_floor_probe(pixel)) || (!floor && is_wall_probe(pixel)) {
            right += 1;
        }
    }
    let share = right as f64 / seen as f64;
    eprintln!(
        "matching view: {:.2}% of {seen} pixels away from the models show the floor below the seam (row {seam:.1}) and the wall above it",
        share * 100.0
    );
    assert!(share > 0.995, "{:.2}%", share * 100.0);

    let floor = room.layout.floor();
    let (lo, hi) = floor
        .positions
        .iter()
        .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let margin = 0.01 * (hi.x - lo.x);
    let (centre, height) = ((lo + hi) / 2.0, room.layout.floor_height);
    let depth = hi.z - lo.z;
    let floor_centre = centre.with_y(height);
    let eye_height = Vec3::Y * 0.12 * depth;
    let views = [
        // Low at the side, level: the floor below the horizon, the wall seen slanting.
        (
            "side",
            floor_centre + Vec3::new(0.9 * depth, 0.0, 0.2 * depth) + eye_height,
            floor_centre + eye_height,
        ),
        // From above, in front and to the left.
        (
            "orbit",
            floor_centre + Vec3::new(-0.6 * depth, 0.8 * depth, 0.9 * depth),
            floor_centre,
        ),
    ];
    for (name, eye, target) in views {
        place_camera(
            renderer,
            (
                Projection::Perspective(default()),
                Transform::from_translation(eye).looking_at(target, Vec3::Y),
            ),
        );
        let frame = renderer
            .capture_png(&output_dir().join(format!("compose_probes_{name}.png")))
            .unwrap();
        let (camera, at) = scene_camera(renderer);
        let (mut floor_pixels, mut wall_pixels, mut standing) = (0usize, 0usize, 0usize);
        for (x, y, pixel) in frame.enumerate_pixels() {
            wall_pixels += usize::from(is_wall_probe(pixel));
            if !is_floor_probe(pixel) {
                continue;
            }
            floor_pixels += 1;
            let pixel = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let ray = camera.viewport_to_world(&at, pixel).unwrap();
            let on_floor = ray.intersect_plane(Vec3::Y * height, InfinitePlane3d::new(Vec3::Y));
            let lies = on_floor.is_some_and(|t| {
                let p = ray.get_point(t);
                (lo.x - margin..=hi.x + margin).contains(&p.x)
                    && (lo.z - margin..=hi.z + margin).contains(&p.z)
            });
            standing += usize::from(!lies);
        }
        eprintln!(
            "{name} view: {floor_pixels} floor pixels, {standing} of them not lying on the floor; {wall_pixels} wall pixels"
        );
        assert!(floor_pixels > 20_000 && wall_pixels > 5_000);
        assert!(
            standing * 1000 < floor_pixels,
            "{standing} of {floor_pixels} floor pixels stand above the ground"
        );
    }
}
