/* The walk of section 2.4 in C99 (repro_walk.h): the rules of repro.core.reconstruct. */
#include "repro_walk.h"

#define RW_MASKED (-32768) /* an obstacle's value: below every output */

/* repro.core.grid.MOVES: the order in which neighbours are tried (ties go to the first) */
static const int8_t MOVES[8][2] = {{-1, 0}, {-1, 1}, {0, 1}, {1, 1}, {1, 0}, {1, -1}, {0, -1}, {-1, -1}};

static int blocked(const rw_map *m, int r, int c) { return m->grid[r * m->cols + c] != 0; }

static int inside(const rw_map *m, int r, int c) { return r >= 0 && r < m->rows && c >= 0 && c < m->cols; }

/* A king step from a to b onto a free cell under the corner rule (repro.core.grid.Grid.allowed). */
static int step_allowed(const rw_map *m, rw_point a, rw_point b) {
    int dr = b.r - a.r, dc = b.c - a.c;
    if (dr < -1 || dr > 1 || dc < -1 || dc > 1 || (dr == 0 && dc == 0)) return 0;
    if (!inside(m, b.r, b.c) || blocked(m, b.r, b.c)) return 0;
    if (dr && dc) {
        int side1 = blocked(m, a.r, b.c), side2 = blocked(m, b.r, a.c);
        return m->corner_rule == RW_PAPER ? !(side1 && side2) : !(side1 || side2);
    }
    return 1;
}

static int same(rw_point a, rw_point b) { return a.r == b.r && a.c == b.c; }

/* The earliest index of other[] that head equals or steps to, or -1. */
static int meeting(const rw_map *m, rw_point head, const rw_point *other, int n) {
    for (int i = 0; i < n; i++)
        if (same(head, other[i]) || step_allowed(m, head, other[i])) return i;
    return -1;
}

/* The best neighbour scoring above the walk's own zeroed cell, or 0 where none does. */
static int best_step(const rw_map *m, const int16_t *values, rw_point here, rw_point *out) {
    int found = 0;
    int16_t best = 0;
    for (int k = 0; k < 8; k++) {
        rw_point next = {(int16_t)(here.r + MOVES[k][0]), (int16_t)(here.c + MOVES[k][1])};
        if (!step_allowed(m, here, next)) continue;
        int16_t value = values[next.r * m->cols + next.c];
        if (value > best) {
            best = value;
            *out = next;
            found = 1;
        }
    }
    return found;
}

static int joined(const rw_point *first, int n_first, const rw_point *second_reversed_from, int from,
                  rw_point *path) {
    int n = 0;
    for (int i = 0; i < n_first; i++) path[n++] = first[i];
    for (int i = from; i >= 0; i--) path[n++] = second_reversed_from[i];
    return n;
}

static int walk(const rw_map *m, rw_point start, rw_point goal, rw_scratch *s, rw_point *path) {
    int cells = m->rows * m->cols, nf = 1, nb = 1, stuck[2] = {0, 0};
    for (int i = 0; i < cells; i++) {
        int q = (int)m->output[i] - (int)m->zero_point;
        s->values[i] = m->grid[i] ? (int16_t)RW_MASKED : (int16_t)q;
    }
    s->values[start.r * m->cols + start.c] = 0;
    s->values[goal.r * m->cols + goal.c] = 0;
    s->forward[0] = start;
    s->backward[0] = goal;
    int meet = meeting(m, start, s->backward, nb);
    if (meet >= 0) return joined(s->forward, nf, s->backward, meet, path);
    for (int round = 0; round < cells; round++) {
        for (int side = 0; side < 2; side++) {
            if (stuck[side]) continue;
            rw_point *mine = side ? s->backward : s->forward, *other = side ? s->forward : s->backward;
            int *n_mine = side ? &nb : &nf, n_other = side ? nf : nb;
            rw_point next;
            if (!best_step(m, s->values, mine[*n_mine - 1], &next)) {
                stuck[side] = 1;
                continue;
            }
            s->values[next.r * m->cols + next.c] = 0; /* section 2.4: a visited cell is set to 0 */
            mine[(*n_mine)++] = next;
            meet = meeting(m, next, other, n_other);
            if (meet >= 0) {
                if (side == 0) return joined(s->forward, nf, s->backward, meet, path);
                return joined(s->forward, meet + 1, s->backward, nb - 1, path);
            }
        }
        if (stuck[0] && stuck[1]) break;
    }
    return 0;
}

static int remove_loops(const rw_map *m, rw_point *path, int n, int32_t *last) {
    for (int i = 0; i < n; i++) last[path[i].r * m->cols + path[i].c] = i;
    int out = 0;
    for (int i = 0; i < n; i = last[path[i].r * m->cols + path[i].c] + 1) path[out++] = path[i];
    return out;
}

static int remove_zigzags(const rw_map *m, rw_point *path, int n) {
    int changed = 1;
    while (changed) {
        changed = 0;
        for (int i = 1; i < n - 1;) {
            if (step_allowed(m, path[i - 1], path[i + 1])) {
                for (int j = i; j < n - 1; j++) path[j] = path[j + 1];
                n--;
                changed = 1;
            } else {
                i++;
            }
        }
    }
    return n;
}

int rw_valid(const rw_map *m, const rw_point *path, int n, rw_point start, rw_point goal) {
    if (n < 1 || !same(path[0], start) || !same(path[n - 1], goal)) return 0;
    for (int i = 0; i < n; i++)
        if (!inside(m, path[i].r, path[i].c) || blocked(m, path[i].r, path[i].c)) return 0;
    for (int i = 0; i + 1 < n; i++)
        if (!step_allowed(m, path[i], path[i + 1])) return 0;
    return 1;
}

int rw_plan(const rw_map *m, rw_point start, rw_point goal, int cleanup, rw_scratch *s, rw_point *path) {
    int n = walk(m, start, goal, s, path);
    if (n && cleanup) n = remove_zigzags(m, path, remove_loops(m, path, n, s->last));
    return n && rw_valid(m, path, n, start, goal) ? n : 0;
}
