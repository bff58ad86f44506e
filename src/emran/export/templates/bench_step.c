/*
 * bench_step.c - time emran_smc_step() of an exported controller, one call at a time.
 *
 * Runs STEPS samples of the controller in a closed loop with a stand-in plant (Euler-integrated
 * qddot = f + g u + d, f = -qd, g = 10 I + 0.5 off the diagonal, d a slow sine) and a sine
 * reference, timing every emran_smc_step() call with CLOCK_MONOTONIC. Prints JSON: the
 * per-step times (median, percentiles, max, mean) in ns, the cost of one clock reading pair, the
 * number of steps inside the sector, the neurons at the end, and the footprint in bytes.
 * Build: cc -O2 -ffp-contract=off -DEMRAN_MAX_JOINTS=<n> bench_step.c emran_net.c emran_smc.c -lm
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "emran_model.h"

#ifndef STEPS
#define STEPS 1000000
#endif
#define N EMRAN_MODEL_N_JOINTS

static long times_ns[STEPS];

static long now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1000000000L + t.tv_nsec;
}

static int by_value(const void *a, const void *b)
{
    long x = *(const long *)a, y = *(const long *)b;
    return (x > y) - (x < y);
}

/* sin without libm for the stand-in signals: a 7th-order Taylor series on [-pi, pi]. */
static double wave(double t)
{
    const double pi = 3.14159265358979323846;
    t -= 2.0 * pi * (double)(long)(t / (2.0 * pi));
    if (t > pi)
        t -= 2.0 * pi;
    double t2 = t * t;
    return t * (1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)));
}

int main(void)
{
    static emran_net net;
    static emran_smc ctrl;
    const char *field = 0;
    int code = emran_model_init(&net, &ctrl, &field);
    if (code != EMRAN_OK) {
        fprintf(stderr, "emran_model_init: %s (%s)\n", emran_strerror(code), field ? field : "");
        return 1;
    }
    double q[N] = {0}, qd[N] = {0}, f[N], g[N * N], q_ref[3 * N], u[N];
    double T = ctrl.set.dt;
    long inside = 0, overhead = 0;
    for (int i = 0; i < 1000; i++) {
        long a = now_ns();
        long b = now_ns();
        overhead = i == 0 || b - a < overhead ? b - a : overhead;
    }
    for (long k = 0; k < STEPS; k++) {
        for (int r = 0; r < 3; r++)
            for (int i = 0; i < N; i++)
                q_ref[r * N + i] = 0.3 * wave(0.5 * (k + r) * T + i);
        for (int i = 0; i < N; i++) {
            f[i] = -qd[i];
            for (int j = 0; j < N; j++)
                g[i * N + j] = i == j ? 10.0 : 0.5;
        }
        long start = now_ns();
        code = emran_smc_step(&ctrl, q, qd, q_ref, f, g, u);
        times_ns[k] = now_ns() - start;
        if (code != EMRAN_OK) {
            fprintf(stderr, "emran_smc_step at %ld: %s\n", k, emran_strerror(code));
            return 1;
        }
        inside += ctrl.inside;
        for (int i = 0; i < N; i++) {
            double qdd = f[i] + 0.2 * wave(0.3 * k * T + i);
            for (int j = 0; j < N; j++)
                qdd += g[i * N + j] * u[j];
            q[i] += T * qd[i];
            qd[i] += T * qdd;
        }
    }
    double mean = 0.0;
    for (long k = 0; k < STEPS; k++)
        mean += (double)times_ns[k];
    mean /= STEPS;
    qsort(times_ns, STEPS, sizeof times_ns[0], by_value);
    size_t net_bytes = EMRAN_MODEL_HAS_NETWORK ? emran_net_memory(&net.cfg) : 0;
    printf("{\"steps\": %d, \"joints\": %d, \"median_ns\": %ld, \"p99_ns\": %ld, "
           "\"p999_ns\": %ld, \"max_ns\": %ld, \"mean_ns\": %.1f, \"clock_pair_ns\": %ld, "
           "\"inside\": %ld, \"neurons\": %ld, \"sizeof_net\": %zu, \"net_memory\": %zu, "
           "\"sizeof_smc\": %zu, \"max_joints\": %d}\n",
           STEPS, N, times_ns[STEPS / 2], times_ns[(long)(STEPS * 0.99)],
           times_ns[(long)(STEPS * 0.999)], times_ns[STEPS - 1], mean, overhead, inside,
           EMRAN_MODEL_HAS_NETWORK ? (long)net.n_neurons : -1L, sizeof(emran_net), net_bytes,
           sizeof(emran_smc), EMRAN_MAX_JOINTS);
    return 0;
}
