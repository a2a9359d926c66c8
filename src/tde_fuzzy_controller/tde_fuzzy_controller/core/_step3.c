/*
 * _step3: TdeController's control step for up to three joints (signals.SCALAR_JOINTS) in C.
 *
 * Step3.step is TdeController._step_values with MeasuredSignals.update_values and
 * BreakawayPull.apply_values in it. It reads the inputs and the state from the numpy
 * buffers and writes every array and attribute the Python code writes, in place, so the
 * Python paths (the float one, the numpy one for dt <= 0) can take over at any step.
 *
 * The results must equal the Python code's to the bit (tde_experiments'
 * test_bit_identical.py holds whole runs recorded with the numpy-only code), so:
 * - every expression is written as Python evaluates it, left to right, no reassociation;
 * - the build uses -ffp-contract=off (no fused multiply-add) and no -ffast-math (setup.py);
 * - exp() is libm's, the one math.exp calls; min, max and the comparisons take NaN as
 *   Python's builtins do (max(u, lo) is lo only if lo > u).
 * What the Python code computes with numpy is called back, not rewritten: the compensator
 * c(s) (TDE-TSM's np.power is numpy's SIMD code, not libm's pow) and the pull's rare lift
 * (np.maximum's signed zeros). The cross-fade after a setup change is not here: the caller
 * takes the Python step while one runs. laws.py, signals.py and rest.py hold the reference
 * code and its documentation.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>

#define MAXJ 3       /* signals.SCALAR_JOINTS */
#define NARRAYS 11   /* the arrays Step3 writes */

static PyObject *str_dt1, *str_fresh, *str_clear, *str_reset, *str_lift_values;

typedef struct {
    PyObject_HEAD
    int n;
    PyObject *signals, *pull;   /* MeasuredSignals, BreakawayPull: attributes, methods */
    PyObject *s, *c, *effort;   /* the compensator's arguments; the step's result */
    PyObject *arrays[NARRAYS];  /* the owners of the buffers below */
    double *state;     /* signals._state rows: q(t-L), q(t-2L), e(0), de(0), integral, e(t-L) */
    double *outputs;   /* signals._outputs rows: e, de, dq, ddq_prev, s */
    double *parts;     /* tde, injection, compensator, effort_unsaturated, effort */
    double *memory;    /* tau(t-L), excess */
    double *still, *added;
    npy_bool *was, *saturated, *pulled, *spent, *active;
    /* The LawSetup last stepped with, read once (NULL: none yet). */
    PyObject *setup, *evaluate, *pull_rate, *pull_cap;
    double kp[MAXJ], kd[MAXJ], m_bar[MAXJ], m_bar_k[MAXJ], lo[MAXJ], hi[MAXJ], deadband[MAXJ];
    double fade_time, stuck_time;
    int anti_windup, quiet, pull_on;
} Step3;

/* ------------------------------------------------------------------------------------ */
/* Reading Python values. */

static int
get_double(PyObject *obj, const char *name, double *out)
{
    PyObject *x = PyObject_GetAttrString(obj, name);
    if (x == NULL)
        return -1;
    *out = PyFloat_AsDouble(x);
    Py_DECREF(x);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* The truth of obj.name (an interned name: on every step). */
static int
get_truth(PyObject *obj, PyObject *name, int *out)
{
    PyObject *x = PyObject_GetAttr(obj, name);
    if (x == NULL)
        return -1;
    *out = PyObject_IsTrue(x);
    Py_DECREF(x);
    return *out < 0 ? -1 : 0;
}

static int
get_flag(PyObject *obj, const char *name, int *out)
{
    PyObject *x = PyUnicode_FromString(name);
    if (x == NULL)
        return -1;
    int err = get_truth(obj, x, out);
    Py_DECREF(x);
    return err;
}

/* Exactly n numbers from a sequence (a list of floats, as the Python code's). */
static int
unpack(PyObject *seq, int n, const char *name, double *out)
{
    PyObject *fast = PySequence_Fast(seq, "expected a sequence");
    if (fast == NULL)
        return -1;
    int ok = PySequence_Fast_GET_SIZE(fast) == n;
    if (!ok)
        PyErr_Format(PyExc_ValueError, "%s: expected %d values", name, n);
    for (int i = 0; ok && i < n; i++) {
        out[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
        ok = !(out[i] == -1.0 && PyErr_Occurred());
    }
    Py_DECREF(fast);
    return ok ? 0 : -1;
}

/* Copy x into out if it is a 1-D float64 array of n values (any stride); else return 0. */
static int
read_input(PyObject *x, int n, double *out)
{
    if (!PyArray_Check(x))
        return 0;
    PyArrayObject *a = (PyArrayObject *)x;
    if (PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n ||
        !PyArray_ISALIGNED(a) || !PyArray_ISNOTSWAPPED(a))
        return 0;
    const char *p = PyArray_BYTES(a);
    const npy_intp stride = PyArray_STRIDE(a, 0);
    for (int i = 0; i < n; i++)
        out[i] = *(const double *)(p + i * stride);
    return 1;
}

/* ------------------------------------------------------------------------------------ */
/* The step. */

/* MeasuredSignals.update_values; rest[i]: the joint's reference is at rest (all 0 without
 * the quiet hold), excess: NULL without anti-windup. */
static int
signals_step(Step3 *self, const double *q, PyObject *dt_obj, double dt, const double *q_d,
             const double *dq_d, const int *rest, const double *excess, double *e, double *de,
             double *dq, double *ddq, double *s)
{
    const int n = self->n;
    double dt1;
    int fresh;
    PyObject *x = PyObject_GetAttr(self->signals, str_dt1);
    if (x == NULL)
        return -1;
    dt1 = PyFloat_AsDouble(x);
    Py_DECREF(x);
    if ((dt1 == -1.0 && PyErr_Occurred()) || get_truth(self->signals, str_fresh, &fresh) < 0)
        return -1;
    if (!(dt1 > 0.0))
        dt1 = dt;
    double *st = self->state;
    double q1[MAXJ], q2[MAXJ], e0[MAXJ], de0[MAXJ], e_int[MAXJ], e1[MAXJ], es[MAXJ];
    for (int i = 0; i < n; i++) {
        q1[i] = st[i];
        q2[i] = st[n + i];
        e0[i] = st[2 * n + i];
        de0[i] = st[3 * n + i];
        e_int[i] = st[4 * n + i];
        e1[i] = st[5 * n + i];
    }
    const double acc = 2.0 / (dt + dt1);
    int shaped = 0;
    for (int i = 0; i < n; i++) {
        double v = (q[i] - q1[i]) / dt;
        dq[i] = v;
        ddq[i] = (v - (q1[i] - q2[i]) / dt1) * acc;
        e[i] = q_d[i] - q[i];
        de[i] = dq_d[i] - v;
        es[i] = e[i];
        shaped |= rest[i] || self->was[i];
    }
    if (shaped) {   /* the quiet hold: fade, dead zone, re-anchoring */
        double fade = 0.0;   /* what the memory keeps of the last sample */
        if (!fresh && self->fade_time > 0.0)
            fade = exp(-dt / self->fade_time);
        for (int i = 0; i < n; i++) {
            if (!fresh && rest[i] && self->was[i]) {
                e_int[i] *= fade;
                e0[i] *= fade;
                de0[i] *= fade;
            }
            double hidden = e[i] * (fabs(e[i]) <= self->deadband[i] ? 1.0 : 0.0);
            if (rest[i]) {
                es[i] -= hidden;
                if (!self->was[i])
                    e0[i] -= hidden;
            } else if (self->was[i]) {
                e0[i] += hidden;
            }
        }
    }
    if (fresh) {
        for (int i = 0; i < n; i++) {
            e0[i] = es[i];
            de0[i] = de[i];
        }
    } else {
        const double half = 0.5 * dt;
        for (int i = 0; i < n; i++) {
            if (excess == NULL || excess[i] * e[i] <= 0.0)
                e_int[i] += (es[i] + e1[i]) * half;
        }
    }
    double *out = self->outputs;
    for (int i = 0; i < n; i++) {
        s[i] = de[i] - de0[i] + self->kd[i] * (es[i] - e0[i]) + self->kp[i] * e_int[i];
        out[i] = e[i];
        out[n + i] = de[i];
        out[2 * n + i] = dq[i];
        out[3 * n + i] = ddq[i];
        out[4 * n + i] = s[i];
        st[i] = q[i];
        st[n + i] = q1[i];
        st[2 * n + i] = e0[i];
        st[3 * n + i] = de0[i];
        st[4 * n + i] = e_int[i];
        st[5 * n + i] = es[i];
        self->was[i] = (npy_bool)rest[i];
    }
    if (PyObject_SetAttr(self->signals, str_dt1, dt_obj) < 0)
        return -1;
    return fresh ? PyObject_SetAttr(self->signals, str_fresh, Py_False) : 0;
}

/* BreakawayPull.lift_values(compensator, e, dt, rate, cap): the numpy lift, on lists. */
static int
lift(Step3 *self, double *comp, const double *e, PyObject *dt_obj)
{
    const int n = self->n;
    PyObject *c_list = PyList_New(n), *e_list = PyList_New(n), *res = NULL;
    int err = -1;
    if (c_list == NULL || e_list == NULL)
        goto done;
    for (int i = 0; i < n; i++) {
        PyObject *ci = PyFloat_FromDouble(comp[i]), *ei = PyFloat_FromDouble(e[i]);
        if (ci == NULL || ei == NULL) {
            Py_XDECREF(ci);
            Py_XDECREF(ei);
            goto done;
        }
        PyList_SET_ITEM(c_list, i, ci);
        PyList_SET_ITEM(e_list, i, ei);
    }
    PyObject *args[] = {self->pull, c_list, e_list, dt_obj, self->pull_rate, self->pull_cap};
    res = PyObject_VectorcallMethod(str_lift_values, args,
                                    6 | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
    if (res != NULL)
        err = unpack(res, n, "lift_values", comp);
done:
    Py_XDECREF(c_list);
    Py_XDECREF(e_list);
    Py_XDECREF(res);
    return err;
}

/* BreakawayPull.apply_values: raises comp in place where the pull acts. */
static int
pull_step(Step3 *self, double *comp, const int *rest, const double *e, const double *dq,
          PyObject *dt_obj, double dt)
{
    const int n = self->n;
    int any_rest = 0, clear;
    for (int i = 0; i < n; i++)
        any_rest |= rest[i];
    if (get_truth(self->pull, str_clear, &clear) < 0)
        return -1;
    if (!any_rest) {   /* every joint idle: its rest is forgotten (as reset does) */
        if (clear)
            return 0;
        PyObject *r = PyObject_CallMethodNoArgs(self->pull, str_reset);
        Py_XDECREF(r);
        return r == NULL ? -1 : 0;
    }
    if (clear && PyObject_SetAttr(self->pull, str_clear, Py_False) < 0)
        return -1;
    int changed = 0, any_active = 0;   /* changed: added or a flag (else not written) */
    int pulled[MAXJ], spent[MAXJ], active[MAXJ];
    double added[MAXJ];
    for (int i = 0; i < n; i++) {
        int moved = dq[i] != 0.0;
        pulled[i] = self->pulled[i];
        spent[i] = self->spent[i];
        added[i] = self->added[i];
        active[i] = 0;
        if (!rest[i]) {
            changed = changed || pulled[i] || spent[i] || added[i] != 0.0;
            self->still[i] = added[i] = 0.0;
            pulled[i] = spent[i] = 0;
            continue;
        }
        self->still[i] = moved ? 0.0 : self->still[i] + dt;
        if (pulled[i] && moved && !spent[i])
            spent[i] = changed = 1;
        active[i] = fabs(e[i]) > self->deadband[i] && !spent[i] &&
            self->still[i] >= self->stuck_time;
        any_active |= active[i];
    }
    for (int i = 0; changed && i < n; i++) {
        self->added[i] = added[i];
        self->pulled[i] = (npy_bool)pulled[i];
        self->spent[i] = (npy_bool)spent[i];
    }
    if (!any_active)
        return 0;
    for (int i = 0; i < n; i++)
        self->active[i] = (npy_bool)active[i];
    return lift(self, comp, e, dt_obj);
}

/* Read a LawSetup's values (on the first step with it). */
static int
bind_setup(Step3 *self, PyObject *setup)
{
    static const char *names[] = {"kp", "kd", "m_bar", "m_bar_k", "neg_limits", "limits",
                                  "deadband"};
    double *rows[] = {self->kp, self->kd, self->m_bar, self->m_bar_k, self->lo, self->hi,
                      self->deadband};
    PyObject *values = NULL, *fast = NULL, *rest = NULL, *comp = NULL;
    int err = -1;
    Py_CLEAR(self->setup);   /* until every value is read */
    Py_CLEAR(self->evaluate);
    Py_CLEAR(self->pull_rate);
    Py_CLEAR(self->pull_cap);
    values = PyObject_GetAttrString(setup, "values");
    if (values == NULL || (fast = PySequence_Fast(values, "values: expected a tuple")) == NULL)
        goto done;
    if (PySequence_Fast_GET_SIZE(fast) != 7) {
        PyErr_SetString(PyExc_ValueError, "values: expected 7 rows");
        goto done;
    }
    for (int k = 0; k < 7; k++) {
        if (unpack(PySequence_Fast_GET_ITEM(fast, k), self->n, names[k], rows[k]) < 0)
            goto done;
    }
    if (get_flag(setup, "anti_windup", &self->anti_windup) < 0 ||
        get_flag(setup, "pull", &self->pull_on) < 0 ||
        (rest = PyObject_GetAttrString(setup, "rest")) == NULL ||
        get_flag(rest, "quiet", &self->quiet) < 0 ||
        get_double(rest, "fade_time", &self->fade_time) < 0 ||
        get_double(rest, "stuck_time", &self->stuck_time) < 0 ||
        (self->pull_rate = PyObject_GetAttrString(setup, "pull_rate")) == NULL ||
        (self->pull_cap = PyObject_GetAttrString(setup, "pull_cap")) == NULL ||
        (comp = PyObject_GetAttrString(setup, "compensator")) == NULL ||
        (self->evaluate = PyObject_GetAttrString(comp, "evaluate_list")) == NULL)
        goto done;
    Py_INCREF(setup);
    self->setup = setup;
    err = 0;
done:
    Py_XDECREF(values);
    Py_XDECREF(fast);
    Py_XDECREF(rest);
    Py_XDECREF(comp);
    return err;
}

/* step(setup, q, dt, q_d, dq_d, ddq_d): TdeController._step_values, dt > 0. */
static PyObject *
Step3_step(Step3 *self, PyObject *const *args, Py_ssize_t nargs)
{
    const int n = self->n;
    double q[MAXJ], q_d[MAXJ], dq_d[MAXJ], ddq_d[MAXJ];
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError, "step() takes 6 arguments (setup, q, dt, q_d, dq_d, "
                     "ddq_d), got %zd", nargs);
        return NULL;
    }
    if (!read_input(args[1], n, q) || !read_input(args[3], n, q_d) ||
        !read_input(args[4], n, dq_d) || !read_input(args[5], n, ddq_d))
        Py_RETURN_NONE;   /* not float64 arrays of n: the Python code converts them */
    const double dt = PyFloat_AsDouble(args[2]);
    if (dt == -1.0 && PyErr_Occurred())
        return NULL;
    if (!(dt > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "step: dt must be > 0 (the numpy step takes the rest)");
        return NULL;
    }
    if (args[0] != self->setup && bind_setup(self, args[0]) < 0)
        return NULL;
    /* Read before anything is written, as the Python code's tolist(). */
    double tau1[MAXJ], excess[MAXJ];
    int rest[MAXJ];
    for (int i = 0; i < n; i++) {
        tau1[i] = self->memory[i];
        excess[i] = self->memory[n + i];
        rest[i] = self->quiet && dq_d[i] == 0.0 && ddq_d[i] == 0.0;
    }
    double e[MAXJ], de[MAXJ], dq[MAXJ], ddq[MAXJ], s[MAXJ];
    if (signals_step(self, q, args[2], dt, q_d, dq_d, rest,
                     self->anti_windup ? excess : NULL, e, de, dq, ddq, s) < 0)
        return NULL;
    double tde[MAXJ], injection[MAXJ], comp[MAXJ];
    for (int i = 0; i < n; i++) {
        tde[i] = tau1[i] - self->m_bar[i] * ddq[i];
        injection[i] = self->m_bar[i] * (ddq_d[i] + self->kd[i] * de[i] + self->kp[i] * e[i]);
    }
    /* c(s) of the s just written, by the compensator's own evaluate_list. */
    PyObject *cargs[] = {self->s, self->c};
    PyObject *c = PyObject_Vectorcall(self->evaluate, cargs, 2, NULL);
    if (c == NULL)
        return NULL;
    int bad = unpack(c, n, "compensator", comp);
    Py_DECREF(c);
    if (bad < 0)
        return NULL;
    for (int i = 0; i < n; i++)
        comp[i] = self->m_bar_k[i] * comp[i];
    if (self->pull_on && pull_step(self, comp, rest, e, dq, args[2], dt) < 0)
        return NULL;
    double *p = self->parts;
    for (int i = 0; i < n; i++) {
        const double u = tde[i] + injection[i] + comp[i];
        const double m = self->lo[i] > u ? self->lo[i] : u;    /* max(u, lo) */
        const double f = self->hi[i] < m ? self->hi[i] : m;    /* min(m, hi) */
        p[i] = tde[i];
        p[n + i] = injection[i];
        p[2 * n + i] = comp[i];
        p[3 * n + i] = u;
        p[4 * n + i] = f;
        self->saturated[i] = u != f;
        self->memory[i] = f;   /* tau(t - L): the torque that really acted */
        self->memory[n + i] = u - f;
    }
    return Py_NewRef(self->effort);
}

/* ------------------------------------------------------------------------------------ */
/* The type. */

/* Keep obj.name, a C-contiguous writeable array of rows x n (type), in arrays[slot]. */
static int
bind_array(Step3 *self, int slot, PyObject *obj, const char *name, int type, int rows,
           void **data)
{
    PyObject *x = PyObject_GetAttrString(obj, name);
    if (x == NULL)
        return -1;
    PyArrayObject *a = (PyArrayObject *)x;
    if (!PyArray_Check(x) || PyArray_TYPE(a) != type || !PyArray_ISCARRAY(a) ||
        PyArray_SIZE(a) != (npy_intp)rows * self->n) {
        PyErr_Format(PyExc_TypeError, "%s: expected a writeable C-contiguous %s array of "
                     "%d x %d", name, type == NPY_BOOL ? "bool" : "float64", rows, self->n);
        Py_DECREF(x);
        return -1;
    }
    Py_XSETREF(self->arrays[slot], x);
    *data = PyArray_DATA(a);
    return 0;
}

static int
Step3_init(Step3 *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"controller", NULL};
    PyObject *ctl;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O:Step3", kwlist, &ctl))
        return -1;
    Py_XSETREF(self->signals, PyObject_GetAttrString(ctl, "_signals"));
    Py_XSETREF(self->pull, PyObject_GetAttrString(ctl, "_pull"));
    Py_XSETREF(self->s, PyObject_GetAttrString(ctl, "s"));
    Py_XSETREF(self->c, PyObject_GetAttrString(ctl, "_c"));
    Py_XSETREF(self->effort, PyObject_GetAttrString(ctl, "effort"));
    Py_CLEAR(self->setup);
    if (self->signals == NULL || self->pull == NULL || self->s == NULL || self->c == NULL ||
        self->effort == NULL)
        return -1;
    Py_ssize_t n = PyObject_Length(self->effort);
    if (n < 0)
        return -1;
    if (n < 1 || n > MAXJ) {
        PyErr_Format(PyExc_ValueError, "Step3: 1 to %d joints, got %zd", MAXJ, n);
        return -1;
    }
    self->n = (int)n;
    if (bind_array(self, 0, self->signals, "_state", NPY_DOUBLE, 6, (void **)&self->state) ||
        bind_array(self, 1, self->signals, "_outputs", NPY_DOUBLE, 5,
                   (void **)&self->outputs) ||
        bind_array(self, 2, self->signals, "_rest", NPY_BOOL, 1, (void **)&self->was) ||
        bind_array(self, 3, ctl, "_parts", NPY_DOUBLE, 5, (void **)&self->parts) ||
        bind_array(self, 4, ctl, "_memory", NPY_DOUBLE, 2, (void **)&self->memory) ||
        bind_array(self, 5, ctl, "saturated", NPY_BOOL, 1, (void **)&self->saturated) ||
        bind_array(self, 6, self->pull, "_still", NPY_DOUBLE, 1, (void **)&self->still) ||
        bind_array(self, 7, self->pull, "_added", NPY_DOUBLE, 1, (void **)&self->added) ||
        bind_array(self, 8, self->pull, "_pulled", NPY_BOOL, 1, (void **)&self->pulled) ||
        bind_array(self, 9, self->pull, "_spent", NPY_BOOL, 1, (void **)&self->spent) ||
        bind_array(self, 10, self->pull, "_active", NPY_BOOL, 1, (void **)&self->active))
        return -1;
    return 0;
}

static void
Step3_dealloc(Step3 *self)
{
    Py_CLEAR(self->signals);
    Py_CLEAR(self->pull);
    Py_CLEAR(self->s);
    Py_CLEAR(self->c);
    Py_CLEAR(self->effort);
    for (int k = 0; k < NARRAYS; k++)
        Py_CLEAR(self->arrays[k]);
    Py_CLEAR(self->setup);
    Py_CLEAR(self->evaluate);
    Py_CLEAR(self->pull_rate);
    Py_CLEAR(self->pull_cap);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyMethodDef Step3_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Step3_step, METH_FASTCALL,
     "step(setup, q, dt, q_d, dq_d, ddq_d) -> effort: TdeController._step_values (dt > 0; "
     "no cross-fade); None, nothing done, if an input is no 1-D float64 array of n."},
    {NULL, NULL, 0, NULL}
};

static PyTypeObject Step3_Type = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "tde_fuzzy_controller.core._step3.Step3",
    .tp_basicsize = sizeof(Step3),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Step3(controller): the control step of a TdeController of up to 3 joints, "
              "on its arrays.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Step3_init,
    .tp_dealloc = (destructor)Step3_dealloc,
    .tp_methods = Step3_methods,
};

static struct PyModuleDef step3_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "tde_fuzzy_controller.core._step3",
    .m_doc = "The control step of up to three joints in C, bit-identical to laws.py.",
    .m_size = -1,
};

PyMODINIT_FUNC
PyInit__step3(void)
{
    import_array();
    if ((str_dt1 = PyUnicode_InternFromString("_dt1")) == NULL ||
        (str_fresh = PyUnicode_InternFromString("_fresh")) == NULL ||
        (str_clear = PyUnicode_InternFromString("_clear")) == NULL ||
        (str_reset = PyUnicode_InternFromString("reset")) == NULL ||
        (str_lift_values = PyUnicode_InternFromString("lift_values")) == NULL ||
        PyType_Ready(&Step3_Type) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&step3_module);
    if (m == NULL)
        return NULL;
    if (PyModule_AddObjectRef(m, "Step3", (PyObject *)&Step3_Type) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
