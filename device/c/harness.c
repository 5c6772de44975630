/* Host harness of repro_walk (issue 67): reads maps and int8 outputs from standard input,
 * writes each map's path to standard output, for tests/test_embedded.py to compare with the
 * Python walk. Input: int32 count, rows, cols, zero_point, corner_rule, cleanup; then per map
 * rows * cols grid bytes, rows * cols int8 outputs, int16 start r, c, goal r, c. Output: per map
 * int32 n, then n (int16 r, int16 c). Sizes up to 64 x 64. With two arguments it reads the first
 * file and writes the second instead: on a Cortex-M under qemu, the host's files by semihosting. */
#include <stdio.h>

#include "repro_walk.h"

#ifndef MAX_CELLS
#define MAX_CELLS (64 * 64) /* a microcontroller build takes less: -DMAX_CELLS=400, the 20 x 20 maps */
#endif

static uint8_t grid[MAX_CELLS];
static int8_t output[MAX_CELLS];
static int16_t values[MAX_CELLS];
static int32_t last[MAX_CELLS];
static rw_point forward[MAX_CELLS + 1], backward[MAX_CELLS + 1], path[2 * (MAX_CELLS + 1)];

int main(int argc, char **argv) {
    FILE *in = argc > 2 ? fopen(argv[1], "rb") : stdin, *out = argc > 2 ? fopen(argv[2], "wb") : stdout;
    if (in == NULL || out == NULL) return 2;
    int32_t head[6];
    if (fread(head, sizeof head, 1, in) != 1) return 2;
    int count = head[0], rows = head[1], cols = head[2];
    if (rows * cols > MAX_CELLS || rows < 1 || cols < 1) return 2;
    rw_map map = {rows, cols, grid, output, (int8_t)head[3], head[4]};
    rw_scratch scratch = {values, last, forward, backward};
    for (int k = 0; k < count; k++) {
        int16_t ends[4];
        if (fread(grid, 1, (size_t)(rows * cols), in) != (size_t)(rows * cols)) return 2;
        if (fread(output, 1, (size_t)(rows * cols), in) != (size_t)(rows * cols)) return 2;
        if (fread(ends, sizeof ends, 1, in) != 1) return 2;
        rw_point start = {ends[0], ends[1]}, goal = {ends[2], ends[3]};
        int32_t n = rw_plan(&map, start, goal, head[5], &scratch, path);
        fwrite(&n, sizeof n, 1, out);
        for (int i = 0; i < n; i++) fwrite(&path[i], sizeof(rw_point), 1, out);
    }
    return fclose(out) == 0 ? 0 : 2;
}
