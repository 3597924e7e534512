/* Whether a cell-major table layout would make the learner's gathers cheaper: a one-off
 * probe for experiments/speed/README.md (eighth pass), not part of the product.
 * 32 tables of the paper's size (3 modules x 2 joints x 4 tilings x 5,184 cells of 64 B,
 * 8.0 MB each, 255 MB in all); one "update" reads the 24 lines a step reads at x (every
 * module and joint at the same 4 cells, one a tiling), at random cells of a table chosen
 * in turn. Module-major is today's [module][joint][tiling][cell]; cell-major puts the 6
 * lines of one (tiling, cell) side by side, [tiling][cell][module][joint], so that they
 * share DRAM rows and the L2's adjacent-line prefetch. Prints ns per 24-line gather.
 *
 *   gcc -O2 -o /tmp/layout experiments/speed/probes/layout.c
 *   for m in 0 1; do /tmp/layout $m huge; done; /tmp/layout 0; /tmp/layout 1
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <time.h>

#define TILINGS 4
#define CELLS 5184
#define BLOCKS 6 /* modules x joints */
#define TABLES 32

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: layout <0: module-major | 1: cell-major> [huge]\n");
        return 2;
    }
    int cell_major = atoi(argv[1]), huge = argc > 2;
    size_t lines = (size_t)TABLES * BLOCKS * TILINGS * CELLS, bytes = lines * 64, updates = 4000000;
    float *a = aligned_alloc(1 << 21, bytes);
    uint32_t *cells = malloc(updates * TILINGS * sizeof *cells);
    if (!a || !cells) return 1;
    if (huge) madvise(a, bytes, MADV_HUGEPAGE); /* before the first touch */
    for (size_t i = 0; i < lines * 16; i++) a[i] = 1.0f;
    srand(7);
    for (size_t i = 0; i < updates * TILINGS; i++) cells[i] = (unsigned)rand() % CELLS;
    float s = 0;
    double t = now();
    for (size_t u = 0; u < updates; u++) {
        float *table = a + (u * 7 % TABLES) * (size_t)BLOCKS * TILINGS * CELLS * 16;
        for (int b = 0; b < BLOCKS; b++)
            for (int k = 0; k < TILINGS; k++) {
                size_t c = cells[u * TILINGS + k];
                size_t line = cell_major ? (k * CELLS + c) * BLOCKS + b : (b * TILINGS + k) * CELLS + c;
                s += table[line * 16];
            }
    }
    printf("%s, %s pages: %.1f ns per 24-line gather (%g)\n", cell_major ? "cell-major" : "module-major", huge ? "2 MB" : "4 KB",
           (now() - t) / updates * 1e9, s);
    return 0;
}
