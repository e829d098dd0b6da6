#version 300 es
// Mesh fragment stage. MODE (MAREY_MODE, else u_mode): 0 shaded (physically based, below), 1 ink-and-paint fill
// (two flat tones of the surface colour), 2 a flat colour (outlines, shadows), 3 unlit (the
// surface colour, sRGB-encoded, no light), 4 the shaded ground: the same lights and sky on
// an upward, fully rough dielectric, diffuse only (its specular is a few percent at grazing
// angles, and the ground covers most of the frame: llvmpipe's time goes there).
// The surface colour is u_base_color × vertex colour × base colour texture (an sRGB texture,
// decoded to linear by the sampler); everything is linear until the sRGB output encoding.
//
// Shaded: the glTF 2.0 metallic-roughness BRDF (its Appendix B): diffuse (1 − F) c_diff / π
// and specular D G F / (4 (n·l)(n·v)) with the GGX (Trowbridge-Reitz) distribution D,
// Schlick-GGX (Smith) geometry G with k = (r + 1)² / 8, and Schlick's Fresnel F, under a key
// light, a diffuse fill light, and image-based ambient from an analytic sky: radiance
// L(d) = A + B d.y (ground below, sky above), whose irradiance is exactly
// E(n) = π (A + (2/3) B n.y); the specular ambient reads L along the reflection, pulled
// towards the cosine-lobe value as roughness grows, and scales it by the environment BRDF
// in Karis's analytic fit ("Physically Based Shading on Mobile", 2014). Occlusion darkens
// the ambient only; emission is added; the sum is tone mapped (Khronos PBR Neutral).
precision highp float;
precision highp int;
#ifdef MAREY_SKINNED
// With the skinning vertex shaders (skin_lbs_vert, skin_dqs_vert) as the vertex stage.
in vec3 v_position;
#define WORLD_POSITION v_position
#else
in vec3 v_world;
in vec4 v_tangent;
#define WORLD_POSITION v_world
#endif
in vec3 v_normal;
in vec4 v_color;
in vec2 v_texcoord0;
in vec2 v_texcoord1;
#ifdef MAREY_MODE
// Each mode has a program of its own: llvmpipe runs both sides of a branch on a uniform
// (masked), so one program for every mode would pay for the physically based path in all.
#define MODE MAREY_MODE
#else
uniform int u_mode;
#define MODE u_mode
#endif
uniform vec4 u_flat_color;
uniform vec3 u_light_dir;
uniform vec3 u_eye;
uniform vec3 u_view_dir;      // orthographic: towards the camera; zero: perspective
uniform float u_opacity;
uniform vec4 u_base_color;
uniform vec2 u_metal_rough;   // metallic, roughness factors
uniform vec3 u_emissive;
uniform int u_alpha_mode;     // 0 OPAQUE, 1 MASK, 2 BLEND
uniform float u_alpha_cutoff;
uniform int u_textures;       // bits: 1 base colour, 2 metallic-roughness, 4 normal, 8 occlusion, 16 emissive
uniform int u_has_tangents;
uniform sampler2D u_tex_base;
uniform sampler2D u_tex_mr;
uniform sampler2D u_tex_normal;
uniform sampler2D u_tex_occlusion;
uniform sampler2D u_tex_emissive;
uniform int u_uv_set[5];      // per texture in the bit order above: TEXCOORD_0 or _1
uniform mat3 u_uv[5];         // KHR_texture_transform
uniform float u_normal_scale;
uniform float u_occlusion_strength;
out vec4 o_color;

const float PI = 3.14159265;
// The sky (above) and ground (below) radiance of the ambient environment.
const vec3 SKY = vec3(0.36, 0.40, 0.48);
const vec3 GROUND = vec3(0.17, 0.15, 0.13);
const vec3 KEY = vec3(2.45, 2.35, 2.2);   // key light irradiance (white, a little warm)
const vec3 FILL = vec3(0.40, 0.45, 0.56); // fill light, cool, from the other side

vec2 uv(int k)
{
    vec2 t = u_uv_set[k] == 1 ? v_texcoord1 : v_texcoord0;
    return (u_uv[k] * vec3(t, 1.0)).xy;
}

vec3 srgb_encode(vec3 c)
{
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

// Khronos PBR Neutral tone mapping: colours below 0.76 stay as they are (an asset's
// albedo reads true), brighter ones are compressed towards white.
vec3 tone_map(vec3 c)
{
    float x = min(c.r, min(c.g, c.b));
    c -= x < 0.08 ? x - 6.25 * x * x : 0.04;
    float peak = max(c.r, max(c.g, c.b));
    const float start = 0.76, d = 0.24;
    if (peak < start) return c;
    float top = 1.0 - d * d / (peak + d - start);
    c *= top / peak;
    float g = 1.0 - 1.0 / (0.15 * (peak - top) + 1.0);
    return mix(c, vec3(top), g);
}

vec3 light(vec3 n, vec3 v, vec3 l, vec3 c_diff, vec3 f0, float a, float nv)
{
    float nl = dot(n, l);
    if (nl <= 0.0) return vec3(0.0);
    vec3 h = normalize(l + v);
    float nh = max(dot(n, h), 0.0), vh = max(dot(v, h), 0.0);
    float a2 = a * a;
    float d = nh * nh * (a2 - 1.0) + 1.0;
    float D = a2 / (PI * d * d);
    float r1 = sqrt(a) + 1.0;
    float k = r1 * r1 / 8.0;
    float G = nv / (nv * (1.0 - k) + k) * (nl / (nl * (1.0 - k) + k));
    float m = 1.0 - vh, m2 = m * m;
    vec3 F = f0 + (1.0 - f0) * (m2 * m2 * m);
    return ((1.0 - F) * c_diff / PI + D * G * F / (4.0 * nv * nl)) * nl;
}

void main()
{
#ifndef MAREY_ALPHA_MASK
    if (MODE == 2) { // nothing to cut out: no texture to read
        o_color = u_flat_color;
        return;
    }
#endif
    vec4 base = u_base_color * v_color;
    if ((u_textures & 1) != 0) base *= texture(u_tex_base, uv(0));
    float alpha = base.a;
    if (u_alpha_mode == 1) {
#ifdef MAREY_ALPHA_MASK
        // Only in the program that MASK materials use: a shader that may discard loses
        // llvmpipe's early depth test, which the others keep.
        if (alpha < u_alpha_cutoff) discard; // the shadow and outline of a cut-out too
#endif
        alpha = 1.0;
    } else if (u_alpha_mode == 0) {
        alpha = 1.0;
    }
    if (MODE == 2) {
        o_color = u_flat_color;
        return;
    }
    alpha *= u_opacity;
    if (MODE == 3) {
        o_color = vec4(srgb_encode(base.rgb), alpha);
        return;
    }
    vec3 n;
    if (dot(v_normal, v_normal) > 1e-12) {
        n = normalize(v_normal);
        if (!gl_FrontFacing) n = -n; // two-sided lighting: thin sheets, open and double-sided meshes
    } else {
        // No normal: a mesh without NORMAL skinned on the GPU (the CPU paths compute one).
        // The glTF spec asks for flat normals then: the face's, from the screen-space
        // derivatives of the position, which face the viewer as the flipped normal does.
        n = normalize(cross(dFdx(WORLD_POSITION), dFdy(WORLD_POSITION)));
    }
    if ((u_textures & 4) != 0) {
        vec2 t_uv = uv(2);
        vec3 tn = texture(u_tex_normal, t_uv).xyz * 2.0 - 1.0;
        tn.xy *= u_normal_scale;
        vec3 t, b;
#ifndef MAREY_SKINNED
        if (u_has_tangents != 0) {
            t = v_tangent.xyz - n * dot(n, v_tangent.xyz);
            t = dot(t, t) > 1e-20 ? normalize(t) : vec3(0.0);
            b = cross(n, t) * (v_tangent.w < 0.0 ? -1.0 : 1.0);
        } else
#endif
        {
            // The cotangent frame from the screen-space derivatives of the position and uv.
            vec3 dp1 = dFdx(WORLD_POSITION), dp2 = dFdy(WORLD_POSITION);
            vec2 duv1 = dFdx(t_uv), duv2 = dFdy(t_uv);
            vec3 dp2perp = cross(dp2, n), dp1perp = cross(n, dp1);
            t = dp2perp * duv1.x + dp1perp * duv2.x;
            b = -(dp2perp * duv1.y + dp1perp * duv2.y); // towards decreasing v: glTF's +Y is up the image
            float m = max(dot(t, t), dot(b, b));
            float s = m > 1e-30 ? inversesqrt(m) : 0.0;
            t *= s;
            b *= s;
        }
        vec3 m = t * tn.x + b * tn.y + n * tn.z;
        if (dot(m, m) > 1e-20) n = normalize(m);
    }
    vec3 l = normalize(u_light_dir);
    if (MODE == 4) {
        vec3 fill_dir = normalize(vec3(-l.x, 0.45, -l.z));
        vec3 A = 0.5 * (SKY + GROUND), B = 0.5 * (SKY - GROUND);
        vec3 e = KEY * max(dot(n, l), 0.0) / PI + FILL * max(dot(n, fill_dir), 0.0) / PI + A + (2.0 / 3.0) * B * n.y;
        o_color = vec4(srgb_encode(tone_map(base.rgb * e)), alpha);
        return;
    }
    if (MODE == 1) {
        float tone = dot(n, l) > 0.25 ? 1.0 : 0.6;
        o_color = vec4(pow(clamp(base.rgb * tone, 0.0, 1.0), vec3(1.0 / 2.2)), alpha); // the 2.2 gamma of the ink look
        return;
    }
    float metallic = u_metal_rough.x, rough = u_metal_rough.y;
    if ((u_textures & 2) != 0) {
        vec4 mr = texture(u_tex_mr, uv(1));
        rough *= mr.g;
        metallic *= mr.b;
    }
    metallic = clamp(metallic, 0.0, 1.0);
    rough = clamp(rough, 0.045, 1.0);
    vec3 v = dot(u_view_dir, u_view_dir) > 0.0 ? u_view_dir : normalize(u_eye - WORLD_POSITION);
    float nv = max(dot(n, v), 1e-4);
    vec3 c_diff = base.rgb * (1.0 - metallic);
    vec3 f0 = mix(vec3(0.04), base.rgb, metallic);
    float a = rough * rough;
    vec3 fill_dir = normalize(vec3(-l.x, 0.45, -l.z));
    // The fill is diffuse only: its highlight would be faint, and llvmpipe pays for each GGX term.
    vec3 c = KEY * light(n, v, l, c_diff, f0, a, nv) + FILL * (c_diff / PI) * max(dot(n, fill_dir), 0.0);
    // Ambient.
    vec3 A = 0.5 * (SKY + GROUND), B = 0.5 * (SKY - GROUND);
    vec3 irradiance = A + (2.0 / 3.0) * B * n.y; // E(n) / π
    vec3 r = reflect(-v, n);
    vec3 prefiltered = A + B * r.y * mix(1.0, 2.0 / 3.0, a);
    const vec4 c0 = vec4(-1.0, -0.0275, -0.572, 0.022);
    const vec4 c1 = vec4(1.0, 0.0425, 1.04, -0.04);
    vec4 rr = rough * c0 + c1;
    float a004 = min(rr.x * rr.x, exp2(-9.28 * nv)) * rr.x + rr.y;
    vec2 ab = vec2(-1.04, 1.04) * a004 + rr.zw;
    vec3 ambient = c_diff * irradiance + prefiltered * (f0 * ab.x + ab.y);
    if ((u_textures & 8) != 0)
        ambient *= 1.0 + u_occlusion_strength * (texture(u_tex_occlusion, uv(3)).r - 1.0);
    c += ambient;
    vec3 e = u_emissive;
    if ((u_textures & 16) != 0) e *= texture(u_tex_emissive, uv(4)).rgb;
    c += e;
    o_color = vec4(srgb_encode(tone_map(c)), alpha);
}
