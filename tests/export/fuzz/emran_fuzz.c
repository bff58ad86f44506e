/*
 * emran_fuzz.c - hostile inputs for the C learner and the C control law, with the guarantees of
 * emran.h asserted after every call.
 *
 * Law (emran_smc_step, each estimator kind): a step returns EMRAN_OK with every |u_i| <= U_M_i
 * finite and the whole kept state finite, or an error code with u equal to the last good
 * voltage and the controller (and its learner) bytewise unchanged. And a bad sample never
 * blocks a later good one: under moderate settings a moderate "probe" sample, sent after any
 * history, must be accepted.
 * Learner (emran_net_learn, emran_net_predict): a step returns >= 0 with every value of the
 * state finite (widths > 0), or an error code with the state bytewise unchanged; a prediction
 * never changes the state.
 *
 * The input bytes are read as a program: the settings (some at the edge of what the checks
 * accept), then samples whose doubles are mostly moderate and otherwise huge, tiny, subnormal,
 * zero of either sign, NaN, +-inf or raw bit patterns. Two drivers share this code:
 *  - libFuzzer (clang -fsanitize=fuzzer,address,undefined): LLVMFuzzerTestOneInput, the first
 *    byte choosing the target;
 *  - standalone (any C99 compiler, -DEMRAN_FUZZ_MAIN): `emran_fuzz TARGET ITERATIONS SEED`
 *    feeds ITERATIONS seeded random programs to TARGET (none, tde, nn, tde+nn or learner) and
 *    prints what the calls returned, so that a test can see both paths were taken.
 * A broken guarantee prints what broke and aborts (a crash for libFuzzer and the sanitizers).
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "emran.h"

/* ------------------------------------------------------------------ reading the program */

typedef struct {
    const uint8_t *p;
    size_t n, i;
} program;

static int more(const program *b) { return b->i < b->n; }

static unsigned take(program *b) { return b->i < b->n ? b->p[b->i++] : 0u; }

/* A moderate double, a few times `scale`. */
static double moderate_value(program *b, double scale)
{
    return scale * (((double)take(b) - 127.5) / 64.0);
}

/* A double of the typical size `scale`, or (one time in three) a hostile one. */
static double value(program *b, double scale)
{
    unsigned kind = take(b), sign_bit = kind & 0x80u;
    double sign = sign_bit ? -1.0 : 1.0;
    switch (kind % 24u) {
    case 16: /* huge: 2^500 .. 2^1023 (1e150 .. 1e308), where products start to overflow */
        return sign * ldexp(1.0 + take(b) / 256.0, 500 + (int)(take(b) % 524u));
    case 17:
        return sign * DBL_MAX;
    case 18: /* tiny, down to the subnormals */
        return sign * ldexp(1.0 + take(b) / 256.0, -(int)(take(b) % 1074u) - 1);
    case 19:
        return NAN;
    case 20:
        return sign * INFINITY;
    case 21: { /* any bit pattern */
        uint64_t bits = 0;
        for (int k = 0; k < 8; k++)
            bits = bits << 8 | (uint64_t)take(b);
        double d;
        memcpy(&d, &bits, sizeof d);
        return d;
    }
    case 22:
        return sign * 0.0;
    case 23: /* near 1e154, where a square overflows */
        return sign * ldexp(1.0 + take(b) / 256.0, 505 + (int)(take(b) % 20u));
    default:
        return moderate_value(b, scale);
    }
}

/* One of a few settings values: the usual one or one at the edge of the accepted range. */
static double pick(program *b, const double *options, unsigned count)
{
    return options[take(b) % count];
}

static void fail(const char *what, int code)
{
    fprintf(stderr, "emran_fuzz: %s (code %d: %s)\n", what, code, emran_strerror(code));
    abort();
}

static int all_finite(const double *a, size_t size)
{
    for (size_t i = 0; i < size; i++)
        if (!isfinite(a[i]))
            return 0;
    return 1;
}

/* ------------------------------------------------------------------ the learner's state */

/* The state of a learner: the struct (settings, counters, where the arrays are), the doubles
 * before the scratch (state arrays, laid out first by emran_net_init) and the low counters. */
typedef struct {
    emran_net net;
    double *doubles;
    size_t n_doubles, n_counts;
} net_copy;

static size_t state_doubles(const emran_net *net, const void *mem)
{
    return (size_t)(net->work - (const double *)mem);
}

static void save_net(net_copy *copy, const emran_net *net, const void *mem)
{
    copy->net = *net;
    copy->n_doubles = state_doubles(net, mem);
    copy->n_counts = (size_t)net->cfg.max_neurons;
    memcpy(copy->doubles, mem, copy->n_doubles * sizeof(double));
    memcpy(copy->doubles + copy->n_doubles, net->counts, copy->n_counts * sizeof(int64_t));
}

static int net_unchanged(const net_copy *copy, const emran_net *net, const void *mem)
{
    return memcmp(&copy->net, net, sizeof *net) == 0
           && memcmp(copy->doubles, mem, copy->n_doubles * sizeof(double)) == 0
           && memcmp(copy->doubles + copy->n_doubles, net->counts,
                     copy->n_counts * sizeof(int64_t)) == 0;
}

/* Every double of the state finite (stale rows of pruned neurons included: they were finite
 * when written) and every width of a neuron positive. */
static int net_sound(const emran_net *net, const void *mem)
{
    if (!all_finite((const double *)mem, state_doubles(net, mem)))
        return 0;
    for (int64_t z = 0; z < net->n_neurons; z++)
        if (!(net->widths[z] > 0.0))
            return 0;
    return net->n_neurons >= 0 && net->n_neurons <= net->cfg.max_neurons;
}

/* A learner's settings from the program: Table I, varied in the options and at some edges. */
static emran_net_config net_settings(program *b, int64_t m, int64_t n, double *scale)
{
    static const double p0s[] = {0.2, 1e300, 1e-300, 5.0};
    static const double overlaps[] = {0.4, 1e300, 1e-300};
    static const double scales[] = {1.0, 1e-300, 1e300, 3.0};
    static const double rates[] = {0.05, 1e300, 1e-300};
    static const double noises[] = {1e-3, 1e300, 1e-300};
    static const double floors[] = {1e-8, 1e-300, 1e300};
    static const double gains[] = {0.05, 1e300, 0.0};
    emran_net_config c = emran_net_config_paper(m, n, 1 + (int64_t)(take(b) % 6u));
    unsigned flags = take(b);
    c.winner_only = flags & 1u ? 0 : 1;
    c.lms = (flags >> 1 & 3u) == 3u;
    c.adaptive = c.lms ? 0 : !(flags & 8u);
    c.vb = c.adaptive && (flags & 16u);
    c.gated = (flags & 32u) != 0;
    c.pruning = !(flags & 64u);
    c.schedule = (flags & 128u) != 0;
    c.rms_window = 1 + (int64_t)(take(b) % 8u);
    c.prune_window = 1 + (int64_t)(take(b) % 8u);
    c.measurement_noise_window = 1 + (int64_t)(take(b) % 6u);
    c.process_noise_window = 1 + (int64_t)(take(b) % 6u);
    c.gate_patience = 1 + (int64_t)(take(b) % 4u);
    c.gate_threshold = take(b) % 2u ? 3.0 : 1e-300;
    c.distance_decay = take(b) % 2u ? 1.0 : 0.9;
    c.distance_max = 1.0;
    c.prune_threshold = take(b) % 2u ? 3e-3 : 0.5;
    unsigned edges = take(b); /* most programs keep the usual values */
    if (edges < 96u) {
        c.p0 = pick(b, p0s, 4);
        c.overlap = pick(b, overlaps, 3);
        c.learning_rate = pick(b, rates, 3);
        c.measurement_noise0 = pick(b, noises, 3);
        c.measurement_noise_floor = pick(b, floors, 3);
        c.process_noise0 = pick(b, noises, 3);
        c.drift_gain = pick(b, gains, 3);
    }
    for (int64_t j = 0; j < m; j++)
        scale[j] = edges < 64u ? pick(b, scales, 4) : 1.0;
    c.input_scale = scale;
    return c;
}

/* A learner in memory of its own (free with free(*mem)); 0 if the settings are refused. */
static int make_net(emran_net *net, const emran_net_config *cfg, void **mem)
{
    size_t bytes = emran_net_memory(cfg);
    if (bytes == 0)
        return 0;
    *mem = malloc(bytes);
    if (!*mem)
        fail("out of memory", 0);
    const char *field = 0;
    int code = emran_net_init(net, cfg, *mem, bytes, &field);
    if (code != EMRAN_OK)
        fail(field ? field : "emran_net_init refused settings emran_net_memory accepted", code);
    return 1;
}

/* ------------------------------------------------------------------ counts for the report */

typedef struct {
    long programs, refused_settings, steps, ok, errors, faults, restarts, probes;
} tally;

static tally counted;

static int known_learner_error(int code)
{
    return code == EMRAN_E_X || code == EMRAN_E_Y || code == EMRAN_E_OVERFLOW
           || code == EMRAN_E_RANGE || code == EMRAN_E_NUMERIC;
}

/* ------------------------------------------------------------------ the learner's target */

static void fuzz_learner(program *b)
{
    int64_t m = 1 + (int64_t)(take(b) % 4u), n = 1 + (int64_t)(take(b) % 3u);
    double scale[4], x[4], y[3], y_hat[3];
    emran_net_config cfg = net_settings(b, m, n, scale);
    emran_net net;
    void *mem = 0;
    counted.programs++;
    if (!make_net(&net, &cfg, &mem)) {
        counted.refused_settings++;
        return;
    }
    net_copy before;
    before.doubles = malloc(emran_net_memory(&cfg) + 64);
    if (!before.doubles)
        fail("out of memory", 0);
    while (more(b)) {
        int hostile = take(b) % 4u == 0u; /* one sample in four may hold hostile values */
        for (int64_t j = 0; j < m; j++)
            x[j] = hostile ? value(b, 1.0) : moderate_value(b, 1.0);
        for (int64_t i = 0; i < n; i++)
            y[i] = hostile ? value(b, 1.0) : moderate_value(b, 0.1);
        save_net(&before, &net, mem);
        if (take(b) % 8u == 0u) { /* a prediction reads the state, never writes it */
            int code = emran_net_predict(&net, x, y_hat);
            if (code != EMRAN_OK && code != EMRAN_E_X)
                fail("emran_net_predict returned an unknown code", code);
            if (!net_unchanged(&before, &net, mem))
                fail("emran_net_predict changed the state", code);
            continue;
        }
        int code = emran_net_learn(&net, x, y, 0, 0);
        counted.steps++;
        if (code >= 0) {
            counted.ok++;
            if (code > 3 + 4 * net.cfg.max_neurons) /* grew + 2 gated + 4 pruned */
                fail("emran_net_learn returned an unknown result", code);
            if (!net_sound(&net, mem))
                fail("emran_net_learn succeeded and left a non-finite state", code);
        } else {
            counted.errors++;
            if (!known_learner_error(code))
                fail("emran_net_learn returned an unknown error code", code);
            if (!net_unchanged(&before, &net, mem))
                fail("emran_net_learn failed and changed the state", code);
        }
    }
    free(before.doubles);
    free(mem);
}

/* ------------------------------------------------------------------ the law's target */

/* The part of the controller that is state (every field before the step's scratch). */
#define SMC_STATE_BYTES offsetof(emran_smc, scratch)

static int smc_sound(const emran_smc *c)
{
    int64_t n = c->set.n_joints;
    const double *rows[] = {c->s, c->sigma, c->sigma_tilde, c->n_meas, c->n_hat, c->u_eq,
                            c->u_n, c->u};
    for (size_t r = 0; r < sizeof rows / sizeof rows[0]; r++)
        if (!all_finite(rows[r], (size_t)n))
            return 0;
    return all_finite(c->history, (size_t)(EMRAN_HIST_ROWS * n))
           && all_finite(c->g_prev, (size_t)(n * n)) && all_finite(c->chi_prev, (size_t)(3 * n))
           && all_finite(c->chi, (size_t)(3 * n)) && isfinite(c->sigma_tilde_norm);
}

static int known_law_error(int code)
{
    return (code <= EMRAN_E_Q && code >= EMRAN_E_SINGULAR) || code == EMRAN_E_SURFACE
           || code == EMRAN_E_UEQ;
}

/* One sample: moderate values, with hostile ones mixed in when `hostile`. A probe is always
 * the same moderate sample. */
static void sample(program *b, int64_t n, int probe, int hostile, double *q, double *qd,
                   double *q_ref, double *f, double *g)
{
    program quiet = {0, 0, 0}; /* an empty program reads as 0: a fixed moderate value */
    program *src = probe ? &quiet : b;
    double (*get)(program *, double) = hostile && !probe ? value : moderate_value;
    for (int64_t i = 0; i < n; i++) {
        q[i] = get(src, 1.0) + (probe ? 0.1 * (double)i : 0.0);
        qd[i] = get(src, 1.0);
        f[i] = get(src, 5.0);
        for (int r = 0; r < 3; r++)
            q_ref[r * n + i] = get(src, 1.0) + (probe ? 0.01 * r : 0.0);
        for (int64_t j = 0; j < n; j++) /* diagonally dominant when moderate */
            g[i * n + j] = (i == j ? 10.0 : 0.0) + get(src, 0.5);
    }
}

static void fuzz_law(program *b, int64_t kind)
{
    static const double dts[] = {0.01, 1e-150, 1e150, 0.001};
    static const double g_norms[] = {12.0, 1e300, 1e-300};
    static const double rhos[] = {0.5, 1e-300, 1e300, 50.0}; /* 0.5 or 50 when moderate */
    static const double limits[] = {10.0, 1e-300, 1e300};
    int64_t n = 1 + (int64_t)(take(b) % 4u);
    emran_smc_settings set;
    memset(&set, 0, sizeof set);
    set.n_joints = n;
    unsigned edges = take(b);
    int moderate = edges >= 96u; /* the usual settings: a moderate probe must then pass */
    set.dt = moderate ? 0.01 : pick(b, dts, 4);
    set.g_norm = moderate ? 12.0 : pick(b, g_norms, 3);
    set.rho_s = pick(b, rhos, moderate ? 1 : 4) * (moderate && take(b) % 2u ? 100.0 : 1.0);
    set.alpha = take(b) % 2u ? 0.95 : -0.5;
    set.outside = take(b) % 2u ? EMRAN_OUTSIDE_PAPER : EMRAN_OUTSIDE_ZERO;
    set.estimator = kind;
    set.guarded = (kind == EMRAN_EST_NN || kind == EMRAN_EST_TDE_NN) && take(b) % 2u;
    for (int64_t i = 0; i < n; i++) {
        set.lambda[i * n + i] = 0.92;
        if (i + 1 < n)
            set.lambda[i * n + i + 1] = 0.05 * (double)(take(b) % 3u);
        set.theta[i] = 0.3;
        set.voltage_limit[i] = moderate ? 10.0 : pick(b, limits, 3);
    }
    emran_net net, *netp = 0;
    void *mem = 0;
    double scale[3 * EMRAN_MAX_JOINTS];
    counted.programs++;
    if (kind == EMRAN_EST_NN || kind == EMRAN_EST_TDE_NN) {
        emran_net_config cfg = net_settings(b, 3 * n, n, scale);
        if (!make_net(&net, &cfg, &mem)) {
            counted.refused_settings++;
            return;
        }
        netp = &net;
    }
    emran_smc ctrl;
    memset(&ctrl, 0, sizeof ctrl);
    const char *field = 0;
    if (emran_smc_init(&ctrl, &set, netp, &field) != EMRAN_OK) {
        if (moderate)
            fail(field ? field : "emran_smc_init refused the usual settings", EMRAN_E_CONFIG);
        counted.refused_settings++;
        free(mem);
        return;
    }
    emran_smc before;
    net_copy net_before;
    net_before.doubles = netp ? malloc(emran_net_memory(&net.cfg) + 64) : 0;
    if (netp && !net_before.doubles)
        fail("out of memory", 0);
    double q[EMRAN_MAX_JOINTS], qd[EMRAN_MAX_JOINTS], q_ref[3 * EMRAN_MAX_JOINTS];
    double f[EMRAN_MAX_JOINTS], g[EMRAN_MAX_JOINTS * EMRAN_MAX_JOINTS];
    double u[EMRAN_MAX_JOINTS], last_good[EMRAN_MAX_JOINTS] = {0};
    while (more(b)) {
        unsigned op = take(b);
        if (op == 255u) { /* forget the history: the last good voltage is then 0 */
            emran_smc_reset(&ctrl);
            memset(last_good, 0, sizeof last_good);
            continue;
        }
        int probe = moderate && op % 5u == 0u;
        sample(b, n, probe, op % 3u == 0u, q, qd, q_ref, f, g); /* a third may be hostile */
        memcpy(&before, &ctrl, SMC_STATE_BYTES);
        if (netp)
            save_net(&net_before, netp, mem);
        for (int64_t i = 0; i < n; i++)
            u[i] = NAN; /* so that an error that writes no u shows */
        int code = emran_smc_step(&ctrl, q, qd, q_ref, f, g, u);
        counted.steps++;
        counted.probes += probe;
        if (code == EMRAN_OK) {
            counted.ok++;
            counted.faults += ctrl.fault != EMRAN_FAULT_NONE;
            counted.restarts += (ctrl.fault & EMRAN_FAULT_HISTORY) != 0;
            for (int64_t i = 0; i < n; i++)
                if (!(isfinite(u[i]) && fabs(u[i]) <= set.voltage_limit[i]))
                    fail("EMRAN_OK with a voltage that is not finite or beyond U_M", code);
            if (!smc_sound(&ctrl))
                fail("EMRAN_OK left a non-finite value in the controller's state", code);
            if (netp && !net_sound(netp, mem))
                fail("EMRAN_OK left a non-finite value in the learner's state", code);
            memcpy(last_good, u, (size_t)n * sizeof(double));
        } else {
            counted.errors++;
            if (probe)
                fail("a moderate sample was refused: an earlier sample blocks the law", code);
            if (!known_law_error(code))
                fail("emran_smc_step returned an unknown error code", code);
            if (memcmp(u, last_good, (size_t)n * sizeof(double)) != 0)
                fail("an error returned a voltage other than the last good one", code);
            if (memcmp(&before, &ctrl, SMC_STATE_BYTES) != 0)
                fail("an error changed the controller's state", code);
            if (netp && !net_unchanged(&net_before, netp, mem))
                fail("an error changed the learner's state", code);
        }
    }
    free(net_before.doubles);
    free(mem);
}

static void run(const uint8_t *data, size_t size, int target)
{
    program b = {data, size, 0};
    if (target == 4)
        fuzz_learner(&b);
    else
        fuzz_law(&b, target);
}

#ifdef EMRAN_FUZZ_MAIN
/* xorshift64*: a small seeded generator, the same stream on every platform. */
static uint64_t next(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ull;
}

int main(int argc, char **argv)
{
    static const char *targets[] = {"none", "tde", "nn", "tde+nn", "learner"};
    int target = -1;
    if (argc == 4)
        for (int t = 0; t < 5; t++)
            if (strcmp(argv[1], targets[t]) == 0)
                target = t;
    if (target < 0) {
        fprintf(stderr, "usage: %s none|tde|nn|tde+nn|learner ITERATIONS SEED\n", argv[0]);
        return 2;
    }
    long iterations = strtol(argv[2], 0, 10);
    uint64_t state = strtoull(argv[3], 0, 10) * 2654435761ull + 1ull;
    static uint8_t data[4096];
    for (long it = 0; it < iterations; it++) {
        size_t size = 16 + (size_t)(next(&state) % (sizeof data - 16));
        for (size_t i = 0; i < size; i++)
            data[i] = (uint8_t)(next(&state) >> 56);
        run(data, size, target);
    }
    printf("{\"target\": \"%s\", \"programs\": %ld, \"refused_settings\": %ld, \"steps\": %ld, "
           "\"ok\": %ld, \"errors\": %ld, \"faults\": %ld, \"restarts\": %ld, \"probes\": %ld}\n",
           targets[target], counted.programs, counted.refused_settings, counted.steps,
           counted.ok, counted.errors, counted.faults, counted.restarts, counted.probes);
    return 0;
}
#else
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    run(data + 1, size - 1, data[0] % 5);
    return 0;
}
#endif
