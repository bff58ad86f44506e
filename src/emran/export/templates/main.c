/*
 * main.c - how the exported controller goes into a control loop (an example to adapt).
 *
 * Each sample: read q, qd; evaluate the nominal model f(q, qd), g(q) (qddot = f + g u, (24));
 * give the reference at k, k+1, k+2; emran_smc_step() returns the voltage to apply. Here the
 * "arm" is a stand-in (the nominal model itself, Euler-integrated, with a constant unmodelled
 * acceleration), so that the example runs anywhere; replace nominal_model() and the plant lines
 * by your arm's model and I/O.
 */
#include <stdio.h>

#include "emran_model.h"

#define N EMRAN_MODEL_N_JOINTS

/* Replace by your arm's nominal model (24): f (N), g (N x N, row-major). */
static void nominal_model(const double *q, const double *qd, double *f, double *g)
{
    for (int i = 0; i < N; i++) {
        f[i] = -qd[i];
        for (int j = 0; j < N; j++)
            g[i * N + j] = i == j ? 10.0 : 0.0;
        (void)q;
    }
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
    double T = ctrl.set.dt, worst = 0.0;
    long refused = 0;
    for (long k = 0; k < 2000; k++) {
        for (int r = 0; r < 3; r++) /* the reference at k, k+1, k+2: a slow ramp to 0.2 rad */
            for (int i = 0; i < N; i++) {
                double t = (k + r) * T;
                q_ref[r * N + i] = 0.2 * (t < 5.0 ? t / 5.0 : 1.0);
            }
        nominal_model(q, qd, f, g);
        code = emran_smc_step(&ctrl, q, qd, q_ref, f, g, u);
        if (code != EMRAN_OK) { /* a refused sample: u holds the last good voltage, apply it */
            if (refused++ == 0)
                fprintf(stderr, "emran_smc_step at %ld: %s\n", k, emran_strerror(code));
        }
        for (int i = 0; i < N; i++) { /* the stand-in plant: model + 0.5 rad/s^2 unmodelled */
            double qdd = f[i] + 0.5;
            for (int j = 0; j < N; j++)
                qdd += g[i * N + j] * u[j];
            q[i] += T * qd[i];
            qd[i] += T * qdd;
        }
        if (k * T > 10.0)
            for (int i = 0; i < N; i++) {
                double e = q[i] - q_ref[i];
                e = e < 0 ? -e : e;
                worst = e > worst ? e : worst;
            }
    }
    printf("max |q - q_ref| after 10 s: %.3g rad; neurons: %ld; refused samples: %ld\n", worst,
           EMRAN_MODEL_HAS_NETWORK ? (long)net.n_neurons : -1L, refused);
    return 0;
}
