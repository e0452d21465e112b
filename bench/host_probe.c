// What the host gives this machine's cores right now, for reading benchmark numbers taken on a
// shared machine (docs/performance.md, "Thread scaling measured within one run").
//
//   gcc -O2 -mavx512f -pthread bench/host_probe.c -o /tmp/host_probe
//   /tmp/host_probe fma THREADS     AVX-512 multiply-adds, 12 independent chains per thread,
//                                   the same work on each thread: seconds for the lot
//   /tmp/host_probe stream THREADS  reads every 16th float of 256 MiB per thread, 4 times
//   /tmp/host_probe random THREADS  as many reads, at pseudo-random places
//
// `fma 1` is a load probe: its time rises when other tenants share the core. `fma 2` taking the
// time of `fma 1` says the two vCPUs are two cores (SMT siblings would take about twice as
// long). `stream` and `random` give the memory's bytes per second (counted as whole 64-byte
// lines) on one and two threads: how far a memory-bound loop can scale here. Each read is added
// to a double in order (one add's latency a line, about 40–50 GB/s a thread at most, above
// what the memory gives here).
#include <immintrin.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define FMAS 400000000L
#define BYTES (256L << 20)
#define REPEATS 4

static int mode; // 0 fma, 1 stream, 2 random
static float *buf[2];
static double result[2];

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

static void *work(void *arg) {
    long id = (long)arg;
    double s = 0;
    if (mode == 0) {
        __m512 a[12];
        __m512 m = _mm512_set1_ps(0.999999f), c = _mm512_set1_ps(1e-7f);
        for (int i = 0; i < 12; i++) a[i] = _mm512_set1_ps((float)i);
        for (long n = 0; n < FMAS / 12; n++)
            for (int i = 0; i < 12; i++) a[i] = _mm512_fmadd_ps(a[i], m, c);
        for (int i = 0; i < 12; i++) s += _mm512_reduce_add_ps(a[i]);
    } else {
        float *b = buf[id];
        long floats = BYTES / 4;
        unsigned long x = 2 * id + 1;
        for (int rep = 0; rep < REPEATS; rep++)
            for (long i = 0; i < floats; i += 16) {
                long at = i;
                if (mode == 2) {
                    x = x * 6364136223846793005UL + 1442695040888963407UL;
                    at = (long)((x >> 20) % (unsigned long)floats);
                }
                s += b[at];
            }
    }
    result[id] = s;
    return NULL;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s fma|stream|random THREADS(1 or 2)\n", argv[0]);
        return 2;
    }
    mode = !strcmp(argv[1], "fma") ? 0 : !strcmp(argv[1], "stream") ? 1 : !strcmp(argv[1], "random") ? 2 : -1;
    int threads = atoi(argv[2]);
    if (mode < 0 || threads < 1 || threads > 2) {
        fprintf(stderr, "usage: %s fma|stream|random THREADS(1 or 2)\n", argv[0]);
        return 2;
    }
    if (mode > 0)
        for (int i = 0; i < threads; i++) {
            // written with non-zero values: zeroed fresh pages could all map the kernel's one
            // zero page (a malloc + memset 0 may become a calloc), which would stay in cache
            buf[i] = malloc(BYTES);
            if (!buf[i]) {
                fprintf(stderr, "out of memory\n");
                return 1;
            }
            for (long k = 0; k < BYTES / 4; k++) buf[i][k] = 1.0f;
        }
    pthread_t t[2];
    double t0 = now();
    for (long i = 0; i < threads; i++) pthread_create(&t[i], NULL, work, (void *)i);
    for (int i = 0; i < threads; i++) pthread_join(t[i], NULL);
    double dt = now() - t0;
    if (mode == 0)
        printf("fma threads %d: %.3f s (checksum %g)\n", threads, dt, result[0] + result[1]);
    else
        printf("%s threads %d: %.3f s, %.1f GB/s in 64-byte lines (checksum %g)\n", argv[1], threads, dt,
               threads * (double)REPEATS * BYTES / dt / 1e9, result[0] + result[1]);
    return 0;
}
