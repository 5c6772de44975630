/* The device side of a plan (issue 67; the walk of section 2.4, Kulvicius et al.): read the
 * network's int8 output, walk greedily from the start and from the goal until the walks meet,
 * optionally remove loops and zig-zags as the authors' release does, and validate the path.
 * C99, no malloc, no floating point: an int8 output dequantizes as (q - zero_point) * scale with
 * scale > 0, so every comparison the walk makes holds on q - zero_point alone. The same rules as
 * repro.core.reconstruct (the one Python walk); tests/test_embedded.py checks the paths agree. */
#ifndef REPRO_WALK_H
#define REPRO_WALK_H

#include <stdint.h>

enum { RW_PAPER = 0, RW_NONE = 1 }; /* the corner rule: the paper's, or no corner cutting */

typedef struct {
    int16_t r, c;
} rw_point;

typedef struct {
    int rows, cols;
    const uint8_t *grid;   /* rows * cols, row-major, 1 = obstacle */
    const int8_t *output;  /* rows * cols, the network's int8 output */
    int8_t zero_point;     /* the output's zero point (its scale does not matter) */
    int corner_rule;       /* RW_PAPER or RW_NONE */
} rw_map;

/* Scratch the caller provides, each of rows * cols entries: values (int16), last (int32). */
typedef struct {
    int16_t *values;
    int32_t *last;
    rw_point *forward, *backward; /* each rows * cols + 1 points */
} rw_scratch;

/* The path from start to goal into path (room for 2 * (rows * cols + 1) points); its point
 * count, or 0 where no path was found (stuck walks, or a path that fails validation).
 * cleanup: 1 removes loops and zig-zags (the authors' clean-up) before validation. */
int rw_plan(const rw_map *map, rw_point start, rw_point goal, int cleanup, rw_scratch *scratch,
            rw_point *path);

/* Whether path (n points) runs from start to goal by legal king steps on free cells. */
int rw_valid(const rw_map *map, const rw_point *path, int n, rw_point start, rw_point goal);

#endif
