// The room's material: the picture's own colour (unlit, as it was drawn), darkened where a
// shadow falls on it. A surface that faces a directional light casting shadows takes the
// share of that light its shadow map hides, times `darkness`; the light's strength and the
// scene's ambient light do not change it, so that seen through the matching camera the room
// is the picture wherever nothing shades it.

#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    mesh_types::MESH_FLAGS_SHADOW_RECEIVER_BIT,
    mesh_view_bindings as view_bindings,
    mesh_view_types::DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT,
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::{alpha_discard, main_pass_post_lighting_processing},
    shadows::fetch_directional_shadow,
}

struct CaughtShadows {
    darkness: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> caught: CaughtShadows;

@fragment
fn fragment(
    in: VertexOutput,
    @builtin(front_facing) is_front: bool,
) -> FragmentOutput {
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    let base = alpha_discard(pbr_input.material, pbr_input.material.base_color);

    let view_z = dot(vec4<f32>(
        view_bindings::view.view_from_world[0].z,
        view_bindings::view.view_from_world[1].z,
        view_bindings::view.view_from_world[2].z,
        view_bindings::view.view_from_world[3].z
    ), in.world_position);
    let normal = normalize(in.world_normal);
    var shaded = 0.0;
    if (pbr_input.flags & MESH_FLAGS_SHADOW_RECEIVER_BIT) != 0u {
        for (var i = 0u; i < view_bindings::lights.n_directional_lights; i = i + 1u) {
            let light = &view_bindings::lights.directional_lights[i];
            let casts = ((*light).flags & DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u;
            if casts && dot(normal, (*light).direction_to_light) > 0.0 {
                let lit = fetch_directional_shadow(i, in.world_position, normal, view_z, in.position.xy);
                shaded = max(shaded, 1.0 - lit);
            }
        }
    }

    var out: FragmentOutput;
    out.color = vec4<f32>(base.rgb * (1.0 - caught.darkness * shaded), base.a);
    out.color = main_pass_post_lighting_processing(pbr_input, out.color);
    return out;
}
