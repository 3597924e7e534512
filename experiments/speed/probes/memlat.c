/* Random-access latency of this machine's memory, in 4 KB pages and in 2 MB ones: a
 * one-off probe for experiments/speed/README.md (seventh pass), not part of the product.
 * A chase of dependent loads through a random cycle of 64-byte lines (the latency), then
 * the same lines as independent loads (what overlapping misses recover).
 *
 *   gcc -O2 -o /tmp/memlat experiments/speed/probes/memlat.c
 *   for mb in 1 16 256 1024; do /tmp/memlat $mb; /tmp/memlat $mb huge; done
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: memlat <MB> [huge]\n");
        return 2;
    }
    size_t mb = strtoul(argv[1], NULL, 10), n = mb * (1 << 20) / 64, steps = 2000000;
    int huge = argc > 2;
    uint64_t *a = aligned_alloc(1 << 21, n * 64);
    size_t *perm = malloc(n * sizeof *perm);
    if (!a || !perm) return 1;
    if (huge) madvise(a, n * 64, MADV_HUGEPAGE); /* before the first touch */
    for (size_t i = 0; i < n; i++) perm[i] = i;
    srand(1);
    for (size_t i = n - 1; i > 0; i--) {
        size_t j = (((size_t)rand() << 16) ^ (size_t)rand()) % (i + 1), t = perm[i];
        perm[i] = perm[j];
        perm[j] = t;
    }
    for (size_t i = 0; i < n; i++) a[perm[i] * 8] = perm[(i + 1) % n] * 8;
    size_t p = 0;
    double t = now();
    for (size_t i = 0; i < steps; i++) p = a[p];
    double chase = (now() - t) / steps * 1e9;
    uint64_t s = 0;
    t = now();
    for (size_t i = 0; i < steps; i++) s += a[perm[i % n] * 8];
    double independent = (now() - t) / steps * 1e9;
    printf("%zu MB, %s pages: dependent %.1f ns a load, independent %.1f ns (%llu)\n", mb, huge ? "2 MB" : "4 KB", chase,
           independent, (unsigned long long)(p + s));
    return 0;
}
