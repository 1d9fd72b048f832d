/* swimbench_player.h - reference player for swimbench stroke files (version 1).
 *
 * One header, C99, no dependencies beyond the C library.  It reads a
 * *.stroke.json file and returns the desired pose of the swimmer at a time
 * with given per-cycle perturbation weights, exactly as docs/stroke-format.md
 * specifies (and as swimbench's Python reference, sim/stroke.py, computes).
 *
 * In ONE C file:
 *     #define SWIMBENCH_PLAYER_IMPLEMENTATION
 *     #include "swimbench_player.h"
 * elsewhere just #include it.
 *
 *     char err[256];
 *     sb_stroke *s = sb_stroke_load("breaststroke.stroke.json", err, sizeof err);
 *     double w[SB_NUM_PERTURBATIONS] = {0};   // pitch_up, pitch_down, yaw_left, yaw_right, roll_left, roll_right
 *     double pose[SB_NUM_DOFS];               // degrees, in sb_dof_names order
 *     sb_desired_pose(s, 0.3, w, pose);
 *     sb_stroke_free(s);
 *
 * The pose is basic(phase) + sum_i w_i * perturbation_i(phase), phase =
 * time / period wrapped into [0, 1), not clamped to joint limits.
 *
 * A small JSON reader (sb_json_*) comes with it; the player's tests use it too.
 * Numbers are read with strtod, so keep LC_NUMERIC at "C" (the default) while loading.
 */
#ifndef SWIMBENCH_PLAYER_H
#define SWIMBENCH_PLAYER_H

#include <stddef.h>

#define SB_NUM_DOFS 33
#define SB_NUM_PERTURBATIONS 6
#define SB_FORMAT_VERSION 1

extern const char *const sb_dof_names[SB_NUM_DOFS];
extern const char *const sb_perturbation_names[SB_NUM_PERTURBATIONS];

typedef struct sb_stroke sb_stroke;

/* Load and validate a stroke file; NULL on error with a message in err. */
sb_stroke *sb_stroke_load(const char *path, char *err, size_t errlen);
/* The same from JSON text already in memory. */
sb_stroke *sb_stroke_parse(const char *json, char *err, size_t errlen);
void sb_stroke_free(sb_stroke *stroke);
double sb_stroke_period(const sb_stroke *stroke);
/* Desired pose (degrees, sb_dof_names order) at time_s with weights (NULL: all 0). */
void sb_desired_pose(const sb_stroke *stroke, double time_s, const double *weights, double *out_deg);

/* ---- the JSON reader ---- */
typedef enum { SB_JSON_NULL, SB_JSON_BOOL, SB_JSON_NUMBER, SB_JSON_STRING, SB_JSON_ARRAY, SB_JSON_OBJECT } sb_json_type;
typedef struct sb_json {
    sb_json_type type;
    double number;          /* NUMBER, and BOOL as 0/1 */
    char *string;           /* STRING */
    char *key;              /* the member's name inside an OBJECT */
    struct sb_json *items;  /* ARRAY elements or OBJECT members */
    size_t count;
} sb_json;

sb_json *sb_json_parse(const char *text, char *err, size_t errlen);
void sb_json_free(sb_json *value);
const sb_json *sb_json_get(const sb_json *object, const char *key); /* NULL if absent */
char *sb_read_file(const char *path, char *err, size_t errlen);       /* malloc'd text, NULL on error */

#endif /* SWIMBENCH_PLAYER_H */

#ifdef SWIMBENCH_PLAYER_IMPLEMENTATION

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const sb_dof_names[SB_NUM_DOFS] = {
    "lumbar_flex", "lumbar_bend", "lumbar_twist", "thorax_flex", "thorax_bend", "thorax_twist",
    "neck_flex", "neck_bend", "neck_twist",
    "shoulder_l_flex", "shoulder_l_abd", "shoulder_l_rot", "elbow_l_flex", "elbow_l_pron", "wrist_l_flex", "wrist_l_dev",
    "hip_l_flex", "hip_l_abd", "hip_l_rot", "knee_l_flex", "ankle_l_flex",
    "shoulder_r_flex", "shoulder_r_abd", "shoulder_r_rot", "elbow_r_flex", "elbow_r_pron", "wrist_r_flex", "wrist_r_dev",
    "hip_r_flex", "hip_r_abd", "hip_r_rot", "knee_r_flex", "ankle_r_flex",
};
const char *const sb_perturbation_names[SB_NUM_PERTURBATIONS] = {
    "pitch_up", "pitch_down", "yaw_left", "yaw_right", "roll_left", "roll_right",
};

enum { SB_STEP, SB_LINEAR, SB_SMOOTH };

typedef struct {
    size_t n;
    int cyclic;
    double *phase, *value;
    int *interp;
} sb_track;

struct sb_stroke {
    double period_s;
    sb_track tracks[1 + SB_NUM_PERTURBATIONS][SB_NUM_DOFS]; /* row 0 basic, then the perturbations */
};

static void sb__error(char *err, size_t errlen, const char *message, const char *detail) {
    if (err && errlen) snprintf(err, errlen, "%s%s%s", message, detail ? ": " : "", detail ? detail : "");
}

/* ---- JSON ---- */
typedef struct {
    const char *p;
    char *err;
    size_t errlen;
    int failed;
} sb__parser;

static void sb__fail(sb__parser *ps, const char *message) {
    if (!ps->failed) {
        char where[32];
        snprintf(where, sizeof where, "near '%.12s'", ps->p);
        sb__error(ps->err, ps->errlen, message, where);
    }
    ps->failed = 1;
}

static void sb__space(sb__parser *ps) {
    while (*ps->p == ' ' || *ps->p == '\t' || *ps->p == '\n' || *ps->p == '\r') ps->p++;
}

static int sb__value(sb__parser *ps, sb_json *out, int depth);

static char *sb__string(sb__parser *ps) {
    size_t cap = 16, len = 0;
    char *s = (char *)malloc(cap);
    if (!s) { sb__fail(ps, "out of memory"); return NULL; }
    ps->p++; /* opening quote */
    while (*ps->p && *ps->p != '"') {
        unsigned long c = (unsigned char)*ps->p++;
        if (c == '\\') {
            char e = *ps->p++;
            switch (e) {
                case '"': c = '"'; break;
                case '\\': c = '\\'; break;
                case '/': c = '/'; break;
                case 'b': c = '\b'; break;
                case 'f': c = '\f'; break;
                case 'n': c = '\n'; break;
                case 'r': c = '\r'; break;
                case 't': c = '\t'; break;
                case 'u': {
                    char hex[5] = {0};
                    int k;
                    for (k = 0; k < 4 && ps->p[k]; k++) hex[k] = ps->p[k];
                    if (k < 4) { sb__fail(ps, "bad \\u escape"); free(s); return NULL; }
                    c = strtoul(hex, NULL, 16);
                    ps->p += 4;
                    break;
                }
                default: sb__fail(ps, "bad escape in a string"); free(s); return NULL;
            }
        }
        if (len + 4 >= cap) {
            char *grown = (char *)realloc(s, cap *= 2);
            if (!grown) { free(s); sb__fail(ps, "out of memory"); return NULL; }
            s = grown;
        }
        if (c < 0x80) s[len++] = (char)c; /* UTF-8 out; a \u surrogate pair stays two code points */
        else if (c < 0x800) { s[len++] = (char)(0xC0 | (c >> 6)); s[len++] = (char)(0x80 | (c & 0x3F)); }
        else { s[len++] = (char)(0xE0 | (c >> 12)); s[len++] = (char)(0x80 | ((c >> 6) & 0x3F)); s[len++] = (char)(0x80 | (c & 0x3F)); }
    }
    if (*ps->p != '"') { free(s); sb__fail(ps, "unterminated string"); return NULL; }
    ps->p++;
    s[len] = '\0';
    return s;
}

static int sb__push(sb__parser *ps, sb_json *parent, size_t *cap) {
    if (parent->count == *cap) {
        size_t n = *cap ? *cap * 2 : 4;
        sb_json *grown = (sb_json *)realloc(parent->items, n * sizeof *grown);
        if (!grown) { sb__fail(ps, "out of memory"); return 0; }
        parent->items = grown;
        *cap = n;
    }
    memset(&parent->items[parent->count], 0, sizeof parent->items[0]);
    parent->count++;
    return 1;
}

static int sb__container(sb__parser *ps, sb_json *out, int depth, int object) {
    size_t cap = 0;
    char close = object ? '}' : ']';
    out->type = object ? SB_JSON_OBJECT : SB_JSON_ARRAY;
    ps->p++;
    sb__space(ps);
    if (*ps->p == close) { ps->p++; return 1; }
    for (;;) {
        sb_json *item;
        char *key = NULL;
        sb__space(ps);
        if (object) {
            if (*ps->p != '"') { sb__fail(ps, "expected a member name"); return 0; }
            key = sb__string(ps);
            if (!key) return 0;
            sb__space(ps);
            if (*ps->p != ':') { free(key); sb__fail(ps, "expected ':'"); return 0; }
            ps->p++;
        }
        if (!sb__push(ps, out, &cap)) { free(key); return 0; }
        item = &out->items[out->count - 1];
        item->key = key;
        if (!sb__value(ps, item, depth + 1)) return 0;
        sb__space(ps);
        if (*ps->p == ',') { ps->p++; continue; }
        if (*ps->p == close) { ps->p++; return 1; }
        sb__fail(ps, object ? "expected ',' or '}'" : "expected ',' or ']'");
        return 0;
    }
}

static int sb__value(sb__parser *ps, sb_json *out, int depth) {
    sb__space(ps);
    if (depth > 64) { sb__fail(ps, "nested too deeply"); return 0; }
    switch (*ps->p) {
        case '{': return sb__container(ps, out, depth, 1);
        case '[': return sb__container(ps, out, depth, 0);
        case '"': out->type = SB_JSON_STRING; return (out->string = sb__string(ps)) != NULL;
        case 't': if (!strncmp(ps->p, "true", 4)) { out->type = SB_JSON_BOOL; out->number = 1; ps->p += 4; return 1; } break;
        case 'f': if (!strncmp(ps->p, "false", 5)) { out->type = SB_JSON_BOOL; out->number = 0; ps->p += 5; return 1; } break;
        case 'n': if (!strncmp(ps->p, "null", 4)) { out->type = SB_JSON_NULL; ps->p += 4; return 1; } break;
        default: {
            char *end;
            out->number = strtod(ps->p, &end); /* correctly rounded: the file's digits give the same double as Python's */
            if (end != ps->p) { out->type = SB_JSON_NUMBER; ps->p = end; return 1; }
        }
    }
    sb__fail(ps, "expected a JSON value");
    return 0;
}

static void sb__free_items(sb_json *v) {
    size_t i;
    for (i = 0; i < v->count; i++) sb__free_items(&v->items[i]);
    free(v->items);
    free(v->string);
    free(v->key);
}

void sb_json_free(sb_json *value) {
    if (!value) return;
    sb__free_items(value);
    free(value);
}

sb_json *sb_json_parse(const char *text, char *err, size_t errlen) {
    sb__parser ps;
    sb_json *root = (sb_json *)calloc(1, sizeof *root);
    ps.p = text;
    ps.err = err;
    ps.errlen = errlen;
    ps.failed = 0;
    if (!root) { sb__error(err, errlen, "out of memory", NULL); return NULL; }
    if (!strncmp(ps.p, "\xEF\xBB\xBF", 3)) ps.p += 3; /* a UTF-8 byte order mark */
    if (sb__value(&ps, root, 0)) {
        sb__space(&ps);
        if (*ps.p) sb__fail(&ps, "text after the JSON value");
    }
    if (ps.failed) { sb_json_free(root); return NULL; }
    return root;
}

const sb_json *sb_json_get(const sb_json *object, const char *key) {
    size_t i;
    if (!object || object->type != SB_JSON_OBJECT) return NULL;
    for (i = 0; i < object->count; i++)
        if (!strcmp(object->items[i].key, key)) return &object->items[i];
    return NULL;
}

char *sb_read_file(const char *path, char *err, size_t errlen) {
    FILE *f = fopen(path, "rb");
    char *text;
    long size;
    if (!f) { sb__error(err, errlen, "cannot open", path); return NULL; }
    if (fseek(f, 0, SEEK_END) || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET)) {
        fclose(f);
        sb__error(err, errlen, "cannot read", path);
        return NULL;
    }
    text = (char *)malloc((size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, f) != (size_t)size) {
        free(text);
        fclose(f);
        sb__error(err, errlen, "cannot read", path);
        return NULL;
    }
    text[size] = '\0';
    fclose(f);
    return text;
}

/* ---- the stroke ---- */
static int sb__dof_index(const char *name) {
    int d;
    for (d = 0; d < SB_NUM_DOFS; d++)
        if (!strcmp(sb_dof_names[d], name)) return d;
    return -1;
}

static int sb__read_track(const sb_json *value, sb_track *track, char *err, size_t errlen) {
    const sb_json *keys = sb_json_get(value, "keys"), *cyclic = sb_json_get(value, "cyclic");
    size_t k;
    if (!keys || keys->type != SB_JSON_ARRAY) { sb__error(err, errlen, "a track needs a \"keys\" array", value->key); return 0; }
    track->cyclic = cyclic ? cyclic->number != 0 : 1;
    track->n = keys->count;
    track->phase = (double *)calloc(keys->count + 1, sizeof(double));
    track->value = (double *)calloc(keys->count + 1, sizeof(double));
    track->interp = (int *)calloc(keys->count + 1, sizeof(int));
    if (!track->phase || !track->value || !track->interp) { sb__error(err, errlen, "out of memory", NULL); return 0; }
    for (k = 0; k < keys->count; k++) {
        const sb_json *phase = sb_json_get(&keys->items[k], "phase"), *v = sb_json_get(&keys->items[k], "value");
        const sb_json *interp = sb_json_get(&keys->items[k], "interp");
        if (!phase || phase->type != SB_JSON_NUMBER || !v || v->type != SB_JSON_NUMBER || !interp || interp->type != SB_JSON_STRING) {
            sb__error(err, errlen, "a key needs a numeric phase and value and an interp", value->key);
            return 0;
        }
        if (phase->number < 0.0 || phase->number >= 1.0 || (k > 0 && phase->number <= track->phase[k - 1])) {
            sb__error(err, errlen, "key phases must be in [0, 1) and strictly increase", value->key);
            return 0;
        }
        track->phase[k] = phase->number;
        track->value[k] = v->number;
        if (!strcmp(interp->string, "step")) track->interp[k] = SB_STEP;
        else if (!strcmp(interp->string, "linear")) track->interp[k] = SB_LINEAR;
        else if (!strcmp(interp->string, "smooth")) track->interp[k] = SB_SMOOTH;
        else { sb__error(err, errlen, "interp must be step, linear or smooth", value->key); return 0; }
    }
    return 1;
}

static int sb__read_set(const sb_json *set, sb_track *row, char *err, size_t errlen) {
    size_t i;
    if (!set) return 1;
    if (set->type != SB_JSON_OBJECT) { sb__error(err, errlen, "a track set must be an object", set->key); return 0; }
    for (i = 0; i < set->count; i++) {
        int d = sb__dof_index(set->items[i].key);
        if (d < 0) { sb__error(err, errlen, "unknown DOF", set->items[i].key); return 0; }
        if (!sb__read_track(&set->items[i], &row[d], err, errlen)) return 0;
    }
    return 1;
}

void sb_stroke_free(sb_stroke *stroke) {
    int t, d;
    if (!stroke) return;
    for (t = 0; t <= SB_NUM_PERTURBATIONS; t++)
        for (d = 0; d < SB_NUM_DOFS; d++) {
            free(stroke->tracks[t][d].phase);
            free(stroke->tracks[t][d].value);
            free(stroke->tracks[t][d].interp);
        }
    free(stroke);
}

sb_stroke *sb_stroke_parse(const char *text, char *err, size_t errlen) {
    sb_json *doc = sb_json_parse(text, err, errlen);
    const sb_json *format, *version, *angles, *period, *perturbations;
    sb_stroke *s;
    int p, ok = 1;
    if (!doc) return NULL;
    format = sb_json_get(doc, "format");
    version = sb_json_get(doc, "version");
    angles = sb_json_get(doc, "angles");
    period = sb_json_get(doc, "period_s");
    perturbations = sb_json_get(doc, "perturbations");
    s = (sb_stroke *)calloc(1, sizeof *s);
    if (!s) { sb__error(err, errlen, "out of memory", NULL); ok = 0; }
    else if (!format || format->type != SB_JSON_STRING || strcmp(format->string, "swimbench.stroke")) {
        sb__error(err, errlen, "not a stroke file: \"format\" must be \"swimbench.stroke\"", NULL); ok = 0;
    } else if (!version || version->type != SB_JSON_NUMBER || version->number != SB_FORMAT_VERSION) {
        sb__error(err, errlen, "this player reads version 1 only; load and save the file with swimbench to upgrade it", NULL); ok = 0;
    } else if (!angles || angles->type != SB_JSON_STRING || strcmp(angles->string, "degrees")) {
        sb__error(err, errlen, "\"angles\" must be \"degrees\"", NULL); ok = 0;
    } else if (!period || period->type != SB_JSON_NUMBER || !(period->number > 0)) {
        sb__error(err, errlen, "\"period_s\" must be a positive number", NULL); ok = 0;
    } else {
        s->period_s = period->number;
        ok = sb__read_set(sb_json_get(doc, "basic"), s->tracks[0], err, errlen);
        for (p = 0; ok && p < SB_NUM_PERTURBATIONS; p++)
            ok = sb__read_set(sb_json_get(perturbations, sb_perturbation_names[p]), s->tracks[1 + p], err, errlen);
    }
    sb_json_free(doc);
    if (!ok) { sb_stroke_free(s); return NULL; }
    return s;
}

sb_stroke *sb_stroke_load(const char *path, char *err, size_t errlen) {
    char *text = sb_read_file(path, err, errlen);
    sb_stroke *s;
    if (!text) return NULL;
    s = sb_stroke_parse(text, err, errlen);
    free(text);
    return s;
}

double sb_stroke_period(const sb_stroke *stroke) { return stroke->period_s; }

static double sb__wrap(double phase) {
    double p = phase - floor(phase);
    return p >= 1.0 ? 0.0 : p;
}

/* Slope at key k, degrees per unit phase (stroke-format.md, "Tangent"). */
static double sb__tangent(const sb_track *t, size_t k) {
    size_t last = t->n - 1, prev = k == 0 ? last : k - 1, next = k == last ? 0 : k + 1;
    double t_prev, t_next, v = t->value[k];
    if (!t->cyclic && k == 0) return (t->value[1] - t->value[0]) / (t->phase[1] - t->phase[0]);
    if (!t->cyclic && k == last) return (t->value[last] - t->value[last - 1]) / (t->phase[last] - t->phase[last - 1]);
    t_prev = t->phase[prev] - (k == 0 ? 1.0 : 0.0);
    t_next = t->phase[next] + (k == last ? 1.0 : 0.0);
    if ((v >= t->value[prev] && v >= t->value[next]) || (v <= t->value[prev] && v <= t->value[next])) return 0.0;
    return (t->value[next] - t->value[prev]) / (t_next - t_prev);
}

static double sb__evaluate(const sb_track *t, double phase) {
    double p, t_n, v_n, h, s, s2, s3;
    size_t k, n;
    if (t->n == 0) return 0.0;
    if (t->n == 1) return t->value[0];
    if (t->cyclic) {
        p = sb__wrap(phase);
        if (p < t->phase[0]) p += 1.0; /* the wrap segment, after the last key */
    } else {
        p = phase;
        if (p <= t->phase[0]) return t->value[0];
        if (p >= t->phase[t->n - 1]) return t->value[t->n - 1];
    }
    for (k = t->n - 1; k > 0 && t->phase[k] > p; k--) {} /* the last key at or before p */
    n = (k + 1) % t->n;
    t_n = t->phase[n] + (n == 0 ? 1.0 : 0.0);
    v_n = t->value[n];
    if (t->interp[k] == SB_STEP) return t->value[k];
    h = t_n - t->phase[k];
    s = (p - t->phase[k]) / h;
    if (t->interp[k] == SB_LINEAR) return t->value[k] + s * (v_n - t->value[k]);
    s2 = s * s;
    s3 = s2 * s;
    return (2.0 * s3 - 3.0 * s2 + 1.0) * t->value[k] + (s3 - 2.0 * s2 + s) * h * sb__tangent(t, k)
         + (-2.0 * s3 + 3.0 * s2) * v_n + (s3 - s2) * h * sb__tangent(t, n);
}

void sb_desired_pose(const sb_stroke *stroke, double time_s, const double *weights, double *out_deg) {
    double phase = sb__wrap(time_s / stroke->period_s);
    int d, p;
    for (d = 0; d < SB_NUM_DOFS; d++) {
        out_deg[d] = sb__evaluate(&stroke->tracks[0][d], phase);
        for (p = 0; weights && p < SB_NUM_PERTURBATIONS; p++)
            out_deg[d] += weights[p] * sb__evaluate(&stroke->tracks[1 + p][d], phase);
    }
}

#endif /* SWIMBENCH_PLAYER_IMPLEMENTATION */
