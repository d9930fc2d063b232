//! Issue 24, the limits: each is a named constant, each is met by an error that says what
//! was too large and how to go on, and each can be raised where a user has a reason.

use crate::common::{annotated_request, asset_dir};
use bevy_picture_character::core::{
    FitOptions, MaskSource, PoseTurns,
    correspondence_file::{CorrespondenceFileError, MAX_CORRESPONDENCES, parse_correspondences},
    job::{self, Job, JobError},
    picture::PictureLimits,
    template::{
        MAX_TEMPLATE_BYTES, MAX_TEMPLATE_VERTICES, TemplateError, TemplateOptions, load_template,
    },
    texture::paint::TexturePaint,
};
use bevy_picture_character::defaults::paths;
use bevy_picture_character::motion::bvh::{
    MAX_MOTION_BYTES, MAX_MOTION_JOINTS, Motion, MotionError, MotionLimits, MotionOptions,
};
use image::RgbaImage;

fn walk() -> String {
    std::fs::read_to_string(asset_dir().join(paths::WALK)).unwrap()
}

#[test]
fn motions_over_the_joint_and_pose_limits_are_refused_and_the_limits_can_be_raised() {
    let text = walk();
    let motion = Motion::parse(text.as_bytes(), &MotionOptions::default()).unwrap();
    let (joints, frames) = (motion.joints.len(), motion.frame_count());
    assert!(joints < MAX_MOTION_JOINTS);

    // The walk under limits a little smaller than itself (its end sites count as joints).
    let tight = |limits| MotionOptions {
        limits,
        ..MotionOptions::default()
    };
    let few_joints = MotionLimits {
        max_joints: joints / 2,
        ..MotionLimits::default()
    };
    let error = Motion::parse(text.as_bytes(), &tight(few_joints)).unwrap_err();
    assert!(
        error.to_string().contains("raise MotionLimits::max_joints"),
        "{error}"
    );
    let few_poses = MotionLimits {
        max_poses: frames / 2 * joints,
        ..MotionLimits::default()
    };
    let error = Motion::parse(text.as_bytes(), &tight(few_poses)).unwrap_err();
    assert!(
        error.to_string().contains("raise MotionLimits::max_poses"),
        "{error}"
    );
    // Raised back, it reads.
    assert!(Motion::parse(text.as_bytes(), &tight(MotionLimits::default())).is_ok());
}

#[test]
fn motion_values_that_are_not_finite_numbers_are_refused_by_line() {
    let text = walk();
    let last_row = text.trim_end().rfind('\n').unwrap() + 1;
    for bad in ["nan", "inf", "1e39"] {
        let mut broken = text.clone();
        let first_value = broken[last_row..].find(' ').unwrap() + last_row;
        broken.replace_range(last_row..first_value, bad);
        let error = Motion::parse(broken.as_bytes(), &MotionOptions::default()).unwrap_err();
        assert!(
            error.to_string().contains("not a finite number"),
            "{bad}: {error}"
        );
    }
}

#[test]
fn template_and_motion_files_over_the_size_limits_are_refused_before_they_are_read() {
    let dir = std::env::temp_dir().join(format!("picchar-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A sparse file: as large as the limit and a byte, without the disk it would take.
    let huge = dir.join("huge.glb");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(MAX_TEMPLATE_BYTES + 1)
        .unwrap();
    let error = load_template(&huge, &TemplateOptions::default()).unwrap_err();
    assert!(matches!(error, TemplateError::TooLarge { .. }), "{error}");
    assert!(error.to_string().contains("huge.glb"), "{error}");
    let long = dir.join("long.bvh");
    std::fs::File::create(&long)
        .unwrap()
        .set_len(MAX_MOTION_BYTES as u64 + 1)
        .unwrap();
    let error = Motion::load(&long, &MotionOptions::default()).unwrap_err();
    assert!(matches!(error, MotionError::TooLarge { .. }), "{error}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn too_many_correspondences_are_refused_with_the_limit_named() {
    let entry = "(template: Vertex(1), picture: (10.0, 20.0)),";
    let text = format!(
        "(correspondences: [{}])",
        entry.repeat(MAX_CORRESPONDENCES + 1)
    );
    let error = parse_correspondences(&text, "many.ron").unwrap_err();
    assert!(
        matches!(error, CorrespondenceFileError::TooMany { count, .. } if count == MAX_CORRESPONDENCES + 1),
        "{error}"
    );
    assert!(error.to_string().starts_with("many.ron: "), "{error}");
}

#[test]
fn a_picture_wider_than_the_limit_is_refused_by_the_job_and_the_limit_can_be_raised() {
    let template = load_template(
        &asset_dir().join(paths::MANNEQUIN),
        &TemplateOptions::default(),
    )
    .unwrap();
    let folder = asset_dir().join(paths::CHARACTERS[0]);
    let annotated = annotated_request(&template, &folder, FitOptions::default());
    let job = |picture: RgbaImage, options: FitOptions| Job {
        picture,
        mask: MaskSource::Alpha,
        correspondences: bevy_picture_character::core::CorrespondenceSource::Joints(
            annotated.request.joints.clone().unwrap(),
        ),
        template: template.clone(),
        pose: PoseTurns::default(),
        parts: Vec::new(),
        paint: TexturePaint::default(),
        options,
        motions: Vec::new(),
        companions: Vec::new(),
        props: Vec::new(),
        backdrop: false,
    };
    let narrow = FitOptions {
        picture: PictureLimits {
            max_side: 256,
            ..PictureLimits::default()
        },
        ..FitOptions::default()
    };
    let wide = RgbaImage::new(257, 16);
    let error = job::run(job(wide.clone(), narrow)).err().unwrap();
    assert!(
        matches!(
            error,
            JobError::PictureTooLarge {
                width: 257,
                max_side: 256,
                ..
            }
        ),
        "{error}"
    );
    assert!(error.to_string().contains("FitOptions::picture"), "{error}");
    // Raised, the picture is taken (and fails further on, for its own reasons: it is empty).
    let error = job::run(job(wide, FitOptions::default())).err().unwrap();
    assert!(
        !matches!(error, JobError::PictureTooLarge { .. }),
        "{error}"
    );
}

#[test]
fn a_template_with_more_vertices_than_the_limit_is_refused_and_the_limit_can_be_raised() {
    let path = asset_dir().join(paths::MANNEQUIN);
    let vertices = load_template(&path, &TemplateOptions::default())
        .unwrap()
        .mesh
        .positions
        .len();
    assert!(vertices < MAX_TEMPLATE_VERTICES);
    let few = TemplateOptions {
        max_vertices: vertices / 2,
        ..TemplateOptions::default()
    };
    let error = load_template(&path, &few).unwrap_err();
    assert!(
        matches!(error, TemplateError::TooManyVertices { max, .. } if max == vertices / 2),
        "{error}"
    );
    assert!(
        error.to_string().contains("TemplateOptions::max_vertices"),
        "{error}"
    );
}
