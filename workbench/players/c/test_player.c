/* Checks swimbench_player.h against the shared test vectors written by swimbench's Python reference.
 * Usage: test_player path/to/vectors.json   (stroke paths in it are relative to its folder)
 * Prints one line per failure and a closing "N passed, M failed"; exits 1 on any failure. */
#define SWIMBENCH_PLAYER_IMPLEMENTATION
#include "swimbench_player.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv) {
    char err[512], path[4096];
    char *text;
    sb_json *doc;
    const sb_json *groups, *tolerance;
    size_t g, c, dir_len;
    int passed = 0, failed = 0, d;
    if (argc != 2) { fprintf(stderr, "usage: %s vectors.json\n", argv[0]); return 2; }
    text = sb_read_file(argv[1], err, sizeof err);
    if (!text || !(doc = sb_json_parse(text, err, sizeof err))) { fprintf(stderr, "%s\n", err); return 2; }
    free(text);
    groups = sb_json_get(doc, "groups");
    tolerance = sb_json_get(doc, "tolerance_deg");
    dir_len = strrchr(argv[1], '/') ? (size_t)(strrchr(argv[1], '/') - argv[1] + 1) : 0;
    for (g = 0; groups && g < groups->count; g++) {
        const sb_json *group = &groups->items[g], *cases = sb_json_get(group, "cases");
        sb_stroke *stroke;
        snprintf(path, sizeof path, "%.*s%s", (int)dir_len, argv[1], sb_json_get(group, "stroke")->string);
        stroke = sb_stroke_load(path, err, sizeof err);
        if (!stroke) { printf("FAIL %s: %s\n", path, err); failed++; continue; }
        for (c = 0; c < cases->count; c++) {
            const sb_json *item = &cases->items[c], *w = sb_json_get(item, "weights"), *want = sb_json_get(item, "pose_deg");
            double weights[SB_NUM_PERTURBATIONS], pose[SB_NUM_DOFS], worst = 0.0;
            int worst_dof = 0;
            for (d = 0; d < SB_NUM_PERTURBATIONS; d++) weights[d] = w->items[d].number;
            sb_desired_pose(stroke, sb_json_get(item, "time_s")->number, weights, pose);
            for (d = 0; d < SB_NUM_DOFS; d++) {
                double e = fabs(pose[d] - want->items[d].number);
                if (!(e <= worst)) { worst = e; worst_dof = d; }
            }
            if (worst <= tolerance->number) passed++;
            else {
                failed++;
                printf("FAIL %s case %zu: %s is %.17g, expected %.17g\n", path, c, sb_dof_names[worst_dof], pose[worst_dof], want->items[worst_dof].number);
            }
        }
        sb_stroke_free(stroke);
    }
    sb_json_free(doc);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
