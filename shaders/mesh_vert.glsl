#version 300 es
// Mesh vertex stage: world-space positions (or a model matrix), optional planar shadow
// projection, and the screen-constant push along the normal used by ink outlines.
// Texture coordinates (sets 0 and 1), vertex colours and tangents pass through.
precision highp float;
precision highp int;
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;
layout(location = 3) in vec2 a_texcoord0;
layout(location = 4) in vec2 a_texcoord1;
layout(location = 5) in vec4 a_tangent;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform mat4 u_view_proj;
uniform mat4 u_shadow;     // identity, or the projection onto the ground along the light
uniform float u_outline;   // > 0: push the vertex this many pixels along its screen normal
uniform vec2 u_viewport;
uniform vec3 u_eye;
uniform vec3 u_view_dir;   // orthographic: towards the camera; zero: perspective (from u_eye)
out vec3 v_world;
out vec3 v_normal;
out vec4 v_color;
out vec2 v_texcoord0;
out vec2 v_texcoord1;
out vec4 v_tangent;
void main()
{
    vec4 world = u_shadow * (u_model * vec4(a_position, 1.0));
    world /= world.w;
    vec3 n = normalize(u_normal_matrix * a_normal);
    vec4 clip = u_view_proj * world;
    if (u_outline > 0.0) {
        vec4 clip_n = u_view_proj * vec4(world.xyz + n * 0.01, 1.0);
        vec2 dir_px = (clip_n.xy / clip_n.w - clip.xy / clip.w) * u_viewport * 0.5;
        float len = length(dir_px);
        // Only vertices near the silhouette move: facing ones would poke through the
        // fill where their screen direction is ill-defined.
        vec3 to_eye = dot(u_view_dir, u_view_dir) > 0.0 ? u_view_dir : normalize(u_eye - world.xyz);
        float rim = 1.0 - abs(dot(n, to_eye));
        if (len > 1e-9) clip.xy += (dir_px / len) * (2.0 * u_outline * rim / u_viewport) * clip.w;
    }
    v_world = world.xyz;
    v_normal = n;
    v_color = a_color;
    v_texcoord0 = a_texcoord0;
    v_texcoord1 = a_texcoord1;
    v_tangent = vec4(mat3(u_model) * a_tangent.xyz, a_tangent.w);
    gl_Position = clip;
}
