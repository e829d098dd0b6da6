/* Retargeting, part 1: the humanoid roles of a skeleton (by name, then by topology) and
 * the map between two skeletons. The transfer itself is in retarget.c. */
#include "marey/kinematics.h"
#include "marey/retarget.h"

#include "internal.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const role_names[MAREY_RETARGET_ROLE_COUNT] = {
    "none", "hips", "spine", "neck", "head",
    "left shoulder", "left upper arm", "left lower arm", "left hand",
    "right shoulder", "right upper arm", "right lower arm", "right hand",
    "left upper leg", "left lower leg", "left foot", "left toes",
    "right upper leg", "right lower leg", "right foot", "right toes"};

const char *marey_retarget_role_name(marey_retarget_role role)
{
    return (unsigned)role < MAREY_RETARGET_ROLE_COUNT ? role_names[role] : NULL;
}

const char *marey_retarget_match_name(marey_retarget_match match)
{
    static const char *const n[] = {"none", "name", "topology", "map"};
    return (unsigned)match < 4 ? n[match] : NULL;
}

/* ---- names ---------------------------------------------------------------------------
 * A name is cut into lower-case words at separators (_ - . space), camel-case humps
 * ("LeftUpLeg" → left up leg, "LHipJoint" → l hip joint) and digits; a namespace
 * ("mixamorig:", "Armature|") is dropped first. Side words (left, right, l, r, and the
 * l/r glued to a CMU ASF word: "lfemur") give the side; the rest, joined, is looked up
 * in the table below. Names with a word that marks a helper (end, nub, twist, roll, ik,
 * ...) get no role. */

enum { SIDE_NONE = 0, SIDE_LEFT, SIDE_RIGHT };

/* A role class: the role for the left side (or the only one), and the offset to the
 * right side's role. */
typedef struct name_entry {
    const char *base;
    uint8_t role;     /* left-side (or middle) role */
    uint8_t priority; /* higher wins when two joints claim the role */
    bool sided;       /* needs a side */
} name_entry;

#define R(x) MAREY_RETARGET_ROLE_##x
static const name_entry name_table[] = {
    {"hips", R(HIPS), 3, false},        {"pelvis", R(HIPS), 3, false},
    {"hip", R(HIPS), 2, false},         {"root", R(HIPS), 1, false},
    {"spine", R(SPINE), 2, false},      {"chest", R(SPINE), 2, false},
    {"upperchest", R(SPINE), 2, false}, {"lowerback", R(SPINE), 2, false},
    {"upperback", R(SPINE), 2, false},  {"thorax", R(SPINE), 2, false},
    {"torso", R(SPINE), 2, false},      {"abdomen", R(SPINE), 2, false},
    {"neck", R(NECK), 2, false},        {"lowerneck", R(NECK), 2, false},
    {"upperneck", R(NECK), 2, false},   {"head", R(HEAD), 2, false},
    {"shoulder", R(LEFT_SHOULDER), 2, true},  {"clavicle", R(LEFT_SHOULDER), 2, true},
    {"collar", R(LEFT_SHOULDER), 2, true},    {"clav", R(LEFT_SHOULDER), 2, true},
    {"arm", R(LEFT_UPPER_ARM), 2, true},      {"upperarm", R(LEFT_UPPER_ARM), 2, true},
    {"uparm", R(LEFT_UPPER_ARM), 2, true},    {"humerus", R(LEFT_UPPER_ARM), 2, true},
    {"forearm", R(LEFT_LOWER_ARM), 2, true},  {"lowerarm", R(LEFT_LOWER_ARM), 2, true},
    {"lowarm", R(LEFT_LOWER_ARM), 2, true},   {"elbow", R(LEFT_LOWER_ARM), 2, true},
    {"radius", R(LEFT_LOWER_ARM), 2, true},   {"hand", R(LEFT_HAND), 2, true},
    {"wrist", R(LEFT_HAND), 2, true},
    {"upleg", R(LEFT_UPPER_LEG), 2, true},    {"upperleg", R(LEFT_UPPER_LEG), 2, true},
    {"thigh", R(LEFT_UPPER_LEG), 2, true},    {"femur", R(LEFT_UPPER_LEG), 2, true},
    {"hip", R(LEFT_UPPER_LEG), 1, true},
    {"leg", R(LEFT_LOWER_LEG), 2, true},      {"lowerleg", R(LEFT_LOWER_LEG), 2, true},
    {"lowleg", R(LEFT_LOWER_LEG), 2, true},   {"calf", R(LEFT_LOWER_LEG), 2, true},
    {"shin", R(LEFT_LOWER_LEG), 2, true},     {"knee", R(LEFT_LOWER_LEG), 2, true},
    {"tibia", R(LEFT_LOWER_LEG), 2, true},
    {"foot", R(LEFT_FOOT), 2, true},          {"ankle", R(LEFT_FOOT), 2, true},
    {"toe", R(LEFT_TOES), 2, true},           {"toes", R(LEFT_TOES), 2, true},
    {"toebase", R(LEFT_TOES), 2, true},       {"ball", R(LEFT_TOES), 2, true},
};
#undef R

/* CMU ASF words that carry a glued l/r ("lfemur", "rtibia"). */
static const char *const asf_words[] = {"femur", "tibia", "foot", "toes", "humerus", "radius",
                                        "wrist", "hand", "clavicle", "hipjoint", "fingers",
                                        "thumb", "hip", "shoulder", "elbow", "knee", "ankle"};

/* Words of helper joints: no role. */
static const char *const helper_words[] = {"end", "nub", "site", "twist", "roll", "ik", "pole",
                                           "helper", "target", "ctrl", "null", "dummy",
                                           "top", "tip", "eye", "jaw", "index", "middle",
                                           "ring", "pinky", "thumb", "finger", "fingers",
                                           "metacarpal", "mch", "org", "prop", "weapon"};
/* Words dropped before the lookup (prefixes of conventions). */
static const char *const noise_words[] = {"mixamorig", "bip", "bip01", "bip001", "j", "def",
                                          "c", "b", "bone", "jnt", "joint", "bn", "sk", "cc",
                                          "base"};

static bool in_list(const char *w, const char *const *list, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (strcmp(w, list[i]) == 0) return true;
    return false;
}
#define IN(w, list) in_list((w), (list), sizeof(list) / sizeof(list[0]))

#define WORD_MAX 16
#define WORDS_MAX 12

typedef struct parsed_name {
    int side;
    bool helper;
    char base[64]; /* the remaining words, joined */
    bool mixamo;   /* had the mixamorig prefix */
} parsed_name;

static void parse_name(const char *name, parsed_name *p)
{
    memset(p, 0, sizeof *p);
    if (!name) return;
    if (strncmp(name, "mixamorig", 9) == 0) p->mixamo = true;
    /* Drop a namespace. */
    const char *s = name;
    for (const char *c = name; *c; c++)
        if (*c == ':' || *c == '|') s = c + 1;
    char words[WORDS_MAX][WORD_MAX];
    int nw = 0;
    size_t n = strlen(s);
    char cur[WORD_MAX];
    size_t cl = 0;
    for (size_t i = 0; i <= n && nw < WORDS_MAX; i++) {
        char c = i < n ? s[i] : '\0';
        bool sep = c == '\0' || c == '_' || c == '-' || c == '.' || c == ' ';
        bool boundary = false;
        if (!sep && cl > 0) {
            char prev = s[i - 1];
            if (isupper((unsigned char)c) &&
                (islower((unsigned char)prev) || isdigit((unsigned char)prev) ||
                 (isupper((unsigned char)prev) && i + 1 < n && islower((unsigned char)s[i + 1]))))
                boundary = true;
            if (isdigit((unsigned char)c) != isdigit((unsigned char)prev)) boundary = true;
        }
        if ((sep || boundary) && cl > 0) {
            cur[cl] = '\0';
            memcpy(words[nw++], cur, cl + 1);
            cl = 0;
            if (nw >= WORDS_MAX) break;
        }
        if (!sep && cl + 1 < WORD_MAX) cur[cl++] = (char)tolower((unsigned char)c);
    }
    size_t bl = 0;
    for (int i = 0; i < nw; i++) {
        char *w = words[i];
        if (isdigit((unsigned char)w[0])) continue;
        if (strcmp(w, "left") == 0 || strcmp(w, "l") == 0) {
            p->side = SIDE_LEFT;
            continue;
        }
        if (strcmp(w, "right") == 0 || strcmp(w, "r") == 0) {
            p->side = SIDE_RIGHT;
            continue;
        }
        if ((w[0] == 'l' || w[0] == 'r') && IN(w + 1, asf_words)) {
            p->side = w[0] == 'l' ? SIDE_LEFT : SIDE_RIGHT;
            w++;
        }
        if (IN(w, helper_words)) p->helper = true;
        if (IN(w, noise_words)) continue;
        size_t wl = strlen(w);
        if (bl + wl + 1 < sizeof p->base) {
            memcpy(p->base + bl, w, wl + 1);
            bl += wl;
        }
    }
}

/* The role a name gives (NONE when none), with its priority. */
static uint8_t role_of_name(const char *name, uint8_t *priority)
{
    parsed_name p;
    parse_name(name, &p);
    *priority = 0;
    if (p.helper || !p.base[0]) return MAREY_RETARGET_ROLE_NONE;
    for (size_t i = 0; i < sizeof name_table / sizeof name_table[0]; i++) {
        const name_entry *e = &name_table[i];
        if (strcmp(e->base, p.base) != 0) continue;
        if (e->sided != (p.side != SIDE_NONE)) continue;
        *priority = e->priority;
        if (!e->sided || p.side == SIDE_LEFT) return e->role;
        /* Each right-side role follows its left one by 4 (the enum's order). */
        return (uint8_t)(e->role + 4);
    }
    return MAREY_RETARGET_ROLE_NONE;
}

static const char *guess_convention(const marey_skeleton *s)
{
    if (!s->names) return "none";
    bool any = false;
    for (uint32_t i = 0; i < s->joint_count; i++) {
        const char *n = s->names[i];
        if (!n) continue;
        if (strncmp(n, "mixamorig", 9) == 0) return "mixamo";
        if (strncmp(n, "J_Bip_", 6) == 0) return "vrm";
        if (strncmp(n, "Bip01", 5) == 0 || strncmp(n, "Bip001", 6) == 0) return "biped";
        if (strcmp(n, "thigh_l") == 0 || strcmp(n, "upperarm_l") == 0) return "unreal";
        if (strcmp(n, "lfemur") == 0 || strcmp(n, "lhumerus") == 0) return "cmu-asf";
        if (strcmp(n, "LHipJoint") == 0) return "cmu-bvh";
        if (strcmp(n, "leftUpperLeg") == 0 || strcmp(n, "leftUpperArm") == 0) return "vrm";
        if (strcmp(n, "LeftUpLeg") == 0 || strcmp(n, "LeftForeArm") == 0) any = true;
    }
    return any ? "humanik" : "generic";
}

/* ---- topology ------------------------------------------------------------------------ */

typedef struct topo {
    const marey_skeleton *s;
    marey_vec3 *pos;      /* rest model positions */
    uint32_t *size;       /* subtree sizes */
    int32_t *big_child;   /* the child with the largest subtree, or -1 */
    uint32_t *child_count;
} topo;

/* The chain below j: j, then the child with the largest subtree, until a leaf or
 * `stop_at_branch` and a joint with several children. Returns its length (<= max). */
static uint32_t chain_of(const topo *t, uint32_t j, uint32_t *out, uint32_t max, bool stop_at_branch)
{
    uint32_t n = 0;
    int32_t k = (int32_t)j;
    while (k >= 0 && n < max) {
        out[n++] = (uint32_t)k;
        if (stop_at_branch && t->child_count[k] > 1) break;
        k = t->big_child[k];
    }
    return n;
}

/* In a limb chain, the three joints (start of the two longest consecutive segments) and
 * the one after them: upper, lower, end, tip (-1 when none). */
static bool limb_joints(const topo *t, const uint32_t *c, uint32_t n, int32_t out[4])
{
    if (n < 3) return false;
    float best = -1;
    uint32_t bi = 0;
    for (uint32_t i = 0; i + 2 < n; i++) {
        float l = marey_vec3_distance(t->pos[c[i]], t->pos[c[i + 1]]) +
                  marey_vec3_distance(t->pos[c[i + 1]], t->pos[c[i + 2]]);
        if (l > best * 1.02f) best = l, bi = i; /* ties: the one nearer the body */
    }
    out[0] = (int32_t)c[bi], out[1] = (int32_t)c[bi + 1], out[2] = (int32_t)c[bi + 2];
    out[3] = bi + 3 < n ? (int32_t)c[bi + 3] : -1;
    return true;
}

static void set_role(marey_retarget_roles *r, int32_t j, uint8_t role)
{
    if (j < 0 || r->joint[role] >= 0 || r->role[j] != MAREY_RETARGET_ROLE_NONE) return;
    r->role[j] = role;
    r->how[j] = MAREY_RETARGET_MATCH_TOPOLOGY;
    r->joint[role] = j;
}

/* Fills the roles names did not give from the tree's shape (docs/retarget.md):
 *   hips: the first joint with at least three children whose subtrees have two joints or
 *         more (or the named hips);
 *   legs: of the hips' branches, the two that reach lowest; forward is where the toes
 *         point from the feet (without toes: +Z, the glTF convention, or −Y when up is
 *         Z), and the left leg is the one on the side of up × forward;
 *   spine: the remaining branch, followed up to the joint where it branches (the chest);
 *   arms: the chest's two branches that go most sideways; the neck chain: the one that
 *         goes most up, its last joint before a leaf being the head;
 *   each limb: the two longest consecutive segments of its chain. */
static void topology_roles(const marey_skeleton *s, const marey_vec3 *pos, marey_vec3 up,
                           uint32_t *scratch, marey_retarget_roles *r)
{
    uint32_t n = s->joint_count;
    topo t = {s, (marey_vec3 *)pos, scratch, (int32_t *)(scratch + n), scratch + 2 * n};
    uint32_t *chain = scratch + 3 * n;
    for (uint32_t i = 0; i < n; i++) t.size[i] = 1, t.big_child[i] = -1, t.child_count[i] = 0;
    for (uint32_t i = n; i-- > 0;) {
        int32_t p = s->parents[i];
        if (p < 0) continue;
        t.size[p] += t.size[i];
        t.child_count[p]++;
        if (t.big_child[p] < 0 || t.size[i] > t.size[t.big_child[p]]) t.big_child[p] = (int32_t)i;
    }
    int32_t hips = r->joint[MAREY_RETARGET_ROLE_HIPS];
    if (hips < 0) {
        for (uint32_t i = 0; i < n && hips < 0; i++) {
            uint32_t branches = 0;
            for (uint32_t k = i + 1; k < n; k++)
                if (s->parents[k] == (int32_t)i && t.size[k] >= 2) branches++;
            if (branches >= 3) hips = (int32_t)i;
        }
        if (hips < 0) return;
        set_role(r, hips, MAREY_RETARGET_ROLE_HIPS);
    }
    marey_vec3 forward = fabsf(up.z) < 0.7f ? marey_vec3_make(0, 0, 1) : marey_vec3_make(0, -1, 0);
    marey_vec3 left = marey_vec3_normalize(marey_vec3_cross(up, forward));
    /* The hips' branches: lowest reach (legs) and the rest. */
    int32_t legs[2] = {-1, -1}, spine = -1;
    float low[2] = {INFINITY, INFINITY};
    float hip_h = marey_vec3_dot(pos[hips], up);
    for (uint32_t k = (uint32_t)hips + 1; k < n; k++) {
        if (s->parents[k] != hips || t.size[k] < 2) continue;
        float m = INFINITY;
        for (uint32_t d = k; d < n; d++)
            if (marey_skeleton_is_descendant(s, d, k)) m = fminf(m, marey_vec3_dot(pos[d], up) - hip_h);
        if (m < low[0]) {
            low[1] = low[0], legs[1] = legs[0];
            low[0] = m, legs[0] = (int32_t)k;
        } else if (m < low[1]) {
            low[1] = m, legs[1] = (int32_t)k;
        }
    }
    for (uint32_t k = (uint32_t)hips + 1; k < n; k++)
        if (s->parents[k] == hips && t.size[k] >= 2 && (int32_t)k != legs[0] && (int32_t)k != legs[1] &&
            (spine < 0 || t.size[k] > t.size[spine]))
            spine = (int32_t)k;
    if (legs[1] >= 0) {
        uint32_t c0[64], c1[64];
        uint32_t n0 = chain_of(&t, (uint32_t)legs[0], c0, 64, false);
        uint32_t n1 = chain_of(&t, (uint32_t)legs[1], c1, 64, false);
        int32_t j0[4], j1[4];
        if (limb_joints(&t, c0, n0, j0) && limb_joints(&t, c1, n1, j1)) {
            /* Forward: where the toes point from the feet (when there are toes). */
            marey_vec3 f = marey_vec3_make(0, 0, 0);
            if (j0[3] >= 0) f = marey_vec3_add(f, marey_vec3_sub(pos[j0[3]], pos[j0[2]]));
            if (j1[3] >= 0) f = marey_vec3_add(f, marey_vec3_sub(pos[j1[3]], pos[j1[2]]));
            f = marey_vec3_sub(f, marey_vec3_scale(up, marey_vec3_dot(f, up)));
            if (marey_vec3_length(f) > 1e-6f * marey_vec3_distance(pos[j0[0]], pos[j0[2]])) {
                forward = marey_vec3_normalize(f);
                left = marey_vec3_normalize(marey_vec3_cross(up, forward));
            }
            /* Left: the leg on the character's left (up × forward). */
            bool first_left = marey_vec3_dot(pos[j0[0]], left) >= marey_vec3_dot(pos[j1[0]], left);
            const int32_t *jl = first_left ? j0 : j1, *jr = first_left ? j1 : j0;
            set_role(r, jl[0], MAREY_RETARGET_ROLE_LEFT_UPPER_LEG);
            set_role(r, jl[1], MAREY_RETARGET_ROLE_LEFT_LOWER_LEG);
            set_role(r, jl[2], MAREY_RETARGET_ROLE_LEFT_FOOT);
            if (jl[3] >= 0) set_role(r, jl[3], MAREY_RETARGET_ROLE_LEFT_TOES);
            set_role(r, jr[0], MAREY_RETARGET_ROLE_RIGHT_UPPER_LEG);
            set_role(r, jr[1], MAREY_RETARGET_ROLE_RIGHT_LOWER_LEG);
            set_role(r, jr[2], MAREY_RETARGET_ROLE_RIGHT_FOOT);
            if (jr[3] >= 0) set_role(r, jr[3], MAREY_RETARGET_ROLE_RIGHT_TOES);
        }
    }
    if (spine < 0) return;
    /* The spine chain up to the branching chest. */
    uint32_t sn = chain_of(&t, (uint32_t)spine, chain, n, true);
    uint32_t chest = chain[sn - 1];
    if (r->spine_count == 0) {
        for (uint32_t i = 0; i < sn; i++) {
            if (r->role[chain[i]] != MAREY_RETARGET_ROLE_NONE) continue;
            r->role[chain[i]] = MAREY_RETARGET_ROLE_SPINE;
            r->how[chain[i]] = MAREY_RETARGET_MATCH_TOPOLOGY;
        }
    }
    /* The chest's branches: the one that goes most up is the neck; of the others, the
     * one whose end lies farthest on the left is the left arm, farthest right the right. */
    int32_t neck = -1, arm_l = -1, arm_r = -1;
    float best_up = -INFINITY, best_l = 0, best_r = 0;
    for (uint32_t k = chest + 1; k < n; k++) {
        if (s->parents[k] != (int32_t)chest) continue;
        uint32_t c[64];
        uint32_t cn = chain_of(&t, k, c, 64, false);
        float u = marey_vec3_dot(marey_vec3_sub(pos[c[cn - 1]], pos[chest]), up);
        if (u > best_up) best_up = u, neck = (int32_t)k;
    }
    for (uint32_t k = chest + 1; k < n; k++) {
        if (s->parents[k] != (int32_t)chest || (int32_t)k == neck || t.size[k] < 3) continue;
        uint32_t c[64];
        uint32_t cn = chain_of(&t, k, c, 64, false);
        float sd = marey_vec3_dot(marey_vec3_sub(pos[c[cn - 1]], pos[chest]), left);
        if (sd > best_l) best_l = sd, arm_l = (int32_t)k;
        if (-sd > best_r) best_r = -sd, arm_r = (int32_t)k;
    }
    for (int side = 0; side < 2; side++) {
        int32_t a = side ? arm_r : arm_l;
        if (a < 0) continue;
        uint32_t c[64];
        uint32_t cn = chain_of(&t, (uint32_t)a, c, 64, false);
        int32_t j[4];
        if (!limb_joints(&t, c, cn, j)) continue;
        uint8_t base = side ? MAREY_RETARGET_ROLE_RIGHT_SHOULDER : MAREY_RETARGET_ROLE_LEFT_SHOULDER;
        if (j[0] != (int32_t)c[0]) set_role(r, (int32_t)c[0], base);
        set_role(r, j[0], (uint8_t)(base + 1));
        set_role(r, j[1], (uint8_t)(base + 2));
        set_role(r, j[2], (uint8_t)(base + 3));
    }
    if (neck >= 0 && r->neck_count == 0 && r->joint[MAREY_RETARGET_ROLE_HEAD] < 0) {
        uint32_t c[64];
        uint32_t cn = chain_of(&t, (uint32_t)neck, c, 64, false);
        /* A leaf at the end is the head's end site. */
        if (cn >= 3 && t.child_count[c[cn - 1]] == 0) cn--;
        if (cn >= 2) {
            for (uint32_t i = 0; i + 1 < cn; i++)
                if (r->role[c[i]] == MAREY_RETARGET_ROLE_NONE) {
                    r->role[c[i]] = MAREY_RETARGET_ROLE_NECK;
                    r->how[c[i]] = MAREY_RETARGET_MATCH_TOPOLOGY;
                }
            set_role(r, (int32_t)c[cn - 1], MAREY_RETARGET_ROLE_HEAD);
        }
    }
}

/* Chain indices of SPINE and NECK joints, counted up from the hips in index order
 * (parents first), and the chains' first joints. */
static void number_chains(const marey_skeleton *s, marey_retarget_roles *r)
{
    r->spine_count = r->neck_count = 0;
    r->joint[MAREY_RETARGET_ROLE_SPINE] = r->joint[MAREY_RETARGET_ROLE_NECK] = -1;
    for (uint32_t i = 0; i < s->joint_count; i++) {
        uint8_t role = r->role[i];
        if (role == MAREY_RETARGET_ROLE_SPINE) {
            if (r->joint[role] < 0) r->joint[role] = (int32_t)i;
            r->chain_index[i] = (uint8_t)(r->spine_count < 255 ? r->spine_count : 255);
            r->spine_count++;
        } else if (role == MAREY_RETARGET_ROLE_NECK) {
            if (r->joint[role] < 0) r->joint[role] = (int32_t)i;
            r->chain_index[i] = (uint8_t)(r->neck_count < 255 ? r->neck_count : 255);
            r->neck_count++;
        }
    }
}

marey_result marey_retarget_roles_find(const marey_skeleton *s, marey_arena *arena,
                                       marey_retarget_roles *out, marey_error *error)
{
    if (!s || !arena || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_retarget_roles_find: NULL argument");
    memset(out, 0, sizeof *out);
    marey_result r = marey_skeleton_validate(s, error);
    if (r != MAREY_OK) return r;
    uint32_t n = s->joint_count;
    out->joint_count = n;
    out->role = marey_arena_array(arena, n ? n : 1, 1);
    out->how = marey_arena_array(arena, n ? n : 1, 1);
    out->chain_index = marey_arena_array(arena, n ? n : 1, 1);
    /* Scratch: positions, then 3n + n words for the topology pass. */
    marey_arena scratch;
    marey_arena_init(&scratch, &arena->allocator, 0);
    marey_transform *rest_w = marey_arena_array(&scratch, n ? n : 1, sizeof *rest_w);
    marey_vec3 *pos = marey_arena_array(&scratch, n ? n : 1, sizeof *pos);
    uint32_t *words = marey_arena_array(&scratch, 4 * (size_t)(n ? n : 1), sizeof *words);
    uint8_t *prio = marey_arena_array(&scratch, n ? n : 1, 1);
    if (!out->role || !out->how || !out->chain_index || !rest_w || !pos || !words || !prio) {
        marey_result fr = !out->role || !out->how || !out->chain_index ? mareyi_arena_failure(arena)
                                                                         : mareyi_arena_failure(&scratch);
        marey_arena_reset(&scratch);
        memset(out, 0, sizeof *out);
        return mareyi_fail(error, fr, "retarget: out of memory finding the roles of %u joints", n);
    }
    for (int k = 0; k < MAREY_RETARGET_ROLE_COUNT; k++) out->joint[k] = -1;
    for (uint32_t i = 0; i < n; i++) {
        int32_t p = s->parents[i];
        rest_w[i] = p < 0 ? s->rest[i] : marey_transform_mul(rest_w[p], s->rest[i]);
        pos[i] = rest_w[i].translation;
    }
    /* Names: each single role goes to the joint with the highest priority, then the one
     * nearest the root (lowest index: parents come first). */
    uint32_t named = 0;
    for (uint32_t i = 0; s->names && i < n; i++) {
        uint8_t pr;
        uint8_t role = role_of_name(s->names[i], &pr);
        if (role == MAREY_RETARGET_ROLE_NONE) continue;
        named++;
        if (role == MAREY_RETARGET_ROLE_SPINE || role == MAREY_RETARGET_ROLE_NECK) {
            out->role[i] = role;
            out->how[i] = MAREY_RETARGET_MATCH_NAME;
            continue;
        }
        int32_t cur = out->joint[role];
        if (cur >= 0 && prio[cur] >= pr) continue;
        if (cur >= 0) out->role[cur] = MAREY_RETARGET_ROLE_NONE, out->how[cur] = 0;
        out->joint[role] = (int32_t)i;
        out->role[i] = role;
        out->how[i] = MAREY_RETARGET_MATCH_NAME;
        prio[i] = pr;
    }
    /* A chain joint above the hips (a "root" spine) is not part of the body's chain. */
    int32_t hips = out->joint[MAREY_RETARGET_ROLE_HIPS];
    for (uint32_t i = 0; i < n; i++)
        if ((out->role[i] == MAREY_RETARGET_ROLE_SPINE || out->role[i] == MAREY_RETARGET_ROLE_NECK) &&
            (hips < 0 || !marey_skeleton_is_descendant(s, i, (uint32_t)hips) || (int32_t)i == hips))
            out->role[i] = MAREY_RETARGET_ROLE_NONE, out->how[i] = 0;
    number_chains(s, out);
    out->convention = named ? guess_convention(s) : "none";
    bool missing = false;
    for (int k = MAREY_RETARGET_ROLE_HIPS; k < MAREY_RETARGET_ROLE_COUNT; k++)
        if (out->joint[k] < 0 && k != MAREY_RETARGET_ROLE_LEFT_TOES && k != MAREY_RETARGET_ROLE_RIGHT_TOES &&
            k != MAREY_RETARGET_ROLE_LEFT_SHOULDER && k != MAREY_RETARGET_ROLE_RIGHT_SHOULDER)
            missing = true;
    if (missing && n > 0) {
        topology_roles(s, pos, marey_vec3_make(0, 1, 0), words, out);
        number_chains(s, out);
    }
    marey_arena_reset(&scratch);
    return MAREY_OK;
}

static const uint8_t required_roles[] = {
    MAREY_RETARGET_ROLE_HIPS,           MAREY_RETARGET_ROLE_LEFT_UPPER_LEG,
    MAREY_RETARGET_ROLE_LEFT_LOWER_LEG, MAREY_RETARGET_ROLE_LEFT_FOOT,
    MAREY_RETARGET_ROLE_RIGHT_UPPER_LEG, MAREY_RETARGET_ROLE_RIGHT_LOWER_LEG,
    MAREY_RETARGET_ROLE_RIGHT_FOOT};

marey_result marey_retarget_roles_check(const marey_retarget_roles *roles, const char *which,
                                        marey_error *error)
{
    if (!roles) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_retarget_roles_check: NULL roles");
    char missing[256] = "";
    size_t len = 0;
    for (size_t i = 0; i < sizeof required_roles; i++) {
        if (roles->joint[required_roles[i]] >= 0) continue;
        int w = snprintf(missing + len, sizeof missing - len, "%s%s", len ? ", " : "",
                         role_names[required_roles[i]]);
        if (w > 0 && (size_t)w < sizeof missing - len) len += (size_t)w;
    }
    if (!len) return MAREY_OK;
    return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "no humanoid found in the %s skeleton: missing %s",
                       which ? which : "", missing);
}

marey_result marey_retarget_map_auto(const marey_skeleton *source, const marey_skeleton *target,
                                     marey_arena *arena, marey_retarget_map *out, marey_error *error)
{
    if (!source || !target || !arena || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_retarget_map_auto: NULL argument");
    memset(out, 0, sizeof *out);
    marey_result r = marey_retarget_roles_find(source, arena, &out->source_roles, error);
    if (r == MAREY_OK) r = marey_retarget_roles_find(target, arena, &out->target_roles, error);
    if (r != MAREY_OK) return r;
    uint32_t n = target->joint_count;
    out->target_joint_count = n;
    out->source = marey_arena_array(arena, n ? n : 1, sizeof *out->source);
    out->how = marey_arena_array(arena, n ? n : 1, 1);
    if (!out->source || !out->how) {
        marey_result fr = mareyi_arena_failure(arena);
        memset(out, 0, sizeof *out);
        return mareyi_fail(error, fr, "retarget: out of memory for a map of %u joints", n);
    }
    const marey_retarget_roles *sr = &out->source_roles, *tr = &out->target_roles;
    for (uint32_t k = 0; k < n; k++) {
        out->source[k] = -1;
        uint8_t role = tr->role[k];
        if (role == MAREY_RETARGET_ROLE_NONE) continue;
        int32_t j = -1;
        if (role == MAREY_RETARGET_ROLE_SPINE || role == MAREY_RETARGET_ROLE_NECK) {
            uint32_t tn = role == MAREY_RETARGET_ROLE_SPINE ? tr->spine_count : tr->neck_count;
            uint32_t sn = role == MAREY_RETARGET_ROLE_SPINE ? sr->spine_count : sr->neck_count;
            if (sn > 0 && tn > 0) {
                uint32_t want = (uint32_t)floor((double)(tr->chain_index[k] + 1) * sn / tn + 0.5);
                want = want > 0 ? want - 1 : 0;
                if (want >= sn) want = sn - 1;
                for (uint32_t i = 0; i < source->joint_count; i++)
                    if (sr->role[i] == role && sr->chain_index[i] == want) {
                        j = (int32_t)i;
                        break;
                    }
            }
        } else {
            j = sr->joint[role];
        }
        if (j < 0) continue;
        out->source[k] = j;
        out->how[k] = tr->how[k] == MAREY_RETARGET_MATCH_TOPOLOGY || sr->how[j] == MAREY_RETARGET_MATCH_TOPOLOGY
                          ? MAREY_RETARGET_MATCH_TOPOLOGY
                          : MAREY_RETARGET_MATCH_NAME;
    }
    r = marey_retarget_roles_check(sr, "source", error);
    if (r == MAREY_OK) r = marey_retarget_roles_check(tr, "target", error);
    return r;
}

marey_result marey_retarget_map_set(marey_retarget_map *map, const marey_skeleton *source,
                                    uint32_t target_joint, int32_t source_joint)
{
    if (!map || !source || target_joint >= map->target_joint_count || source_joint < -1 ||
        (source_joint >= 0 && (uint32_t)source_joint >= source->joint_count) ||
        map->source_roles.joint_count != source->joint_count)
        return MAREY_ERROR_INVALID_ARGUMENT;
    map->source[target_joint] = source_joint;
    map->how[target_joint] = MAREY_RETARGET_MATCH_MAP;
    marey_retarget_roles *tr = &map->target_roles;
    uint8_t old = tr->role[target_joint];
    uint8_t role = source_joint >= 0 ? map->source_roles.role[source_joint] : (uint8_t)MAREY_RETARGET_ROLE_NONE;
    /* The role follows the source, so the limbs of a map given by hand are found. */
    if (old != role) {
        if (old != MAREY_RETARGET_ROLE_NONE && tr->joint[old] == (int32_t)target_joint) tr->joint[old] = -1;
        if (role != MAREY_RETARGET_ROLE_NONE && role != MAREY_RETARGET_ROLE_SPINE &&
            role != MAREY_RETARGET_ROLE_NECK && tr->joint[role] >= 0 && tr->joint[role] != (int32_t)target_joint) {
            int32_t prev = tr->joint[role];
            tr->role[prev] = MAREY_RETARGET_ROLE_NONE;
        }
        tr->role[target_joint] = role;
        tr->how[target_joint] = MAREY_RETARGET_MATCH_MAP;
        if (role != MAREY_RETARGET_ROLE_NONE && role != MAREY_RETARGET_ROLE_SPINE && role != MAREY_RETARGET_ROLE_NECK)
            tr->joint[role] = (int32_t)target_joint;
        /* Renumber the chains (parents come first, so index order is chain order). */
        tr->spine_count = tr->neck_count = 0;
        tr->joint[MAREY_RETARGET_ROLE_SPINE] = tr->joint[MAREY_RETARGET_ROLE_NECK] = -1;
        for (uint32_t i = 0; i < tr->joint_count; i++) {
            uint8_t ro = tr->role[i];
            if (ro == MAREY_RETARGET_ROLE_SPINE) {
                if (tr->joint[ro] < 0) tr->joint[ro] = (int32_t)i;
                tr->chain_index[i] = (uint8_t)(tr->spine_count < 255 ? tr->spine_count : 255);
                tr->spine_count++;
            } else if (ro == MAREY_RETARGET_ROLE_NECK) {
                if (tr->joint[ro] < 0) tr->joint[ro] = (int32_t)i;
                tr->chain_index[i] = (uint8_t)(tr->neck_count < 255 ? tr->neck_count : 255);
                tr->neck_count++;
            }
        }
    }
    return MAREY_OK;
}

marey_result marey_retarget_map_check(const marey_retarget_map *map, const marey_skeleton *source,
                                      const marey_skeleton *target, marey_error *error)
{
    if (!map || !source || !target)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_retarget_map_check: NULL argument");
    if (map->target_joint_count != target->joint_count || !map->source || !map->how ||
        map->source_roles.joint_count != source->joint_count ||
        map->target_roles.joint_count != target->joint_count)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                           "the map is for %u target joints and roles of %u/%u joints; the skeletons have %u and %u",
                           map->target_joint_count, map->source_roles.joint_count,
                           map->target_roles.joint_count, source->joint_count, target->joint_count);
    for (uint32_t k = 0; k < map->target_joint_count; k++)
        if (map->source[k] < -1 || (map->source[k] >= 0 && (uint32_t)map->source[k] >= source->joint_count))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "the map sends target joint %u to source joint %d, out of range (%u joints)", k,
                               map->source[k], source->joint_count);
    int32_t th = map->target_roles.joint[MAREY_RETARGET_ROLE_HIPS];
    if (th < 0 || map->source[th] < 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                           "the map does not map the hips: %s", th < 0 ? "the target has no hips joint"
                                                                       : "the target's hips follow no source joint");
    return MAREY_OK;
}
