/*
 * emran_net.c - EMRAN: growth (4)-(9), (14), pruning (15), the (A)EKF update (11)-(21).
 *
 * The compiled step of the emran package: its Python learner runs this file (the extension
 * emran._clib) on its own state buffers, and `emran export` ships it to a robot. The
 * per-equation reference it is tested against is the numpy of emran/network (rbf, growth,
 * pruning, kalman). See emran.h.
 */
#include "emran.h"

#include <math.h> /* exp, sqrt only */

#define EMRAN_INF (1.0 / 0.0)

static int finite_value(double v) { return v - v == 0.0; } /* false for NaN and +-inf */

static int all_finite(const double *a, int64_t size)
{
    for (int64_t i = 0; i < size; i++)
        if (!finite_value(a[i]))
            return 0;
    return 1;
}

/* Python's max(a, b) / min(a, b) on floats: a unless b is strictly larger (smaller). */
static double max2(double a, double b) { return b > a ? b : a; }
static double min2(double a, double b) { return b < a ? b : a; }
static double absv(double a) { return a < 0.0 ? -a : a; }

static void copy(double *to, const double *from, int64_t size)
{
    for (int64_t i = 0; i < size; i++)
        to[i] = from[i];
}

const char *emran_strerror(int code)
{
    switch (code) {
    case EMRAN_OK: return "ok";
    case EMRAN_E_X: return "x must contain only finite values (no NaN or inf)";
    case EMRAN_E_Y: return "y must contain only finite values (no NaN or inf)";
    case EMRAN_E_CONFIG: return "a setting is out of range";
    case EMRAN_E_MEMORY: return "the memory given is NULL or too small";
    case EMRAN_E_NUMERIC: return "the update failed (innovation covariance S not positive "
                                 "definite, or a non-finite result); the learner's state is "
                                 "unchanged";
    case EMRAN_E_STATE: return "the state to load is inconsistent";
    case EMRAN_E_OVERFLOW: return "the squared error norm overflows";
    case EMRAN_E_RANGE: return "x is beyond the learner's range (x / input_scale, or the new "
                               "neuron's width, is not finite); the learner's state is unchanged";
    case EMRAN_E_Q: return "q must be finite";
    case EMRAN_E_QD: return "qd must be finite";
    case EMRAN_E_QREF: return "q_ref must be finite";
    case EMRAN_E_F: return "model.f(q, qd) must be finite";
    case EMRAN_E_G: return "model.g(q) must be finite";
    case EMRAN_E_SINGULAR: return "model.g(q) is singular";
    case EMRAN_E_NHAT: return "estimator prediction n_hat must be finite";
    case EMRAN_E_SURFACE: return "the sliding surface overflows at this sample: s (28), sigma (29) "
                                 "or sigma~ (32) is not finite (q, qd or q_ref too large for T)";
    case EMRAN_E_UEQ: return "the equivalent control u_eq (30) overflows at this sample (q, qd, "
                             "q_ref or f too large for T^2 g)";
    case EMRAN_E_UN: return "the term u_n (31) overflows at this sample (the estimate n_hat is "
                            "too large for T g)";
    default: return "unknown error";
    }
}

emran_net_config emran_net_config_paper(int64_t n_inputs, int64_t n_outputs, int64_t max_neurons)
{
    emran_net_config c;
    c.n_inputs = n_inputs;
    c.n_outputs = n_outputs;
    c.max_neurons = max_neurons;
    c.rms_window = 48;
    c.prune_window = 100;
    c.measurement_noise_window = 50;
    c.process_noise_window = 50;
    c.winner_only = 1;
    c.adaptive = 1;
    c.lms = 0;
    c.pruning = 1;
    c.schedule = 0;
    c.error_threshold = 4e-4;
    c.rms_threshold = 3e-4;
    c.distance_threshold = 0.3;
    c.distance_max = 0.3;
    c.distance_min = 0.3;
    c.distance_decay = 1.0;
    c.prune_threshold = 3e-3;
    c.overlap = 0.4;
    c.p0 = 0.2;
    c.measurement_noise0 = 1e-3;
    c.process_noise0 = 8e-3;
    c.measurement_noise_floor = 1e-8;
    c.process_noise_floor = 0.0;
    c.width_floor = 1e-6;
    c.learning_rate = 0.05;
    c.vb = 0;
    c.gated = 0;
    c.gate_patience = 5;
    c.noise_forgetting = 0.99;
    c.drift_gain = 0.05;
    c.drift_smoothing = 0.02;
    c.gate_threshold = 1.0;
    c.linear_tail = 0;
    c.relative_thresholds = 0;
    c.scale_window = 1000;
    c.joint_output_weights = 0;
    c.tail_per_output = 0;
    c.tail_degree = 1;
    c.process_noise_ratio = EMRAN_INF;
    c.input_scale = 0;
    return c;
}

int emran_net_config_check(const emran_net_config *c, const char **field)
{
    const char *bad = 0;
#define NEED(cond, name) do { if (!bad && !(cond)) bad = name; } while (0)
    NEED(c != 0, "cfg");
    if (bad) goto done;
    NEED(c->n_inputs >= 1, "n_inputs");
    NEED(c->n_outputs >= 1, "n_outputs");
    NEED(c->max_neurons >= 1, "max_neurons");
    NEED(c->rms_window >= 1, "rms_window");
    NEED(c->prune_window >= 1, "prune_window");
    NEED(c->measurement_noise_window >= 1, "measurement_noise_window");
    NEED(c->process_noise_window >= 1, "process_noise_window");
    NEED(c->winner_only == 0 || c->winner_only == 1, "winner_only");
    NEED(c->adaptive == 0 || c->adaptive == 1, "adaptive");
    NEED(c->lms == 0 || c->lms == 1, "update_rule");
    NEED(c->pruning == 0 || c->pruning == 1, "pruning");
    NEED(c->schedule == 0 || c->schedule == 1, "distance_decay");
    NEED(finite_value(c->error_threshold) && c->error_threshold >= 0.0, "error_threshold");
    NEED(finite_value(c->rms_threshold) && c->rms_threshold >= 0.0, "rms_threshold");
    NEED(finite_value(c->process_noise0) && c->process_noise0 >= 0.0, "process_noise0");
    NEED(finite_value(c->process_noise_floor) && c->process_noise_floor >= 0.0, "process_noise_floor");
    NEED(finite_value(c->distance_threshold) && c->distance_threshold > 0.0, "distance_threshold");
    NEED(finite_value(c->distance_max) && c->distance_max > 0.0, "distance_max");
    NEED(finite_value(c->distance_min) && c->distance_min > 0.0, "distance_min");
    NEED(finite_value(c->overlap) && c->overlap > 0.0, "overlap");
    NEED(finite_value(c->p0) && c->p0 > 0.0, "p0");
    NEED(finite_value(c->measurement_noise0) && c->measurement_noise0 > 0.0, "measurement_noise0");
    NEED(finite_value(c->learning_rate) && c->learning_rate > 0.0, "learning_rate");
    NEED(finite_value(c->measurement_noise_floor) && c->measurement_noise_floor > 0.0,
         "measurement_noise_floor");
    NEED(finite_value(c->width_floor) && c->width_floor > 0.0, "width_floor");
    NEED(finite_value(c->prune_threshold) && c->prune_threshold >= 0.0 && c->prune_threshold <= 1.0,
         "prune_threshold");
    NEED(finite_value(c->distance_decay) && c->distance_decay > 0.0 && c->distance_decay <= 1.0,
         "distance_decay");
    NEED(!c->schedule || c->distance_min <= c->distance_max, "distance_min");
    NEED(!(c->adaptive && c->lms), "adaptive");
    NEED(c->vb == 0 || c->vb == 1, "noise_estimator");
    NEED(c->gated == 0 || c->gated == 1, "gate_probability");
    NEED(c->gate_patience >= 1, "gate_patience");
    NEED(finite_value(c->noise_forgetting) && c->noise_forgetting > 0.0
         && c->noise_forgetting <= 1.0, "noise_forgetting");
    NEED(finite_value(c->drift_gain) && c->drift_gain >= 0.0, "drift_gain");
    NEED(finite_value(c->drift_smoothing) && c->drift_smoothing > 0.0
         && c->drift_smoothing <= 1.0, "drift_smoothing");
    NEED(!c->gated || (finite_value(c->gate_threshold) && c->gate_threshold > 0.0),
         "gate_probability");
    NEED(c->linear_tail == 0 || c->linear_tail == 1, "linear_tail");
    NEED(c->relative_thresholds == 0 || c->relative_thresholds == 1, "relative_thresholds");
    NEED(c->scale_window >= 2, "scale_window");
    NEED(c->joint_output_weights == 0
         || (c->joint_output_weights == 1 && c->winner_only && !c->lms), "joint_output_weights");
    NEED(c->tail_per_output == 0
         || (c->tail_per_output == 1 && c->linear_tail && c->winner_only && !c->lms
             && !c->joint_output_weights), "tail_per_output");
    NEED(c->tail_degree == 1 || (c->tail_degree == 2 && c->linear_tail), "tail_degree");
    NEED(c->process_noise_ratio > 0.0, "process_noise_ratio"); /* +inf: no ceiling; NaN fails */
    if (!bad && c->input_scale) {
        for (int64_t j = 0; j < c->n_inputs; j++)
            NEED(finite_value(c->input_scale[j]) && c->input_scale[j] > 0.0, "input_scale");
    }
#undef NEED
done:
    if (field)
        *field = bad;
    return bad ? EMRAN_E_CONFIG : EMRAN_OK;
}


/* ------------------------------------------------------------------------------ sizes */

/* b = n + m + 1: a neuron's parameters [lambda_z, c_z, beta_z] (10). */
static int64_t block(const emran_net_config *c) { return c->n_outputs + c->n_inputs + 1; }

/* mt: the tail's inputs f(chi), m of them, or m + m (m + 1) / 2 with degree 2 (PAPER-NOTES 38);
 * 0 without the tail. */
static int64_t tail_width(const emran_net_config *c)
{
    int64_t m = c->n_inputs;
    return !c->linear_tail ? 0 : c->tail_degree == 2 ? m + m * (m + 1) / 2 : m;
}

/* l: lambda_0's n doubles, and A's n mt with the tail (PAPER-NOTES 19). */
static int64_t linear_size(const emran_net_config *c)
{
    return c->n_outputs * (1 + tail_width(c));
}

/* out[i] = lambda_0i + A_i f(chi) for every output i, A_i the tail's row i (mt entries after
 * lambda_0 in l), chi_j = x_j / scale_j (scale NULL: x is chi): f(chi) = chi, then with degree
 * 2 the products chi_j chi_k for j <= k, row by row of the upper triangle
 * (emran.network.rbf.tail_features; PAPER-NOTES 19, 38). Each output's sum runs in that
 * order; the outputs run side by side, so that each chi_j and chi_j chi_k is formed once. */
static void add_tails(const emran_net_config *c, const double *l, const double *x,
                      const double *scale, double *out)
{
    int64_t n = c->n_outputs, m = c->n_inputs, mt = tail_width(c);
    const double *A = l + n;
    for (int64_t i = 0; i < n; i++)
        out[i] = l[i];
    for (int64_t j = 0; c->linear_tail && j < m; j++) {
        double xj = scale ? x[j] / scale[j] : x[j];
        for (int64_t i = 0; i < n; i++)
            out[i] += A[i * mt + j] * xj; /* (1) + A chi */
    }
    for (int64_t j = 0, a = m; c->linear_tail && c->tail_degree == 2 && j < m; j++) {
        double xj = scale ? x[j] / scale[j] : x[j];
        for (int64_t k = j; k < m; k++, a++) {
            double f = xj * (scale ? x[k] / scale[k] : x[k]);
            for (int64_t i = 0; i < n; i++)
                out[i] += A[i * mt + a] * f; /* + A_jk chi_j chi_k */
        }
    }
}

/* A neuron's own block in winner mode: b, or m + 1 ([c_z, beta_z]) with the joint output
 * block (PAPER-NOTES 22). */
static int64_t unit_block(const emran_net_config *c)
{
    return c->joint_output_weights ? c->n_inputs + 1 : block(c);
}

/* Side (and row stride) of the stored P0: l, or l + C n with the joint block. */
static int64_t output_stride(const emran_net_config *c)
{
    return linear_size(c) + (c->joint_output_weights ? c->max_neurons * c->n_outputs : 0);
}

/* Side (and row stride) of the full mode's P: l + C b. */
static int64_t full_stride(const emran_net_config *c)
{
    return linear_size(c) + c->max_neurons * block(c);
}

/* The largest subproblem of a step: nu parameters. */
static int64_t step_size(const emran_net_config *c)
{
    return c->winner_only ? output_stride(c) + unit_block(c) : full_stride(c);
}

static int64_t stats_size(const emran_net_config *c)
{
    return c->relative_thresholds ? 1 + 2 * c->n_inputs : 0;
}

/* Doubles of one step's scratch: xs, phi, d2, peak, y_hat, e; then w, H, P and the filter's:
 * P- H, R, the windows' undo, H_i^T H_i, beta, the "vb" temporaries, S, its factor, V, a, and
 * the per-output tail's S^-1 e and a block's u. */
static int64_t work_doubles(const emran_net_config *c)
{
    int64_t n = c->n_outputs, m = c->n_inputs, C = c->max_neurons, nu = step_size(c);
    return m + 2 * C + 3 * n + nu + 3 * nu * n + nu * nu + 5 * n * n + 7 * n + 2
           + tail_width(c);
}

/* Doubles of the state and of one step's scratch, and the int64s of the pruning counters and
 * of pruning's kept indices. */
static void sizes(const emran_net_config *c, int64_t *n_doubles, int64_t *n_ints)
{
    int64_t n = c->n_outputs, m = c->n_inputs, C = c->max_neurons, nl = linear_size(c);
    int64_t NO = output_stride(c), bu = unit_block(c), NU = full_stride(c);
    int64_t state = nl + C * n + C * m + C + (c->winner_only ? NO * NO + C * bu * bu : NU * NU)
                    + c->rms_window + c->measurement_noise_window * n + c->process_noise_window
                    + 2 * n + 4 + stats_size(c) + m;
    *n_doubles = state + work_doubles(c);
    *n_ints = C + NU;
}

size_t emran_net_scratch_memory(const emran_net_config *cfg)
{
    if (emran_net_config_check(cfg, 0) != EMRAN_OK)
        return 0;
    return (size_t)(work_doubles(cfg) * (int64_t)sizeof(double)
                    + full_stride(cfg) * (int64_t)sizeof(int64_t));
}

int emran_net_init_scratch(emran_net *net, const emran_net_config *cfg, void *mem, size_t bytes,
                           const char **field)
{
    if (field)
        *field = 0;
    if (emran_net_config_check(cfg, field) != EMRAN_OK)
        return EMRAN_E_CONFIG;
    if (!net || !mem || ((uintptr_t)mem % 8) != 0 || bytes < emran_net_scratch_memory(cfg))
        return EMRAN_E_MEMORY;
    net->cfg = *cfg;
    net->cfg.input_scale = 0;
    net->linear = net->weights = net->centers = net->widths = 0;
    net->P0 = net->Pb = net->Pf = net->err_ring = net->r_ring = net->q_ring = 0;
    net->vb = net->stats = net->scale = 0;
    net->counts = 0;
    net->work = (double *)mem;
    net->keep = (int64_t *)(net->work + work_doubles(cfg));
    net->n_neurons = net->n_seen = net->n_errors = net->n_r = net->n_q = 0;
    net->n_gated = net->n_gate_run = 0;
    return EMRAN_OK;
}

size_t emran_net_memory(const emran_net_config *cfg)
{
    int64_t nd, ni;
    if (emran_net_config_check(cfg, 0) != EMRAN_OK)
        return 0;
    sizes(cfg, &nd, &ni);
    return (size_t)(nd * (int64_t)sizeof(double) + ni * (int64_t)sizeof(int64_t));
}

int emran_net_init(emran_net *net, const emran_net_config *cfg, void *mem, size_t bytes,
                   const char **field)
{
    int64_t nd, ni;
    if (field)
        *field = 0;
    if (emran_net_config_check(cfg, field) != EMRAN_OK)
        return EMRAN_E_CONFIG;
    if (!net || !mem || ((uintptr_t)mem % 8) != 0 || bytes < emran_net_memory(cfg))
        return EMRAN_E_MEMORY;
    sizes(cfg, &nd, &ni);
    int64_t n = cfg->n_outputs, m = cfg->n_inputs, C = cfg->max_neurons, nl = linear_size(cfg);
    int64_t NO = output_stride(cfg), bu = unit_block(cfg), NU = full_stride(cfg);
    double *p = (double *)mem;
    for (int64_t i = 0; i < nd; i++)
        p[i] = 0.0;
    net->cfg = *cfg;
    net->linear = p; p += nl;
    net->weights = p; p += C * n;
    net->centers = p; p += C * m;
    net->widths = p; p += C;
    if (cfg->winner_only) {
        net->P0 = p; p += NO * NO;
        net->Pb = p; p += C * bu * bu;
        net->Pf = 0;
    } else {
        net->P0 = 0;
        net->Pb = 0;
        net->Pf = p; p += NU * NU;
    }
    net->err_ring = p; p += cfg->rms_window;
    net->r_ring = p; p += cfg->measurement_noise_window * n;
    net->q_ring = p; p += cfg->process_noise_window;
    net->vb = p; p += 2 * n + 4;
    net->stats = cfg->relative_thresholds ? p : 0; p += stats_size(cfg);
    net->scale = p; p += m;
    net->work = p;
    net->counts = (int64_t *)((double *)mem + nd);
    net->keep = net->counts + C;
    for (int64_t i = 0; i < ni; i++)
        net->counts[i] = 0;
    for (int64_t j = 0; j < m; j++)
        net->scale[j] = cfg->input_scale ? cfg->input_scale[j] : 1.0;
    net->cfg.input_scale = net->scale;
    net->n_neurons = net->n_seen = net->n_errors = net->n_r = net->n_q = 0;
    net->n_gated = net->n_gate_run = 0;
    net->vb[0] = 1.0; /* the Python's initial "vb" state: alpha = 1, beta = sigma_v^2(0), */
    for (int64_t i = 0; i < n; i++) /* c0 = 1, q = sigma_eta^2(0) within its bounds */
        net->vb[1 + i] = cfg->measurement_noise0;
    net->vb[1 + 2 * n] = 1.0;
    {
        double q_min = max2(cfg->process_noise_floor, 1e-12 * cfg->p0);
        double q = max2(cfg->process_noise0, q_min);
        net->vb[3 + 2 * n] = q > cfg->p0 ? cfg->p0 : q;
    }
    for (int64_t i = 0; i < cfg->measurement_noise_window * n; i++)
        net->r_ring[i] = cfg->measurement_noise0; /* window seeds, PAPER-NOTES 4 */
    for (int64_t i = 0; i < cfg->process_noise_window; i++)
        net->q_ring[i] = cfg->process_noise0;
    for (int64_t i = 0; i < nl; i++) { /* [lambda_0, A] start at 0 with covariance p0 I */
        if (cfg->winner_only)          /* (PAPER-NOTES 7, 19) */
            net->P0[i * NO + i] = cfg->p0;
        else
            net->Pf[i * NU + i] = cfg->p0;
    }
    return EMRAN_OK;
}

/* ------------------------------------------------------------------------------ the forward pass */

/* d2[k] += sum over j = j0 .. j1-1 of (chi[j - j0] - C[k m + j])^2 for k < nz, each sum in
 * the order of j: four neurons' sums side by side in registers (a single sum waits on each
 * addition before the next). */
static inline void add_distances(const double *chi, const double *C, int64_t m, int64_t j0,
                                 int64_t j1, int64_t nz, double *d2)
{
    int64_t k = 0;
    for (; k + 4 <= nz; k += 4) {
        const double *c0 = C + k * m, *c1 = c0 + m, *c2 = c1 + m, *c3 = c2 + m;
        double s0 = d2[k], s1 = d2[k + 1], s2 = d2[k + 2], s3 = d2[k + 3];
        for (int64_t j = j0; j < j1; j++) {
            double xj = chi[j - j0];
            double t0 = xj - c0[j], t1 = xj - c1[j], t2 = xj - c2[j], t3 = xj - c3[j];
            s0 += t0 * t0;
            s1 += t1 * t1;
            s2 += t2 * t2;
            s3 += t3 * t3;
        }
        d2[k] = s0;
        d2[k + 1] = s1;
        d2[k + 2] = s2;
        d2[k + 3] = s3;
    }
    for (; k < nz; k++) {
        double s = d2[k];
        for (int64_t j = j0; j < j1; j++) {
            double t = chi[j - j0] - C[k * m + j];
            s += t * t;
        }
        d2[k] = s;
    }
}

/* Inputs a prediction scales at once, on the stack (emran_net_predict has no scratch). */
#define CHI_CHUNK 32

/* d2[k] = ||chi - c_z||^2 and phi[k] = phi_z of (3) for the neurons z = z0 + k, k < nz,
 * chi_j = x_j / scale_j (scale NULL: x is chi, and the learner's step passes it so), each
 * distance summed in the order of j. */
static void activations(const emran_net *net, const double *x, const double *scale,
                        int64_t z0, int64_t nz, double *phi, double *d2)
{
    int64_t m = net->cfg.n_inputs;
    const double *C = net->centers + z0 * m;
    for (int64_t k = 0; k < nz; k++)
        d2[k] = 0.0;
    if (!scale)
        add_distances(x, C, m, 0, m, nz, d2);
    for (int64_t j0 = 0; scale && j0 < m; j0 += CHI_CHUNK) {
        double chi[CHI_CHUNK];
        int64_t j1 = m - j0 < CHI_CHUNK ? m : j0 + CHI_CHUNK;
        for (int64_t j = j0; j < j1; j++)
            chi[j - j0] = x[j] / scale[j];
        add_distances(chi, C, m, j0, j1, nz, d2);
    }
    for (int64_t k = 0; k < nz; k++) {
        double beta = net->widths[z0 + k];
        phi[k] = exp(-d2[k] / (beta * beta)); /* (3) */
    }
}

/* Neurons a prediction forms the activations of at once, on the stack: its inputs are scaled
 * once a group. */
#define PREDICT_GROUP 32

int emran_net_predict(const emran_net *net, const double *x, double *out)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, L = net->n_neurons;
    if (!all_finite(x, m))
        return EMRAN_E_X;
    add_tails(c, net->linear, x, net->scale, out);
    for (int64_t z0 = 0; z0 < L; z0 += PREDICT_GROUP) {
        double phi[PREDICT_GROUP], d2[PREDICT_GROUP];
        int64_t nz = L - z0 < PREDICT_GROUP ? L - z0 : PREDICT_GROUP;
        activations(net, x, net->scale, z0, nz, phi, d2);
        for (int64_t k = 0; k < nz; k++)
            for (int64_t i = 0; i < n; i++)
                out[i] += phi[k] * net->weights[(z0 + k) * n + i]; /* (1) */
    }
    return EMRAN_OK;
}

/* sum_j a[j stride], j < count, in index order: a window's sum (the rings of (5), (20), (21)). */
static double window_sum(const double *a, int64_t count, int64_t stride)
{
    double s = 0.0;
    for (int64_t j = 0; j < count; j++)
        s += a[j * stride];
    return s;
}

/* ------------------------------------------------------------------------------ linear algebra */

/* S = Lc Lc^T with Lc lower triangular (n x n); 0 if S is not positive definite. */
static int cholesky(const double *S, double *Lc, int64_t n)
{
    for (int64_t j = 0; j < n; j++) {
        double s = S[j * n + j];
        for (int64_t k = 0; k < j; k++)
            s -= Lc[j * n + k] * Lc[j * n + k];
        if (!(s > 0.0))
            return 0;
        Lc[j * n + j] = sqrt(s);
        for (int64_t i = j + 1; i < n; i++) {
            double t = S[i * n + j];
            for (int64_t k = 0; k < j; k++)
                t -= Lc[i * n + k] * Lc[j * n + k];
            Lc[i * n + j] = t / Lc[j * n + j];
        }
    }
    return 1;
}

/* The halves of a solve with S = Lc Lc^T, for solve_rows. */
enum { FORWARD = 1, BACK = 2 };

/* For each of the `count` rows c of B (count, n): X[c] = Lc^-1 B[c] (FORWARD), X[c] =
 * Lc^-T B[c] (BACK), or X[c] = (Lc Lc^T)^-1 B[c] (FORWARD | BACK: the first, then the second
 * on its result). The rows are solved side by side, one entry of each at a time: every row's
 * sums are in the same order as alone, and the divisions of different rows do not wait on
 * each other. X may be B (an entry is read before it is written). */
static inline void solve_rows(const double *Lc, const double *B, double *X, int64_t n,
                              int64_t count, int halves)
{
    for (int64_t i = 0; i < n; i++)
        for (int64_t c = 0; c < count; c++) {
            const double *b = B + c * n;
            double *x = X + c * n, t = b[i];
            for (int64_t k = 0; (halves & FORWARD) && k < i; k++)
                t -= Lc[i * n + k] * x[k];
            x[i] = halves & FORWARD ? t / Lc[i * n + i] : t;
        }
    for (int64_t i = n - 1; (halves & BACK) && i >= 0; i--)
        for (int64_t c = 0; c < count; c++) {
            double *x = X + c * n, t = x[i];
            for (int64_t k = i + 1; k < n; k++)
                t -= Lc[k * n + i] * x[k];
            x[i] = t / Lc[i * n + i];
        }
}

/* ------------------------------------------------------------------------------ the noise */

/* The "vb" estimate of R (variational Bayes, Sarkka and Nummenmaa; PAPER-NOTES 16) into R and
 * the new beta into beta, from A = H^T P- H; returns the new alpha, or -1 if S is not positive
 * definite. scratch: 2 n^2 + n. */
static double vb_noise(const emran_net *net, const double *e, const double *A, double *R,
                       double *beta, double *scratch)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs;
    const double *vb = net->vb;
    double rho = c->noise_forgetting, floor = c->measurement_noise_floor;
    double *S = scratch, *Lc = S + n * n, *x = Lc + n * n, *Y = S; /* Y: S once factored */
    double alpha_prior = rho * (vb[0] - 1.0) + 1.0; /* alpha- = rho (alpha - 1) + 1 */
    double alpha = alpha_prior + 0.5;               /* alpha = alpha- + 1/2 */
    for (int64_t i = 0; i < n; i++)
        R[i] = max2(rho * vb[1 + i] / alpha_prior, floor); /* R = beta- / alpha- */
    for (int it = 0; it < 2; it++) { /* VB_ITERATIONS fixed-point passes */
        for (int64_t i = 0; i < n; i++)
            for (int64_t k = 0; k < n; k++)
                S[i * n + k] = A[i * n + k] + (i == k ? R[i] : 0.0); /* S = R + H^T P- H */
        if (!cholesky(S, Lc, n))
            return -1.0;
        solve_rows(Lc, e, x, n, 1, FORWARD | BACK);    /* S^-1 e */
        solve_rows(Lc, A, Y, n, n, FORWARD | BACK);    /* row i: S^-1 A_i (A is symmetric) */
        for (int64_t i = 0; i < n; i++) {
            double a_post = A[i * n + i];
            for (int64_t k = 0; k < n; k++)
                a_post -= A[i * n + k] * Y[i * n + k]; /* (H^T P+ H)_ii */
            double e_post = R[i] * x[i];         /* y - h(w+) = R S^-1 e */
            beta[i] = rho * vb[1 + i] + 0.5 * (e_post * e_post + a_post);
        }
        for (int64_t i = 0; i < n; i++)
            R[i] = max2(beta[i] / alpha, floor); /* R = beta / alpha */
    }
    return alpha;
}

/* Commit the "vb" state: alpha, beta, and q moved by the whiteness test of the whitened
 * innovations u (log q += eta rho_1, q kept in [max(q_floor, 1e-12 p0), min(p0,
 * process_noise_ratio mean(R))], PAPER-NOTES 23). Returns 0, with nothing written, if a value
 * of the new state is not finite (u so large that u^T u overflows, say). */
static int drift_test(emran_net *net, const double *u, double q, double alpha,
                      const double *beta)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs;
    double *vb = net->vb, uu = 0.0, cross = 0.0, r = 0.0;
    for (int64_t i = 0; i < n; i++) {
        uu += u[i] * u[i];
        cross += u[i] * vb[1 + n + i];
    }
    double lam = c->drift_smoothing;
    double c0 = (1.0 - lam) * vb[1 + 2 * n] + lam * uu / (double)n;    /* EW mean u_k^T u_k / n */
    double c1 = (1.0 - lam) * vb[2 + 2 * n] + lam * cross / (double)n; /* u_k^T u_k-1 / n */
    double corr = c0 > 0.0 ? c1 / c0 : 0.0;
    for (int64_t i = 0; i < n; i++)
        r += max2(beta[i] / alpha, c->measurement_noise_floor);
    double q_min = max2(c->process_noise_floor, 1e-12 * c->p0);
    double q_ratio = c->process_noise_ratio * r / (double)n;
    double q_max = q_ratio < c->p0 ? q_ratio : c->p0;
    double qn = max2(q * exp(c->drift_gain * corr), q_min);
    qn = q_max < qn ? q_max : qn;
    if (!(finite_value(alpha) && finite_value(c0) && finite_value(c1) && finite_value(qn)
          && all_finite(beta, n) && all_finite(u, n)))
        return 0;
    vb[0] = alpha;
    for (int64_t i = 0; i < n; i++) {
        vb[1 + i] = beta[i];
        vb[1 + n + i] = u[i];
    }
    vb[1 + 2 * n] = c0;
    vb[2 + 2 * n] = c1;
    vb[3 + 2 * n] = qn;
    return 1;
}

/* This step's q: the "vb" state's, else the mean of the process-noise window (20). */
static double step_noise(const emran_net *net)
{
    if (net->cfg.adaptive && net->cfg.vb)
        return net->vb[3 + 2 * net->cfg.n_outputs];
    return window_sum(net->q_ring, net->cfg.process_noise_window, 1)
           / (double)net->cfg.process_noise_window;
}

/* r_i of the R held before this sample: beta_i / alpha of the "vb" state (floored), else the
 * mean of the measurement-noise window (21). */
static double held_noise(const emran_net *net, int64_t i)
{
    const emran_net_config *c = &net->cfg;
    if (c->adaptive && c->vb)
        return max2(net->vb[1 + i] / net->vb[0], c->measurement_noise_floor);
    int64_t lv = c->measurement_noise_window;
    return window_sum(net->r_ring + i, lv, c->n_outputs) / (double)lv;
}

/* Restore the window slots and counters this step's pushes changed (the Python's undo). */
static void undo_windows(emran_net *net, const double *undo)
{
    int64_t n = net->cfg.n_outputs, lv = net->cfg.measurement_noise_window;
    net->n_r -= 1;
    net->n_q -= 1;
    for (int64_t i = 0; i < n; i++)
        net->r_ring[(net->n_r % lv) * n + i] = undo[i];
    net->q_ring[net->n_q % net->cfg.process_noise_window] = undo[n];
}

/* ------------------------------------------------------------------------------ the filter */

/* Output i's block of the linear part with tail_per_output (PAPER-NOTES 31): lambda_0i (index
 * i), then A_i (a0 .. a0 + m - 1, a0 = n + i m); r < m + 1 indexes it. */
static int64_t tail_start(int64_t i, int64_t n, int64_t m) { return n + i * m; }
static int64_t tail_index(int64_t i, int64_t r, int64_t n, int64_t m)
{
    return r == 0 ? i : tail_start(i, n, m) + r - 1;
}

/* Output i's tail block, (nb, nb) with nb = mt + 1, back into Pt from `upper`, which holds its
 * upper triangle (row r's entries k >= r, at r nb + k), and so the whole block, which is
 * symmetric. */
static void restore_tail_block(emran_net *net, int64_t i, const double *upper)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, mt = tail_width(c), nl = linear_size(c), nb = mt + 1;
    for (int64_t r = 0; r < nb; r++)
        for (int64_t k = r; k < nb; k++) {
            double v = upper[r * nb + k];
            int64_t jr = tail_index(i, r, n, mt), jk = tail_index(i, k, n, mt);
            net->P0[jr * nl + jk] = v; /* a block's row and column indices are alike */
            net->P0[jk * nl + jr] = v;
        }
}

/* out[col] += sum over r = lo .. hi-1 of a[r a_stride] M[r m_stride + col], for col < n, each
 * sum in the order of r: the sums of four columns (then of the last one to three) run side by
 * side in registers, since a single sum waits on each addition before the next (the same
 * numbers, sooner). */
static inline void accumulate(const double *a, int64_t a_stride, const double *M,
                              int64_t m_stride, int64_t lo, int64_t hi, int64_t n, double *out)
{
    int64_t col = 0;
    for (; col + 4 <= n; col += 4) {
        double t0 = out[col], t1 = out[col + 1], t2 = out[col + 2], t3 = out[col + 3];
        for (int64_t r = lo; r < hi; r++) {
            double ar = a[r * a_stride];
            const double *row = M + r * m_stride + col;
            t0 += ar * row[0];
            t1 += ar * row[1];
            t2 += ar * row[2];
            t3 += ar * row[3];
        }
        out[col] = t0;
        out[col + 1] = t1;
        out[col + 2] = t2;
        out[col + 3] = t3;
    }
    switch (n - col) { /* the last one to three columns, each width its own loop */
    case 3: {
        double t0 = out[col], t1 = out[col + 1], t2 = out[col + 2];
        for (int64_t r = lo; r < hi; r++) {
            double ar = a[r * a_stride];
            const double *row = M + r * m_stride + col;
            t0 += ar * row[0];
            t1 += ar * row[1];
            t2 += ar * row[2];
        }
        out[col] = t0;
        out[col + 1] = t1;
        out[col + 2] = t2;
        break;
    }
    case 2: {
        double t0 = out[col], t1 = out[col + 1];
        for (int64_t r = lo; r < hi; r++) {
            double ar = a[r * a_stride];
            t0 += ar * M[r * m_stride + col];
            t1 += ar * M[r * m_stride + col + 1];
        }
        out[col] = t0;
        out[col + 1] = t1;
        break;
    }
    case 1: {
        double t0 = out[col];
        for (int64_t r = lo; r < hi; r++)
            t0 += a[r * a_stride] * M[r * m_stride + col];
        out[col] = t0;
        break;
    }
    default:
        break;
    }
}

/* U = P H + q H for P = blockdiag(P[:split, :split], P[split:, split:]) (PAPER-NOTES 13),
 * summing over each row's diagonal block only; with tail_per_output the first block is itself
 * n blocks, output i's over [lambda_0i, A_i], read from the stored Pt (stride nl), whose rows
 * of H are zero but in column i (PAPER-NOTES 31): only column i of those rows of H and U is
 * stored, and read. The other entries of P are never read. */
static void covariance_gradient(const emran_net *net, const double *P, const double *H,
                                int64_t nu, int64_t split, double q, double *U)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, mt = tail_width(c), nl = linear_size(c);
    int64_t j0 = c->tail_per_output ? nl : 0; /* rows below j0: the per-output tail blocks' */
    const double *Pt = net->P0;
    /* (P H)[j, col] = 0 and H[j, col] = 0 for col != j's output: those entries of U are
     * neither written nor read */
    for (int64_t i = 0; j0 > 0 && i < n; i++) { /* output i's block: rows tail_index(i, 0 .. mt) */
        int64_t a0 = tail_start(i, n, mt), r = 0;
        /* four rows at a time: four independent sums, each in the order of one row's */
        for (; r + 3 <= mt; r += 4) {
            const double *p0 = Pt + tail_index(i, r, n, mt) * nl, *p1 = Pt + (a0 + r) * nl;
            const double *p2 = p1 + nl, *p3 = p2 + nl;
            double h0 = H[i * n + i];
            double t0 = q * H[tail_index(i, r, n, mt) * n + i] + p0[i] * h0;
            double t1 = q * H[(a0 + r) * n + i] + p1[i] * h0;
            double t2 = q * H[(a0 + r + 1) * n + i] + p2[i] * h0;
            double t3 = q * H[(a0 + r + 2) * n + i] + p3[i] * h0;
            for (int64_t k = a0; k < a0 + mt; k++) {
                double h = H[k * n + i];
                t0 += p0[k] * h;
                t1 += p1[k] * h;
                t2 += p2[k] * h;
                t3 += p3[k] * h;
            }
            U[tail_index(i, r, n, mt) * n + i] = t0;
            U[(a0 + r) * n + i] = t1;
            U[(a0 + r + 1) * n + i] = t2;
            U[(a0 + r + 2) * n + i] = t3;
        }
        for (; r <= mt; r++) {
            int64_t j = tail_index(i, r, n, mt);
            double t = q * H[j * n + i] + Pt[j * nl + i] * H[i * n + i];
            for (int64_t k = a0; k < a0 + mt; k++)
                t += Pt[j * nl + k] * H[k * n + i];
            U[j * n + i] = t;
        }
    }
    for (int64_t j = j0; j < nu; j++) {
        int64_t lo = j < split ? 0 : split, hi = j < split ? split : nu; /* j's diagonal block */
        for (int64_t col = 0; col < n; col++)
            U[j * n + col] = q * H[j * n + col];
        accumulate(P + j * nu, 1, H, n, lo, hi, n, U + j * n);
    }
}

/* Row i of t + H^T U into out (n), t = diag for k = i and 0 otherwise, with U = P- H; with
 * tail_per_output a tail row of output z is zero in H and in U but in column z (the only one
 * stored), so the tail adds to the diagonal only, over output i's block (PAPER-NOTES 31). Each
 * entry is summed in the order of j. With diagonal_only, out[i] alone is written. */
static void gradient_products(const emran_net *net, const double *H, const double *U,
                              int64_t nu, int64_t i, double diag, int diagonal_only,
                              double *out)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, mt = tail_width(c), lo = 0;
    for (int64_t k = diagonal_only ? i : 0; k < (diagonal_only ? i + 1 : n); k++)
        out[k] = k == i ? diag : 0.0;
    if (c->tail_per_output) {
        int64_t a0 = tail_start(i, n, mt);
        lo = linear_size(c);
        out[i] += H[i * n + i] * U[i * n + i];
        for (int64_t j = a0; j < a0 + mt; j++)
            out[i] += H[j * n + i] * U[j * n + i];
    }
    if (diagonal_only)
        accumulate(H + i, n, U + i, n, lo, nu, 1, out + i);
    else
        accumulate(H + i, n, U, n, lo, nu, n, out);
}

/* The filter in place: w += K e, P <- P+ from the posterior P of the last step, the AEKF noise
 * windows updated (PAPER-NOTES 5). w (nu), P (nu, nu), blockdiag(P[:split, :split],
 * P[split:, split:]) (the winner mode's P*, PAPER-NOTES 13; split = nu in full mode), H
 * (nu, n); scratch from `work`. Of P+ only the diagonal blocks are computed (the caller drops
 * the cross blocks); with tail_per_output the tail's blocks are updated in the stored P0 once
 * the whole step is finite. Returns EMRAN_OK, or EMRAN_E_NUMERIC with every piece of state as
 * before the call when S is not positive definite or a result is not finite. */
static int filter(emran_net *net, double *w, double *P, const double *H, const double *e,
                  int64_t nu, int64_t split, double *work)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, mt = tail_width(c), nl = linear_size(c);
    int64_t lv = c->measurement_noise_window, leta = c->process_noise_window;
    int per_output = (int)c->tail_per_output;
    double *r_ring = net->r_ring, *q_ring = net->q_ring, *Pt = net->P0;
    int vbmode = c->adaptive && c->vb, windowed = c->adaptive && !vbmode;
    double q = step_noise(net); /* this step's q: last step's estimate */
    double *U = work; work += nu * n;   /* P+ H, then P- H = P+ H + q H */
    covariance_gradient(net, P, H, nu, split, 0.0, U);
    double *R = work; work += n;
    double *undo = work; work += n + 1; /* window slots the pushes overwrite */
    double *hhs = work; work += n;      /* H_i^T H_i, for (21) and (20) */
    int finite = 1, bad = 0; /* bad: a result not finite (an OR waits on no addition) */
    if (windowed) {
        int64_t slot = net->n_r % lv;
        for (int64_t i = 0; i < n; i++) {
            double hph = 0.0, hh = 0.0;
            for (int64_t r = 0; per_output && r <= mt; r++) {
                /* a tail row of H is zero but in its own output's column (PAPER-NOTES 31):
                 * the sum over output i's block is the sum over every tail row */
                int64_t j = tail_index(i, r, n, mt);
                hph += H[j * n + i] * U[j * n + i];
                hh += H[j * n + i] * H[j * n + i];
            }
            for (int64_t j = per_output ? nl : 0; j < nu; j++) {
                hph += H[j * n + i] * U[j * n + i];
                hh += H[j * n + i] * H[j * n + i];
            }
            R[i] = hph; /* H_i^T P+ H_i, kept for (20) */
            hhs[i] = hh;
            undo[i] = r_ring[slot * n + i];
            /* (21) one-stage r_hat_i = max(e_i^2 - H_i^T P- H_i, floor) */
            r_ring[slot * n + i] = max2(e[i] * e[i] - (hph + q * hh), c->measurement_noise_floor);
        }
        net->n_r += 1;
    }
    double qsum = 0.0;
    for (int64_t i = 0; !vbmode && i < n; i++) {
        double hph = R[i];
        R[i] = window_sum(r_ring + i, lv, n) / (double)lv; /* (21) window mean */
        if (windowed) /* (20) q_hat_i = max((e_i^2 - H_i^T P+ H_i - r_i) / H_i^T H_i, floor) */
            qsum += max2((e[i] * e[i] - hph - R[i]) / hhs[i], c->process_noise_floor);
    }
    if (windowed) {
        undo[n] = q_ring[net->n_q % leta];
        q_ring[net->n_q % leta] = qsum / (double)n; /* the q of the next step */
        net->n_q += 1;
        finite = finite_value(qsum);
    }
    /* P- H = P+ H + q H with P- = P+ + q I; a tail row's entries outside its own output's
     * column are 0 in U and in H, and stay 0 */
    for (int64_t i = 0; per_output && i < n; i++)
        for (int64_t r = 0; r <= mt; r++)
            U[tail_index(i, r, n, mt) * n + i] += q * H[tail_index(i, r, n, mt) * n + i];
    for (int64_t j = per_output ? nl : 0; j < nu; j++)
        for (int64_t i = 0; i < n; i++)
            U[j * n + i] += q * H[j * n + i];
    double alpha = 0.0, *beta = work, *A = NULL; /* A = H^T P- H, for "vb" mode */
    work += n;
    if (vbmode) {
        A = work;
        work += n * n;
        for (int64_t i = 0; i < n; i++)
            gradient_products(net, H, U, nu, i, 0.0, 0, A + i * n);
        alpha = vb_noise(net, e, A, R, beta, work);
        work += 2 * n * n + n;
    }
    double *S = work; work += n * n; /* (12) S = R + H^T P- H */
    for (int64_t i = 0; i < n; i++) {
        finite = finite && finite_value(R[i]);
        /* off its diagonal S is A (0 plus the same sums, in the same order): only the
         * diagonal, summed from R_i, is summed again */
        if (A)
            copy(S + i * n, A + i * n, n);
        gradient_products(net, H, U, nu, i, R[i], A != NULL, S + i * n);
    }
    double *Lc = work; work += n * n; /* S = Lc Lc^T */
    if (!(finite && alpha >= 0.0 && cholesky(S, Lc, n))) {
        if (windowed)
            undo_windows(net, undo);
        return EMRAN_E_NUMERIC;
    }
    double *V = work; work += nu * n; /* (P- H) Lc^-T: row j is Lc^-1 (P- H)[j]^T */
    double *a = work; work += n;      /* Lc^-1 e, the whitened innovation */
    int64_t j0 = per_output ? nl : 0; /* the per-output tail blocks take the shortcut below */
    solve_rows(Lc, e, a, n, 1, FORWARD);
    solve_rows(Lc, U + j0 * n, V + j0 * n, n, nu - j0, FORWARD);
    for (int64_t j = j0; j < nu; j++) {
        double t = 0.0;
        for (int64_t i = 0; i < n; i++)
            t += V[j * n + i] * a[i];
        w[j] += t; /* (11) w += K e with K = P- H S^-1 = V Lc^-1 */
        bad |= !finite_value(w[j]);
    }
    double zeros = 0.0; /* the sum of pjk - pjk: 0, or NaN once an entry is not finite (one
                         * addition an entry, where a test of each took four operations) */
    for (int64_t j = j0; j < nu; j++)
        for (int64_t k = j; k < (j < split ? split : nu); k++) { /* the diagonal blocks only */
            double t = 0.0;
            for (int64_t i = 0; i < n; i++)
                t += V[j * n + i] * V[k * n + i];
            /* (13) P+ = P- - P- H S^-1 H^T P-, symmetric by construction */
            double pjk = P[j * nu + k] + (j == k ? q : 0.0) - t;
            P[j * nu + k] = pjk;
            P[k * nu + j] = pjk;
            zeros += pjk - pjk;
        }
    bad |= zeros != 0.0; /* NaN != 0 */
    int64_t nb = mt + 1; /* an output's tail block: [lambda_0i, A_i] */
    double *kept = P;    /* the upper triangles of the stored tail blocks as they were,
                          * (n, nb, nb): P's first nl rows are scratch with tail_per_output
                          * (the tail is read from Pt) */
    if (per_output) {
        /* Output i's block: its rows of P- H are zero but in column i, so K e and the
         * correction of (13) reduce to (S^-1 e)_i and the rank one (S^-1)_ii u u^T, with
         * u = P- H[:, i] on the block (PAPER-NOTES 31). The block is updated where it is
         * stored, its upper triangle computed, then mirrored: it is exactly symmetric before
         * (emran_net_load refuses one that is not) and after. Each old entry of the upper
         * triangle goes to `kept`, from which the block is restored if the step fails. */
        double *g = work, *ub = g + n; /* S^-1 e; u on the block */
        double *Li = V; /* Lc^-T, whose row i is Lc^-1 e_i (V is read no more) */
        double top = 0.0, low = 0.0; /* the largest and the smallest new entry (see below) */
        solve_rows(Lc, a, g, n, 1, BACK); /* S^-1 e = Lc^-T a */
        for (int64_t k = 0; k < n * n; k++)
            Li[k] = k % (n + 1) == 0 ? 1.0 : 0.0;
        solve_rows(Lc, Li, Li, n, n, FORWARD);
        for (int64_t i = 0; i < n; i++) {
            double sii = 0.0;
            for (int64_t k = 0; k < n; k++)
                sii += Li[i * n + k] * Li[i * n + k]; /* (S^-1)_ii = ||Lc^-1 e_i||^2 */
            double *block = kept + i * nb * nb;
            int64_t a0 = tail_start(i, n, mt); /* A_i's entry k >= 1 is at a0 + k - 1 */
            for (int64_t r = 0; r < nb; r++) {
                ub[r] = U[tail_index(i, r, n, mt) * n + i];
                bad |= !finite_value(ub[r]);
            }
            for (int64_t r = 0; r < nb; r++) {
                int64_t j = tail_index(i, r, n, mt);
                double *pa = Pt + j * nl + a0 - 1; /* row r of the block: pa[k] for k >= 1 */
                double *mirror = Pt + (a0 - 1) * nl + j; /* (k, r) at mirror[k nl], k >= 1 */
                double *old = block + r * nb;
                double su = sii * ub[r]; /* before the product with ub[k]: u u^T may
                                          * overflow where (S^-1)_ii u u^T does not */
                bad |= !finite_value(su);
                w[j] += ub[r] * g[i]; /* (11) on the block */
                bad |= !finite_value(w[j]);
                if (r == 0) {
                    old[0] = Pt[j * nl + i];
                    double v = old[0] - su * ub[0]; /* (13), lambda_0i's entry */
                    Pt[j * nl + i] = v;
                    top = max2(top, v);
                    low = min2(low, v);
                }
                /* (13) on entry (r, k) and its mirror (k, r): the old entry, su and ub[k]
                 * are finite, so the new one is finite or, where su ub[k] overflows,
                 * +-inf, never NaN: the largest and the smallest tell (two operations, where
                 * a test of each entry took four) */
                for (int64_t k = r > 0 ? r : 1; k < nb; k++) {
                    old[k] = pa[k];
                    double v = old[k] - su * ub[k];
                    pa[k] = v;
                    mirror[k * nl] = v;
                    top = max2(top, v);
                    low = min2(low, v);
                }
                double *diag = r == 0 ? Pt + j * nl + i : pa + r;
                *diag += q; /* P- = P+ + q I, which may overflow too */
                top = max2(top, *diag);
            }
        }
        bad |= !finite_value(top) || !finite_value(low);
    }
    if (!finite || bad || (vbmode && !drift_test(net, a, q, alpha, beta))) {
        /* nothing committed: the windows and the tail blocks are restored ("vb" mode has no
         * windows, and its drift test writes nothing when it fails) */
        if (windowed)
            undo_windows(net, undo);
        for (int64_t i = 0; per_output && i < n; i++)
            restore_tail_block(net, i, kept + i * nb * nb);
        return EMRAN_E_NUMERIC;
    }
    return EMRAN_OK;
}

/* ------------------------------------------------------------------------------ the update */

/* Copy a (size, size) block between the state (row stride `stride`) and P (row stride nu, at
 * offset `at`), in either direction. */
static void copy_block(double *state, int64_t stride, int64_t size, double *P, int64_t nu,
                       int64_t at, int into_P)
{
    for (int64_t i = 0; i < size; i++) {
        double *s = state + i * stride, *p = P + (at + i) * nu + at;
        if (into_P)
            for (int64_t k = 0; k < size; k++)
                p[k] = s[k];
        else
            for (int64_t k = 0; k < size; k++)
                s[k] = p[k];
    }
}

/* w and H of (12) into w (nu) and H (nu, n): the linear part [lambda_0, A], the output
 * weights lambda_z of neurons 0 .. L_out-1 (the joint output block, PAPER-NOTES 22; L_out = 0
 * without it) and the own blocks of neurons z0 .. z0+nz-1 ([lambda_z, c_z, beta_z], or
 * [c_z, beta_z] with the joint block). */
static void build(const emran_net *net, const double *xs, int64_t z0, int64_t nz, int64_t L_out,
                  const double *phi, const double *d2, double *w, double *H)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, bu = unit_block(c), nl = linear_size(c);
    int64_t own = bu - m - 1; /* output weights in a unit's own block: n, or 0 (joint) */
    int64_t no = nl + L_out * n, nu = no + nz * bu;
    const double *W = net->weights, *Cn = net->centers, *S = net->widths;
    /* with tail_per_output, a row of the linear part is read in its own output's column only
     * (PAPER-NOTES 31): the others are left as they are */
    for (int64_t i = c->tail_per_output ? nl * n : 0; i < nu * n; i++)
        H[i] = 0.0;
    for (int64_t k = 0; k < nl; k++)
        w[k] = net->linear[k];
    for (int64_t i = 0; i < n; i++)
        H[i * n + i] = 1.0; /* dy/dlambda_0 = I */
    if (c->linear_tail) {
        int64_t mt = tail_width(c);
        for (int64_t i = 0; i < n; i++) { /* dy_i/dA_ij = f_j(chi) (PAPER-NOTES 19, 38) */
            double *h = H + (n + i * mt) * n + i; /* row n + i mt + j of H at h[j n] */
            for (int64_t j = 0; j < m; j++)
                h[j * n] = xs[j];
            for (int64_t j = 0, a = m; c->tail_degree == 2 && j < m; j++)
                for (int64_t k = j; k < m; k++, a++)
                    h[a * n] = xs[j] * xs[k];
        }
    }
    for (int64_t z = 0; z < L_out; z++)
        for (int64_t i = 0; i < n; i++) {
            w[nl + z * n + i] = W[z * n + i];
            H[(nl + z * n + i) * n + i] = phi[z]; /* dy/dlambda_z = phi_z I (PAPER-NOTES 22) */
        }
    for (int64_t jz = 0; jz < nz; jz++) {
        int64_t z = z0 + jz, row = no + jz * bu, rc = row + own;
        double beta = S[z], p = phi[z];
        for (int64_t i = 0; i < own; i++) {
            w[row + i] = W[z * n + i];
            H[(row + i) * n + i] = p; /* dy/dlambda_z = phi_z I */
        }
        for (int64_t j = 0; j < m; j++) {
            w[rc + j] = Cn[z * m + j];
            double coef = 2.0 * p / (beta * beta) * (xs[j] - Cn[z * m + j]);
            for (int64_t i = 0; i < n; i++)
                H[(rc + j) * n + i] = coef * W[z * n + i]; /* dy/dc_z */
        }
        w[rc + m] = beta;
        double beta3 = beta * (beta * beta);
        for (int64_t i = 0; i < n; i++)
            H[(rc + m) * n + i] = W[z * n + i] * (2.0 * p * d2[z] / beta3); /* dy/dbeta_z */
    }
}

/* P+ of the subproblem into P (nu, nu): blockdiag(P0's leading no rows, P_r) in winner mode
 * (PAPER-NOTES 13, 22), the leading block of the full P otherwise; into_P = 0 writes it back.
 * Only the diagonal blocks are written: the cross blocks of P* are zero and no reader looks at
 * them. The per-output tail blocks (PAPER-NOTES 31) are read and updated where they are stored. */
static void load_covariance(emran_net *net, int64_t z0, int64_t nz, int64_t no, int64_t nu,
                            double *P, int into_P)
{
    const emran_net_config *c = &net->cfg;
    if (c->winner_only) {
        int64_t bu = unit_block(c);
        if (!c->tail_per_output)
            copy_block(net->P0, output_stride(c), no, P, nu, 0, into_P);
        if (nz == 1)
            copy_block(net->Pb + z0 * bu * bu, bu, bu, P, nu, no, into_P);
    } else {
        copy_block(net->Pf, full_stride(c), nu, P, nu, 0, into_P);
    }
}

/* The gate's normalised innovation e^T S^-1 e, S = R + H^T P- H of this step's subproblem with
 * the R and q held before the sample; +inf if S is not positive definite. */
static double gate_statistic(emran_net *net, const double *xs, const double *e, int64_t z0,
                             int64_t nz, int64_t L_out, const double *phi, const double *d2,
                             double *work)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, no = linear_size(c) + L_out * n, nu = no + nz * unit_block(c);
    double *w = work, *H = w + nu, *P = H + nu * n, *U = P + nu * nu;
    double *S = U + nu * n, *Lc = S + n * n, *a = Lc + n * n;
    build(net, xs, z0, nz, L_out, phi, d2, w, H);
    load_covariance(net, z0, nz, no, nu, P, 1);
    covariance_gradient(net, P, H, nu, c->winner_only ? no : nu, step_noise(net), U); /* P- H */
    for (int64_t i = 0; i < n; i++)
        gradient_products(net, H, U, nu, i, held_noise(net, i), 0, S + i * n);
    if (!cholesky(S, Lc, n))
        return EMRAN_INF;
    solve_rows(Lc, e, a, n, 1, FORWARD);
    double nis = 0.0;
    for (int64_t i = 0; i < n; i++)
        nis += a[i] * a[i]; /* e^T S^-1 e = ||Lc^-1 e||^2 */
    return nis;
}

/* (A)EKF (or LMS) step on neurons z0 .. z0+nz-1 and the linear part (and the output weights of
 * neurons 0 .. L_out-1, the joint block of PAPER-NOTES 22): (11)-(13) or (16)-(19). */
static int update(emran_net *net, const double *xs, const double *e, int64_t z0, int64_t nz,
                  int64_t L_out, const double *phi, const double *d2, double *work)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, bu = unit_block(c), nl = linear_size(c);
    int64_t own = bu - m - 1, no = nl + L_out * n, nu = no + nz * bu;
    double *W = net->weights, *Cn = net->centers, *S = net->widths;
    double *w = work; work += nu;
    double *H = work; work += nu * n;
    build(net, xs, z0, nz, L_out, phi, d2, w, H);
    if (c->lms) {
        for (int64_t jz = 0; jz < nz; jz++)
            for (int64_t i = 0; i < n; i++)
                H[(nl + jz * bu + n + m) * n + i] = 0.0; /* Platt's RAN keeps the widths fixed */
        for (int64_t j = 0; j < nu; j++) {
            double t = 0.0;
            for (int64_t i = 0; i < n; i++)
                t += H[j * n + i] * e[i];
            w[j] += c->learning_rate * t; /* LMS: w += alpha H e */
        }
        if (!all_finite(w, nu)) /* w is a copy: nothing committed yet */
            return EMRAN_E_NUMERIC;
    } else {
        double *P = work; work += nu * nu; /* contiguous copy of this step's P+ */
        load_covariance(net, z0, nz, no, nu, P, 1);
        int code = filter(net, w, P, H, e, nu, c->winner_only ? no : nu, work);
        if (code != EMRAN_OK)
            return code;
        load_covariance(net, z0, nz, no, nu, P, 0); /* cross terms dropped, PAPER-NOTES 13 */
    }
    for (int64_t k = 0; k < nl; k++)
        net->linear[k] = w[k];
    for (int64_t z = 0; z < L_out; z++)
        for (int64_t i = 0; i < n; i++)
            W[z * n + i] = w[nl + z * n + i];
    for (int64_t jz = 0; jz < nz; jz++) {
        int64_t z = z0 + jz, row = no + jz * bu;
        for (int64_t i = 0; i < own; i++)
            W[z * n + i] = w[row + i];
        for (int64_t j = 0; j < m; j++)
            Cn[z * m + j] = w[row + own + j];
        S[z] = max2(w[row + own + m], c->width_floor);
    }
    return EMRAN_OK;
}

/* ------------------------------------------------------------------------------ growth, pruning */

/* Zero rows and columns at .. at + size - 1 of the leading (at + size) square of P (row stride
 * `stride`) and set their diagonal to p0: (14), a new parameter block. */
static void enlarge(double *P, int64_t stride, int64_t at, int64_t size, double p0)
{
    for (int64_t i = 0; i < at + size; i++)
        for (int64_t k = at; k < at + size; k++)
            P[i * stride + k] = 0.0;
    for (int64_t i = at; i < at + size; i++)
        for (int64_t k = 0; k < at + size; k++)
            P[i * stride + k] = 0.0;
    for (int64_t i = at; i < at + size; i++)
        P[i * stride + i] = p0; /* (14) */
}

/* Allocate neuron L by (7)-(9) and enlarge P by (14). */
static void grow(emran_net *net, const double *xs, const double *e, double reach)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, b = block(c), L = net->n_neurons;
    for (int64_t i = 0; i < n; i++)
        net->weights[L * n + i] = e[i]; /* (7) lambda = e */
    for (int64_t j = 0; j < m; j++)
        net->centers[L * m + j] = xs[j]; /* (8) c = chi */
    net->widths[L] = max2(c->overlap * reach, c->width_floor); /* (9) beta = gamma d */
    net->counts[L] = 0;
    if (c->winner_only) {
        int64_t bu = unit_block(c);
        double *Pz = net->Pb + L * bu * bu;
        for (int64_t i = 0; i < bu * bu; i++)
            Pz[i] = 0.0;
        for (int64_t i = 0; i < bu; i++)
            Pz[i * bu + i] = c->p0; /* (14), the neuron's own block */
        if (c->joint_output_weights) /* (14) on the output block: lambda_L joins it */
            enlarge(net->P0, output_stride(c), linear_size(c) + L * n, n, c->p0);
    } else {
        enlarge(net->Pf, full_stride(c), linear_size(c) + L * b, b, c->p0);
    }
    net->n_neurons = L + 1;
}

/* (15) with |o_zi| (PAPER-NOTES 3) and the consecutive-low counters; removes the neurons low
 * for xi observations. Returns how many. */
static int64_t prune(emran_net *net, const double *phi, double *peak)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, b = block(c), L = net->n_neurons;
    int64_t nl = linear_size(c), bu = unit_block(c);
    double *W = net->weights, *Cn = net->centers, *S = net->widths;
    int64_t *counts = net->counts, *keep = net->keep;
    for (int64_t i = 0; i < n; i++) {
        double t = 0.0;
        for (int64_t z = 0; z < L; z++)
            t = max2(t, absv(W[z * n + i] * phi[z])); /* |o_zi| of (2) */
        peak[i] = t;
    }
    int64_t gone = 0;
    for (int64_t z = 0; z < L; z++) {
        int low = 1;
        for (int64_t i = 0; i < n; i++) {
            double val = peak[i] > 0.0 ? absv(W[z * n + i] * phi[z]) / peak[i] : 0.0; /* (15) */
            if (!(val < c->prune_threshold))
                low = 0;
        }
        counts[z] = low ? counts[z] + 1 : 0;
        if (counts[z] >= c->prune_window)
            gone += 1;
    }
    if (gone == 0)
        return 0;
    /* P's kept rows: the positions in w of (10), or in the joint output block (its lambda_z,
     * PAPER-NOTES 22); a winner-mode P without the joint block is per neuron and moves with it */
    int compact = !c->winner_only || c->joint_output_weights;
    int64_t bk = c->joint_output_weights ? n : b;
    for (int64_t i = 0; compact && i < nl; i++)
        keep[i] = i;
    int64_t dst = 0;
    for (int64_t z = 0; z < L; z++) {
        if (counts[z] >= c->prune_window)
            continue;
        for (int64_t i = 0; compact && i < bk; i++)
            keep[nl + dst * bk + i] = nl + z * bk + i;
        if (dst != z) {
            for (int64_t i = 0; i < n; i++)
                W[dst * n + i] = W[z * n + i];
            for (int64_t j = 0; j < m; j++)
                Cn[dst * m + j] = Cn[z * m + j];
            S[dst] = S[z];
            counts[dst] = counts[z];
            if (c->winner_only)
                for (int64_t i = 0; i < bu * bu; i++)
                    net->Pb[dst * bu * bu + i] = net->Pb[z * bu * bu + i];
        }
        dst += 1;
    }
    if (compact) { /* in place: keep is increasing, no entry is read after it is written */
        double *P = c->winner_only ? net->P0 : net->Pf;
        int64_t NU = c->winner_only ? output_stride(c) : full_stride(c);
        int64_t nk = nl + (L - gone) * bk;
        for (int64_t i = 0; i < nk; i++)
            for (int64_t k = 0; k < nk; k++)
                P[i * NU + k] = P[keep[i] * NU + keep[k]];
    }
    net->n_neurons = L - gone;
    return gone;
}

/* decay^k by squaring (libm's pow is not used; within a few ulps of it). */
static double power(double base, int64_t k)
{
    double r = 1.0;
    while (k > 0) {
        if (k & 1)
            r *= base;
        base *= base;
        k >>= 1;
    }
    return r;
}

/* (E1, E2, E3) as multiples of sigma = sqrt(sum_i r_i) of the R held and of the inputs'
 * running spread, from the statistics before this sample (PAPER-NOTES 20). */
static void relative_thresholds(const emran_net *net, double *E1, double *E2, double *E3)
{
    const emran_net_config *c = &net->cfg;
    int64_t m = c->n_inputs;
    double noise = 0.0, var = 0.0;
    for (int64_t i = 0; i < c->n_outputs; i++)
        noise += held_noise(net, i);
    double sigma = sqrt(noise);
    for (int64_t j = 0; j < m; j++)
        var += net->stats[1 + m + j];
    *E1 = c->error_threshold * sigma;
    *E2 = c->rms_threshold * sigma;
    *E3 = *E3 * sqrt(var);
}

/* The running count, mean and variance of the inputs (growth.update_input_statistics): the
 * weight 1 / k, held at 1 / scale_window once k passes it. With commit = 0 nothing is written:
 * the return says whether every new value is finite (an input ~1e155 from the mean squares
 * to +inf, which would stop all growth for good), which the step checks before it changes
 * anything. */
static int update_input_statistics(emran_net *net, const double *xs, int commit)
{
    int64_t m = net->cfg.n_inputs;
    double *st = net->stats, k = st[0] + 1.0;
    double w = max2(1.0 / k, 1.0 / (double)net->cfg.scale_window);
    for (int64_t j = 0; j < m; j++) {
        double d = xs[j] - st[1 + j];
        double mean = st[1 + j] + w * d;                          /* mean += w d */
        double var = (1.0 - w) * (st[1 + m + j] + w * d * d);     /* var */
        if (!commit && !(finite_value(mean) && finite_value(var)))
            return 0;
        if (commit) {
            st[1 + j] = mean;
            st[1 + m + j] = var;
        }
    }
    if (commit)
        st[0] = k;
    return 1;
}

/* ------------------------------------------------------------------------------ one step */

int emran_net_learn(emran_net *net, const double *x, const double *y, double *y_hat_out,
                    double *e_out)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, L = net->n_neurons, C = c->max_neurons;
    if (!all_finite(x, m))
        return EMRAN_E_X;
    if (!all_finite(y, n))
        return EMRAN_E_Y;
    double *xs = net->work, *phi = xs + m, *d2 = phi + C, *peak = d2 + C, *y_hat = peak + n;
    double *e = y_hat + n, *work = e + n;
    for (int64_t j = 0; j < m; j++)
        xs[j] = x[j] / net->scale[j];
    if (!all_finite(xs, m)) /* a centre of (8) or a term of H (12) would not be finite */
        return EMRAN_E_RANGE;
    activations(net, xs, NULL, 0, L, phi, d2);
    add_tails(c, net->linear, xs, NULL, y_hat); /* (1) with the tail: + A f(chi) */
    for (int64_t i = 0; i < n; i++) {
        double t = y_hat[i];
        for (int64_t z = 0; z < L; z++)
            t += phi[z] * net->weights[z * n + i]; /* (1) */
        y_hat[i] = t;
    }
    double e2 = 0.0;
    for (int64_t i = 0; i < n; i++) {
        e[i] = y[i] - y_hat[i];
        e2 += e[i] * e[i];
    }
    if (!finite_value(e2))
        return EMRAN_E_OVERFLOW;
    int64_t r = -1;
    double best = EMRAN_INF;
    for (int64_t z = 0; z < L; z++)
        if (d2[z] < best) {
            r = z;
            best = d2[z];
        }
    if (L > 0 && r < 0) /* x so far from every centre that each d^2 of (6) overflows */
        return EMRAN_E_RANGE;
    if (c->relative_thresholds && !update_input_statistics(net, xs, 0))
        return EMRAN_E_RANGE; /* the statistics would not stay finite */
    int64_t M = c->rms_window, slot = net->n_errors % M, k = net->n_seen;
    double undo_err = net->err_ring[slot];
    net->err_ring[slot] = e2;
    net->n_errors += 1;
    int64_t cnt = net->n_errors < M ? net->n_errors : M;
    double e_rms = sqrt(window_sum(net->err_ring, cnt, 1) / (double)cnt); /* (5) */
    double d = r >= 0 ? sqrt(best) : EMRAN_INF; /* (6), r is also the winner */
    int64_t gate_run = net->n_gate_run;
    /* the joint output block's neurons (PAPER-NOTES 22): every one, once there is a winner */
    int64_t L_out = c->joint_output_weights && r >= 0 ? L : 0;
    if (c->gated) {
        int64_t zg = c->winner_only ? (r > 0 ? r : 0) : 0;
        int64_t nzg = c->winner_only ? (r >= 0 ? 1 : 0) : L;
        double nis = gate_statistic(net, xs, e, zg, nzg, L_out, phi, d2, work);
        if (nis > c->gate_threshold && net->n_gate_run < c->gate_patience) {
            net->err_ring[slot] = undo_err; /* a gated sample leaves only the counters */
            net->n_errors -= 1;
            net->n_seen = k + 1;
            net->n_gate_run += 1;
            net->n_gated += 1;
            if (y_hat_out)
                for (int64_t i = 0; i < n; i++)
                    y_hat_out[i] = y_hat[i];
            if (e_out)
                for (int64_t i = 0; i < n; i++)
                    e_out[i] = e[i];
            return 2;
        }
        net->n_gate_run = 0;
    }
    double E3k = c->schedule ? max2(c->distance_max * power(c->distance_decay, net->n_seen),
                                    c->distance_min)
                             : c->distance_threshold;
    double E1k = c->error_threshold, E2k = c->rms_threshold;
    if (c->relative_thresholds)
        relative_thresholds(net, &E1k, &E2k, &E3k);
    net->n_seen += 1;
    /* E3k > 0 always holds for absolute thresholds; relative ones need a spread first */
    int grew = L < C && sqrt(e2) > E1k && e_rms > E2k && d > E3k && E3k > 0.0;
    int64_t z0, nz;
    int code = EMRAN_OK;
    if (grew) { /* (4)-(9), (14) */
        double reach = r >= 0 ? d : E3k;
        /* (9)'s width gamma d (gamma E3 for the first neuron) overflows only for an overlap or
         * a threshold near the largest double: refused all the same */
        if (finite_value(max2(c->overlap * reach, c->width_floor)))
            grow(net, xs, e, reach);
        else
            code = EMRAN_E_RANGE;
        z0 = L;
        nz = 1; /* the only neuron whose activation changed */
    } else if (c->winner_only) { /* (16)-(19) */
        z0 = r > 0 ? r : 0;
        nz = r >= 0 ? 1 : 0;
        code = update(net, xs, e, z0, nz, L_out, phi, d2, work);
    } else { /* (11)-(13) */
        z0 = 0;
        nz = L;
        code = update(net, xs, e, z0, nz, 0, phi, d2, work);
    }
    if (y_hat_out)
        for (int64_t i = 0; i < n; i++)
            y_hat_out[i] = y_hat[i];
    if (e_out)
        for (int64_t i = 0; i < n; i++)
            e_out[i] = e[i];
    if (code != EMRAN_OK) { /* undo the step, as the Python does */
        net->err_ring[slot] = undo_err;
        net->n_errors -= 1;
        net->n_seen = k;
        net->n_gate_run = gate_run;
        return code;
    }
    int64_t pruned = 0;
    if (c->pruning && net->n_neurons > 0) {
        /* the others' parameters did not change */
        activations(net, xs, NULL, z0, nz, phi + z0, d2 + z0);
        pruned = prune(net, phi, peak);
    }
    if (c->relative_thresholds)
        update_input_statistics(net, xs, 1);
    return (grew ? 1 : 0) + 4 * (int)pruned;
}

/* ------------------------------------------------------------------------------ a saved state */


/* Whether each per-output tail block of P0 (row stride nl, PAPER-NOTES 31) is exactly
 * symmetric, as the learner keeps it. */
static int tail_blocks_symmetric(const emran_net_config *c, const double *P0)
{
    int64_t n = c->n_outputs, mt = tail_width(c), nl = linear_size(c);
    for (int64_t i = 0; i < n; i++)
        for (int64_t r = 0; r <= mt; r++)
            for (int64_t k = r + 1; k <= mt; k++) {
                int64_t jr = tail_index(i, r, n, mt), jk = tail_index(i, k, n, mt);
                if (P0[jr * nl + jk] != P0[jk * nl + jr])
                    return 0;
            }
    return 1;
}

int emran_net_load(emran_net *net, const int64_t counters[7], const double *linear,
                   const double *weights, const double *centers, const double *widths,
                   const double *P0, const double *Pb, const double *Pf,
                   const double *err_ring, const double *r_ring, const double *q_ring,
                   const double *vb, const double *stats, const int64_t *counts)
{
    const emran_net_config *c = &net->cfg;
    int64_t n = c->n_outputs, m = c->n_inputs, b = block(c), L = counters[0];
    int64_t nl = linear_size(c), bu = unit_block(c), NO = output_stride(c), NU = full_stride(c);
    int64_t no = nl + (c->joint_output_weights ? L * n : 0), nu = nl + L * b;
    int64_t lv = c->measurement_noise_window, leta = c->process_noise_window, ns = stats_size(c);
    if (L < 0 || L > c->max_neurons)
        return EMRAN_E_STATE;
    for (int i = 1; i < 7; i++)
        if (counters[i] < 0)
            return EMRAN_E_STATE;
    if (L > 0 && (!weights || !centers || !widths || !counts))
        return EMRAN_E_STATE;
    if (!err_ring || !r_ring || !q_ring)
        return EMRAN_E_STATE;
    if (!linear || !all_finite(linear, nl) || !all_finite(weights, L * n)
        || !all_finite(centers, L * m) || !all_finite(widths, L)
        || !all_finite(err_ring, c->rms_window) || !all_finite(r_ring, lv * n)
        || !all_finite(q_ring, leta) || !vb || !all_finite(vb, 2 * n + 4)
        || (ns && (!stats || !all_finite(stats, ns))))
        return EMRAN_E_STATE;
    if (c->winner_only ? (!P0 || !Pb || !all_finite(P0, no * no) || !all_finite(Pb, L * bu * bu))
                       : (!Pf || !all_finite(Pf, nu * nu)))
        return EMRAN_E_STATE;
    if (c->tail_per_output && !tail_blocks_symmetric(c, P0))
        return EMRAN_E_STATE; /* the step restores a block from its upper triangle */
    for (int64_t z = 0; z < L; z++)
        if (!(widths[z] > 0.0) || counts[z] < 0)
            return EMRAN_E_STATE;
    if (ns) {
        if (!(stats[0] >= 0.0))
            return EMRAN_E_STATE;
        for (int64_t j = 0; j < m; j++)
            if (!(stats[1 + m + j] >= 0.0))
                return EMRAN_E_STATE;
    }
    net->n_neurons = L;
    net->n_seen = counters[1];
    net->n_errors = counters[2];
    net->n_r = counters[3];
    net->n_q = counters[4];
    net->n_gated = counters[5];
    net->n_gate_run = counters[6];
    copy(net->vb, vb, 2 * n + 4);
    copy(net->linear, linear, nl);
    copy(net->weights, weights, L * n);
    copy(net->centers, centers, L * m);
    copy(net->widths, widths, L);
    for (int64_t z = 0; z < L; z++)
        net->counts[z] = counts[z];
    if (c->winner_only) {
        for (int64_t i = 0; i < no; i++)
            copy(net->P0 + i * NO, P0 + i * no, no);
        copy(net->Pb, Pb, L * bu * bu);
    } else {
        for (int64_t i = 0; i < nu; i++)
            copy(net->Pf + i * NU, Pf + i * nu, nu);
    }
    copy(net->err_ring, err_ring, c->rms_window);
    copy(net->r_ring, r_ring, lv * n);
    copy(net->q_ring, q_ring, leta);
    if (ns)
        copy(net->stats, stats, ns);
    return EMRAN_OK;
}
