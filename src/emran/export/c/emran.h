/*
 * emran.h - the EMRAN learner and the NN-SMC law of the emran project as portable C99.
 *
 * Paper: Corradini et al., "Minimal Resource Allocating Networks for Discrete Time Sliding Mode
 * Control of Robotic Manipulators" (IEEE TII). Equation numbers are the paper's; "PAPER-NOTES n"
 * refers to docs/PAPER-NOTES.md of the project, where the code departs from the printed paper.
 *
 * The learner here is the one the Python package runs: emran.network.EMRAN steps its state
 * through this file (the extension emran._clib), so that what a user deploys is what
 * the tests ran; the project's tests compare it with the per-equation numpy reference.
 *
 * Rules of the library:
 *  - dependency-free C99: <stddef.h>, <stdint.h> and, from libm, only exp() and sqrt() (the
 *    compiler may turn struct copies and zeroing loops into memcpy/memset, which every C
 *    environment, freestanding ones included, provides);
 *  - no allocation: the caller gives the memory (emran_net_memory() says how much); nothing is
 *    allocated after emran_net_init(), a step touches only that memory;
 *  - a bad input returns a negative EMRAN_E* code and changes nothing (the Python raises
 *    ValueError at the same points); emran_strerror() names the problem;
 *  - compile without -ffast-math and with -ffp-contract=off, or the results drift from the
 *    Python's by rounding (the arithmetic is IEEE double, in the order written).
 */
#ifndef EMRAN_H
#define EMRAN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EMRAN_VERSION 2 /* 2: the fields of the Python's formats 3-5 (tail, relative
                           thresholds, joint output block, q ceiling, per-output tail) */

/* Largest number of joints the controller handles (its buffers live in the struct). Every file
 * that includes this header must see the same value; `emran export` writes the exported joint
 * count here when it is larger. */
#ifndef EMRAN_MAX_JOINTS
#define EMRAN_MAX_JOINTS 8
#endif

/* ------------------------------------------------------------------------------ error codes */
enum {
    EMRAN_OK = 0,
    EMRAN_E_X = -1,        /* x (the input pattern) is not finite */
    EMRAN_E_Y = -2,        /* y (the target) is not finite */
    EMRAN_E_CONFIG = -3,   /* a setting is out of range: see the field name returned */
    EMRAN_E_MEMORY = -4,   /* the memory given is too small or NULL */
    EMRAN_E_NUMERIC = -5,  /* S = R + H^T P H is not positive definite or the update is not
                              finite: the step is undone, nothing changed */
    EMRAN_E_STATE = -6,    /* a state handed to emran_net_load is inconsistent */
    EMRAN_E_OVERFLOW = -7, /* ||e||^2 overflows (nothing changed) */
    EMRAN_E_RANGE = -8,    /* x is finite but beyond the learner's range: x / input_scale, or
                              the width of the neuron x would grow, is not finite (nothing
                              changed) */
    EMRAN_E_Q = -11,       /* controller: q is not finite */
    EMRAN_E_QD = -12,      /* qd is not finite */
    EMRAN_E_QREF = -13,    /* q_ref is not finite */
    EMRAN_E_F = -15,       /* f(q, qd) is not finite */
    EMRAN_E_G = -16,       /* g(q) is not finite */
    EMRAN_E_SINGULAR = -17,/* g(q) is singular */
    EMRAN_E_NHAT = -18,    /* the law: the estimate n_hat(k) is not finite (emran_smc_step
                              replaces it by 0 and flags EMRAN_FAULT_ESTIMATE) */
    EMRAN_E_SURFACE = -19, /* s(k) of (28), sigma(k) of (29) or sigma~(k) of (32) overflows at
                              this sample: q, qd or q_ref too large for T^2 (g_M + rho_g) */
    EMRAN_E_UEQ = -20,     /* u_eq(k) of (30) overflows: q, qd, q_ref or f too large for T^2 g */
    EMRAN_E_UN = -21       /* the law: u_n(k) of (31) overflows (n_hat too large for T g) */
};

/* What a successful controller step fell back from (emran_smc.fault, bit flags; the Python's
 * SMCStep.fault). */
enum {
    EMRAN_FAULT_NONE = 0,
    EMRAN_FAULT_LEARNING = 1, /* the learner refused the pair (chi(k-1), n(k-1)): not learned */
    EMRAN_FAULT_ESTIMATE = 2, /* n_hat(k), or the cancelling term (31) from it, was not finite:
                                 the law ran with n_hat = 0 */
    EMRAN_FAULT_HISTORY = 4   /* the history overflowed the law at this sample (an earlier
                                 sample was huge): the sample was taken as a first step */
};

/* A short English description of an error code. */
const char *emran_strerror(int code);

/* ------------------------------------------------------------------------------ the network */

/* Settings of the learner: emran.network.EMRANConfig field by field (same names, same rules).
 * Defaults are Table I of the paper: see emran_net_config_paper(). */
typedef struct {
    int64_t n_inputs;          /* m, >= 1 */
    int64_t n_outputs;         /* n, >= 1 */
    int64_t max_neurons;       /* capacity C, >= 1: the fixed maximum size */
    int64_t rms_window;        /* M of (5), >= 1 */
    int64_t prune_window;      /* xi, >= 1 (PAPER-NOTES 3) */
    int64_t measurement_noise_window; /* l_v of (21), >= 1 (PAPER-NOTES 4) */
    int64_t process_noise_window;     /* l_eta of (20), >= 1 */
    int64_t winner_only;       /* 1: EMRAN (16)-(19) winner update with block-diagonal P
                                  (PAPER-NOTES 13); 0: MRAN's full update (11)-(13) */
    int64_t adaptive;          /* 1: AEKF (20)-(21); 0: EKF with constant R, q */
    int64_t lms;               /* 1: Platt's LMS step instead of the filter (adaptive = 0) */
    int64_t pruning;           /* 1: apply (15) */
    int64_t schedule;          /* 1: MRAN's E3(k) = max(distance_max decay^k, distance_min) */
    int64_t vb;                /* with adaptive: 1 = the "vb" noise estimator (variational-Bayes
                                  R, q moved by a whiteness test; PAPER-NOTES 16), 0 = (20)-(21) */
    int64_t gated;             /* 1: the innovation gate (skip a sample whose e^T S^-1 e exceeds
                                  gate_threshold, at most gate_patience in a row) */
    int64_t gate_patience;     /* >= 1 */
    int64_t linear_tail;       /* 1: the linear tail, y = lambda_0 + A chi + sum phi_z lambda_z
                                  (PAPER-NOTES 19); 0: (1) as printed */
    int64_t relative_thresholds; /* 1: E1, E2 as multiples of sqrt(sum of the R held) and E3 of
                                  the inputs' running spread (PAPER-NOTES 20) */
    int64_t scale_window;      /* >= 2: samples of the running input statistics (their weight
                                  is at least 1 / scale_window) */
    int64_t joint_output_weights; /* 1 (winner_only, EKF): every lambda_z in the filter's output
                                  block with [lambda_0, A] (PAPER-NOTES 22) */
    int64_t tail_per_output;   /* 1 (linear_tail, winner_only, EKF, not joint): the linear
                                  part's covariance one block per output (PAPER-NOTES 31) */
    int64_t tail_degree;       /* 1, or 2 (linear_tail): the tail's inputs are chi, or chi and
                                  its products chi_j chi_k, j <= k (PAPER-NOTES 38) */
    double error_threshold;    /* E1 of (4), >= 0 */
    double rms_threshold;      /* E2 of (5), >= 0 */
    double distance_threshold; /* E3 of (6), > 0 */
    double distance_max, distance_min, distance_decay; /* the schedule, 0 < min <= max, decay in (0, 1] */
    double prune_threshold;    /* delta of (15), in [0, 1] */
    double overlap;            /* gamma of (9), > 0 */
    double p0;                 /* p0 of (14), > 0 */
    double measurement_noise0; /* sigma_v^2(0), > 0 */
    double process_noise0;     /* sigma_eta^2(0), >= 0 */
    double measurement_noise_floor; /* > 0: keeps S positive definite (PAPER-NOTES 5) */
    double process_noise_floor;     /* >= 0 */
    double width_floor;        /* > 0, lower bound of every beta_z */
    double learning_rate;      /* LMS step, > 0 */
    double noise_forgetting;   /* rho of "vb", in (0, 1] */
    double drift_gain;         /* eta of "vb", >= 0 */
    double drift_smoothing;    /* lambda of "vb", in (0, 1] */
    double gate_threshold;     /* chi-square quantile of the gate (n degrees of freedom), > 0 */
    double process_noise_ratio; /* "vb": q <= process_noise_ratio * mean(R) (PAPER-NOTES 23),
                                  > 0; +inf (1.0 / 0.0) for no such ceiling */
    const double *input_scale; /* m positive divisors of chi (PAPER-NOTES 14) or NULL (ones);
                                  copied into the network's memory at init */
} emran_net_config;

/* The learner. Every pointer points into the memory given to emran_net_init(); the layout
 * follows the Python's saved state (EMRAN.save): rows are neurons, matrices row-major. */
typedef struct {
    emran_net_config cfg;      /* cfg.input_scale points at `scale` below after init */
    int64_t n_neurons;         /* L */
    int64_t n_seen;            /* samples seen (k of the E3 schedule) */
    int64_t n_errors;          /* pushes into the (5) window */
    int64_t n_r, n_q;          /* pushes into the (21) and (20) windows */
    int64_t n_gated, n_gate_run; /* samples gated, and gated in a row */
    double *linear;            /* the linear part: lambda_0 (n), then with linear_tail A (n, m)
                                  row by row; l = n (1 + m) doubles with it, n without */
    double *weights;           /* lambda_z (C, n) */
    double *centers;           /* c_z (C, m), scaled input space */
    double *widths;            /* beta_z (C) */
    double *P0;                /* winner mode: P of the linear part (l, l), or with
                                  joint_output_weights of the output block [lambda_0, A,
                                  lambda_1 .. lambda_C] (l + C n, l + C n) */
    double *Pb;                /* winner mode: per-neuron blocks (C, bu, bu): bu = n + m + 1
                                  over [lambda_z, c_z, beta_z], or m + 1 over [c_z, beta_z]
                                  with joint_output_weights */
    double *Pf;                /* full mode: P over w of (10), (l + C b)^2, b = n + m + 1 */
    double *err_ring;          /* ||e||^2 window of (5) (M) */
    double *r_ring;            /* r_hat window of (21) (l_v, n) */
    double *q_ring;            /* q_hat window of (20) (l_eta) */
    double *vb;                /* "vb" state (2 n + 4): alpha, beta (n), last whitened
                                  innovation u (n), c0, c1, q */
    double *stats;             /* relative_thresholds: samples counted, the inputs' running
                                  mean (m) and variance (m); NULL without */
    double *scale;             /* input scale (m) */
    int64_t *counts;           /* consecutive-low counters of pruning (C) */
    double *work;              /* scratch of one step (not state) */
    int64_t *keep;             /* scratch of pruning (not state) */
} emran_net;

/* Table I of the paper (EMRANConfig.paper()) for m inputs, n outputs and capacity C. */
emran_net_config emran_net_config_paper(int64_t n_inputs, int64_t n_outputs, int64_t max_neurons);

/* Check every setting against EMRANConfig's rules; EMRAN_OK or EMRAN_E_CONFIG with *field (if
 * not NULL) set to the setting's name. */
int emran_net_config_check(const emran_net_config *cfg, const char **field);

/* Bytes of memory the learner needs for cfg (state + scratch), 0 if cfg is invalid.
 * The footprint of a learner is sizeof(emran_net) + emran_net_memory(cfg). */
size_t emran_net_memory(const emran_net_config *cfg);

/* Lay the learner out in mem (8-byte aligned, `bytes` long) and set it to the start of
 * EMRAN: no neuron, lambda_0 = 0 with P = p0 I, the noise windows seeded with sigma_v^2(0),
 * sigma_eta^2(0) (PAPER-NOTES 4, 7). Returns EMRAN_OK, EMRAN_E_CONFIG or EMRAN_E_MEMORY. */
int emran_net_init(emran_net *net, const emran_net_config *cfg, void *mem, size_t bytes,
                   const char **field);

/* For a caller that keeps the learner's state in memory of its own (the Python package does):
 * emran_net_scratch_memory() bytes of scratch (one step's doubles and pruning's indices), and
 * emran_net_init_scratch(), which sets the settings and the scratch and leaves every state
 * pointer (linear .. stats, scale, counts) NULL for the caller to point at its state, laid out
 * as emran_net_init() lays it out and initialised by the caller. Returns as emran_net_init. */
size_t emran_net_scratch_memory(const emran_net_config *cfg);
int emran_net_init_scratch(emran_net *net, const emran_net_config *cfg, void *mem, size_t bytes,
                           const char **field);

/* y_hat = h(chi) of (1)-(3) into y_hat (n). EMRAN_E_X (nothing written) if x is not finite.
 * Its only memory besides the net's is 96 doubles of stack: the activations of 32 neurons at a
 * time and the inputs they are formed from, scaled once a group. */
int emran_net_predict(const emran_net *net, const double *x, double *y_hat);

/* Learn one observation (chi(k), y(k)) (section II, the summary's steps):
 *   (1) y_hat, e = y - y_hat; (5) e_rms over the last M errors; (6) nearest centre (also the
 *   winner); if (4), (5), (6) hold and L < C: grow by (7)-(9) and enlarge P by (14) (with
 *   relative_thresholds, E1, E2, E3 scaled by the noise held and the inputs' spread);
 *   else update: the winner's parameters and lambda_0 (16)-(19) or all of w (11)-(13), with the
 *   AEKF noise estimates (20)-(21) in predict/update form (PAPER-NOTES 4, 5, 13);
 *   then pruning (15) with absolute values (PAPER-NOTES 3).
 * y_hat and e (n each, may be NULL) receive the prediction before the update and the error.
 * With the gate, a sample whose e^T S^-1 e exceeds the threshold is skipped (returns 2).
 * Returns grew + 2 * gated + 4 * pruned (>= 0, the Python's layout),
 * or, with nothing of the state changed: EMRAN_E_X / EMRAN_E_Y (not finite), EMRAN_E_OVERFLOW,
 * EMRAN_E_RANGE (x / input_scale or a new width not finite), EMRAN_E_NUMERIC (the update failed
 * or would leave a non-finite value in the state, and was undone, as the Python's transactional
 * step). A step that returns >= 0 leaves every value of the state finite. */
int emran_net_learn(emran_net *net, const double *x, const double *y, double *y_hat, double *e);

/* Replace the state by a saved one (the arrays of EMRAN.save, trimmed to L neurons):
 * counters = {L, n_seen, n_errors, n_r, n_q, n_gated, n_gate_run}; linear (l): lambda_0, then
 * A with linear_tail; in winner mode P0 (no, no), no = l (+ L n with joint_output_weights),
 * and Pb (L, bu, bu); in full mode Pf (nu, nu) with nu = l + L b (the other may be NULL); vb
 * (2 n + 4); stats (1 + 2 m) with relative_thresholds (else ignored). Checks first (L <= C,
 * every value finite, widths > 0, counts >= 0, the statistics' count and variances >= 0, with
 * tail_per_output each output's block of P0 exactly symmetric): EMRAN_E_STATE and nothing
 * changed on failure. */
int emran_net_load(emran_net *net, const int64_t counters[7], const double *linear,
                   const double *weights, const double *centers, const double *widths,
                   const double *P0, const double *Pb, const double *Pf,
                   const double *err_ring, const double *r_ring, const double *q_ring,
                   const double *vb, const double *stats, const int64_t *counts);

/* ------------------------------------------------------------------------------ the controller */

enum { EMRAN_EST_NONE = 0, EMRAN_EST_TDE = 1, EMRAN_EST_NN = 2, EMRAN_EST_TDE_NN = 3 };
enum { EMRAN_OUTSIDE_PAPER = 0, EMRAN_OUTSIDE_ZERO = 1 };

/* The law of one sample, in two parts that every caller shares: the Python controller
 * (emran.control.SlidingModeController, through the extension emran._clib), the
 * compiled closed loop of the sweeps (emran.study.compiled) and emran_smc_step below. Rows of a
 * step's block `out` (n values each, row-major) and of the history block (the previous sample): */
enum { EMRAN_ROW_S, EMRAN_ROW_SIGMA, EMRAN_ROW_SIGMA_TILDE, EMRAN_ROW_N, EMRAN_ROW_N_HAT,
       EMRAN_ROW_U_EQ, EMRAN_ROW_U_N, EMRAN_ROW_U, EMRAN_ROW_U_OUT, EMRAN_ROW_CHI,
       EMRAN_LAW_ROWS = EMRAN_ROW_CHI + 3 }; /* chi(k) is the last three rows: 3 n values */
enum { EMRAN_HIST_QD, EMRAN_HIST_F, EMRAN_HIST_U, EMRAN_HIST_S, EMRAN_HIST_U_N,
       EMRAN_HIST_ROWS };
/* Scratch doubles the two functions need for n joints. */
#define EMRAN_LAW_SCRATCH(n) ((n) * (n) + 3 * (n))

/* (28), (30), (29), (32), (25), (33) of one sample into out's rows S, SIGMA, SIGMA_TILDE, N,
 * U_EQ and CHI, and ||sigma~(k)|| into *norm (scaled so that squaring cannot overflow; +inf
 * beyond the largest double). q, qd (n), q_ref (3, n) and the history are finite (the caller
 * checks the measurement and the reference); f (n), g (n, n) come from the nominal model;
 * started = 0 takes the sample as a first step (s(-1) := s(0), n(-1) := 0, u_n(-1) := 0).
 * Returns EMRAN_OK, or, in this order, EMRAN_E_F / EMRAN_E_G (not finite), EMRAN_E_SURFACE (s
 * not finite), EMRAN_E_SINGULAR, EMRAN_E_UEQ, EMRAN_E_SURFACE (sigma, sigma~ or n(k-1) not
 * finite: the history's doing); reads the history only. */
int emran_law_surface(int64_t n, const double *q, const double *qd, const double *q_ref,
                      const double *f, const double *g, const double *history,
                      const double *g_prev, int64_t started, const double *lambda, double alpha,
                      double dt, double g_norm, double *out, double *norm, double *scratch);

/* (31) with the estimate n_hat (n): inside the sector (inside = 1) u_n = -(T g)^-1 n_hat
 * (corrected, PAPER-NOTES 1), outside Theta (||sigma~|| - rho_s) [1/sqrt(n), ...]^T
 * (outside_paper = 1, PAPER-NOTES 2) or 0; u = sat(u_eq + u_n) at +-limit. Writes out's rows
 * N_HAT, U_N, U, U_OUT, then the history and g_prev (the sample becomes the previous one), and
 * *saturated. Returns EMRAN_OK, or EMRAN_E_NHAT (n_hat not finite) / EMRAN_E_UN (u_n
 * overflows) / EMRAN_E_SINGULAR (g singular: not the g emran_law_surface solved with) with
 * nothing written. */
int emran_law_switching(int64_t n, const double *qd, const double *f, const double *g,
                        const double *n_hat, int64_t inside, double norm, double rho_s,
                        const double *theta, int64_t outside_paper, double dt,
                        const double *limit, double *out, double *history, double *g_prev,
                        int64_t *saturated, double *scratch);

/* Settings of the sliding mode law (emran.control.SlidingModeController). */
typedef struct {
    int64_t n_joints;                 /* n, 1 .. EMRAN_MAX_JOINTS */
    double dt;                        /* T, s, > 0 */
    double lambda[EMRAN_MAX_JOINTS * EMRAN_MAX_JOINTS]; /* Lambda of (27), n x n row-major,
                                         spectral radius < 1 */
    double alpha;                     /* alpha of (29), 0 < |alpha| < 1 */
    double theta[EMRAN_MAX_JOINTS];   /* Theta = diag(theta) of (31), each in (0, 1) (PAPER-NOTES 2) */
    double rho_s;                     /* sector width of (32), > 0 */
    double g_norm;                    /* g_M + rho_g of (32), > 0 */
    double voltage_limit[EMRAN_MAX_JOINTS]; /* U_M per joint, > 0 */
    int64_t outside;                  /* EMRAN_OUTSIDE_PAPER: (31)'s fixed direction; _ZERO: u_n = 0 */
    int64_t estimator;                /* EMRAN_EST_*: none (standard DT-SMC), TDE n_hat = n(k-1),
                                         NN n_hat = h(chi), TDE+NN n_hat = n(k-1) + h(chi) */
    int64_t guarded;                  /* 1 (NN and TDE+NN only): h(chi) is used only where the
                                         network has earned it, else 0 (the prior): clipped to
                                         the range of its targets, 0 after a gated pair and
                                         while its running mean square error is not below the
                                         targets' (emran.control.GuardedEstimator,
                                         PAPER-NOTES 25); 0: h(chi) as it is */
} emran_smc_settings;

/* The guard's running weight: 1 / 50 samples (emran.control.estimators.GUARD_WINDOW). */
#define EMRAN_GUARD_WINDOW 50

/* The controller: settings, the previous sample, the diagnostics of the last step. */
typedef struct {
    emran_smc_settings set;
    emran_net *net;                    /* the estimator h for NN and TDE+NN, else NULL */
    int64_t started;                   /* a previous sample exists */
    int64_t have_chi_prev;             /* (chi(k-1), n(k-1)) is still to be learned */
    double history[EMRAN_HIST_ROWS * EMRAN_MAX_JOINTS]; /* the previous sample, the rows
                                         EMRAN_HIST_* of n values each */
    double g_prev[EMRAN_MAX_JOINTS * EMRAN_MAX_JOINTS];
    double chi_prev[3 * EMRAN_MAX_JOINTS];
    double guard[EMRAN_MAX_JOINTS + 3]; /* with guarded: m_1 .. m_n (the largest |target|
                                         learned), 1 after a gated pair, the running mean
                                         square error of h and of the estimate 0 (the layout
                                         of GuardedEstimator.state); 0 at init, kept by reset */
    /* diagnostics of the last step (emran.control.SMCStep) */
    double s[EMRAN_MAX_JOINTS], sigma[EMRAN_MAX_JOINTS], sigma_tilde[EMRAN_MAX_JOINTS];
    double n_meas[EMRAN_MAX_JOINTS], n_hat[EMRAN_MAX_JOINTS], u_eq[EMRAN_MAX_JOINTS];
    double u_n[EMRAN_MAX_JOINTS], u[EMRAN_MAX_JOINTS], chi[3 * EMRAN_MAX_JOINTS];
    double sigma_tilde_norm;
    int64_t inside, saturated;
    int64_t fault;                     /* EMRAN_FAULT_* bits of the last step */
    double scratch[EMRAN_LAW_SCRATCH(EMRAN_MAX_JOINTS)]; /* of one step (not state) */
} emran_smc;

/* Check the settings (SlidingModeController's rules); EMRAN_E_CONFIG with *field naming the
 * setting. */
int emran_smc_settings_check(const emran_smc_settings *set, const char **field);

/* Set up the controller; `net` is required for NN and TDE+NN (m = 3 n inputs, n outputs (33))
 * and ignored otherwise. The network is not reset: a trained one is meant to be reused; the
 * guard starts with no record (its estimate is the prior until the network beats it), as a
 * GuardedEstimator wrapped around a loaded network. */
int emran_smc_init(emran_smc *ctrl, const emran_smc_settings *set, emran_net *net,
                   const char **field);

/* Forget the history (s(k-1), the previous sample, u_n(k-1), n(k-1)); keeps the network and
 * the guard's record of it. */
void emran_smc_reset(emran_smc *ctrl);

/* One sample k of the law u = sat(u_eq + u_n) (section III-B):
 *   (28) s(k) = (I - Lambda) q_s(k) + T qdot_s(k) - q_d(k+1) + Lambda q_d(k)
 *   (29) sigma(k) = s(k) - alpha s(k-1)           (s(-1) := s(0) at start-up)
 *   (32) sigma~(k) = sigma(k) / (T^2 (g_M + rho_g)), inside iff ||sigma~|| <= rho_s
 *   (25) n(k-1) = qdot_s(k) - qdot_s(k-1) - T f(k-1) - T g(k-1) u(k-1)  (PAPER-NOTES 6)
 *   (33) chi(k) = [q_s(k), u_n(k-1), n(k-1)]; the estimator learns (chi(k-1), n(k-1)) and then
 *        predicts n_hat(k)
 *   (30) T^2 g u_eq = -(I - Lambda) q_s - T (2I - Lambda) qdot_s - T^2 f - Lambda q_d(k+1)
 *                     + q_d(k+2) + alpha s(k)
 *   (31) inside: u_n = -(T g)^-1 n_hat (corrected by a factor T, PAPER-NOTES 1);
 *        outside: u_n = Theta (||sigma~|| - rho_s) [1/sqrt(n), ...]^T (PAPER-NOTES 2) or 0.
 * q, qd (n): measured positions (rad) and velocities (rad/s); q_ref (3, n) row-major: q_d(k),
 * q_d(k+1), q_d(k+2); f (n), g (n, n) row-major: the nominal model at (q, qd), qddot = f + g u.
 *
 * Returns EMRAN_OK with u (n) finite and within +-U_M (every value of the step, and so every
 * value it keeps for the next one, was checked finite), or an error code with u = the last good
 * voltage (0 after init or reset) and nothing of the controller or its learner changed:
 * EMRAN_E_Q .. EMRAN_E_SINGULAR (bad inputs), EMRAN_E_SURFACE, EMRAN_E_UEQ (finite inputs too
 * large for the law). The step computes into scratch and commits only on success.
 * Where the Python controller falls back, this step does too and says so in ctrl->fault: a
 * learner that refuses the pair (not learned), a non-finite estimate (n_hat = 0). A history that
 * overflows the law at a good sample (left by a huge but accepted one) is dropped and the sample
 * taken as a first step (EMRAN_FAULT_HISTORY), so that a bad sample never blocks a later good
 * one. The Python holds its last voltage at such a sample and restarts at the next; after a
 * refused sample it restarts too, where this step keeps the last good history (the state is
 * unchanged by a refused sample), so the next good sample's n(k-1) of (25) spans two samples. */
int emran_smc_step(emran_smc *ctrl, const double *q, const double *qd, const double *q_ref,
                   const double *f, const double *g, double *u);

#ifdef __cplusplus
}
#endif
#endif /* EMRAN_H */
