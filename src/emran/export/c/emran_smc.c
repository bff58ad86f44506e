/*
 * emran_smc.c - the discrete-time sliding mode law (25), (27)-(33) with an estimator hook.
 *
 * A port of emran/control/_fast.py (surface_into, switching_into) and of the step order of
 * SlidingModeController.step and the estimators of emran/control/estimators.py. See emran.h.
 */
#include "emran.h"

#include <math.h> /* sqrt only */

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
    NEED(s->outside == EMRAN_OUTSIDE_PAPER || s->outside == EMRAN_OUTSIDE_ZERO, "outside");
    NEED(s->estimator >= EMRAN_EST_NONE && s->estimator <= EMRAN_EST_TDE_NN, "estimator");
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
    for (int64_t i = 0; i < n; i++)
        c->hist_qd[i] = c->hist_f[i] = c->hist_u[i] = c->hist_s[i] = c->hist_u_n[i] = 0.0;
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
    c->set = *set;
    c->net = needs_net ? net : 0;
    emran_smc_reset(c);
    return EMRAN_OK;
}

int emran_smc_step(emran_smc *c, const double *q, const double *qd, const double *q_ref,
                   const double *f, const double *g, double *u_out)
{
    const emran_smc_settings *set = &c->set;
    int64_t n = set->n_joints;
    double dt = set->dt, alpha = set->alpha;
    const double *Lambda = set->lambda;
    double s_[EMRAN_MAX_JOINTS], rhs[EMRAN_MAX_JOINTS] = {0}, u_eq[EMRAN_MAX_JOINTS];
    double sigma[EMRAN_MAX_JOINTS], st[EMRAN_MAX_JOINTS], nm[EMRAN_MAX_JOINTS];
    double chi[3 * EMRAN_MAX_JOINTS], n_hat[EMRAN_MAX_JOINTS], u_n[EMRAN_MAX_JOINTS];
    if (!all_finite(q, n))
        return EMRAN_E_Q;
    if (!all_finite(qd, n))
        return EMRAN_E_QD;
    if (!all_finite(q_ref, 3 * n))
        return EMRAN_E_QREF;
    if (!all_finite(f, n))
        return EMRAN_E_F;
    if (!all_finite(g, n * n))
        return EMRAN_E_G;
    for (int64_t i = 0; i < n; i++) {
        double lq = 0.0, lqd = 0.0, lr0 = 0.0, lr1 = 0.0;
        for (int64_t j = 0; j < n; j++) {
            lq += Lambda[i * n + j] * q[j];
            lqd += Lambda[i * n + j] * qd[j];
            lr0 += Lambda[i * n + j] * q_ref[j];
            lr1 += Lambda[i * n + j] * q_ref[n + j];
        }
        /* (28) s(k) = (I - Lambda) q_s(k) + T qdot_s(k) - q_d(k+1) + Lambda q_d(k) */
        double s = q[i] - lq + dt * qd[i] - q_ref[n + i] + lr0;
        s_[i] = s;
        /* (30) T^2 g u_eq = -(I - Lambda) q_s - T (2I - Lambda) qdot_s - T^2 f
         *                   - Lambda q_d(k+1) + q_d(k+2) + alpha s(k) */
        rhs[i] = (lq - q[i] - dt * (2.0 * qd[i] - lqd) - dt * dt * f[i] - lr1 + q_ref[2 * n + i]
                  + alpha * s) / (dt * dt);
    }
    if (!solve(g, rhs, u_eq, n, c->scratch))
        return EMRAN_E_SINGULAR;
    double square = 0.0;
    for (int64_t i = 0; i < n; i++) {
        double s = s_[i];
        /* (29) sigma(k) = s(k) - alpha s(k-1), with s(-1) := s(0) */
        sigma[i] = s - alpha * (c->started ? c->hist_s[i] : s);
        /* (32) sigma~(k) = sigma(k) / (T^2 (g_M + rho_g)) */
        st[i] = sigma[i] / (dt * dt * set->g_norm);
        square += st[i] * st[i];
        if (c->started) {
            double gu = 0.0;
            for (int64_t j = 0; j < n; j++)
                gu += c->g_prev[i * n + j] * c->hist_u[j];
            /* (25) n(k-1) = qdot_s(k) - qdot_s(k-1) - T f(k-1) - T g(k-1) u(k-1) */
            nm[i] = qd[i] - c->hist_qd[i] - dt * (c->hist_f[i] + gu);
        } else {
            nm[i] = 0.0;
        }
        /* (33) chi(k) = [q_s(k), u_n(k-1), n(k-1)] */
        chi[i] = q[i];
        chi[n + i] = c->started ? c->hist_u_n[i] : 0.0;
        chi[2 * n + i] = nm[i];
    }
    double norm = sqrt(square);
    int inside = norm <= set->rho_s;

    /* the estimator: learn (chi(k-1), n(k-1)), then predict n_hat(k) (PAPER-NOTES 6) */
    int64_t est = set->estimator;
    if (est == EMRAN_EST_NONE) {
        for (int64_t i = 0; i < n; i++)
            n_hat[i] = 0.0;
    } else if (est == EMRAN_EST_TDE) {
        for (int64_t i = 0; i < n; i++)
            n_hat[i] = chi[2 * n + i]; /* TDE: n_hat(k) = n(k-1) */
    } else {
        if (c->have_chi_prev) {
            double target[EMRAN_MAX_JOINTS];
            for (int64_t i = 0; i < n; i++) /* TDE+NN learns the residual n - n(k-2) */
                target[i] = est == EMRAN_EST_TDE_NN ? nm[i] - c->chi_prev[2 * n + i] : nm[i];
            int code = emran_net_learn(c->net, c->chi_prev, target, 0, 0);
            c->have_chi_prev = 0; /* the pair is learned once, as in the Python */
            if (code < 0)
                return code;
        }
        int code = emran_net_predict(c->net, chi, n_hat);
        if (code < 0)
            return code;
        if (est == EMRAN_EST_TDE_NN)
            for (int64_t i = 0; i < n; i++)
                n_hat[i] = chi[2 * n + i] + n_hat[i]; /* n_hat = n(k-1) + h(chi) */
    }
    if (!all_finite(n_hat, n))
        return EMRAN_E_NHAT;

    /* (31) and the saturation */
    if (inside) {
        double b[EMRAN_MAX_JOINTS] = {0};
        for (int64_t i = 0; i < n; i++)
            b[i] = n_hat[i] / dt;
        solve(g, b, u_n, n, c->scratch); /* (31), corrected (PAPER-NOTES 1): -(T g)^-1 n_hat */
        for (int64_t i = 0; i < n; i++)
            u_n[i] = -u_n[i];
    } else if (set->outside == EMRAN_OUTSIDE_PAPER) {
        double root = sqrt((double)n);
        for (int64_t i = 0; i < n; i++) /* (31) Theta (||sigma~|| - rho_s) [1/sqrt(n), ...]^T */
            u_n[i] = set->theta[i] * ((norm - set->rho_s) / root);
    } else {
        for (int64_t i = 0; i < n; i++)
            u_n[i] = 0.0;
    }
    int saturated = 0;
    for (int64_t i = 0; i < n; i++) {
        double raw = u_eq[i] + u_n[i], lim = set->voltage_limit[i];
        double lo = -lim > raw ? -lim : raw; /* Python's max(raw, -lim) */
        double u = lim < lo ? lim : lo;      /* min(., lim) */
        saturated = saturated || u != raw;
        u_out[i] = u;
        c->s[i] = s_[i];
        c->sigma[i] = sigma[i];
        c->sigma_tilde[i] = st[i];
        c->n_meas[i] = nm[i];
        c->n_hat[i] = n_hat[i];
        c->u_eq[i] = u_eq[i];
        c->u_n[i] = u_n[i];
        c->u[i] = u;
        c->hist_qd[i] = qd[i];
        c->hist_f[i] = f[i];
        c->hist_u[i] = u;
        c->hist_s[i] = s_[i];
        c->hist_u_n[i] = u_n[i];
        for (int64_t j = 0; j < n; j++)
            c->g_prev[i * n + j] = g[i * n + j];
    }
    for (int64_t i = 0; i < 3 * n; i++) {
        c->chi[i] = chi[i];
        c->chi_prev[i] = chi[i];
    }
    c->sigma_tilde_norm = norm;
    c->inside = inside;
    c->saturated = saturated;
    c->started = 1;
    c->have_chi_prev = 1;
    return EMRAN_OK;
}
