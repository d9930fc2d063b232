// The character's material: Bevy's standard PBR fragment (bevy_pbr's `pbr.wgsl`, without
// its decals, order-independent transparency, visibility-range dithering and meshlet paths,
// which a character does not use), except that the texture is read between the picture's
// own coordinates (`uv`) and the well-seen ones (`uv_b`, `core::texture::grazing`) by how
// stretched the texture is on screen at this fragment: the picture's own in the fitting
// view, the well-seen ones on a side the fitting view saw edge-on and this view sees
// squarely. (The texture has no mipmaps, so the mixed coordinates' derivatives do not
// matter to its sampling.)

#import bevy_pbr::{
    mesh_view_bindings::view,
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::{alpha_discard, calculate_view},
}

#ifdef PREPASS_PIPELINE
#import bevy_pbr::{
    prepass_io::{VertexOutput, FragmentOutput},
    pbr_deferred_functions::deferred_output,
}
#else
#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    pbr_functions::{apply_pbr_lighting, main_pass_post_lighting_processing},
    pbr_types::STANDARD_MATERIAL_FLAGS_UNLIT_BIT,
}
#endif

struct WellSeenColours {
    texture_size: vec2<f32>,
    stretch_from: f32,
    stretch_to: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> well_seen: WellSeenColours;

// How much more the texture is stretched on screen one way than the other: the ratio of the
// singular values of the texels-per-pixel Jacobian of `uv`. In the fitting view it is 1
// whichever way the surface faces (every vertex's coordinates are its place in the
// picture); a surface that view saw edge-on and this one sees squarely stretches its few
// texels across many pixels one way only.
fn stretch(uv: vec2<f32>) -> f32 {
    let across = dpdx(uv) * well_seen.texture_size;
    let down = dpdy(uv) * well_seen.texture_size;
    // For a 2 × 2 matrix, σ₁² + σ₂² is the sum of its squared entries and σ₁σ₂ its
    // determinant's size.
    let squares = dot(across, across) + dot(down, down);
    let det = abs(across.x * down.y - across.y * down.x);
    let spread = sqrt(max(squares * squares - 4.0 * det * det, 0.0));
    return sqrt((squares + spread) / max(squares - spread, 1e-12));
}

@fragment
fn fragment(
    vertex_output: VertexOutput,
    @builtin(front_facing) is_front: bool,
) -> FragmentOutput {
    var in = vertex_output;
#ifdef VERTEX_UVS_A
#ifdef VERTEX_UVS_B
    // A surface this camera sees edge-on covers few pixels whatever it shows, and its
    // derivatives are unsound (the slivers along the silhouette in the fitting view): it
    // keeps the picture's own coordinates.
    let towards_eye = calculate_view(in.world_position, view.clip_from_view[3].w == 1.0);
    let facing = abs(dot(normalize(in.world_normal), towards_eye));
    let well_seen_share = smoothstep(well_seen.stretch_from, well_seen.stretch_to, stretch(in.uv))
        * smoothstep(0.15, 0.3, facing);
    in.uv = mix(in.uv, in.uv_b, well_seen_share);
#endif
#endif

    var pbr_input = pbr_input_from_standard_material(in, is_front);
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);

#ifdef PREPASS_PIPELINE
    let out = deferred_output(in, pbr_input);
#else
    var out: FragmentOutput;
    if (pbr_input.material.flags & STANDARD_MATERIAL_FLAGS_UNLIT_BIT) == 0u {
        out.color = apply_pbr_lighting(pbr_input);
    } else {
        out.color = pbr_input.material.base_color;
    }
    out.color = main_pass_post_lighting_processing(pbr_input, out.color);
#endif
    return out;
}
