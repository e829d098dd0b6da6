#version 300 es
// Dual-quaternion skinning vertex stage (GLSL ES 3.00), Kavan et al. 2008, with the
// antipodality fix against the dominant influence and optional two-phase scale/shear.
// Interface: docs/skinning.md; the same formulas as src/skin_ref.c.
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

uniform sampler2D u_palette;     // RGBA32F; joint j: texel 2j = real (x,y,z,w), 2j+1 = dual
uniform int u_palette_width;
uniform sampler2D u_stretch;     // RGBA32F; joint j: texels 3j..3j+2 = columns of U_j (xyz)
uniform int u_stretch_width;
uniform bool u_has_stretch;
uniform int u_influences;        // 0 (unskinned: identity) .. 8
uniform sampler2D u_morph;
uniform int u_morph_width;
uniform int u_morph_count;
uniform int u_vertex_count;
uniform float u_morph_weights[64];
uniform mat4 u_view_projection;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_texcoord0;
out vec2 v_texcoord1;
out vec4 v_color;

vec4 fetch(sampler2D s, int i, int w) { return texelFetch(s, ivec2(i % w, i / w), 0); }

vec3 cofactor_apply(mat3 L, vec3 n)
{
    vec3 k0 = cross(L[1], L[2]), k1 = cross(L[2], L[0]), k2 = cross(L[0], L[1]);
    float s = dot(L[0], k0) < 0.0 ? -1.0 : 1.0;
    return s * (k0 * n.x + k1 * n.y + k2 * n.z);
}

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
    vec4 br = vec4(0.0, 0.0, 0.0, 1.0), bd = vec4(0.0);
    if (u_influences > 0) {
        int dom = 0;
        float wd = a_weights0[0];
        for (int k = 1; k < 8; k++) {
            if (k >= u_influences) break;
            float w = k < 4 ? a_weights0[k] : a_weights1[k - 4];
            if (w > wd) { wd = w; dom = k; }
        }
        vec4 qd = fetch(u_palette, 2 * int(dom < 4 ? a_joints0[dom] : a_joints1[dom - 4]), u_palette_width);
        br = vec4(0.0);
        mat3 U = mat3(0.0);
        for (int k = 0; k < 8; k++) {
            if (k >= u_influences) break;
            int j = int(k < 4 ? a_joints0[k] : a_joints1[k - 4]);
            float w = k < 4 ? a_weights0[k] : a_weights1[k - 4];
            vec4 q = fetch(u_palette, 2 * j, u_palette_width);
            float sw = dot(q, qd) < 0.0 ? -w : w;
            br += sw * q;
            bd += sw * fetch(u_palette, 2 * j + 1, u_palette_width);
            if (u_has_stretch)
                U += w * mat3(fetch(u_stretch, 3 * j, u_stretch_width).xyz,
                              fetch(u_stretch, 3 * j + 1, u_stretch_width).xyz,
                              fetch(u_stretch, 3 * j + 2, u_stretch_width).xyz);
        }
        if (u_has_stretch) {
            p = U * p;
            n = cofactor_apply(U, n);
        }
    }
    float len2 = dot(br, br);
    float inv = len2 > 1e-30 ? inversesqrt(len2) : 0.0;
    vec3 r0 = br.xyz * inv, re = bd.xyz * inv;
    float w0 = len2 > 1e-30 ? br.w * inv : 1.0, we = bd.w * inv;
    vec3 world = p + 2.0 * cross(r0, cross(r0, p) + w0 * p) + 2.0 * (w0 * re - we * r0 + cross(r0, re));
    vec3 m = n + 2.0 * cross(r0, cross(r0, n) + w0 * n);
    float l2 = dot(m, m);
    v_normal = l2 > 1e-30 ? m * inversesqrt(l2) : m;
    v_position = world;
    v_texcoord0 = a_texcoord0;
    v_texcoord1 = a_texcoord1;
    v_color = a_color;
    gl_Position = u_view_projection * vec4(world, 1.0);
}
