#version 300 es
// Linear blend skinning vertex stage (GLSL ES 3.00). Interface: docs/skinning.md.
// Morph first (p0 + sum w_k d_k), then p' = A p with A = sum w_i M_j(i); normals by
// sign(det L) cof(L) n, renormalised (L the upper 3x3 of A), as in src/skin_ref.c.
precision highp float;
precision highp int;
precision highp sampler2D;

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in uvec4 a_joints0;
layout(location = 3) in uvec4 a_joints1;
layout(location = 4) in vec4 a_weights0;
layout(location = 5) in vec4 a_weights1;
// Passed through to the renderer's fragment stage (marey_render_skinned); unused by the
// transform feedback of marey_skin_gpu_run.
layout(location = 6) in vec2 a_texcoord0;
layout(location = 7) in vec2 a_texcoord1;
layout(location = 8) in vec4 a_color;

uniform sampler2D u_palette;     // RGBA32F; joint j: texels 3j, 3j+1, 3j+2 = rows 0..2 of M_j
uniform int u_palette_width;     // texel i is at (i % width, i / width)
uniform int u_influences;        // 0 (unskinned: identity) .. 8
uniform sampler2D u_morph;       // RGBA32F; texel 2 (k V + v): position delta, +1: normal delta
uniform int u_morph_width;
uniform int u_morph_count;       // targets (<= 64)
uniform int u_vertex_count;      // V
uniform float u_morph_weights[64];
uniform mat4 u_view_projection;  // identity for transform feedback

out vec3 v_position;             // world (model) space
out vec3 v_normal;
out vec2 v_texcoord0;
out vec2 v_texcoord1;
out vec4 v_color;

vec4 fetch(sampler2D s, int i, int w) { return texelFetch(s, ivec2(i % w, i / w), 0); }

void main()
{
    vec3 p = a_position;
    vec3 n = a_normal;
    for (int k = 0; k < u_morph_count; k++) {
        float w = u_morph_weights[k];
        if (w != 0.0) {
            int b = 2 * (k * u_vertex_count + gl_VertexID);
            p += w * fetch(u_morph, b, u_morph_width).xyz;
            n += w * fetch(u_morph, b + 1, u_morph_width).xyz;
        }
    }
    vec4 r0 = vec4(1.0, 0.0, 0.0, 0.0), r1 = vec4(0.0, 1.0, 0.0, 0.0), r2 = vec4(0.0, 0.0, 1.0, 0.0);
    if (u_influences > 0) {
        r0 = vec4(0.0); r1 = vec4(0.0); r2 = vec4(0.0);
        for (int k = 0; k < 8; k++) {
            if (k >= u_influences) break;
            int j = int(k < 4 ? a_joints0[k] : a_joints1[k - 4]);
            float w = k < 4 ? a_weights0[k] : a_weights1[k - 4];
            r0 += w * fetch(u_palette, 3 * j, u_palette_width);
            r1 += w * fetch(u_palette, 3 * j + 1, u_palette_width);
            r2 += w * fetch(u_palette, 3 * j + 2, u_palette_width);
        }
    }
    vec4 P = vec4(p, 1.0);
    vec3 world = vec3(dot(r0, P), dot(r1, P), dot(r2, P));
    vec3 c0 = vec3(r0.x, r1.x, r2.x), c1 = vec3(r0.y, r1.y, r2.y), c2 = vec3(r0.z, r1.z, r2.z);
    vec3 k0 = cross(c1, c2), k1 = cross(c2, c0), k2 = cross(c0, c1);
    float s = dot(c0, k0) < 0.0 ? -1.0 : 1.0;
    vec3 m = s * (k0 * n.x + k1 * n.y + k2 * n.z);
    float l2 = dot(m, m);
    v_normal = l2 > 1e-30 ? m * inversesqrt(l2) : m;
    v_position = world;
    v_texcoord0 = a_texcoord0;
    v_texcoord1 = a_texcoord1;
    v_color = a_color;
    gl_Position = u_view_projection * vec4(world, 1.0);
}
