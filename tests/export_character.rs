//! The fitted, textured character written as `.glb`: the file reads back, in the `gltf` crate
//! and through the project's own template loader, with the same vertices (within 1e-5 m),
//! skin weights, joints and texture.

use crate::common::{output_dir, textured_mannequin_fits};
use bevy_picture_character::{
    core::template::{TemplateOptions, load_template},
    export::{character::character_model, glb::write_glb},
};

#[test]
fn a_fitted_character_round_trips_through_glb() {
    for (name, fit, texture) in
        textured_mannequin_fits("a_fitted_character_round_trips_through_glb", &["char1"])
    {
        let fitted = fit.fitted;
        let model = character_model(&name, &fitted.model, Some(&texture)).unwrap();
        let bytes = write_glb(&model).unwrap();
        let path = output_dir().join(format!("character_{name}.glb"));
        std::fs::write(&path, &bytes).unwrap();

        // The gltf crate: one skinned, textured primitive with every vertex and joint.
        let (document, buffers, images) = gltf::import_slice(&bytes).unwrap();
        let mesh = document.meshes().next().expect("a mesh");
        let primitive = mesh.primitives().next().expect("a primitive");
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let vertices = fitted.model.mesh.positions.len();
        assert_eq!(reader.read_positions().unwrap().count(), vertices);
        assert_eq!(
            reader.read_tex_coords(0).unwrap().into_f32().count(),
            vertices
        );
        let skeleton = fitted.model.skeleton.as_ref().unwrap();
        let skin = document.skins().next().expect("a skin");
        assert_eq!(skin.joints().count(), skeleton.joints.len());
        let base = primitive
            .material()
            .pbr_metallic_roughness()
            .base_color_texture()
            .expect("a base colour texture");
        let image = &images[base.texture().source().index()];
        assert_eq!(
            (image.width, image.height),
            texture.image.dimensions(),
            "{name}: the embedded texture"
        );

        // The project's own loader: the same vertices, weights and joints.
        let back = load_template(&path, &TemplateOptions::default()).unwrap();
        assert_eq!(back.mesh.positions.len(), vertices, "{name}: vertex count");
        let moved = back
            .mesh
            .positions
            .iter()
            .zip(&fitted.model.mesh.positions)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0f32, f32::max);
        assert!(moved <= 1e-5, "{name}: a vertex came back {moved} m away");
        let (weights, original) = (back.skin.unwrap(), fitted.model.skin.as_ref().unwrap());
        for (v, (a, b)) in weights.weights.iter().zip(&original.weights).enumerate() {
            for k in 0..4 {
                let (ja, jb) = (weights.joints[v][k], original.joints[v][k]);
                assert!(
                    (a[k] - b[k]).abs() < 1e-6 && (a[k] == 0.0 || ja == jb),
                    "{name}: vertex {v}'s influence {k}"
                );
            }
        }
        let joints_back = back.skeleton.unwrap().rest_positions();
        let worst = joints_back
            .iter()
            .zip(skeleton.rest_positions())
            .map(|(a, b)| a.distance(b))
            .fold(0.0f32, f32::max);
        assert!(worst <= 1e-5, "{name}: a joint came back {worst} m away");
        eprintln!(
            "{name}: {} KiB, {vertices} vertices, {} joints, texture {}×{}",
            bytes.len() / 1024,
            skeleton.joints.len(),
            image.width,
            image.height
        );
    }
}
