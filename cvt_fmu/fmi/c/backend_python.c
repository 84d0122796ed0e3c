/*
 * Backend of the Python-runtime FMUs: the model is a Python object (cvt_fmu/fmi/runtime.py, class Adapter, made by
 * its function adapter) in the
 * host's interpreter, or in one this backend starts when the host has none (a C host).
 *
 * The binary does not link libpython: every Python C-API function is looked up at instantiation, in the process
 * (a Python host) or in the libpython that the FMU's container names (py.libpython, the interpreter the FMU was
 * built with; $CVT_FMU_LIBPYTHON overrides it). A missing interpreter is an error of fmi2Instantiate with the
 * path it tried, not a failed load. An interpreter this backend started is never finalized: some extension modules
 * (scipy's among them) do not survive Py_Finalize, and the process's exit frees everything anyway.
 * Per step the layer makes one call into Python; fmi2Get/Set never do.
 */
#define _GNU_SOURCE /* RTLD_DEFAULT */
#include "fmu.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <wchar.h>

typedef struct _object PyObject;
typedef long Py_ssize_t_;

static struct {
    int ready;
    int (*IsInitialized)(void);
    void (*InitializeEx)(int);
    void (*SetPythonHome)(const wchar_t *);
    wchar_t *(*DecodeLocale)(const char *, size_t *);
    void *(*EvalSaveThread)(void);
    int (*GILStateEnsure)(void);
    void (*GILStateRelease)(int);
    PyObject *(*ImportModule)(const char *);
    PyObject *(*GetAttrString)(PyObject *, const char *);
    PyObject *(*CallObject)(PyObject *, PyObject *);
    PyObject *(*TupleNew)(Py_ssize_t_);
    int (*TupleSetItem)(PyObject *, Py_ssize_t_, PyObject *);
    PyObject *(*TupleGetItem)(PyObject *, Py_ssize_t_);
    Py_ssize_t_ (*TupleSize)(PyObject *);
    PyObject *(*FloatFromDouble)(double);
    double (*FloatAsDouble)(PyObject *);
    PyObject *(*LongFromLong)(long);
    long (*LongAsLong)(PyObject *);
    PyObject *(*BoolFromLong)(long);
    PyObject *(*UnicodeFromString)(const char *);
    const char *(*UnicodeAsUTF8)(PyObject *);
    PyObject *(*BytesFromStringAndSize)(const char *, Py_ssize_t_);
    int (*BytesAsStringAndSize)(PyObject *, char **, Py_ssize_t_ *);
    PyObject *(*DictNew)(void);
    int (*DictSetItemString)(PyObject *, const char *, PyObject *);
    PyObject *(*ErrOccurred)(void);
    void (*ErrFetch)(PyObject **, PyObject **, PyObject **);
    void (*ErrClear)(void);
    PyObject *(*ObjectStr)(PyObject *);
    void (*DecRef)(PyObject *);
    PyObject *(*SysGetObject)(const char *);
    int (*ListInsert)(PyObject *, Py_ssize_t_, PyObject *);
    int (*SequenceContains)(PyObject *, PyObject *);
} py;

typedef struct {
    PyObject *adapter, *step;
    int *input, *output;  /* variable indices of the inputs and outputs, in the adapter's order */
    int ninput, noutput;
} PyData;

static int resolve(void *handle, char *msg, size_t len) {
#define GET(field, symbol)                                                                           \
    if ((*(void **)&py.field = dlsym(handle, symbol)) == NULL) {                                     \
        snprintf(msg, len, "the Python interpreter lacks %s", symbol);                               \
        return 1;                                                                                    \
    }
    GET(IsInitialized, "Py_IsInitialized") GET(InitializeEx, "Py_InitializeEx") GET(SetPythonHome, "Py_SetPythonHome")
    GET(DecodeLocale, "Py_DecodeLocale") GET(EvalSaveThread, "PyEval_SaveThread")
    GET(GILStateEnsure, "PyGILState_Ensure") GET(GILStateRelease, "PyGILState_Release")
    GET(ImportModule, "PyImport_ImportModule") GET(GetAttrString, "PyObject_GetAttrString")
    GET(CallObject, "PyObject_CallObject") GET(TupleNew, "PyTuple_New") GET(TupleSetItem, "PyTuple_SetItem")
    GET(TupleGetItem, "PyTuple_GetItem") GET(TupleSize, "PyTuple_Size") GET(FloatFromDouble, "PyFloat_FromDouble")
    GET(FloatAsDouble, "PyFloat_AsDouble") GET(LongFromLong, "PyLong_FromLong") GET(LongAsLong, "PyLong_AsLong")
    GET(BoolFromLong, "PyBool_FromLong") GET(UnicodeFromString, "PyUnicode_FromString")
    GET(UnicodeAsUTF8, "PyUnicode_AsUTF8") GET(BytesFromStringAndSize, "PyBytes_FromStringAndSize")
    GET(BytesAsStringAndSize, "PyBytes_AsStringAndSize") GET(DictNew, "PyDict_New")
    GET(DictSetItemString, "PyDict_SetItemString") GET(ErrOccurred, "PyErr_Occurred") GET(ErrFetch, "PyErr_Fetch")
    GET(ErrClear, "PyErr_Clear") GET(ObjectStr, "PyObject_Str") GET(DecRef, "Py_DecRef")
    GET(SysGetObject, "PySys_GetObject") GET(ListInsert, "PyList_Insert") GET(SequenceContains, "PySequence_Contains")
#undef GET
    return 0;
}

static const char *config_text(const Instance *inst, const char *block, char *out, size_t size) {
    size_t n;
    const char *p = (const char *)cvtb_find(&inst->config, block, CVTB_BYTES, &n);
    if (p == NULL || n >= size) return NULL;
    memcpy(out, p, n);
    out[n] = 0;
    return out;
}

/* find or start an interpreter; the GIL is not held on return */
static int interpreter(const Instance *inst, char *msg, size_t len) {
    char lib[1024], home[1024], paths[8192];
    void *handle = RTLD_DEFAULT;
    const char *env = getenv("CVT_FMU_LIBPYTHON");
    if (py.ready) return 0;
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") == NULL) {  /* no interpreter in the process: load the FMU's */
        const char *path = env != NULL ? env : config_text(inst, "py.libpython", lib, sizeof(lib));
        if (path == NULL || (handle = dlopen(path, RTLD_NOW | RTLD_GLOBAL)) == NULL) {
            snprintf(msg, len, "this FMU runs its model in Python (it declares needsExecutionTool) and the host has no "
                     "Python interpreter; loading %s failed (%s). Install Python 3.11 with numpy (the FMU's "
                     "documentation page lists what it needs), set $CVT_FMU_LIBPYTHON to a libpython3.11 shared "
                     "library, or run it in a host that embeds Python (FMPy)", path ? path : "(no libpython recorded)",
                     dlerror());
            return 1;
        }
    }
    if (resolve(handle, msg, len) != 0) return 1;
    if (!py.IsInitialized()) {
        wchar_t *whome = NULL;
        if (getenv("PYTHONHOME") == NULL && config_text(inst, "py.home", home, sizeof(home)) != NULL
            && (whome = py.DecodeLocale(home, NULL)) != NULL)
            py.SetPythonHome(whome);  /* kept for the interpreter's lifetime */
        py.InitializeEx(0);
        if (config_text(inst, "py.paths", paths, sizeof(paths)) != NULL) {  /* the build environment's packages */
            PyObject *sys_path = py.SysGetObject("path");
            char *entry = paths, *next;
            for (; entry != NULL && *entry; entry = next) {
                PyObject *item;
                size_t n = strcspn(entry, "\n");  /* (strchr is a C11 _Generic macro in newer glibc headers) */
                next = entry[n] ? entry + n + 1 : NULL;
                entry[n] = 0;
                item = py.UnicodeFromString(entry);
                if (item != NULL && sys_path != NULL) py.ListInsert(sys_path, 1 << 30, item);
                if (item != NULL) py.DecRef(item);
            }
        }
        py.EvalSaveThread();  /* release the GIL: every call below takes it */
    }
    py.ready = 1;
    return 0;
}

/* the message of the pending Python exception (cleared), into msg */
static void exception(const char *what, char *msg, size_t len) {
    PyObject *type = NULL, *value = NULL, *trace = NULL, *text;
    const char *s = NULL;
    py.ErrFetch(&type, &value, &trace);
    text = value != NULL ? py.ObjectStr(value) : NULL;
    if (text != NULL) s = py.UnicodeAsUTF8(text);
    snprintf(msg, len, "%s: %s", what, s != NULL ? s : "unknown Python error");
    if (py.ErrOccurred() != NULL) py.ErrClear();
    if (text != NULL) py.DecRef(text);
    if (type != NULL) py.DecRef(type);
    if (value != NULL) py.DecRef(value);
    if (trace != NULL) py.DecRef(trace);
}

/* call adapter.method(*args) (args stolen); NULL with a message on an exception */
static PyObject *call(PyData *d, PyObject *method, PyObject *args, const char *what, char *msg, size_t len) {
    PyObject *r = method != NULL ? py.CallObject(method, args) : NULL;
    if (args != NULL) py.DecRef(args);
    if (r == NULL) exception(what, msg, len);
    (void)d;
    return r;
}

/* a result that is None (ok) or a message (an error) */
static int message_result(PyObject *r, char *msg, size_t len) {
    int rc = 0;
    const char *s;
    if (r == NULL) return 1;
    if ((s = py.UnicodeAsUTF8(r)) != NULL) { snprintf(msg, len, "%s", s); rc = 1; }  /* NULL (an error) for None */
    else py.ErrClear();
    py.DecRef(r);
    return rc;
}

/* a (code, message) pair: the code; the message into msg */
static long code_result(PyObject *r, char *msg, size_t len) {
    PyObject *code = r != NULL ? py.TupleGetItem(r, 0) : NULL, *text = r != NULL ? py.TupleGetItem(r, 1) : NULL;
    long c = code != NULL ? py.LongAsLong(code) : -1;
    const char *s = text != NULL ? py.UnicodeAsUTF8(text) : NULL;
    if (py.ErrOccurred() != NULL) py.ErrClear();
    snprintf(msg, len, "%s", s != NULL ? s : "the model answered no (code, message) pair");
    if (c < 0 || c > 2) c = STEP_ERROR;
    return c;
}

static PyObject *names_tuple(const Instance *inst, const int *index, int n) {
    PyObject *t = py.TupleNew(n);
    int i;
    for (i = 0; t != NULL && i < n; i++) py.TupleSetItem(t, i, py.UnicodeFromString(inst->vars[index[i]].name));
    return t;
}

static int py_create(Instance *inst, char *msg, size_t len) {
    PyData *d;
    char runtime[256], factory[512], options[4096];
    PyObject *module = NULL, *cls = NULL, *args, *sys_path, *item;
    int gil, i, rc = 1;
    if (interpreter(inst, msg, len) != 0) return 1;
    if (config_text(inst, "py.runtime", runtime, sizeof(runtime)) == NULL
        || config_text(inst, "py.factory", factory, sizeof(factory)) == NULL
        || config_text(inst, "py.options", options, sizeof(options)) == NULL) {
        snprintf(msg, len, "resources/fmu.cvtb names no Python model");
        return 1;
    }
    if ((d = (PyData *)inst_alloc(inst, sizeof(PyData))) == NULL) { snprintf(msg, len, "out of memory"); return 1; }
    memset(d, 0, sizeof(*d));
    inst->model = d;
    d->input = (int *)inst_alloc(inst, inst->nvars * sizeof(int));
    d->output = (int *)inst_alloc(inst, inst->nvars * sizeof(int));
    if (d->input == NULL || d->output == NULL) { snprintf(msg, len, "out of memory"); return 1; }
    for (i = 0; i < inst->nvars; i++) {
        if (inst->vars[i].causality == CAUSALITY_INPUT) d->input[d->ninput++] = i;
        if (inst->vars[i].causality == CAUSALITY_OUTPUT) d->output[d->noutput++] = i;
    }
    gil = py.GILStateEnsure();
    sys_path = py.SysGetObject("path");
    item = py.UnicodeFromString(inst->resources);
    if (sys_path != NULL && item != NULL && py.SequenceContains(sys_path, item) == 0) py.ListInsert(sys_path, 0, item);
    if (item != NULL) py.DecRef(item);
    if ((module = py.ImportModule(runtime)) == NULL) exception("importing the FMU's Python runtime", msg, len);
    else if ((cls = py.GetAttrString(module, "adapter")) == NULL) exception("the FMU's Python runtime", msg, len);
    else {
        args = py.TupleNew(5);
        py.TupleSetItem(args, 0, py.UnicodeFromString(factory));
        py.TupleSetItem(args, 1, py.UnicodeFromString(inst->resources));
        py.TupleSetItem(args, 2, names_tuple(inst, d->input, d->ninput));
        py.TupleSetItem(args, 3, names_tuple(inst, d->output, d->noutput));
        py.TupleSetItem(args, 4, py.UnicodeFromString(options));
        if ((d->adapter = call(d, cls, args, "loading the model", msg, len)) != NULL
            && (d->step = py.GetAttrString(d->adapter, "step")) != NULL)
            rc = 0;
        else if (d->adapter != NULL)
            exception("the model adapter", msg, len);
    }
    if (cls != NULL) py.DecRef(cls);
    if (module != NULL) py.DecRef(module);
    py.GILStateRelease(gil);
    return rc;
}

/* outputs from a tuple of floats into the variables; 1 when it is not one */
static int store_outputs(Instance *inst, PyData *d, PyObject *values, char *msg, size_t len) {
    int i;
    if (values == NULL || py.TupleSize(values) != d->noutput) {
        if (py.ErrOccurred() != NULL) py.ErrClear();
        snprintf(msg, len, "the model returned %ld outputs, the FMU has %d", values ? (long)py.TupleSize(values) : -1L,
                 d->noutput);
        return 1;
    }
    for (i = 0; i < d->noutput; i++) inst->values[d->output[i]] = py.FloatAsDouble(py.TupleGetItem(values, i));
    if (py.ErrOccurred() != NULL) { exception("reading the outputs", msg, len); return 1; }
    return 0;
}

static PyObject *method(PyData *d, const char *name, char *msg, size_t len) {
    PyObject *m = py.GetAttrString(d->adapter, name);
    if (m == NULL) exception(name, msg, len);
    return m;
}

static int py_initialize(Instance *inst, char *msg, size_t len) {
    PyData *d = (PyData *)inst->model;
    PyObject *params, *m, *args, *outputs, *r = NULL;
    int gil = py.GILStateEnsure(), i, rc = 1;
    params = py.DictNew();
    for (i = 0; params != NULL && i < inst->nvars; i++) {
        const Variable *v = &inst->vars[i];
        PyObject *value;
        if (v->causality != CAUSALITY_PARAMETER) continue;
        value = v->type == VAR_REAL ? py.FloatFromDouble(inst->values[i]) : v->type == VAR_INTEGER ?
                py.LongFromLong((long)inst->values[i]) : v->type == VAR_BOOLEAN ? py.BoolFromLong(inst->values[i] != 0)
                : py.UnicodeFromString(inst->strings[i]);
        if (value != NULL) { py.DictSetItemString(params, v->name, value); py.DecRef(value); }
    }
    if ((m = method(d, "initialize", msg, len)) != NULL) {
        PyObject *inputs = py.TupleNew(d->ninput);
        for (i = 0; i < d->ninput; i++) py.TupleSetItem(inputs, i, py.FloatFromDouble(inst->values[d->input[i]]));
        args = py.TupleNew(3);
        py.TupleSetItem(args, 0, params);
        py.TupleSetItem(args, 1, py.FloatFromDouble(inst->start_time));
        py.TupleSetItem(args, 2, inputs);
        params = NULL;  /* stolen */
        r = call(d, m, args, "initialising the model", msg, len);
        if (r != NULL && code_result(r, msg, len) == STEP_OK) {
            if (msg[0]) inst_log(inst, fmi2Warning, "logStatusWarning", "%s", msg);
            PyObject *o = method(d, "outputs", msg, len);
            outputs = o != NULL ? call(d, o, py.TupleNew(0), "the initial outputs", msg, len) : NULL;
            rc = store_outputs(inst, d, outputs, msg, len);
            if (outputs != NULL) py.DecRef(outputs);
            if (o != NULL) py.DecRef(o);
        }
        if (r != NULL) py.DecRef(r);
        py.DecRef(m);
    }
    if (params != NULL) py.DecRef(params);
    py.GILStateRelease(gil);
    return rc;
}

static int py_step(Instance *inst, double t, double dt, char *msg, size_t len) {
    PyData *d = (PyData *)inst->model;
    PyObject *inputs, *args, *r;
    int gil = py.GILStateEnsure(), i, rc = STEP_ERROR;
    inputs = py.TupleNew(d->ninput);
    for (i = 0; i < d->ninput; i++) py.TupleSetItem(inputs, i, py.FloatFromDouble(inst->values[d->input[i]]));
    args = py.TupleNew(3);
    py.TupleSetItem(args, 0, py.FloatFromDouble(t));
    py.TupleSetItem(args, 1, py.FloatFromDouble(dt));
    py.TupleSetItem(args, 2, inputs);
    /* (code, outputs), (code, outputs, warning) or (code, message) */
    if ((r = call(d, d->step, args, "the model's step", msg, len)) != NULL) {
        PyObject *code = py.TupleGetItem(r, 0);
        long c = code != NULL ? py.LongAsLong(code) : -1;
        if (c == STEP_OK) {
            rc = store_outputs(inst, d, py.TupleGetItem(r, 1), msg, len) ? STEP_ERROR : STEP_OK;
            if (rc == STEP_OK && py.TupleSize(r) == 3) {
                const char *warning = py.UnicodeAsUTF8(py.TupleGetItem(r, 2));
                if (warning != NULL) inst_log(inst, fmi2Warning, "logStatusWarning", "t = %g s: %s", t + dt, warning);
                else py.ErrClear();
            }
        } else
            rc = (int)code_result(r, msg, len);
        py.DecRef(r);
    }
    py.GILStateRelease(gil);
    return rc;
}

static int py_get_state(Instance *inst, void **blob, size_t *size, char *msg, size_t len) {
    PyData *d = (PyData *)inst->model;
    PyObject *m, *r = NULL;
    char *data;
    Py_ssize_t_ n;
    int gil = py.GILStateEnsure(), rc = 1;
    if ((m = method(d, "get_state", msg, len)) != NULL) {
        r = call(d, m, py.TupleNew(0), "saving the model state", msg, len);
        py.DecRef(m);
    }
    if (r != NULL && py.BytesAsStringAndSize(r, &data, &n) == 0) {
        if ((*blob = inst_alloc(inst, (size_t)n)) != NULL) {
            memcpy(*blob, data, (size_t)n);
            *size = (size_t)n;
            rc = 0;
        } else snprintf(msg, len, "out of memory");
    } else if (r != NULL) exception("the model state is not bytes", msg, len);
    if (r != NULL) py.DecRef(r);
    py.GILStateRelease(gil);
    return rc;
}

static int py_set_state(Instance *inst, const void *blob, size_t size, char *msg, size_t len) {
    PyData *d = (PyData *)inst->model;
    PyObject *m, *args;
    int gil = py.GILStateEnsure(), rc = 1;
    if ((m = method(d, "set_state", msg, len)) != NULL) {
        args = py.TupleNew(1);
        py.TupleSetItem(args, 0, py.BytesFromStringAndSize((const char *)blob, (Py_ssize_t_)size));
        rc = message_result(call(d, m, args, "restoring the model state", msg, len), msg, len);
        py.DecRef(m);
    }
    py.GILStateRelease(gil);
    return rc;
}

static void py_release(Instance *inst) {
    PyData *d = (PyData *)inst->model;
    PyObject *m;
    char msg[64];
    int gil;
    if (d == NULL || d->adapter == NULL) return;
    gil = py.GILStateEnsure();
    if ((m = method(d, "release", msg, sizeof(msg))) != NULL) {
        PyObject *r = call(d, m, py.TupleNew(0), "release", msg, sizeof(msg));
        if (r != NULL) py.DecRef(r);
        py.DecRef(m);
    }
    py.GILStateRelease(gil);
}

static void py_destroy(Instance *inst) {
    PyData *d = (PyData *)inst->model;
    if (d == NULL) return;
    if (py.ready && (d->adapter != NULL || d->step != NULL)) {
        int gil = py.GILStateEnsure();
        if (d->step != NULL) py.DecRef(d->step);
        if (d->adapter != NULL) py.DecRef(d->adapter);
        py.GILStateRelease(gil);
    }
    inst_free(inst, d->input);
    inst_free(inst, d->output);
    inst_free(inst, d);
    inst->model = NULL;
}

const Backend CVTFMU_BACKEND = {py_create, py_initialize, py_step, py_get_state, py_set_state, NULL, py_release,
                                py_destroy};
