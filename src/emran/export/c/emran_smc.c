/*
 * emran_smc.c - the discrete-time sliding mode law (25), (27)-(33) with an estimator hook.
 *
 * The law of one sample (emran_law_surface, emran_law_switching) is the one the Python
 * controller calls (emran.control.law); emran_smc_step adds the step order of
 * SlidingModeController.step and the estimators of emran/control/estimators.py, and is what the
 * sweeps' compiled loop runs (emran.control.deployed) and a robot runs.
 * The per-formula reference the tests compare it with: the functions of emran/control/smc.py.
 * See emran.h.
 */
#include "emran.h"

#include <float.h> /* DBL_MIN */
#include <math.h>  /* sqrt only */

static int finite_value(double v) { return v - v == 0.0; }

static int all_finite(const double *a, int64_t size)
{
    for (int64_t i = 0; i < size; i++)
        if (!finite_value(a[i]))
            return 0;
    return 1;
}

static double absv(double a) { return a < 0.0 ? -a : a; }

/* x = g^-1 b; 0 if g is singular. Closed form for n == 2 (as the Python); otherwise Gaussian
 * elimination with partial pivoting (the Python calls LAPACK there: equal to rounding). */
static int solve(const double *g, const double *b, double *x, int64_t n, double *scratch)
{
    if (n == 1) {
        if (g[0] == 0.0)
            return 0;
        x[0] = b[0] / g[0];
        return 1;
    }
    if (n == 2) {
        double det = g[0] * g[3] - g[1] * g[2];
        if (det == 0.0)
            return 0;
        x[0] = (g[3] * b[0] - g[1] * b[1]) / det;
        x[1] = (g[0] * b[1] - g[2] * b[0]) / det;
        return 1;
    }
    double *A = scratch, *y = scratch + n * n;
    for (int64_t i = 0; i < n * n; i++)
        A[i] = g[i];
    for (int64_t i = 0; i < n; i++)
        y[i] = b[i];
    for (int64_t j = 0; j < n; j++) {
        int64_t p = j;
        for (int64_t i = j + 1; i < n; i++)
            if (absv(A[i * n + j]) > absv(A[p * n + j]))
                p = i;
        if (A[p * n + j] == 0.0)
            return 0;
        if (p != j) {
            for (int64_t k = 0; k < n; k++) {
                double t = A[j * n + k];
                A[j * n + k] = A[p * n + k];
                A[p * n + k] = t;
            }
            double t = y[j];
            y[j] = y[p];
            y[p] = t;
        }
        for (int64_t i = j + 1; i < n; i++) {
            double l = A[i * n + j] / A[j * n + j];
            for (int64_t k = j + 1; k < n; k++)
                A[i * n + k] -= l * A[j * n + k];
            y[i] -= l * y[j];
        }
    }
    for (int64_t i = n - 1; i >= 0; i--) {
        double t = y[i];
        for (int64_t k = i + 1; k < n; k++)
            t -= A[i * n + k] * x[k];
        x[i] = t / A[i * n + i];
    }
    return 1;
}

/* Spectral radius of A (n x n) below 1, decided without eigenvalues: rho(A) < 1 iff some power
 * A^(2^j) has Frobenius norm < 1 (rho(A)^k <= ||A^k||, and A^k -> 0 when rho < 1). */
static int stable(const double *lambda, int64_t n, double *scratch)
{
    double *A = scratch, *B = scratch + n * n;
    for (int64_t i = 0; i < n * n; i++)
        A[i] = lambda[i];
    for (int step = 0; step < 60; step++) {
        double fro = 0.0;
        for (int64_t i = 0; i < n * n; i++)
            fro += A[i] * A[i];
        if (!finite_value(fro))
            return 0;
        if (fro < 1.0)
            return 1;
        for (int64_t i = 0; i < n; i++)
            for (int64_t k = 0; k < n; k++) {
                double t = 0.0;
                for (int64_t j = 0; j < n; j++)
                    t += A[i * n + j] * A[j * n + k];
                B[i * n + k] = t;
            }
        for (int64_t i = 0; i < n * n; i++)
            A[i] = B[i];
    }
    return 0;
}

int emran_smc_settings_check(const emran_smc_settings *s, const char **field)
{
    const char *bad = 0;
    double scratch[2 * EMRAN_MAX_JOINTS * EMRAN_MAX_JOINTS];
#define NEED(cond, name) do { if (!bad && !(cond)) bad = name; } while (0)
    NEED(s != 0, "settings");
    if (bad) goto done;
    int64_t n = s->n_joints;
    NEED(n >= 1 && n <= EMRAN_MAX_JOINTS, "n_joints");
    if (bad) goto done;
    NEED(finite_value(s->dt) && s->dt > 0.0, "dt");
    NEED(all_finite(s->lambda, n * n), "lambda_");
    NEED(stable(s->lambda, n, scratch), "lambda_"); /* |eigenvalues| < 1 (27) */
    NEED(finite_value(s->alpha) && absv(s->alpha) > 0.0 && absv(s->alpha) < 1.0, "alpha");
    for (int64_t i = 0; i < n; i++) {
        NEED(finite_value(s->theta[i]) && s->theta[i] > 0.0 && s->theta[i] < 1.0, "theta");
        NEED(finite_value(s->voltage_limit[i]) && s->voltage_limit[i] > 0.0, "voltage_limit");
    }
    NEED(finite_value(s->rho_s) && s->rho_s > 0.0, "rho_s");
    NEED(finite_value(s->g_norm) && s->g_norm > 0.0, "g_norm");
    /* the law divides by T^2 (30) and T^2 (g_M + rho_g) (32): both must be normal doubles
     * (neither 0 nor subnormal, whose reciprocals overflow) and finite */
    NEED(finite_value(s->dt * s->dt) && s->dt * s->dt >= DBL_MIN, "dt");
    NEED(finite_value(s->dt * s->dt * s->g_norm) && s->dt * s->dt * s->g_norm >= DBL_MIN,
         "g_norm");
    NEED(s->outside == EMRAN_OUTSIDE_PAPER || s->outside == EMRAN_OUTSIDE_ZERO, "outside");
    NEED(s->estimator >= EMRAN_EST_NONE && s->estimator <= EMRAN_EST_TDE_NN, "estimator");
    NEED(s->guarded == 0 || (s->guarded == 1 && (s->estimator == EMRAN_EST_NN
                                                 || s->estimator == EMRAN_EST_TDE_NN)),
         "guarded");
#undef NEED
done:
    if (field)
        *field = bad;
    return bad ? EMRAN_E_CONFIG : EMRAN_OK;
}

void emran_smc_reset(emran_smc *c)
{
    int64_t n = c->set.n_joints;
    c->started = 0;
    c->have_chi_prev = 0;
    for (int64_t i = 0; i < EMRAN_HIST_ROWS * n; i++)
        c->history[i] = 0.0;
    for (int64_t i = 0; i < n * n; i++)
        c->g_prev[i] = 0.0;
}

int emran_smc_init(emran_smc *c, const emran_smc_settings *set, emran_net *net,
                   const char **field)
{
    if (emran_smc_settings_check(set, field) != EMRAN_OK)
        return EMRAN_E_CONFIG;
    int needs_net = set->estimator == EMRAN_EST_NN || set->estimator == EMRAN_EST_TDE_NN;
    if (needs_net && (!net || net->cfg.n_inputs != 3 * set->n_joints
                      || net->cfg.n_outputs != set->n_joints)) {
        if (field)
            *field = "estimator";
        return EMRAN_E_CONFIG;
    }
    /* the diagnostics read as zeros until a step succeeds */
    double *diagnostics[] = {c->s, c->sigma, c->sigma_tilde, c->n_meas, c->n_hat, c->u_eq,
                             c->u_n, c->u};
    for (size_t r = 0; r < sizeof diagnostics / sizeof diagnostics[0]; r++)
        for (int64_t i = 0; i < EMRAN_MAX_JOINTS; i++)
            diagnostics[r][i] = 0.0;
    for (int64_t i = 0; i < 3 * EMRAN_MAX_JOINTS; i++)
        c->chi[i] = c->chi_prev[i] = 0.0;
    c->sigma_tilde_norm = 0.0;
    c->inside = c->saturated = c->fault = 0;
    c->set = *set;
    c->net = needs_net ? net : 0;
    for (int64_t i = 0; i < set->n_joints + 3; i++)
        c->guard[i] = 0.0;
    emran_smc_reset(c);
    return EMRAN_OK;
}

/* ||x|| scaled by max |x_i| first, so that squaring cannot overflow (x finite). */
static double scaled_norm(const double *x, int64_t n)
{
    double largest = 0.0, square = 0.0;
    for (int64_t i = 0; i < n; i++)
        largest = absv(x[i]) > largest ? absv(x[i]) : largest;
    if (largest == 0.0)
        return 0.0;
    for (int64_t i = 0; i < n; i++) {
        double r = x[i] / largest;
        square += r * r;
    }
    return largest * sqrt(square);
}

/* ------------------------------------------------------------------------------ the law */

int emran_law_surface(int64_t n, const double *q, const double *qd, const double *q_ref,
                      const double *f, const double *g, const double *history,
                      const double *g_prev, int64_t started, const double *lambda, double alpha,
                      double dt, double g_norm, double *out, double *norm, double *scratch)
{
    double *rhs = scratch, *u_eq = rhs + n, *work = u_eq + n; /* n, n, then n^2 + n */
    const double *hist_qd = history + EMRAN_HIST_QD * n, *hist_f = history + EMRAN_HIST_F * n;
    const double *hist_u = history + EMRAN_HIST_U * n, *hist_s = history + EMRAN_HIST_S * n;
    const double *hist_u_n = history + EMRAN_HIST_U_N * n;
    double *s_row = out + EMRAN_ROW_S * n, *chi = out + EMRAN_ROW_CHI * n;
    *norm = 0.0;
    if (!all_finite(f, n))
        return EMRAN_E_F;
    if (!all_finite(g, n * n))
        return EMRAN_E_G;
    for (int64_t i = 0; i < n; i++) {
        double lq = 0.0, lqd = 0.0, lr0 = 0.0, lr1 = 0.0;
        for (int64_t j = 0; j < n; j++) {
            lq += lambda[i * n + j] * q[j];
            lqd += lambda[i * n + j] * qd[j];
            lr0 += lambda[i * n + j] * q_ref[j];
            lr1 += lambda[i * n + j] * q_ref[n + j];
        }
        /* (28) s(k) = (I - Lambda) q_s(k) + T qdot_s(k) - q_d(k+1) + Lambda q_d(k) */
        double s = q[i] - lq + dt * qd[i] - q_ref[n + i] + lr0;
        s_row[i] = s;
        /* (30) T^2 g u_eq = -(I - Lambda) q_s - T (2I - Lambda) qdot_s - T^2 f
         *                   - Lambda q_d(k+1) + q_d(k+2) + alpha s(k) */
        rhs[i] = (lq - q[i] - dt * (2.0 * qd[i] - lqd) - dt * dt * f[i] - lr1 + q_ref[2 * n + i]
                  + alpha * s) / (dt * dt);
    }
    /* s and u_eq use this sample only, and are checked first: a history that overflows the rest
     * is then the only cause of EMRAN_E_SURFACE (emran_smc_step drops it and retries) */
    if (!all_finite(s_row, n))
        return EMRAN_E_SURFACE;
    if (!solve(g, rhs, u_eq, n, work))
        return EMRAN_E_SINGULAR;
    if (!all_finite(u_eq, n)) /* also rhs: a non-finite rhs gives a non-finite solution */
        return EMRAN_E_UEQ;
    for (int64_t i = 0; i < n; i++) {
        double s = s_row[i], nm = 0.0;
        out[EMRAN_ROW_U_EQ * n + i] = u_eq[i];
        /* (29) sigma(k) = s(k) - alpha s(k-1), with s(-1) := s(0) */
        double sigma = s - alpha * (started ? hist_s[i] : s);
        out[EMRAN_ROW_SIGMA * n + i] = sigma;
        /* (32) sigma~(k) = sigma(k) / (T^2 (g_M + rho_g)) */
        out[EMRAN_ROW_SIGMA_TILDE * n + i] = sigma / (dt * dt * g_norm);
        if (started) {
            double gu = 0.0;
            for (int64_t j = 0; j < n; j++)
                gu += g_prev[i * n + j] * hist_u[j];
            /* (25) n(k-1) = qdot_s(k) - qdot_s(k-1) - T f(k-1) - T g(k-1) u(k-1) */
            nm = qd[i] - hist_qd[i] - dt * (hist_f[i] + gu);
        }
        out[EMRAN_ROW_N * n + i] = nm;
        /* (33) chi(k) = [q_s(k), u_n(k-1), n(k-1)] */
        chi[i] = q[i];
        chi[n + i] = started ? hist_u_n[i] : 0.0;
        chi[2 * n + i] = nm;
    }
    if (!all_finite(out + EMRAN_ROW_SIGMA * n, n) || !all_finite(out + EMRAN_ROW_SIGMA_TILDE * n, n)
        || !all_finite(out + EMRAN_ROW_N * n, n))
        return EMRAN_E_SURFACE;
    *norm = scaled_norm(out + EMRAN_ROW_SIGMA_TILDE * n, n);
    return EMRAN_OK;
}

int emran_law_switching(int64_t n, const double *qd, const double *f, const double *g,
                        const double *n_hat, int64_t inside, double norm, double rho_s,
                        const double *theta, int64_t outside_paper, double dt,
                        const double *limit, double *out, double *history, double *g_prev,
                        int64_t *saturated, double *scratch)
{
    double *u_n = scratch, *b = u_n + n, *work = b + n; /* n, n, then n^2 + n */
    if (!all_finite(n_hat, n))
        return EMRAN_E_NHAT;
    for (int64_t i = 0; i < n; i++)
        u_n[i] = 0.0;
    if (inside) {
        for (int64_t i = 0; i < n; i++)
            b[i] = n_hat[i] / dt;
        if (!all_finite(b, n)) /* a finite n_hat near the largest double overflows over T */
            return EMRAN_E_UN;
        if (!solve(g, b, u_n, n, work)) /* (31) corrected (PAPER-NOTES 1): -(T g)^-1 n_hat */
            return EMRAN_E_SINGULAR; /* not after emran_law_surface solved with this g */
        for (int64_t i = 0; i < n; i++)
            u_n[i] = -u_n[i];
    } else if (outside_paper) {
        double root = sqrt((double)n);
        for (int64_t i = 0; i < n; i++) /* (31) Theta (||sigma~|| - rho_s) [1/sqrt(n), ...]^T */
            u_n[i] = theta[i] * ((norm - rho_s) / root);
    }
    if (!all_finite(u_n, n))
        return EMRAN_E_UN;
    int64_t clipped = 0;
    for (int64_t i = 0; i < n; i++) {
        /* u_eq and u_n are finite, their sum finite or +-inf: the clamp maps either into
         * [-U_M, U_M] (and would map a NaN to -U_M, never through) */
        double raw = out[EMRAN_ROW_U_EQ * n + i] + u_n[i], lim = limit[i];
        double u = raw >= -lim ? (raw <= lim ? raw : lim) : -lim;
        clipped = clipped || u != raw;
        out[EMRAN_ROW_N_HAT * n + i] = n_hat[i];
        out[EMRAN_ROW_U_N * n + i] = u_n[i];
        out[EMRAN_ROW_U * n + i] = u;
        out[EMRAN_ROW_U_OUT * n + i] = u;
        history[EMRAN_HIST_QD * n + i] = qd[i];
        history[EMRAN_HIST_F * n + i] = f[i];
        history[EMRAN_HIST_U * n + i] = u;
        history[EMRAN_HIST_S * n + i] = out[EMRAN_ROW_S * n + i];
        history[EMRAN_HIST_U_N * n + i] = u_n[i];
        for (int64_t j = 0; j < n; j++)
            g_prev[i * n + j] = g[i * n + j];
    }
    *saturated = clipped;
    return EMRAN_OK;
}

/* ------------------------------------------------------------------------------ the step */

/* sum_i v_i^2 in index order (GuardedEstimator's _square_sum). */
static double square_sum(const double *v, int64_t n)
{
    double total = 0.0;
    for (int64_t i = 0; i < n; i++)
        total += v[i] * v[i];
    return total;
}

/* The guard's record after the network learned the pair (chi(k-1), y) with error e = y - h
 * before its update, gated or not (GuardedEstimator.learn_one, PAPER-NOTES 25): the range m
 * widens to |y| unless the pair was gated, the two running mean squares move by 1/50. */
static void guard_learned(emran_smc *c, const double *y, const double *e, int gated)
{
    int64_t n = c->set.n_joints;
    double *m = c->guard, weight = 1.0 / EMRAN_GUARD_WINDOW;
    m[n] = gated ? 1.0 : 0.0;
    if (!gated)
        for (int64_t i = 0; i < n; i++)
            m[i] = absv(y[i]) > m[i] ? absv(y[i]) : m[i];
    m[n + 1] += weight * (square_sum(e, n) - m[n + 1]);
    m[n + 2] += weight * (square_sum(y, n) - m[n + 2]);
}

/* h (finite) as the guard lets it through (GuardedEstimator.predict_one): 0 unless the last
 * pair was not gated and the network's running mean square error is below the estimate 0's,
 * else clipped to +-m. */
static void guard_estimate(const emran_smc *c, double *h)
{
    int64_t n = c->set.n_joints;
    const double *m = c->guard;
    int trusted = m[n] == 0.0 && m[n + 1] < m[n + 2];
    for (int64_t i = 0; i < n; i++) {
        double v = h[i] > -m[i] ? h[i] : -m[i];
        h[i] = trusted ? (v < m[i] ? v : m[i]) : 0.0;
    }
}

/* The step's answer on an error: the last good voltage (0 after init or reset), nothing of the
 * controller changed. */
static int refuse(const emran_smc *c, double *u_out, int code)
{
    int64_t n = c->set.n_joints;
    for (int64_t i = 0; i < n; i++)
        u_out[i] = c->history[EMRAN_HIST_U * n + i];
    return code;
}

/* emran_law_surface with this controller's settings and history (started: use the history). */
static int surface(emran_smc *c, int64_t started, const double *q, const double *qd,
                   const double *q_ref, const double *f, const double *g, double *out,
                   double *norm)
{
    const emran_smc_settings *set = &c->set;
    int code = emran_law_surface(set->n_joints, q, qd, q_ref, f, g, c->history, c->g_prev,
                                 started, set->lambda, set->alpha, set->dt, set->g_norm, out,
                                 norm, c->scratch);
    if (code == EMRAN_OK && !finite_value(*norm)) /* ||sigma~|| beyond the largest double */
        return EMRAN_E_SURFACE;
    return code;
}

/* emran_law_switching with this controller's settings: the commit of the step. */
static int switching(emran_smc *c, const double *qd, const double *f, const double *g,
                     const double *n_hat, double norm, double *out)
{
    const emran_smc_settings *set = &c->set;
    int64_t saturated = 0;
    int code = emran_law_switching(set->n_joints, qd, f, g, n_hat, norm <= set->rho_s, norm,
                                   set->rho_s, set->theta, set->outside == EMRAN_OUTSIDE_PAPER,
                                   set->dt, set->voltage_limit, out, c->history, c->g_prev,
                                   &saturated, c->scratch);
    c->saturated = saturated;
    return code;
}

int emran_smc_step(emran_smc *c, const double *q, const double *qd, const double *q_ref,
                   const double *f, const double *g, double *u_out)
{
    const emran_smc_settings *set = &c->set;
    int64_t n = set->n_joints;
    double out[EMRAN_LAW_ROWS * EMRAN_MAX_JOINTS], n_hat[EMRAN_MAX_JOINTS], norm;
    const double *nm = out + EMRAN_ROW_N * n, *chi = out + EMRAN_ROW_CHI * n;
    if (!all_finite(q, n))
        return refuse(c, u_out, EMRAN_E_Q);
    if (!all_finite(qd, n))
        return refuse(c, u_out, EMRAN_E_QD);
    if (!all_finite(q_ref, 3 * n))
        return refuse(c, u_out, EMRAN_E_QREF);
    /* s and u_eq use this sample only; (29), (25), (33) use the history too. A history that
     * overflows the law at this sample (left by an earlier sample that was huge but finite) is
     * dropped and the sample taken as a first step, so that no history can block every later
     * sample: a sample the law cannot take even so is refused. */
    int64_t fault = EMRAN_FAULT_NONE, restarted = 0;
    int code = surface(c, c->started, q, qd, q_ref, f, g, out, &norm);
    if (code == EMRAN_E_SURFACE && c->started) {
        code = surface(c, 0, q, qd, q_ref, f, g, out, &norm);
        restarted = 1;
        fault |= EMRAN_FAULT_HISTORY;
    }
    if (code != EMRAN_OK)
        return refuse(c, u_out, code);
    /* Every check that can refuse the sample is behind us: only now may the learner change.
     * The estimator learns (chi(k-1), n(k-1)), then predicts n_hat(k) (PAPER-NOTES 6); a learner
     * that fails keeps its state and the step goes on, an estimate that is not finite is
     * replaced by 0 (the law of the standard DT-SMC), as the Python controller does. */
    int64_t est = set->estimator;
    int estimate_ok = 1;
    if (est == EMRAN_EST_NONE) {
        for (int64_t i = 0; i < n; i++)
            n_hat[i] = 0.0;
    } else if (est == EMRAN_EST_TDE) {
        for (int64_t i = 0; i < n; i++)
            n_hat[i] = chi[2 * n + i]; /* TDE: n_hat(k) = n(k-1) */
    } else {
        if (c->have_chi_prev && !restarted) {
            double target[EMRAN_MAX_JOINTS], error[EMRAN_MAX_JOINTS];
            for (int64_t i = 0; i < n; i++) /* TDE+NN learns the residual n - n(k-2) */
                target[i] = est == EMRAN_EST_TDE_NN ? nm[i] - c->chi_prev[2 * n + i] : nm[i];
            int learned = emran_net_learn(c->net, c->chi_prev, target, 0, error);
            if (learned < 0)
                fault |= EMRAN_FAULT_LEARNING; /* a refused pair leaves the guard as it was */
            else if (set->guarded)
                guard_learned(c, target, error, learned & 2);
        }
        if (emran_net_predict(c->net, chi, n_hat) != EMRAN_OK)
            estimate_ok = 0;
        else if (set->guarded && !all_finite(n_hat, n))
            estimate_ok = 0; /* the guard refuses a non-finite h before it looks at its record */
        else {
            if (set->guarded)
                guard_estimate(c, n_hat);
            if (est == EMRAN_EST_TDE_NN)
                for (int64_t i = 0; i < n; i++)
                    n_hat[i] = chi[2 * n + i] + n_hat[i]; /* n_hat = n(k-1) + h(chi) */
        }
    }
    /* (31) and the saturation, which commit the sample as the previous one; an estimate that
     * is not finite or overflows (31) gives the law with n_hat = 0, which cannot fail */
    if (!estimate_ok || switching(c, qd, f, g, n_hat, norm, out) != EMRAN_OK) {
        fault |= EMRAN_FAULT_ESTIMATE;
        for (int64_t i = 0; i < n; i++)
            n_hat[i] = 0.0;
        /* -(T g)^-1 0 inside, Theta (||sigma~|| - rho_s) / sqrt(n) of a finite norm outside:
         * finite, so this cannot fail (the learner has learned by now; the law's history is
         * left as it was if it did) */
        if (switching(c, qd, f, g, n_hat, norm, out) != EMRAN_OK)
            return refuse(c, u_out, EMRAN_E_SURFACE);
    }
    for (int64_t i = 0; i < n; i++) { /* the diagnostics */
        u_out[i] = out[EMRAN_ROW_U * n + i];
        c->s[i] = out[EMRAN_ROW_S * n + i];
        c->sigma[i] = out[EMRAN_ROW_SIGMA * n + i];
        c->sigma_tilde[i] = out[EMRAN_ROW_SIGMA_TILDE * n + i];
        c->n_meas[i] = nm[i];
        c->n_hat[i] = out[EMRAN_ROW_N_HAT * n + i];
        c->u_eq[i] = out[EMRAN_ROW_U_EQ * n + i];
        c->u_n[i] = out[EMRAN_ROW_U_N * n + i];
        c->u[i] = out[EMRAN_ROW_U * n + i];
    }
    for (int64_t i = 0; i < 3 * n; i++) {
        c->chi[i] = chi[i];
        c->chi_prev[i] = chi[i];
    }
    c->sigma_tilde_norm = norm;
    c->inside = norm <= set->rho_s;
    c->fault = fault;
    c->started = 1;
    c->have_chi_prev = 1;
    return EMRAN_OK;
}
