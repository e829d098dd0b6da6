#version 300 es
// Mesh fragment stage. u_mode: 0 shaded (Blinn-Phong key light + sky/ground hemisphere
// fill), 1 ink-and-paint fill (two flat tones), 2 a flat colour (outlines, shadows), 3 unlit
// (the surface's own colour, gamma-encoded, no light).
// Vertex colours are linear; the output is gamma-encoded for display.
precision highp float;
precision highp int;
#ifdef MAREY_SKINNED
// With the skinning vertex shaders (skin_lbs_vert, skin_dqs_vert) as the vertex stage.
in vec3 v_position;
in vec3 v_normal;
uniform vec4 u_base_color;
#define WORLD_POSITION v_position
#define BASE_COLOR u_base_color
#else
in vec3 v_world;
in vec3 v_normal;
in vec4 v_color;
#define WORLD_POSITION v_world
#define BASE_COLOR v_color
#endif
uniform int u_mode;
uniform vec4 u_flat_color;
uniform vec3 u_light_dir;
uniform vec3 u_eye;
uniform float u_opacity;
out vec4 o_color;
void main()
{
    if (u_mode == 2) {
        o_color = u_flat_color;
        return;
    }
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n; // two-sided lighting: thin sheets and open meshes
    vec3 l = normalize(u_light_dir);
    vec3 base = BASE_COLOR.rgb;
    float alpha = BASE_COLOR.a * u_opacity;
    if (u_mode == 3) {
        o_color = vec4(pow(clamp(base, 0.0, 1.0), vec3(1.0 / 2.2)), alpha);
        return;
    }
    if (u_mode == 1) {
        float tone = dot(n, l) > 0.25 ? 1.0 : 0.6;
        o_color = vec4(pow(base * tone, vec3(1.0 / 2.2)), alpha);
        return;
    }
    vec3 v = normalize(u_eye - WORLD_POSITION);
    vec3 h = normalize(l + v);
    float diffuse = max(dot(n, l), 0.0);
    float hemi = 0.5 + 0.5 * n.y;
    vec3 fill = mix(vec3(0.30, 0.27, 0.24), vec3(0.58, 0.63, 0.72), hemi);
    float spec = pow(max(dot(n, h), 0.0), 40.0) * 0.22 * step(0.0, dot(n, l));
    vec3 c = base * (0.55 * fill + 0.80 * diffuse * vec3(1.0, 0.96, 0.90)) + vec3(spec);
    o_color = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), alpha);
}
