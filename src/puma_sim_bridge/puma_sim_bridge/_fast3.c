/*
 * _fast3: the three-joint physics hot path of puma_sim_bridge in C.
 *
 * Solver3 is FrictionSolver._solve3 (with _project and _slide) and its warm start;
 * Rigid3.step is PumaModel._substep3: the float arithmetic around the same PyBullet calls,
 * which are made through the same Python callables with the same arguments.
 *
 * The results must equal the Python code's to the bit (the README's tables are reproduced
 * to the last digit), so:
 * - every expression is written as Python evaluates it, left to right, no reassociation;
 * - the build uses -ffp-contract=off (no fused multiply-add) and no -ffast-math (setup.py);
 * - exp() is libm's, the one CPython's math.exp calls;
 * - min/max follow Python's builtins (min(x, y) is y only if y < x) and a division by zero
 *   raises ZeroDivisionError as a Python float division does.
 * friction.py and model.py hold the reference implementation and its documentation; the
 * tests compare both paths for equality.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <structmember.h>
#include <math.h>

/* Python's float division: a zero divisor raises instead of giving inf or nan. */
#define DIV(out, num, den)                                                             \
    do {                                                                               \
        double den_ = (den);                                                           \
        if (den_ == 0.0) {                                                             \
            PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");        \
            return -1;                                                                 \
        }                                                                              \
        (out) = (num) / den_;                                                          \
    } while (0)

/* A Python number as a double: float (or a subclass, e.g. numpy.float64) or int, as the
 * Python code's arithmetic accepts them; anything else is a TypeError. */
static int
as_double(PyObject *x, const char *name, double *out)
{
    if (!PyFloat_Check(x) && !PyLong_Check(x)) {
        PyErr_Format(PyExc_TypeError, "%s: expected a number, got %.200s", name,
                     Py_TYPE(x)->tp_name);
        return -1;
    }
    *out = PyFloat_AsDouble(x);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

/* Unpack exactly n numbers from a sequence (ValueError on another length, as Python's
 * tuple unpacking raises). */
static int
unpack(PyObject *seq, Py_ssize_t n, const char *name, double *out)
{
    PyObject *fast = PySequence_Fast(seq, "expected a sequence");
    if (fast == NULL)
        return -1;
    Py_ssize_t size = PySequence_Fast_GET_SIZE(fast);
    if (size != n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd values, got %zd", name, n, size);
        Py_DECREF(fast);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (Py_ssize_t i = 0; i < n; i++) {
        if (as_double(items[i], name, &out[i]) < 0) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

/* A 3 x 3 nested sequence, row by row. */
static int
unpack33(PyObject *seq, const char *name, double m[9])
{
    PyObject *fast = PySequence_Fast(seq, "expected a 3 x 3 nested sequence");
    if (fast == NULL)
        return -1;
    int ok = PySequence_Fast_GET_SIZE(fast) == 3;
    if (!ok)
        PyErr_Format(PyExc_ValueError, "%s: expected 3 rows, got %zd", name,
                     PySequence_Fast_GET_SIZE(fast));
    for (int i = 0; ok && i < 3; i++)
        ok = unpack(PySequence_Fast_GET_ITEM(fast, i), 3, name, &m[3 * i]) == 0;
    Py_DECREF(fast);
    return ok ? 0 : -1;
}

/* ------------------------------------------------------------------------------------ */
/* Solver3: FrictionSolver's three-joint Gauss-Seidel. */

typedef struct {
    PyObject_HEAD
    double fc[3], fs[3], vs[3];
    int enabled;
    long max_sweeps;
    double tol;
    double f[3], l[3];          /* the warm start: the previous solve's torques */
    long last_sweeps;
    int last_converged;
} Solver3;

/* friction._slide: the Stribeck level Fk(u) at the root of u + c Fk(u) = a_abs. */
static double
slide_level(double a_abs, double c, double coulomb, double stiction, double vs)
{
    double hi = a_abs - c * coulomb;
    double dfs = stiction - coulomb;
    if (dfs <= 0.0)
        return coulomb;
    double inv_vs = 1.0 / vs;   /* vs > 0: checked by the constructor */
    double r = hi * inv_vs;
    if (r > 6.0)
        return coulomb + dfs * exp(-r * r);
    double lo = 0.0, u = hi, level = 0.0;
    for (int k = 0; k < 60; k++) {
        r = u * inv_vs;
        double e = exp(-r * r);
        level = coulomb + dfs * e;
        double phi = u + c * level - a_abs;
        if (phi == 0.0)
            return level;
        if (phi > 0.0)
            hi = u;
        else
            lo = u;
        double dphi = 1.0 - 2.0 * c * dfs * e * r * inv_vs;
        double un;
        if (dphi > 0.0) {
            un = u - phi / dphi;
            if (!(lo < un && un < hi))
                un = 0.5 * (lo + hi);
        } else {
            un = 0.5 * (lo + hi);
        }
        if (fabs(un - u) <= 1e-15 * u) {
            r = un * inv_vs;
            return coulomb + dfs * exp(-r * r);
        }
        u = un;
    }
    return level;
}

/* FrictionSolver._project: (friction, limit) of joint i given its velocity a without them. */
static int
project(const Solver3 *s, int i, double a, double c, double lo, double hi, double *f_out,
        double *l_out)
{
    double f;
    if (s->enabled) {
        double fs = s->fs[i];
        if (a <= c * fs && a >= -c * fs) {
            DIV(*f_out, -a, c);
            *l_out = 0.0;
            return 0;
        }
        if (a > 0.0)
            f = -slide_level(a, c, s->fc[i], fs, s->vs[i]);
        else
            f = slide_level(-a, c, s->fc[i], fs, s->vs[i]);
    } else {
        f = 0.0;
    }
    double v = a + c * f;
    *f_out = f;
    if (v > hi)
        DIV(*l_out, hi - v, c);
    else if (v < lo)
        DIV(*l_out, lo - v, c);
    else
        *l_out = 0.0;
    return 0;
}

/* FrictionSolver._solve3 on doubles: m is Minv row by row; v gets the end velocities.
 * The warm start and the statistics change only when the solve succeeds. */
static int
solve3(Solver3 *s, const double m[9], const double v_free[3], double dt, const double lo[3],
       const double hi[3], double f_out[3], double l_out[3], double v[3])
{
    double w[9];
    for (int k = 0; k < 9; k++)
        w[k] = dt * m[k];
    double f[3] = {s->f[0], s->f[1], s->f[2]};
    double l[3] = {s->l[0], s->l[1], s->l[2]};
    double p0 = f[0] + l[0], p1 = f[1] + l[1], p2 = f[2] + l[2];
    for (int k = 0; k < 3; k++)
        v[k] = v_free[k] + w[3 * k] * p0 + w[3 * k + 1] * p1 + w[3 * k + 2] * p2;
    int converged = 0;
    long sweeps = 0;
    while (sweeps < s->max_sweeps) {
        sweeps++;
        double change = 0.0;
        for (int i = 0; i < 3; i++) {
            double c = w[4 * i];  /* w[i][i] */
            double p_old = f[i] + l[i];
            if (project(s, i, v[i] - c * p_old, c, lo[i], hi[i], &f[i], &l[i]) < 0)
                return -1;
            double dp = f[i] + l[i] - p_old;
            if (dp != 0.0) {
                v[0] += w[i] * dp;      /* column i of w */
                v[1] += w[3 + i] * dp;
                v[2] += w[6 + i] * dp;
                double dv = fabs(c * dp);
                /* Joint 0 assigns (a nan counts as a change), the others take the max. */
                if (i == 0 || dv > change)
                    change = dv;
            }
        }
        if (change <= s->tol) {
            converged = 1;
            break;
        }
    }
    for (int k = 0; k < 3; k++) {
        s->f[k] = f_out[k] = f[k];
        s->l[k] = l_out[k] = l[k];
    }
    s->last_sweeps = sweeps;
    s->last_converged = converged;
    return 0;
}

static int
Solver3_init(Solver3 *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"coulomb", "stiction", "stribeck_velocity", "enabled",
                             "max_sweeps", "velocity_tolerance", NULL};
    PyObject *fc, *fs, *vs;
    int enabled;
    long max_sweeps;
    double tol;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OOOpld:Solver3", kwlist, &fc, &fs, &vs,
                                     &enabled, &max_sweeps, &tol))
        return -1;
    if (unpack(fc, 3, "coulomb", self->fc) < 0 || unpack(fs, 3, "stiction", self->fs) < 0 ||
        unpack(vs, 3, "stribeck_velocity", self->vs) < 0)
        return -1;
    for (int i = 0; i < 3; i++) {
        if (!(self->vs[i] > 0.0 && isfinite(self->vs[i]))) {
            PyErr_SetString(PyExc_ValueError, "stribeck_velocity: must be finite and > 0");
            return -1;
        }
        self->f[i] = self->l[i] = 0.0;
    }
    if (max_sweeps < 1) {
        PyErr_SetString(PyExc_ValueError, "max_sweeps: must be >= 1");
        return -1;
    }
    self->enabled = enabled;
    self->max_sweeps = max_sweeps;
    self->tol = tol;
    self->last_sweeps = 0;
    self->last_converged = 1;
    return 0;
}

static PyObject *
Solver3_solve(Solver3 *self, PyObject *const *args, Py_ssize_t nargs)
{
    double m[9], v_free[3], dt, lo[3], hi[3], f[3], l[3], v[3];
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError, "solve() takes 5 arguments (minv, v_free, dt, lo, hi),"
                     " got %zd", nargs);
        return NULL;
    }
    if (unpack33(args[0], "minv", m) < 0 || unpack(args[1], 3, "v_free", v_free) < 0 ||
        as_double(args[2], "dt", &dt) < 0 || unpack(args[3], 3, "lo", lo) < 0 ||
        unpack(args[4], 3, "hi", hi) < 0)
        return NULL;
    if (solve3(self, m, v_free, dt, lo, hi, f, l, v) < 0)
        return NULL;
    return Py_BuildValue("((ddd)(ddd)(ddd))", f[0], f[1], f[2], l[0], l[1], l[2], v[0], v[1],
                         v[2]);
}

static PyObject *
Solver3_reset(Solver3 *self, PyObject *Py_UNUSED(ignored))
{
    for (int i = 0; i < 3; i++)
        self->f[i] = self->l[i] = 0.0;
    self->last_sweeps = 0;
    self->last_converged = 1;
    Py_RETURN_NONE;
}

static PyObject *
Solver3_get_warm_start(Solver3 *self, void *Py_UNUSED(closure))
{
    return Py_BuildValue("((ddd)(ddd))", self->f[0], self->f[1], self->f[2], self->l[0],
                         self->l[1], self->l[2]);
}

static PyObject *
Solver3_get_converged(Solver3 *self, void *Py_UNUSED(closure))
{
    return PyBool_FromLong(self->last_converged);
}

static PyMethodDef Solver3_methods[] = {
    {"solve", (PyCFunction)(void (*)(void))Solver3_solve, METH_FASTCALL,
     "solve(minv, v_free, dt, lo, hi) -> (friction, limit, v_next): FrictionSolver.solve3."},
    {"reset", (PyCFunction)Solver3_reset, METH_NOARGS, "Forget the warm start."},
    {NULL, NULL, 0, NULL}
};

static PyMemberDef Solver3_members[] = {
    {"last_sweeps", T_LONG, offsetof(Solver3, last_sweeps), READONLY,
     "Gauss-Seidel sweeps of the last solve."},
    {NULL, 0, 0, 0, NULL}
};

static PyGetSetDef Solver3_getset[] = {
    {"warm_start", (getter)Solver3_get_warm_start, NULL,
     "(friction, limit) of the last solve, the next one's start.", NULL},
    {"last_converged", (getter)Solver3_get_converged, NULL,
     "Whether the last solve met the tolerance.", NULL},
    {NULL, NULL, NULL, NULL, NULL}
};

static PyTypeObject Solver3_Type = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "puma_sim_bridge._fast3.Solver3",
    .tp_basicsize = sizeof(Solver3),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Solver3(coulomb, stiction, stribeck_velocity, enabled, max_sweeps, "
              "velocity_tolerance): FrictionSolver's three-joint path (values validated by "
              "FrictionSolver).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Solver3_init,
    .tp_methods = Solver3_methods,
    .tp_members = Solver3_members,
    .tp_getset = Solver3_getset,
};

/* ------------------------------------------------------------------------------------ */
/* Rigid3: PumaModel._substep3 around the PyBullet calls. */

typedef struct {
    PyObject_HEAD
    Solver3 *solver;
    double dt, ja[3], b[3], lower[3], upper[3];
    /* Bound by bind() at every PyBullet world (re)build; NULL before. */
    PyObject *mass_matrix, *inverse_dynamics, *motor, *step, *states;
    PyObject *body, *indices, *torque_control;
    PyObject *motor_args;       /* (body, indices, torque_control) */
    PyObject *states_args;      /* (body, indices) */
} Rigid3;

static void
Rigid3_clear_bound(Rigid3 *self)
{
    Py_CLEAR(self->mass_matrix);
    Py_CLEAR(self->inverse_dynamics);
    Py_CLEAR(self->motor);
    Py_CLEAR(self->step);
    Py_CLEAR(self->states);
    Py_CLEAR(self->body);
    Py_CLEAR(self->indices);
    Py_CLEAR(self->torque_control);
    Py_CLEAR(self->motor_args);
    Py_CLEAR(self->states_args);
}

static void
Rigid3_dealloc(Rigid3 *self)
{
    Rigid3_clear_bound(self);
    Py_CLEAR(self->solver);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int
Rigid3_init(Rigid3 *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"solver", "dt", "armature", "viscous", "lower", "upper", NULL};
    PyObject *solver, *ja, *b, *lower, *upper;
    double dt;
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!dOOOO:Rigid3", kwlist, &Solver3_Type,
                                     &solver, &dt, &ja, &b, &lower, &upper))
        return -1;
    if (!(dt > 0.0 && isfinite(dt))) {
        PyErr_SetString(PyExc_ValueError, "dt: must be finite and > 0");
        return -1;
    }
    if (unpack(ja, 3, "armature", self->ja) < 0 || unpack(b, 3, "viscous", self->b) < 0 ||
        unpack(lower, 3, "lower", self->lower) < 0 || unpack(upper, 3, "upper", self->upper) < 0)
        return -1;
    self->dt = dt;
    Py_INCREF(solver);
    Py_XSETREF(self->solver, (Solver3 *)solver);
    return 0;
}

static PyObject *
Rigid3_bind(Rigid3 *self, PyObject *args)
{
    PyObject *mm, *id, *motor, *step, *states, *body, *indices, *tc;
    if (!PyArg_ParseTuple(args, "OOOOOOOO:bind", &mm, &id, &motor, &step, &states, &body,
                          &indices, &tc))
        return NULL;
    PyObject *calls[] = {mm, id, motor, step, states};
    for (int i = 0; i < 5; i++) {
        if (!PyCallable_Check(calls[i])) {
            PyErr_SetString(PyExc_TypeError, "bind: the first five arguments must be the "
                            "PyBullet callables");
            return NULL;
        }
    }
    PyObject *motor_args = PyTuple_Pack(3, body, indices, tc);
    PyObject *states_args = PyTuple_Pack(2, body, indices);
    if (motor_args == NULL || states_args == NULL) {
        Py_XDECREF(motor_args);
        Py_XDECREF(states_args);
        return NULL;
    }
    Rigid3_clear_bound(self);
    Py_INCREF(mm); self->mass_matrix = mm;
    Py_INCREF(id); self->inverse_dynamics = id;
    Py_INCREF(motor); self->motor = motor;
    Py_INCREF(step); self->step = step;
    Py_INCREF(states); self->states = states;
    Py_INCREF(body); self->body = body;
    Py_INCREF(indices); self->indices = indices;
    Py_INCREF(tc); self->torque_control = tc;
    self->motor_args = motor_args;
    self->states_args = states_args;
    Py_RETURN_NONE;
}

/* The six upper entries of (M_links + diag(armature))^-1 from PyBullet's mass matrix:
 * PumaModel._inverse_mass and model._inverse_sym3. */
static int
inverse_mass(const Rigid3 *self, PyObject *rows, double i6[6])
{
    double r[9];
    if (unpack33(rows, "mass matrix", r) < 0)
        return -1;
    double a00 = r[0] + self->ja[0], a01 = r[1], a02 = r[2];
    double a11 = r[4] + self->ja[1], a12 = r[5], a22 = r[8] + self->ja[2];
    double c00 = a11 * a22 - a12 * a12;
    double c01 = a02 * a12 - a01 * a22;
    double c02 = a01 * a12 - a02 * a11;
    double inv_det;
    DIV(inv_det, 1.0, a00 * c00 + a01 * c01 + a02 * c02);
    i6[0] = c00 * inv_det;
    i6[1] = c01 * inv_det;
    i6[2] = c02 * inv_det;
    i6[3] = (a00 * a22 - a02 * a02) * inv_det;
    i6[4] = (a01 * a02 - a00 * a12) * inv_det;
    i6[5] = (a00 * a11 - a01 * a01) * inv_det;
    return 0;
}

/* min(x, 0.0) and max(x, 0.0) as Python's builtins (the second only if strictly beyond). */
static double py_min0(double x) { return 0.0 < x ? 0.0 : x; }
static double py_max0(double x) { return 0.0 > x ? 0.0 : x; }

static PyObject *
call2(PyObject *f, PyObject *a, PyObject *b)
{
    PyObject *args[] = {a, b};
    return PyObject_Vectorcall(f, args, 2, NULL);
}

/* The state rows of getJointStates: ([q0, q1, q2], [qd0, qd1, qd2]) from rows[j][0], [1]. */
static int
joint_states(PyObject *s, PyObject **q_out, PyObject **qd_out)
{
    PyObject *fast = PySequence_Fast(s, "getJointStates: expected a sequence");
    if (fast == NULL)
        return -1;
    PyObject *q = NULL, *qd = NULL;
    if (PySequence_Fast_GET_SIZE(fast) != 3) {
        PyErr_SetString(PyExc_ValueError, "getJointStates: expected 3 joints");
        goto fail;
    }
    q = PyList_New(3);
    qd = PyList_New(3);
    if (q == NULL || qd == NULL)
        goto fail;
    for (Py_ssize_t j = 0; j < 3; j++) {
        PyObject *pos = PySequence_GetItem(PySequence_Fast_GET_ITEM(fast, j), 0);
        if (pos == NULL)
            goto fail;
        PyList_SET_ITEM(q, j, pos);
        PyObject *vel = PySequence_GetItem(PySequence_Fast_GET_ITEM(fast, j), 1);
        if (vel == NULL)
            goto fail;
        PyList_SET_ITEM(qd, j, vel);
    }
    Py_DECREF(fast);
    *q_out = q;
    *qd_out = qd;
    return 0;
fail:
    Py_DECREF(fast);
    Py_XDECREF(q);
    Py_XDECREF(qd);
    return -1;
}

/* The substep's arithmetic, between PyBullet calls; the references are released by step. */
static int
substep(Rigid3 *self, PyObject *q, PyObject *qd, const double t[3], PyObject **res)
{
    const double dt = self->dt;
    double qv[3], vv[3], i6[6], h[3];
    PyObject *rows = NULL, *hs = NULL, *zeros = NULL, *out = NULL;
    int err = -1;
    if (unpack(q, 3, "q", qv) < 0 || unpack(qd, 3, "qd", vv) < 0)
        return -1;
    rows = call2(self->mass_matrix, self->body, q);
    if (rows == NULL || inverse_mass(self, rows, i6) < 0)
        goto done;
    zeros = Py_BuildValue("[ddd]", 0.0, 0.0, 0.0);
    if (zeros == NULL)
        goto done;
    {
        PyObject *args[] = {self->body, q, qd, zeros};
        hs = PyObject_Vectorcall(self->inverse_dynamics, args, 4, NULL);
    }
    if (hs == NULL || unpack(hs, 3, "inverse dynamics", h) < 0)
        goto done;
    const double i00 = i6[0], i01 = i6[1], i02 = i6[2], i11 = i6[3], i12 = i6[4],
                 i22 = i6[5];
    double fv[3], e[3];
    for (int k = 0; k < 3; k++) {
        fv[k] = -self->b[k] * vv[k];
        e[k] = t[k] + fv[k] - h[k];
    }
    double acc0 = i00 * e[0] + i01 * e[1] + i02 * e[2];
    double acc1 = i01 * e[0] + i11 * e[1] + i12 * e[2];
    double acc2 = i02 * e[0] + i12 * e[1] + i22 * e[2];
    /* Velocity bounds from the position limits (inelastic stop exactly at the limit). */
    double vlo[3], vup[3];
    for (int k = 0; k < 3; k++) {
        vlo[k] = py_min0((self->lower[k] - qv[k]) / dt);  /* dt > 0: checked by init */
        vup[k] = py_max0((self->upper[k] - qv[k]) / dt);
    }
    const double minv[9] = {i00, i01, i02, i01, i11, i12, i02, i12, i22};
    const double vfree[3] = {vv[0] + dt * acc0, vv[1] + dt * acc1, vv[2] + dt * acc2};
    double f[3], l[3], vnext[3];
    if (solve3(self->solver, minv, vfree, dt, vlo, vup, f, l, vnext) < 0)
        goto done;
    double p0 = f[0] + l[0], p1 = f[1] + l[1], p2 = f[2] + l[2];
    acc0 += i00 * p0 + i01 * p1 + i02 * p2;
    acc1 += i01 * p0 + i11 * p1 + i12 * p2;
    acc2 += i02 * p0 + i12 * p1 + i22 * p2;
    /* Torque for PyBullet (no rotor inertia there): tau_net - armature * q''. */
    {
        PyObject *forces = Py_BuildValue(
            "[ddd]", t[0] + fv[0] + p0 - self->ja[0] * acc0,
            t[1] + fv[1] + p1 - self->ja[1] * acc1, t[2] + fv[2] + p2 - self->ja[2] * acc2);
        if (forces == NULL)
            goto done;
        PyObject *kwargs = PyDict_New();
        if (kwargs == NULL || PyDict_SetItemString(kwargs, "forces", forces) < 0) {
            Py_DECREF(forces);
            Py_XDECREF(kwargs);
            goto done;
        }
        Py_DECREF(forces);
        PyObject *r = PyObject_Call(self->motor, self->motor_args, kwargs);
        Py_DECREF(kwargs);
        if (r == NULL)
            goto done;
        Py_DECREF(r);
    }
    {
        PyObject *r = PyObject_CallNoArgs(self->step);
        if (r == NULL)
            goto done;
        Py_DECREF(r);
    }
    PyObject *s = PyObject_Call(self->states, self->states_args, NULL);
    if (s == NULL)
        goto done;
    PyObject *q_new, *qd_new;
    int bad = joint_states(s, &q_new, &qd_new);
    Py_DECREF(s);
    if (bad)
        goto done;
    out = Py_BuildValue("(NN(ddd)(ddd))", q_new, qd_new, fv[0] + f[0], fv[1] + f[1],
                        fv[2] + f[2], l[0], l[1], l[2]);
    if (out != NULL) {
        *res = out;
        err = 0;
    }
done:
    Py_XDECREF(rows);
    Py_XDECREF(hs);
    Py_XDECREF(zeros);
    return err;
}

static PyObject *
Rigid3_step(Rigid3 *self, PyObject *const *args, Py_ssize_t nargs)
{
    double t[3];
    PyObject *res = NULL;
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError, "step() takes 5 arguments (q, qd, t0, t1, t2), got %zd",
                     nargs);
        return NULL;
    }
    if (self->mass_matrix == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "step: bind() the PyBullet world first");
        return NULL;
    }
    for (int k = 0; k < 3; k++) {
        if (as_double(args[2 + k], "tau", &t[k]) < 0)
            return NULL;
    }
    if (substep(self, args[0], args[1], t, &res) < 0)
        return NULL;
    return res;
}

static PyMethodDef Rigid3_methods[] = {
    {"bind", (PyCFunction)Rigid3_bind, METH_VARARGS,
     "bind(mass_matrix, inverse_dynamics, motor, step, states, body, indices, "
     "torque_control): the PyBullet world's callables (after every rebuild)."},
    {"step", (PyCFunction)(void (*)(void))Rigid3_step, METH_FASTCALL,
     "step(q, qd, t0, t1, t2) -> (q, qd, friction, limit): one PumaModel._substep3."},
    {NULL, NULL, 0, NULL}
};

static PyTypeObject Rigid3_Type = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "puma_sim_bridge._fast3.Rigid3",
    .tp_basicsize = sizeof(Rigid3),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Rigid3(solver, dt, armature, viscous, lower, upper): PumaModel's rigid "
              "three-joint substep.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Rigid3_init,
    .tp_dealloc = (destructor)Rigid3_dealloc,
    .tp_methods = Rigid3_methods,
};

/* ------------------------------------------------------------------------------------ */

static struct PyModuleDef fast3_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "puma_sim_bridge._fast3",
    .m_doc = "The three-joint physics hot path in C, bit-identical to friction.py/model.py.",
    .m_size = -1,
};

PyMODINIT_FUNC
PyInit__fast3(void)
{
    if (PyType_Ready(&Solver3_Type) < 0 || PyType_Ready(&Rigid3_Type) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&fast3_module);
    if (m == NULL)
        return NULL;
    if (PyModule_AddObjectRef(m, "Solver3", (PyObject *)&Solver3_Type) < 0 ||
        PyModule_AddObjectRef(m, "Rigid3", (PyObject *)&Rigid3_Type) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
