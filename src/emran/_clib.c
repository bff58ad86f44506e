/*
 * emran._clib: the C library of emran/export/c (the one `emran export` ships to a robot) as a
 * CPython extension, so that what the Python API runs is what a robot runs (issue 23): the
 * learner (emran_net.c), stepping an EMRAN's own state buffers (emran.network._state; its one
 * caller is emran.network.backends.CBackend), and the sliding mode law of one sample
 * (emran_smc.c's emran_law_surface and emran_law_switching; its one caller is
 * emran.control.law) and the whole controller emran_smc_step, as a robot runs it, for the
 * sweeps' compiled loop (emran.control.deployed).
 *
 * The learner's struct lives in a numpy buffer the caller owns ("the handle": an emran_net
 * followed by the int buffer's slots of the seven counters and of the capacity). bind() sets
 * the struct's settings and scratch memory and points its state at the buffers' segments
 * (same layout as the C library's own, emran.h); learn() copies the counters in from the int
 * buffer, steps, and copies them back. Every array argument is checked (type, dtype,
 * contiguity, size) before it is touched: a wrong one raises TypeError or ValueError.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include "emran.h"

enum { N_COUNTERS = 7, N_SLOTS = 8, N_SEGMENTS = 12 };

typedef struct {
    emran_net net;
    int64_t where[N_SLOTS]; /* the int buffer's slots: 7 counters, then the capacity */
} handle;

/* The array `o` as a C-contiguous float64 (or int64) ndarray with at least `size` entries
 * (writeable if asked), else NULL with an exception naming `name`. */
static void *array(PyObject *o, int type, npy_intp size, int writeable, const char *name)
{
    if (!PyArray_Check(o)) {
        PyErr_Format(PyExc_TypeError, "%s must be a numpy array", name);
        return NULL;
    }
    PyArrayObject *a = (PyArrayObject *)o;
    if (PyArray_TYPE(a) != type || !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a)
        || (writeable && !PyArray_ISWRITEABLE(a))) {
        PyErr_Format(PyExc_TypeError, "%s must be an aligned C-contiguous%s %s array", name,
                     writeable ? " writeable" : "", type == NPY_FLOAT64 ? "float64" : "int64");
        return NULL;
    }
    if (PyArray_SIZE(a) < size) {
        PyErr_Format(PyExc_ValueError, "%s must have at least %zd entries, got %zd", name,
                     (Py_ssize_t)size, (Py_ssize_t)PyArray_SIZE(a));
        return NULL;
    }
    return PyArray_DATA(a);
}

static handle *get_handle(PyObject *o)
{
    return (handle *)array(o, NPY_FLOAT64, (sizeof(handle) + 7) / 8, 1, "handle");
}

static int64_t *get_ist(PyObject *o, const handle *h)
{
    int64_t *ist = array(o, NPY_INT64, 1, 1, "ist");
    if (!ist)
        return NULL;
    npy_intp size = PyArray_SIZE((PyArrayObject *)o);
    for (int i = 0; i < N_SLOTS; i++)
        if (h->where[i] < 0 || h->where[i] >= size) {
            PyErr_SetString(PyExc_ValueError, "ist is shorter than the handle's slots");
            return NULL;
        }
    if (ist[h->where[0]] < 0 || ist[h->where[0]] > h->net.cfg.max_neurons) {
        PyErr_SetString(PyExc_ValueError, "ist holds more neurons than the handle's capacity");
        return NULL;
    }
    return ist;
}

static void counters_in(emran_net *net, const int64_t *ist, const int64_t *w)
{
    net->n_neurons = ist[w[0]]; net->n_seen = ist[w[1]]; net->n_errors = ist[w[2]];
    net->n_r = ist[w[3]]; net->n_q = ist[w[4]]; net->n_gated = ist[w[5]];
    net->n_gate_run = ist[w[6]];
}

static void counters_out(const emran_net *net, int64_t *ist, const int64_t *w)
{
    ist[w[0]] = net->n_neurons; ist[w[1]] = net->n_seen; ist[w[2]] = net->n_errors;
    ist[w[3]] = net->n_r; ist[w[4]] = net->n_q; ist[w[5]] = net->n_gated;
    ist[w[6]] = net->n_gate_run;
}

/* The library's error codes as EMRAN reads them (emran.network.emran._raise_for): -1 x,
 * -2 y, -3 the update failed, -4 ||e||^2 overflows, -5 x beyond the learner's range (nothing
 * of the state changed in each case). A success: the library's grew + 2 gated + 4 pruned,
 * plus 2^32 L. */
static int64_t kernel_code(int code, const emran_net *net)
{
    if (code >= 0)
        return (int64_t)code + (net->n_neurons << 32);
    if (code == EMRAN_E_X || code == EMRAN_E_Y)
        return code;
    if (code == EMRAN_E_OVERFLOW)
        return -4;
    return code == EMRAN_E_RANGE ? -5 : -3;
}

/* One observation on the handle, its counters in the int buffer, y_hat and e into their (n)
 * arrays: the kernels' result code. */
static int64_t step(handle *h, int64_t *ist, const double *x, const double *y, double *y_hat,
                    double *e)
{
    counters_in(&h->net, ist, h->where);
    int code = emran_net_learn(&h->net, x, y, y_hat, e);
    counters_out(&h->net, ist, h->where);
    return kernel_code(code, &h->net);
}

/* The first two arguments of a stepping call, checked: the handle (returned) and the int
 * buffer (*ist); NULL with an exception if nargs is not `want` (the call's usage in the
 * message) or either argument is wrong. */
static handle *begin(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t want,
                     const char *usage, int64_t **ist)
{
    if (nargs != want) {
        PyErr_SetString(PyExc_TypeError, usage);
        return NULL;
    }
    handle *h = get_handle(args[0]);
    *ist = h ? get_ist(args[1], h) : NULL;
    return *ist ? h : NULL;
}

/* The rows of `o` (an ndarray of rows * width float64 values, (rows, width) or (width,)),
 * into *rows; NULL with an exception if it is not one. */
static const double *rows_of(PyObject *o, int64_t width, npy_intp *rows, const char *name)
{
    if (!PyArray_Check(o)) {
        PyErr_Format(PyExc_TypeError, "%s must be a numpy array", name);
        return NULL;
    }
    *rows = PyArray_SIZE((PyArrayObject *)o) / width;
    return array(o, NPY_FLOAT64, *rows * width, 0, name);
}

static int config_from(emran_net_config *c, PyObject *ints, PyObject *floats)
{
    const int64_t *i = array(ints, NPY_INT64, 21, 0, "ints");
    const double *f = i ? array(floats, NPY_FLOAT64, 20, 0, "floats") : NULL;
    if (!f)
        return -1;
    /* the order of emran.h's emran_net_config (emran.network.backends.INT_FIELDS, FLOAT_FIELDS) */
    c->n_inputs = i[0]; c->n_outputs = i[1]; c->max_neurons = i[2]; c->rms_window = i[3];
    c->prune_window = i[4]; c->measurement_noise_window = i[5]; c->process_noise_window = i[6];
    c->winner_only = i[7]; c->adaptive = i[8]; c->lms = i[9]; c->pruning = i[10];
    c->schedule = i[11]; c->vb = i[12]; c->gated = i[13]; c->gate_patience = i[14];
    c->linear_tail = i[15]; c->relative_thresholds = i[16]; c->scale_window = i[17];
    c->joint_output_weights = i[18]; c->tail_per_output = i[19]; c->tail_degree = i[20];
    c->error_threshold = f[0]; c->rms_threshold = f[1]; c->distance_threshold = f[2];
    c->distance_max = f[3]; c->distance_min = f[4]; c->distance_decay = f[5];
    c->prune_threshold = f[6]; c->overlap = f[7]; c->p0 = f[8]; c->measurement_noise0 = f[9];
    c->process_noise0 = f[10]; c->measurement_noise_floor = f[11];
    c->process_noise_floor = f[12]; c->width_floor = f[13]; c->learning_rate = f[14];
    c->noise_forgetting = f[15]; c->drift_gain = f[16]; c->drift_smoothing = f[17];
    c->gate_threshold = f[18]; c->process_noise_ratio = f[19];
    c->input_scale = NULL;
    return 0;
}

/* memory(ints, floats) -> bytes of scratch and state emran_net_init needs (0: refused);
 * scratch_memory(ints, floats) -> bytes of scratch alone (emran_net_scratch_memory), what
 * bind() needs as `mem`. */
/* The bytes `size` returns for the settings (ints, floats); `usage` names the call. */
static PyObject *bytes_for(PyObject *const *args, Py_ssize_t nargs, const char *usage,
                           size_t (*size)(const emran_net_config *))
{
    emran_net_config c;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, usage);
        return NULL;
    }
    if (config_from(&c, args[0], args[1]))
        return NULL;
    return PyLong_FromSize_t(size(&c));
}

static PyObject *memory(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    return bytes_for(args, nargs, "memory(ints, floats)", emran_net_memory);
}

static PyObject *scratch_memory(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    return bytes_for(args, nargs, "scratch_memory(ints, floats)", emran_net_scratch_memory);
}

/* bind(handle, ints, floats, scale, mem, fs, segments, counts, where) -> None.
 * segments (12 int64): the fs offsets of linear, weights, centers, widths, P0, Pb, Pf, err_ring,
 * r_ring, q_ring, vb, stats (-1: none); each segment's extent follows from the settings and is
 * checked against fs. */
static PyObject *bind(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    emran_net_config c;
    const char *field = NULL;
    if (nargs != 9) {
        PyErr_SetString(PyExc_TypeError,
                        "bind(handle, ints, floats, scale, mem, fs, segments, counts, where)");
        return NULL;
    }
    handle *h = get_handle(args[0]);
    if (!h || config_from(&c, args[1], args[2]))
        return NULL;
    int64_t n = c.n_outputs, m = c.n_inputs, C = c.max_neurons, b = n + m + 1;
    int64_t nl = c.linear_tail ? n * (1 + m) : n, bu = c.joint_output_weights ? m + 1 : b;
    int64_t NO = nl + (c.joint_output_weights ? C * n : 0), NU = nl + C * b;
    const double *scale = array(args[3], NPY_FLOAT64, m, 0, "scale");
    if (!scale)
        return NULL;
    c.input_scale = scale;
    size_t need = emran_net_scratch_memory(&c);
    if (need == 0) {
        PyErr_SetString(PyExc_ValueError, "the C library refuses the settings");
        return NULL;
    }
    void *mem = array(args[4], NPY_FLOAT64, (npy_intp)(need / 8 + 1), 1, "mem");
    double *fs = mem ? array(args[5], NPY_FLOAT64, 1, 1, "fs") : NULL;
    const int64_t *seg = fs ? array(args[6], NPY_INT64, N_SEGMENTS, 0, "segments") : NULL;
    int64_t *counts = seg ? array(args[7], NPY_INT64, C, 1, "counts") : NULL;
    const int64_t *where = counts ? array(args[8], NPY_INT64, N_SLOTS, 0, "where") : NULL;
    if (!where)
        return NULL;
    int code = emran_net_init_scratch(&h->net, &c, mem, need, &field);
    if (code != EMRAN_OK) {
        PyErr_Format(PyExc_ValueError, "emran_net_init_scratch: %s (%s)", emran_strerror(code),
                     field ? field : "memory");
        return NULL;
    }
    int64_t extent[N_SEGMENTS] = {nl, C * n, C * m, C, NO * NO, C * bu * bu, NU * NU,
                                  c.rms_window, c.measurement_noise_window * n,
                                  c.process_noise_window, 2 * n + 4,
                                  c.relative_thresholds ? 1 + 2 * m : 0};
    double **ptr[N_SEGMENTS] = {&h->net.linear, &h->net.weights, &h->net.centers,
                                &h->net.widths, &h->net.P0, &h->net.Pb, &h->net.Pf,
                                &h->net.err_ring, &h->net.r_ring, &h->net.q_ring, &h->net.vb,
                                &h->net.stats};
    /* the segments these settings use: P0 and Pb in winner mode, Pf in full mode, the
     * statistics with relative thresholds */
    int used[N_SEGMENTS] = {1, 1, 1, 1, c.winner_only != 0, c.winner_only != 0,
                            c.winner_only == 0, 1, 1, 1, 1, c.relative_thresholds != 0};
    npy_intp size = PyArray_SIZE((PyArrayObject *)args[5]);
    for (int i = 0; i < N_SEGMENTS; i++) {
        if (seg[i] < 0) {
            if (used[i]) { /* the C needs this segment for these settings */
                PyErr_Format(PyExc_ValueError, "segment %d is needed", i);
                return NULL;
            }
            continue;
        }
        if (seg[i] + extent[i] > size) {
            PyErr_Format(PyExc_ValueError, "segment %d runs past fs", i);
            return NULL;
        }
        *ptr[i] = fs + seg[i];
    }
    h->net.counts = counts;
    h->net.scale = (double *)scale; /* the buffers' input scales: read, never written */
    h->net.cfg.input_scale = h->net.scale;
    for (int i = 0; i < N_SLOTS; i++)
        h->where[i] = where[i];
    Py_RETURN_NONE;
}

/* The data of `o` if it is exactly the vector a step takes: an ndarray (not a subclass) of
 * shape (size,), float64, aligned and C-contiguous; NULL, with no exception, otherwise. */
static const double *exact_vector(PyObject *o, npy_intp size)
{
    if (!PyArray_CheckExact(o))
        return NULL;
    PyArrayObject *a = (PyArrayObject *)o;
    if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != size || PyArray_TYPE(a) != NPY_FLOAT64
        || !PyArray_IS_C_CONTIGUOUS(a) || !PyArray_ISALIGNED(a))
        return NULL;
    return PyArray_DATA(a);
}

/* learn_one(handle, ist, x, y) -> the fields of a LearnStep (y_hat and e fresh (n,) arrays,
 * grew, pruned, L, gated), from the result code's layout (grew + 2 gated + 4 pruned + 2^32 L);
 * the code itself (an int < 0) where the step refused the sample or failed, with the state
 * unchanged; None where x or y is not exactly an (m,) or (n,) vector of exact_vector, before
 * anything is learned (the caller converts them and calls again). EMRAN.learn_one's path:
 * the checks, the result's arrays and the code's decoding done here. */
static PyObject *learn_one(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    int64_t *ist;
    handle *h = begin(args, nargs, 4, "learn_one(handle, ist, x, y)", &ist);
    if (!h)
        return NULL;
    npy_intp n = h->net.cfg.n_outputs;
    const double *x = exact_vector(args[2], h->net.cfg.n_inputs);
    const double *y = x ? exact_vector(args[3], n) : NULL;
    if (!y)
        Py_RETURN_NONE;
    PyObject *y_hat = PyArray_SimpleNew(1, &n, NPY_FLOAT64);
    PyObject *e = y_hat ? PyArray_SimpleNew(1, &n, NPY_FLOAT64) : NULL;
    PyObject *fields = e ? PyTuple_New(6) : NULL;
    if (!fields) {
        Py_XDECREF(y_hat);
        Py_XDECREF(e);
        return NULL;
    }
    int64_t code = step(h, ist, x, y, PyArray_DATA((PyArrayObject *)y_hat),
                        PyArray_DATA((PyArrayObject *)e));
    if (code < 0) {
        Py_DECREF(fields);
        Py_DECREF(y_hat);
        Py_DECREF(e);
        return PyLong_FromLongLong(code);
    }
    PyObject *pruned = PyLong_FromLongLong((code >> 2) & 0x3FFFFFFF);
    PyObject *L = pruned ? PyLong_FromLongLong(code >> 32) : NULL;
    if (!L) {
        Py_XDECREF(pruned);
        Py_DECREF(fields);
        Py_DECREF(y_hat);
        Py_DECREF(e);
        return NULL;
    }
    PyTuple_SET_ITEM(fields, 0, y_hat);
    PyTuple_SET_ITEM(fields, 1, e);
    PyTuple_SET_ITEM(fields, 2, PyBool_FromLong(code & 1));
    PyTuple_SET_ITEM(fields, 3, pruned);
    PyTuple_SET_ITEM(fields, 4, L);
    PyTuple_SET_ITEM(fields, 5, PyBool_FromLong(code & 2));
    return fields;
}

/* learn_many(handle, ist, X, Y, start, out, codes, can_grow) -> the next row to learn.
 * Rows start.. of X (N, m), Y (N, n); out (N, 2, n), codes (N). Stops after a row that fills
 * the buffers when can_grow, or at a failed row (returned), as the kernels' learn_many. */
static PyObject *learn_many(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    int64_t *ist;
    npy_intp rows;
    handle *h = begin(args, nargs, 8, "learn_many(handle, ist, X, Y, start, out, codes, "
                      "can_grow)", &ist);
    if (!h)
        return NULL;
    int64_t m = h->net.cfg.n_inputs, n = h->net.cfg.n_outputs;
    const double *X = rows_of(args[2], m, &rows, "X");
    const double *Y = X ? array(args[3], NPY_FLOAT64, rows * n, 0, "Y") : NULL;
    long long start = Y ? PyLong_AsLongLong(args[4]) : -1;
    if (start == -1 && PyErr_Occurred())
        return NULL;
    double *out = array(args[5], NPY_FLOAT64, rows * 2 * n, 1, "out");
    int64_t *codes = out ? array(args[6], NPY_INT64, rows, 1, "codes") : NULL;
    int can_grow = codes ? PyObject_IsTrue(args[7]) : -1;
    if (can_grow < 0)
        return NULL;
    if (start < 0 || start > rows) {
        PyErr_SetString(PyExc_ValueError, "start must be a row of X");
        return NULL;
    }
    for (int64_t k = start; k < rows; k++) {
        codes[k] = step(h, ist, X + k * m, Y + k * n, out + 2 * k * n, out + (2 * k + 1) * n);
        if (codes[k] < 0)
            return PyLong_FromLongLong(k);
        if (can_grow && ist[h->where[0]] == ist[h->where[7]])
            return PyLong_FromLongLong(k + 1);
    }
    return PyLong_FromLongLong(rows);
}

/* predict(handle, ist, X, out) -> True, or False at a row that is not finite; X (N, m)
 * (or one pattern (m,)), out (N, n). */
static PyObject *predict(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    int64_t *ist;
    npy_intp rows;
    handle *h = begin(args, nargs, 4, "predict(handle, ist, X, out)", &ist);
    if (!h)
        return NULL;
    int64_t m = h->net.cfg.n_inputs, n = h->net.cfg.n_outputs;
    const double *X = rows_of(args[2], m, &rows, "X");
    double *out = X ? array(args[3], NPY_FLOAT64, rows * n, 1, "out") : NULL;
    if (!out)
        return NULL;
    h->net.n_neurons = ist[h->where[0]];
    for (npy_intp k = 0; k < rows; k++)
        if (emran_net_predict(&h->net, X + k * m, out + k * n) != EMRAN_OK)
            Py_RETURN_FALSE;
    Py_RETURN_TRUE;
}

/* A C double from a Python number, or -1 with an exception naming `name`. */
static int number(PyObject *o, double *v, const char *name)
{
    *v = PyFloat_AsDouble(o);
    if (*v == -1.0 && PyErr_Occurred()) {
        PyErr_Format(PyExc_TypeError, "%s must be a number", name);
        return -1;
    }
    return 0;
}

/* The first argument of a law call, with the argument count checked (`usage` the message): a
 * float64 vector whose size is the joint count *n; NULL with an exception if either is wrong. */
static const double *joints(PyObject *const *args, Py_ssize_t nargs, Py_ssize_t want,
                            const char *usage, const char *name, npy_intp *n)
{
    if (nargs != want) {
        PyErr_SetString(PyExc_TypeError, usage);
        return NULL;
    }
    const double *v = array(args[0], NPY_FLOAT64, 1, 0, name);
    if (v)
        *n = PyArray_SIZE((PyArrayObject *)args[0]);
    return v;
}

/* law_surface(q, qd, q_ref, f, g, history, g_prev, started, lambda, alpha, dt, g_norm, out,
 * scratch) -> (code, ||sigma~||): emran_law_surface for n = q.size joints (emran.h); q_ref
 * (3, n), history (5, n), out (12, n), scratch EMRAN_LAW_SCRATCH(n). */
static PyObject *law_surface(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    npy_intp n = 0;
    const double *q = joints(args, nargs, 14, "law_surface(q, qd, q_ref, f, g, history, g_prev, "
                             "started, lambda, alpha, dt, g_norm, out, scratch)", "q", &n);
    if (!q)
        return NULL;
    const double *qd = array(args[1], NPY_FLOAT64, n, 0, "qd");
    const double *q_ref = qd ? array(args[2], NPY_FLOAT64, 3 * n, 0, "q_ref") : NULL;
    const double *f = q_ref ? array(args[3], NPY_FLOAT64, n, 0, "f") : NULL;
    const double *g = f ? array(args[4], NPY_FLOAT64, n * n, 0, "g") : NULL;
    const double *history = g ? array(args[5], NPY_FLOAT64, EMRAN_HIST_ROWS * n, 0, "history")
                              : NULL;
    const double *g_prev = history ? array(args[6], NPY_FLOAT64, n * n, 0, "g_prev") : NULL;
    int started = g_prev ? PyObject_IsTrue(args[7]) : -1;
    const double *lambda = started >= 0 ? array(args[8], NPY_FLOAT64, n * n, 0, "lambda")
                                        : NULL;
    double alpha, dt, g_norm, norm;
    if (!lambda || number(args[9], &alpha, "alpha") || number(args[10], &dt, "dt")
        || number(args[11], &g_norm, "g_norm"))
        return NULL;
    double *out = array(args[12], NPY_FLOAT64, EMRAN_LAW_ROWS * n, 1, "out");
    double *scratch = out ? array(args[13], NPY_FLOAT64, EMRAN_LAW_SCRATCH(n), 1, "scratch")
                          : NULL;
    if (!scratch)
        return NULL;
    int code = emran_law_surface(n, q, qd, q_ref, f, g, history, g_prev, started, lambda, alpha,
                                 dt, g_norm, out, &norm, scratch);
    return Py_BuildValue("(id)", code, norm);
}

/* law_switching(qd, f, g, n_hat, inside, norm, rho_s, theta, outside_paper, dt, limit, out,
 * history, g_prev, scratch) -> (code, saturated): emran_law_switching for n = qd.size joints. */
static PyObject *law_switching(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    npy_intp n = 0;
    const double *qd = joints(args, nargs, 15, "law_switching(qd, f, g, n_hat, inside, norm, "
                              "rho_s, theta, outside_paper, dt, limit, out, history, g_prev, "
                              "scratch)", "qd", &n);
    if (!qd)
        return NULL;
    const double *f = array(args[1], NPY_FLOAT64, n, 0, "f");
    const double *g = f ? array(args[2], NPY_FLOAT64, n * n, 0, "g") : NULL;
    const double *n_hat = g ? array(args[3], NPY_FLOAT64, n, 0, "n_hat") : NULL;
    int inside = n_hat ? PyObject_IsTrue(args[4]) : -1;
    double norm, rho_s, dt;
    if (inside < 0 || number(args[5], &norm, "norm") || number(args[6], &rho_s, "rho_s"))
        return NULL;
    const double *theta = array(args[7], NPY_FLOAT64, n, 0, "theta");
    int outside_paper = theta ? PyObject_IsTrue(args[8]) : -1;
    if (outside_paper < 0 || number(args[9], &dt, "dt"))
        return NULL;
    const double *limit = array(args[10], NPY_FLOAT64, n, 0, "limit");
    double *out = limit ? array(args[11], NPY_FLOAT64, EMRAN_LAW_ROWS * n, 1, "out") : NULL;
    double *history = out ? array(args[12], NPY_FLOAT64, EMRAN_HIST_ROWS * n, 1, "history")
                          : NULL;
    double *g_prev = history ? array(args[13], NPY_FLOAT64, n * n, 1, "g_prev") : NULL;
    double *scratch = g_prev ? array(args[14], NPY_FLOAT64, EMRAN_LAW_SCRATCH(n), 1, "scratch")
                             : NULL;
    if (!scratch)
        return NULL;
    int64_t saturated = 0;
    int code = emran_law_switching(n, qd, f, g, n_hat, inside, norm, rho_s, theta, outside_paper,
                                   dt, limit, out, history, g_prev, &saturated, scratch);
    return Py_BuildValue("(iO)", code, saturated ? Py_True : Py_False);
}

/* smc_init(smc, n, dt, lambda, alpha, theta, rho_s, g_norm, limit, outside, estimator, guarded,
 * net) -> None: emran_smc_init on the buffer `smc` (SMC_FLOATS float64), for n joints; `net` a
 * learner's handle (bound by bind()) or None; ValueError naming the setting it refuses. */
static PyObject *smc_init(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    emran_smc_settings set = {0};
    const char *field = NULL;
    if (nargs != 13) {
        PyErr_SetString(PyExc_TypeError, "smc_init(smc, n, dt, lambda, alpha, theta, rho_s, "
                        "g_norm, limit, outside, estimator, guarded, net)");
        return NULL;
    }
    emran_smc *c = array(args[0], NPY_FLOAT64, (sizeof(emran_smc) + 7) / 8, 1, "smc");
    long long n = c ? PyLong_AsLongLong(args[1]) : -1;
    if (!c || (n == -1 && PyErr_Occurred()))
        return NULL;
    if (n < 1 || n > EMRAN_MAX_JOINTS) {
        PyErr_Format(PyExc_ValueError, "n must be 1 to %d joints", EMRAN_MAX_JOINTS);
        return NULL;
    }
    set.n_joints = n;
    const double *lambda = NULL, *theta = NULL, *limit = NULL;
    if (number(args[2], &set.dt, "dt") || !(lambda = array(args[3], NPY_FLOAT64, n * n, 0,
                                                            "lambda"))
        || number(args[4], &set.alpha, "alpha")
        || !(theta = array(args[5], NPY_FLOAT64, n, 0, "theta"))
        || number(args[6], &set.rho_s, "rho_s") || number(args[7], &set.g_norm, "g_norm")
        || !(limit = array(args[8], NPY_FLOAT64, n, 0, "limit")))
        return NULL;
    long long outside = PyLong_AsLongLong(args[9]), est = PyLong_AsLongLong(args[10]);
    int guarded = PyObject_IsTrue(args[11]);
    if (PyErr_Occurred() || guarded < 0)
        return NULL;
    for (long long i = 0; i < n * n; i++)
        set.lambda[i] = lambda[i];
    for (long long i = 0; i < n; i++) {
        set.theta[i] = theta[i];
        set.voltage_limit[i] = limit[i];
    }
    set.outside = outside;
    set.estimator = est;
    set.guarded = guarded;
    handle *h = args[12] == Py_None ? NULL : get_handle(args[12]);
    if (args[12] != Py_None && !h)
        return NULL;
    int code = emran_smc_init(c, &set, h ? &h->net : NULL, &field);
    if (code != EMRAN_OK) {
        PyErr_Format(PyExc_ValueError, "emran_smc_init: %s (%s)", emran_strerror(code),
                     field ? field : "settings");
        return NULL;
    }
    Py_RETURN_NONE;
}

/* smc_guard(smc, guard, into_smc) -> None: the guard's record (n + 3 values, the layout of
 * GuardedEstimator.state) copied into the controller (into_smc true) or out of it. */
static PyObject *smc_guard(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "smc_guard(smc, guard, into_smc)");
        return NULL;
    }
    emran_smc *c = array(args[0], NPY_FLOAT64, (sizeof(emran_smc) + 7) / 8, 1, "smc");
    if (c && (c->set.n_joints < 1 || c->set.n_joints > EMRAN_MAX_JOINTS)) {
        PyErr_SetString(PyExc_ValueError, "smc is not a controller set up by smc_init");
        return NULL;
    }
    int into = c ? PyObject_IsTrue(args[2]) : -1;
    double *guard = into >= 0 ? array(args[1], NPY_FLOAT64, c->set.n_joints + 3, !into, "guard")
                              : NULL;
    if (!guard)
        return NULL;
    for (int64_t i = 0; i < c->set.n_joints + 3; i++) {
        if (into)
            c->guard[i] = guard[i];
        else
            guard[i] = c->guard[i];
    }
    Py_RETURN_NONE;
}

/* One emran_smc_step for a compiled caller (emran.control.deployed), the learner's counters
 * copied in from its int buffer and back (net NULL: no learner). diag receives u (n), n(k-1)
 * (n), n_hat(k) (n), ||sigma~(k)||, inside. Returns the step's error code (< 0, nothing
 * changed) or its fault bits (EMRAN_FAULT_*, >= 0). */
static int64_t smc_step_raw(void *sp, void *hp, int64_t *ist, const double *q, const double *qd,
                            const double *q_ref, const double *f, const double *g, double *diag)
{
    emran_smc *c = sp;
    handle *h = hp;
    int64_t n = c->set.n_joints;
    double u[EMRAN_MAX_JOINTS];
    if (h)
        counters_in(&h->net, ist, h->where);
    int code = emran_smc_step(c, q, qd, q_ref, f, g, u);
    if (h)
        counters_out(&h->net, ist, h->where);
    if (code != EMRAN_OK)
        return code;
    for (int64_t i = 0; i < n; i++) {
        diag[i] = c->u[i];
        diag[n + i] = c->n_meas[i];
        diag[2 * n + i] = c->n_hat[i];
    }
    diag[3 * n] = c->sigma_tilde_norm;
    diag[3 * n + 1] = (double)c->inside;
    return c->fault;
}

/* The entry points for compiled callers (emran.network.kernels: numba calls them through
 * ctypes, inside its own loop): no Python objects, the handle and buffers as bind() left
 * them, every size the caller's promise (the learner's m, n). */
static int64_t learn_raw(void *hp, int64_t *ist, const double *x, const double *y, double *out)
{
    return step(hp, ist, x, y, out, out + ((handle *)hp)->net.cfg.n_outputs);
}

static int64_t predict_raw(void *hp, const int64_t *ist, const double *x, double *out)
{
    handle *h = hp;
    h->net.n_neurons = ist[h->where[0]];
    return emran_net_predict(&h->net, x, out) == EMRAN_OK;
}

static PyMethodDef methods[] = {
    {"memory", (PyCFunction)(void (*)(void))memory, METH_FASTCALL, "memory(ints, floats)"},
    {"scratch_memory", (PyCFunction)(void (*)(void))scratch_memory, METH_FASTCALL,
     "scratch_memory(ints, floats)"},
    {"bind", (PyCFunction)(void (*)(void))bind, METH_FASTCALL,
     "bind(handle, ints, floats, scale, mem, fs, segments, counts, where)"},
    {"learn_one", (PyCFunction)(void (*)(void))learn_one, METH_FASTCALL,
     "learn_one(handle, ist, x, y)"},
    {"learn_many", (PyCFunction)(void (*)(void))learn_many, METH_FASTCALL,
     "learn_many(handle, ist, X, Y, start, out, codes, can_grow)"},
    {"predict", (PyCFunction)(void (*)(void))predict, METH_FASTCALL,
     "predict(handle, ist, X, out)"},
    {"smc_init", (PyCFunction)(void (*)(void))smc_init, METH_FASTCALL,
     "smc_init(smc, n, dt, lambda, alpha, theta, rho_s, g_norm, limit, outside, estimator, "
     "guarded, net)"},
    {"smc_guard", (PyCFunction)(void (*)(void))smc_guard, METH_FASTCALL,
     "smc_guard(smc, guard, into_smc)"},
    {"law_surface", (PyCFunction)(void (*)(void))law_surface, METH_FASTCALL,
     "law_surface(q, qd, q_ref, f, g, history, g_prev, started, lambda, alpha, dt, g_norm, out, "
     "scratch)"},
    {"law_switching", (PyCFunction)(void (*)(void))law_switching, METH_FASTCALL,
     "law_switching(qd, f, g, n_hat, inside, norm, rho_s, theta, outside_paper, dt, limit, out, "
     "history, g_prev, scratch)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "emran._clib",
                                    "The C library of emran/export/c: the learner's step on "
                                    "EMRAN's buffers and the sliding mode law.", -1, methods};

PyMODINIT_FUNC PyInit__clib(void)
{
    import_array();
    PyObject *mod = PyModule_Create(&module);
    if (mod && (PyModule_AddIntConstant(mod, "HANDLE_FLOATS", (sizeof(handle) + 7) / 8) < 0
                || PyModule_AddObject(mod, "LEARN_ADDRESS",
                                      PyLong_FromVoidPtr((void *)learn_raw)) < 0
                || PyModule_AddObject(mod, "PREDICT_ADDRESS",
                                      PyLong_FromVoidPtr((void *)predict_raw)) < 0
                || PyModule_AddObject(mod, "SMC_STEP_ADDRESS",
                                      PyLong_FromVoidPtr((void *)smc_step_raw)) < 0
                || PyModule_AddIntConstant(mod, "SMC_FLOATS", (sizeof(emran_smc) + 7) / 8) < 0
                || PyModule_AddIntConstant(mod, "LAW_ROWS", EMRAN_LAW_ROWS) < 0
                || PyModule_AddIntConstant(mod, "HIST_ROWS", EMRAN_HIST_ROWS) < 0)) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
