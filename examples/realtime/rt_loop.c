/*
 * rt_loop.c - the exported NN-SMC in a fixed-rate loop against a plant in another process.
 *
 * Every period the loop sleeps to an absolute deadline (clock_nanosleep, TIMER_ABSTIME), takes
 * the last measurement and reference window the plant sent, evaluates the nominal model f, g
 * (24) of the 2-link arm, runs emran_smc_step(), sends the voltage and waits for the plant's
 * next measurement over a Unix socket. It records, per cycle: the wake-up latency (wake time -
 * deadline), the controller's compute time, and whether the cycle finished after the next
 * deadline (a deadline miss: the next release is then skipped, the schedule stays on the period
 * grid). Prints one JSON line of statistics at the end.
 *
 * Usage: rt_loop SOCKET_PATH RATE_HZ
 * The model parameters come from arm_model.h, the controller from emran_model.h (both written
 * by run.py).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "arm_model.h"
#include "emran_model.h"

#define N 2
#define MSG_IN 11 /* q (2), qd (2), q_ref rows k, k+1, k+2 (6), more-to-come flag */
#define MAX_CYCLES 2000000

static long wake_ns[MAX_CYCLES], compute_ns[MAX_CYCLES];

/* f(q, qd) and g(q) of (24): the numbers of emran.robots.NominalModel (robots/_fast.py). */
static void nominal_model(const double *q, const double *qd, double *f, double *g)
{
    double c3 = cos(q[1]), s3 = sin(q[1]);
    double b11 = ARM_B11 + 2.0 * ARM_B_COS * c3;
    double b12 = ARM_J2 + ARM_B_COS * c3 + ARM_COUPLING;
    double b22 = ARM_J2 + ARM_ARM2;
    double h = -ARM_B_COS * s3;
    double c1 = h * qd[1] * qd[0] + h * (qd[0] + qd[1]) * qd[1];
    double c2 = -h * qd[0] * qd[0];
    double g2 = ARM_G2 * cos(q[0] + q[1]);
    double g1 = ARM_G1 * cos(q[0]) + g2;
    double r1 = c1 + (ARM_VISCOUS_0 + ARM_EMF_0) * qd[0] + g1;
    double r2 = c2 + (ARM_VISCOUS_1 + ARM_EMF_1) * qd[1] + g2;
    double det = b11 * b22 - b12 * b12;
    f[0] = -(b22 * r1 - b12 * r2) / det;
    f[1] = -(b11 * r2 - b12 * r1) / det;
    g[0] = b22 * ARM_GAIN_0 / det;
    g[1] = -b12 * ARM_GAIN_1 / det;
    g[2] = -b12 * ARM_GAIN_0 / det;
    g[3] = b11 * ARM_GAIN_1 / det;
}

static long ns(const struct timespec *t) { return t->tv_sec * 1000000000L + t->tv_nsec; }

static void add_ns(struct timespec *t, long d)
{
    t->tv_nsec += d;
    while (t->tv_nsec >= 1000000000L) {
        t->tv_nsec -= 1000000000L;
        t->tv_sec += 1;
    }
}

static int exact_io(int fd, void *buf, size_t size, int sending)
{
    char *p = buf;
    while (size > 0) {
        ssize_t k = sending ? send(fd, p, size, 0) : recv(fd, p, size, 0);
        if (k <= 0) {
            if (k < 0 && errno == EINTR)
                continue;
            return -1;
        }
        p += k;
        size -= (size_t)k;
    }
    return 0;
}

static int by_value(const void *a, const void *b)
{
    long x = *(const long *)a, y = *(const long *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s SOCKET_PATH RATE_HZ\n", argv[0]);
        return 2;
    }
    long period = (long)(1e9 / atof(argv[2]));
    static emran_net net;
    static emran_smc ctrl;
    const char *field = 0;
    int code = emran_model_init(&net, &ctrl, &field);
    if (code != EMRAN_OK) {
        fprintf(stderr, "emran_model_init: %s (%s)\n", emran_strerror(code), field ? field : "");
        return 1;
    }
    /* real-time scheduling and locked memory if the system grants them (not required) */
    struct sched_param sp = {.sched_priority = 80};
    int fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    int locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    prctl(PR_SET_TIMERSLACK, 1UL); /* wake at the deadline, not up to 50 us after it */

    int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    struct sockaddr_un addr = {.sun_family = AF_UNIX};
    strncpy(addr.sun_path, argv[1], sizeof addr.sun_path - 1);
    if (fd < 0 || connect(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        perror("connect");
        return 1;
    }
    double in[MSG_IN], u[N], f[N], g[N * N];
    if (exact_io(fd, in, sizeof in, 0) != 0) {
        fprintf(stderr, "no first measurement\n");
        return 1;
    }
    struct timespec deadline, now, t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &deadline);
    add_ns(&deadline, period);
    long cycles = 0, misses = 0, skipped = 0, inside = 0;
    while (in[MSG_IN - 1] > 0.5 && cycles < MAX_CYCLES) {
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, 0) == EINTR) {
        }
        clock_gettime(CLOCK_MONOTONIC, &t0);
        wake_ns[cycles] = ns(&t0) - ns(&deadline);
        nominal_model(in, in + N, f, g);
        code = emran_smc_step(&ctrl, in, in + N, in + 2 * N, f, g, u);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        compute_ns[cycles] = ns(&t1) - ns(&t0);
        if (code != EMRAN_OK) {
            fprintf(stderr, "emran_smc_step at cycle %ld: %s\n", cycles, emran_strerror(code));
            return 1;
        }
        inside += ctrl.inside;
        if (exact_io(fd, u, sizeof u, 1) != 0 || exact_io(fd, in, sizeof in, 0) != 0) {
            fprintf(stderr, "plant connection lost at cycle %ld\n", cycles);
            return 1;
        }
        add_ns(&deadline, period);
        clock_gettime(CLOCK_MONOTONIC, &now);
        if (ns(&now) > ns(&deadline)) { /* the next cycle's measurement came too late */
            misses++;
            while (ns(&deadline) < ns(&now)) { /* skip the missed releases */
                add_ns(&deadline, period);
                skipped++;
            }
        }
        cycles++;
    }
    close(fd);
    double mean_wake = 0.0;
    for (long k = 0; k < cycles; k++)
        mean_wake += (double)wake_ns[k];
    mean_wake /= cycles > 0 ? (double)cycles : 1.0;
    qsort(wake_ns, (size_t)cycles, sizeof(long), by_value);
    qsort(compute_ns, (size_t)cycles, sizeof(long), by_value);
    long c = cycles > 0 ? cycles : 1;
    printf("{\"rate_hz\": %s, \"cycles\": %ld, \"misses\": %ld, \"skipped\": %ld, "
           "\"inside\": %ld, "
           "\"wake_mean_ns\": %.0f, \"wake_median_ns\": %ld, \"wake_p99_ns\": %ld, "
           "\"wake_max_ns\": %ld, \"compute_median_ns\": %ld, \"compute_p99_ns\": %ld, "
           "\"compute_max_ns\": %ld, \"sched_fifo\": %d, \"mlockall\": %d, \"neurons\": %ld}\n",
           argv[2], cycles, misses, skipped, inside, mean_wake, wake_ns[c / 2], wake_ns[(long)(c * 0.99)],
           wake_ns[c - 1], compute_ns[c / 2], compute_ns[(long)(c * 0.99)], compute_ns[c - 1],
           fifo, locked, (long)net.n_neurons);
    return 0;
}
