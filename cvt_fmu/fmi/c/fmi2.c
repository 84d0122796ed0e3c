/*
 * FMI 2.0 co-simulation functions of every cvt-fmu FMU (see fmu.h). C99, no dependency but the C library and the
 * backend this binary is linked with.
 *
 * Rules the layer enforces (each refusal is logged with the call, the rule and the values, and returns fmi2Error;
 * the instance stays usable unless its initialization failed):
 *  - calls in the order of the FMI 2.0 co-simulation state machine (setupExperiment and parameter changes before
 *    initialization, doStep only after it and before terminate, ...);
 *  - value references that exist, with the type of the function (fmi2GetReal on a Real, ...);
 *  - no fmi2Set on outputs, locals or constants, fixed parameters only before exitInitializationMode;
 *  - every value within its declared range (NaN never, infinities only where declared), refused at fmi2Set;
 *  - communication steps finite and positive; a step the model rejects returns fmi2Discard with the state kept.
 */
#include "fmu.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define MSG 512
static const char *const CATEGORIES[] = {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                         "logStatusFatal", "logAll"};
static const char *const STATE_NAMES[] = {"instantiated", "initialization mode", "step mode", "terminated",
                                          "error (initialization failed)"};
static const char *const TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};
static const char *const CAUSALITY_NAMES[] = {"parameter", "input", "output", "local"};

/* ------------------------------------------------------------------------------------------- utilities */
void *inst_alloc(const Instance *inst, size_t n) { return inst->cb.allocateMemory(n ? n : 1, 1); }
void inst_free(const Instance *inst, void *p) { if (p != NULL) inst->cb.freeMemory(p); }

void inst_log(const Instance *inst, fmi2Status status, const char *category, const char *fmt, ...) {
    char buffer[2 * MSG], escaped[4 * MSG];
    size_t i, k = 0;
    va_list ap;
    if (inst == NULL) return;
    if (status == fmi2Warning) ((Instance *)inst)->warned = 1;  /* the call's status, not the instance's data */
    if (inst->cb.logger == NULL) return;
    if (status == fmi2OK && !(inst->logging && inst->log_events)) return;
    va_start(ap, fmt);
    vsnprintf(buffer, sizeof(buffer), fmt, ap);
    va_end(ap);
    /* the message is a format for the host (FMI 2.0), and many hosts ignore the variadic arguments (every ctypes
       callback): pass it formatted, with '%' doubled */
    for (i = 0; buffer[i] && k + 2 < sizeof(escaped); i++) {
        if (buffer[i] == '%') escaped[k++] = '%';
        escaped[k++] = buffer[i];
    }
    escaped[k] = 0;
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, escaped);
}

static fmi2Status refuse(const Instance *inst, const char *call, const char *fmt, ...) {
    char buffer[MSG];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buffer, sizeof(buffer), fmt, ap);
    va_end(ap);
    inst_log(inst, fmi2Error, "logStatusError", "%s: %s", call, buffer);
    return fmi2Error;
}

static char *copy_string(const Instance *inst, const char *s) {
    size_t n = strlen(s) + 1;
    char *p = (char *)inst_alloc(inst, n);
    if (p != NULL) memcpy(p, s, n);
    return p;
}

/* the instance cannot go on until fmi2Reset (or a state restored): why, for the calls that follow */
static void fail(Instance *inst, const char *why) {
    inst_free(inst, inst->failure);
    inst->failure = copy_string(inst, why);
    inst->state = STATE_ERROR;
}

int inst_find(const Instance *inst, const char *name) {
    int i;
    for (i = 0; i < inst->nvars; i++)
        if (strcmp(inst->vars[i].name, name) == 0) return i;
    return -1;
}

/* file path of a resource URI: file:///a/b, file:/a/b, file://localhost/a/b; %XX decoded; file:///C:/x -> C:/x */
static char *uri_to_path(const Instance *inst, const char *uri) {
    const char *p = uri;
    char *out, *q;
    size_t n;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file:///", 8) == 0) p += 7;
    else if (strncmp(p, "file:/", 6) == 0) p += 5;
    else if (strncmp(p, "file:", 5) == 0) return NULL;
    if (p[0] == '/' && p[1] != 0 && p[2] == ':') p++; /* /C:/... */
    n = strlen(p);
    if ((out = (char *)inst_alloc(inst, n + 1)) == NULL) return NULL;
    for (q = out; *p; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            char *end;
            long v = strtol(hex, &end, 16);
            if (*end == 0) { *q++ = (char)v; p += 2; continue; }
        }
        *q++ = *p;
    }
    while (q > out + 1 && q[-1] == '/') q--;
    *q = 0;
    return out;
}

void *inst_read_resource(const Instance *inst, const char *relative, size_t *size, char *msg, size_t len) {
    char *path;
    FILE *f;
    long n;
    void *buf;
    size_t need = strlen(inst->resources) + strlen(relative) + 2;
    if ((path = (char *)inst_alloc(inst, need)) == NULL) { snprintf(msg, len, "out of memory"); return NULL; }
    snprintf(path, need, "%s/%s", inst->resources, relative);
    f = fopen(path, "rb");
    if (f == NULL) {
        snprintf(msg, len, "cannot open %s", path);
        inst_free(inst, path);
        return NULL;
    }
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        snprintf(msg, len, "cannot read %s", path);
        fclose(f);
        inst_free(inst, path);
        return NULL;
    }
    /* the host's allocator returns memory aligned for any type (calloc semantics) */
    buf = inst_alloc(inst, (size_t)n);
    if (buf == NULL || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        snprintf(msg, len, buf == NULL ? "out of memory reading %s" : "cannot read %s", path);
        inst_free(inst, buf);
        buf = NULL;
    }
    fclose(f);
    inst_free(inst, path);
    *size = (size_t)n;
    return buf;
}

/* a value allowed for variable v, else a message naming it, the value and the range */
static int check_value(const Variable *v, double x, char *msg, size_t len) {
    if (v->type == VAR_BOOLEAN || v->type == VAR_STRING) return 1;
    if (v->type == VAR_INTEGER && v->nchoices > 0) {
        int k;
        if (!(x > -2147483648.0 && x < 2147483648.0) || x != floor(x)) {  /* (int)x is defined only for these */
            snprintf(msg, len, "%s = %g is not one of the allowed values (see the modelDescription)", v->name, x);
            return 0;
        }
        for (k = 0; k < v->nchoices; k++) if (v->choices[k] == (int)x) return 1;
        snprintf(msg, len, "%s = %d is not one of the allowed values (see the modelDescription)", v->name, (int)x);
        return 0;
    }
    if (isnan(x) || (isinf(x) && !(v->flags & FLAG_ALLOW_INF))) {
        snprintf(msg, len, "%s = %g is not a finite number; allowed range %c%g, %g%c", v->name, x,
                 v->flags & FLAG_MIN_OPEN ? '(' : '[', v->min, v->max, v->flags & FLAG_MAX_OPEN ? ')' : ']');
        return 0;
    }
    if (x < v->min || x > v->max || ((v->flags & FLAG_MIN_OPEN) && x == v->min)
        || ((v->flags & FLAG_MAX_OPEN) && x == v->max)) {
        snprintf(msg, len, "%s = %g is outside the allowed range %c%g, %g%c", v->name, x,
                 v->flags & FLAG_MIN_OPEN ? '(' : '[', v->min, v->max, v->flags & FLAG_MAX_OPEN ? ')' : ']');
        return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------------------------------- the variable table */
static int load_config(Instance *inst, char *msg, size_t len) {
    size_t size, n, k;
    const int *type, *causality, *variability, *flags, *nchoices, *choices;
    const double *start, *lo, *hi;
    const char *names, *strings, *p, *s;
    size_t names_n, strings_n, choices_n, at_choice = 0;
    char err[256];
    inst->config_buffer = inst_read_resource(inst, "fmu.cvtb", &size, msg, len);
    if (inst->config_buffer == NULL) return 1;
    if (cvtb_open(&inst->config, inst->config_buffer, size, 1, err, sizeof(err)) != 0) {
        snprintf(msg, len, "resources/fmu.cvtb: %s", err);
        return 1;
    }
#define FIND(var, name, kind)                                                                                     \
    if ((var = cvtb_find(&inst->config, name, kind, &k)) == NULL || (kind != CVTB_BYTES && k != n)) {             \
        snprintf(msg, len, "resources/fmu.cvtb has no valid block %s", name);                                     \
        return 1;                                                                                                 \
    }
    type = (const int *)cvtb_find(&inst->config, "var.type", CVTB_INT32, &n);
    if (type == NULL || n == 0 || n > 100000) { snprintf(msg, len, "resources/fmu.cvtb has no variables"); return 1; }
    FIND(causality, "var.causality", CVTB_INT32)
    FIND(variability, "var.variability", CVTB_INT32)
    FIND(flags, "var.flags", CVTB_INT32)
    FIND(nchoices, "var.nchoices", CVTB_INT32)
    FIND(start, "var.start", CVTB_FLOAT64)
    FIND(lo, "var.min", CVTB_FLOAT64)
    FIND(hi, "var.max", CVTB_FLOAT64)
#undef FIND
    names = (const char *)cvtb_find(&inst->config, "var.names", CVTB_BYTES, &names_n);
    strings = (const char *)cvtb_find(&inst->config, "var.strings", CVTB_BYTES, &strings_n);
    choices = (const int *)cvtb_find(&inst->config, "var.choices", CVTB_INT32, &choices_n);
    if (names == NULL || strings == NULL || choices == NULL || names_n == 0 || names[names_n - 1] != 0
        || (strings_n > 0 && strings[strings_n - 1] != 0)) {
        snprintf(msg, len, "resources/fmu.cvtb has no valid names, strings or choices");
        return 1;
    }
    inst->nvars = (int)n;
    inst->vars = (Variable *)inst_alloc(inst, n * sizeof(Variable));
    inst->values = (double *)inst_alloc(inst, n * sizeof(double));
    inst->strings = (char **)inst_alloc(inst, n * sizeof(char *));
    if (inst->vars == NULL || inst->values == NULL || inst->strings == NULL) { snprintf(msg, len, "out of memory"); return 1; }
    for (k = 0, p = names, s = strings; k < n; k++) {
        Variable *v = &inst->vars[k];
        if (p >= names + names_n) { snprintf(msg, len, "resources/fmu.cvtb has fewer names than variables"); return 1; }
        v->name = p;
        p += strlen(p) + 1;
        v->type = type[k];
        v->causality = causality[k];
        v->variability = variability[k];
        v->flags = flags[k];
        v->start = start[k];
        v->min = lo[k];
        v->max = hi[k];
        v->nchoices = nchoices[k];
        if (v->type < 0 || v->type > 3 || v->causality < 0 || v->causality > 3 || v->variability < 0
            || v->variability > 3 || v->nchoices < 0 || at_choice + (size_t)v->nchoices > choices_n) {
            snprintf(msg, len, "resources/fmu.cvtb: variable %s is malformed", v->name);
            return 1;
        }
        v->choices = choices + at_choice;
        at_choice += (size_t)v->nchoices;
        if (v->type == VAR_STRING) {
            if (s >= strings + strings_n) { snprintf(msg, len, "resources/fmu.cvtb: string %s has no start", v->name); return 1; }
            v->start_string = s;
            s += strlen(s) + 1;
        }
    }
    return 0;
}

static int set_starts(Instance *inst) {
    int i;
    for (i = 0; i < inst->nvars; i++) {
        const Variable *v = &inst->vars[i];
        inst->values[i] = v->start;
        if (v->type == VAR_STRING) {
            inst_free(inst, inst->strings[i]);
            if ((inst->strings[i] = copy_string(inst, v->start_string)) == NULL) return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------- life cycle */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static void destroy(Instance *inst) {
    int i;
    if (inst->backend != NULL && inst->backend->destroy != NULL) inst->backend->destroy(inst);
    if (inst->strings != NULL)
        for (i = 0; i < inst->nvars; i++) inst_free(inst, inst->strings[i]);
    inst_free(inst, inst->strings);
    inst_free(inst, inst->values);
    inst_free(inst, inst->vars);
    inst_free(inst, inst->config_buffer);
    inst_free(inst, inst->failure);
    inst_free(inst, inst->resources);
    inst_free(inst, inst->name);
    inst->cb.freeMemory(inst);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    char msg[MSG];
    size_t n;
    const char *guid;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) return NULL;
    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    memset(inst, 0, sizeof(*inst));
    inst->cb = *functions;
    inst->name = copy_string(inst, instanceName != NULL ? instanceName : "");
    inst->logging = loggingOn ? 1 : 0;
    inst->log_events = 1;
    inst->backend = &CVTFMU_BACKEND;
    if (inst->name == NULL) { destroy(inst); return NULL; }
    if (fmuType != fmi2CoSimulation) {
        refuse(inst, "fmi2Instantiate", "this FMU supports co-simulation only (fmuType = %d)", (int)fmuType);
        destroy(inst);
        return NULL;
    }
    if (fmuResourceLocation == NULL || (inst->resources = uri_to_path(inst, fmuResourceLocation)) == NULL) {
        refuse(inst, "fmi2Instantiate", "the resource location %s is not a file URI",
               fmuResourceLocation ? fmuResourceLocation : "(null)");
        destroy(inst);
        return NULL;
    }
    if (load_config(inst, msg, sizeof(msg)) != 0) {
        refuse(inst, "fmi2Instantiate", "%s", msg);
        destroy(inst);
        return NULL;
    }
    guid = (const char *)cvtb_find(&inst->config, "fmu.guid", CVTB_BYTES, &n);
    if (guid == NULL || fmuGUID == NULL || strlen(fmuGUID) != n || strncmp(guid, fmuGUID, n) != 0) {
        refuse(inst, "fmi2Instantiate", "GUID %s is not this FMU's (%.*s)", fmuGUID ? fmuGUID : "(null)",
               guid ? (int)n : 0, guid ? guid : "");
        destroy(inst);
        return NULL;
    }
    if (set_starts(inst) != 0 || inst->backend->create(inst, msg, sizeof(msg)) != 0) {
        refuse(inst, "fmi2Instantiate", "%s", msg);
        destroy(inst);
        return NULL;
    }
    inst->state = STATE_INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c != NULL) destroy((Instance *)c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *inst = (Instance *)c;
    size_t i, k;
    int events = nCategories == 0;
    if (inst == NULL) return fmi2Error;
    if (nCategories > 0 && categories == NULL) return refuse(inst, "fmi2SetDebugLogging", "categories is NULL");
    for (i = 0; i < nCategories; i++) {
        for (k = 0; k < sizeof(CATEGORIES) / sizeof(CATEGORIES[0]); k++)
            if (categories[i] != NULL && strcmp(categories[i], CATEGORIES[k]) == 0) break;
        if (k == sizeof(CATEGORIES) / sizeof(CATEGORIES[0]))
            return refuse(inst, "fmi2SetDebugLogging", "unknown log category %s (known: logEvents, logStatusWarning, "
                          "logStatusDiscard, logStatusError, logStatusFatal, logAll)", categories[i] ? categories[i] : "(null)");
        if (k == 0 || k == 5) events = 1;
    }
    inst->logging = loggingOn ? 1 : 0;
    inst->log_events = events;
    return fmi2OK;
}

static fmi2Status wrong_state(const Instance *inst, const char *call, const char *rule) {
    return refuse(inst, call, "not allowed in %s (%s)", STATE_NAMES[inst->state], rule);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = (Instance *)c;
    (void)toleranceDefined; (void)tolerance;
    if (inst == NULL) return fmi2Error;
    if (inst->state != STATE_INSTANTIATED)
        return wrong_state(inst, "fmi2SetupExperiment", "it must come before fmi2EnterInitializationMode");
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime)))
        return refuse(inst, "fmi2SetupExperiment", "startTime = %g, stopTime = %g: need a finite start before the stop",
                      startTime, stopTime);
    inst->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (inst->state != STATE_INSTANTIATED)
        return wrong_state(inst, "fmi2EnterInitializationMode", "it follows fmi2Instantiate or fmi2Reset, once");
    inst->state = STATE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *inst = (Instance *)c;
    char msg[MSG] = "";
    int i;
    if (inst == NULL) return fmi2Error;
    if (inst->state != STATE_INIT)
        return wrong_state(inst, "fmi2ExitInitializationMode", "it follows fmi2EnterInitializationMode");
    inst->warned = 0;
    if (!inst->outputs_current) {  /* else the model the outputs were read from in initialization mode stays */
        if (inst->built) inst->backend->release(inst);
        inst->built = 0;
        if (inst->backend->initialize(inst, msg, sizeof(msg)) != 0) {
            fail(inst, msg);
            return refuse(inst, "fmi2ExitInitializationMode", "the model cannot be initialised: %s", msg);
        }
    }
    for (i = 0; i < inst->nvars; i++)
        if (inst->vars[i].causality == CAUSALITY_OUTPUT && !isfinite(inst->values[i])) {
            fail(inst, "non-finite initial output");
            return refuse(inst, "fmi2ExitInitializationMode", "the initial output %s = %g is not finite",
                          inst->vars[i].name, inst->values[i]);
        }
    inst->built = 1;
    inst->outputs_current = 0;
    inst->time = inst->start_time;
    inst->state = STATE_STEP;
    return inst->warned ? fmi2Warning : fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (inst->state != STATE_STEP && inst->state != STATE_ERROR)
        return wrong_state(inst, "fmi2Terminate", "it follows initialization");
    inst->state = STATE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (inst->built) inst->backend->release(inst);
    inst->built = 0;
    inst->outputs_current = 0;
    inst_free(inst, inst->failure);
    inst->failure = NULL;
    if (set_starts(inst) != 0) return refuse(inst, "fmi2Reset", "out of memory");
    inst->time = inst->start_time = 0.0;
    inst->state = STATE_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------- get and set */
static fmi2Status check_refs(const Instance *inst, const char *call, const fmi2ValueReference vr[], size_t nvr,
                             const void *values, int type) {
    size_t i;
    if (nvr > 0 && (vr == NULL || values == NULL)) return refuse(inst, call, "NULL value reference or value array");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)inst->nvars)
            return refuse(inst, call, "unknown value reference %u (this FMU has %d variables)", (unsigned)vr[i], inst->nvars);
        if (inst->vars[vr[i]].type != type)
            return refuse(inst, call, "variable %s (value reference %u) is a %s, not a %s", inst->vars[vr[i]].name,
                          (unsigned)vr[i], TYPE_NAMES[inst->vars[vr[i]].type], TYPE_NAMES[type]);
    }
    return fmi2OK;
}

static fmi2Status may_get(const Instance *inst, const char *call) {
    if (inst->state == STATE_INSTANTIATED)
        return wrong_state(inst, call, "values can be read from fmi2EnterInitializationMode on");
    return fmi2OK;
}

static fmi2Status may_set(const Instance *inst, const char *call, const Variable *v) {
    if (v->causality == CAUSALITY_OUTPUT || v->causality == CAUSALITY_LOCAL || v->variability == VARIABILITY_CONSTANT)
        return refuse(inst, call, "%s is %s%s: it cannot be set%s", v->name,
                      v->variability == VARIABILITY_CONSTANT ? "a constant " : "an ", v->variability ==
                      VARIABILITY_CONSTANT ? CAUSALITY_NAMES[v->causality] : CAUSALITY_NAMES[v->causality],
                      v->flags & FLAG_STRUCTURAL ? " (a structural parameter, fixed when the FMU was built: rebuild "
                      "it with cvt-fmu build-fmu --set)" : "");
    if (inst->state == STATE_TERMINATED || inst->state == STATE_ERROR)
        return wrong_state(inst, call, "nothing can be set after fmi2Terminate or a failed initialization");
    if (v->causality == CAUSALITY_PARAMETER && v->variability == VARIABILITY_FIXED && inst->state == STATE_STEP)
        return refuse(inst, call, "%s is a fixed parameter: it can only be set before fmi2ExitInitializationMode",
                      v->name);
    return fmi2OK;
}

/* in initialization mode the outputs are computable on request (FMI 2.0, the initial unknowns): the model is built
   from the parameters and inputs set so far, and built again when one is set after */
static fmi2Status initial_outputs(Instance *inst, const char *call, const fmi2ValueReference vr[], size_t nvr) {
    char msg[MSG] = "";
    size_t i;
    int wanted = 0;
    if (inst->state != STATE_INIT || inst->outputs_current) return fmi2OK;
    for (i = 0; i < nvr; i++) wanted |= inst->vars[vr[i]].causality == CAUSALITY_OUTPUT;
    if (!wanted) return fmi2OK;
    if (inst->built) inst->backend->release(inst);
    inst->built = 0;
    if (inst->backend->initialize(inst, msg, sizeof(msg)) != 0)
        return refuse(inst, call, "the outputs cannot be computed from the values set so far: %s", msg);
    inst->built = 1;
    inst->outputs_current = 1;
    return fmi2OK;
}

static fmi2Status get_numbers(fmi2Component c, const char *call, const fmi2ValueReference vr[], size_t nvr,
                              void *value, int type) {
    Instance *inst = (Instance *)c;
    fmi2Status s;
    size_t i;
    if (inst == NULL) return fmi2Error;
    if ((s = may_get(inst, call)) != fmi2OK || (s = check_refs(inst, call, vr, nvr, value, type)) != fmi2OK
        || (s = initial_outputs(inst, call, vr, nvr)) != fmi2OK) return s;
    if (inst->built && inst->backend->complete != NULL) inst->backend->complete(inst, vr, nvr);
    for (i = 0; i < nvr; i++)  /* a failed model may hold a non-finite output: never hand it over with fmi2OK */
        if (inst->vars[vr[i]].causality == CAUSALITY_OUTPUT && !isfinite(inst->values[vr[i]]))
            return refuse(inst, call, "the output %s is not finite (%s)", inst->vars[vr[i]].name,
                          inst->failure ? inst->failure : "the model failed");
    for (i = 0; i < nvr; i++) {
        double x = inst->values[vr[i]];
        if (type == VAR_REAL) ((fmi2Real *)value)[i] = x;
        else if (type == VAR_INTEGER) ((fmi2Integer *)value)[i] = (fmi2Integer)x;
        else ((fmi2Boolean *)value)[i] = x != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

static fmi2Status set_numbers(fmi2Component c, const char *call, const fmi2ValueReference vr[], size_t nvr,
                              const void *value, int type) {
    Instance *inst = (Instance *)c;
    fmi2Status s;
    size_t i;
    char msg[MSG];
    if (inst == NULL) return fmi2Error;
    if ((s = check_refs(inst, call, vr, nvr, value, type)) != fmi2OK) return s;
    for (i = 0; i < nvr; i++) {  /* all or nothing: check every value first */
        const Variable *v = &inst->vars[vr[i]];
        double x = type == VAR_REAL ? ((const fmi2Real *)value)[i] : type == VAR_INTEGER ?
                   (double)((const fmi2Integer *)value)[i] : (((const fmi2Boolean *)value)[i] ? 1.0 : 0.0);
        if ((s = may_set(inst, call, v)) != fmi2OK) return s;
        if (!check_value(v, x, msg, sizeof(msg))) return refuse(inst, call, "%s (the value is not changed)", msg);
    }
    for (i = 0; i < nvr; i++)
        inst->values[vr[i]] = type == VAR_REAL ? ((const fmi2Real *)value)[i] : type == VAR_INTEGER ?
                              (double)((const fmi2Integer *)value)[i] : (((const fmi2Boolean *)value)[i] ? 1.0 : 0.0);
    if (nvr > 0) inst->outputs_current = 0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_numbers(c, "fmi2GetReal", vr, nvr, value, VAR_REAL);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_numbers(c, "fmi2GetInteger", vr, nvr, value, VAR_INTEGER);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_numbers(c, "fmi2GetBoolean", vr, nvr, value, VAR_BOOLEAN);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_numbers(c, "fmi2SetReal", vr, nvr, value, VAR_REAL);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_numbers(c, "fmi2SetInteger", vr, nvr, value, VAR_INTEGER);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_numbers(c, "fmi2SetBoolean", vr, nvr, value, VAR_BOOLEAN);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance *inst = (Instance *)c;
    fmi2Status s;
    size_t i;
    if (inst == NULL) return fmi2Error;
    if ((s = may_get(inst, "fmi2GetString")) != fmi2OK
        || (s = check_refs(inst, "fmi2GetString", vr, nvr, value, VAR_STRING)) != fmi2OK) return s;
    for (i = 0; i < nvr; i++) value[i] = inst->strings[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance *inst = (Instance *)c;
    fmi2Status s;
    size_t i;
    if (inst == NULL) return fmi2Error;
    if ((s = check_refs(inst, "fmi2SetString", vr, nvr, value, VAR_STRING)) != fmi2OK) return s;
    for (i = 0; i < nvr; i++) {
        if ((s = may_set(inst, "fmi2SetString", &inst->vars[vr[i]])) != fmi2OK) return s;
        if (value[i] == NULL) return refuse(inst, "fmi2SetString", "%s: NULL string", inst->vars[vr[i]].name);
    }
    for (i = 0; i < nvr; i++) {
        char *copy = copy_string(inst, value[i]);
        if (copy == NULL) return refuse(inst, "fmi2SetString", "out of memory");
        inst_free(inst, inst->strings[vr[i]]);
        inst->strings[vr[i]] = copy;
    }
    if (nvr > 0) inst->outputs_current = 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------- stepping */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real dt, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = (Instance *)c;
    char msg[MSG] = "";
    int rc, i;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL) return fmi2Error;
    if (inst->state == STATE_ERROR)
        return refuse(inst, "fmi2DoStep", "the model was not initialised (%s)", inst->failure ? inst->failure : "");
    if (inst->state != STATE_STEP || !inst->built)  /* (a restored state may claim the step mode without a model) */
        return wrong_state(inst, "fmi2DoStep", "steps are taken after fmi2ExitInitializationMode and before fmi2Terminate");
    if (!isfinite(t) || !isfinite(dt) || !(dt > 0.0))
        return refuse(inst, "fmi2DoStep", "currentCommunicationPoint = %g, communicationStepSize = %g: the step must "
                      "be finite and positive", t, dt);
    if (fabs(t - inst->time) > 1e-9 * (1.0 + fabs(t)))
        inst_log(inst, fmi2OK, "logEvents", "fmi2DoStep from t = %.17g s, the FMU is at %.17g s", t, inst->time);
    inst->warned = 0;
    rc = inst->backend->step(inst, t, dt, msg, sizeof(msg));
    if (rc == STEP_DISCARD) {
        inst_log(inst, fmi2Discard, "logStatusDiscard", "t = %g s: step of %g s rejected, state unchanged: %s", t, dt, msg);
        return fmi2Discard;
    }
    if (rc != STEP_OK) return refuse(inst, "fmi2DoStep", "t = %g s: %s", t, msg);
    for (i = 0; i < inst->nvars; i++)
        if (inst->vars[i].causality == CAUSALITY_OUTPUT && !isfinite(inst->values[i])) {
            fail(inst, "a step produced a non-finite output");
            return refuse(inst, "fmi2DoStep", "t = %g s: the output %s = %g is not finite", t, inst->vars[i].name,
                          inst->values[i]);
        }
    inst->time = t + dt;
    return inst->warned ? fmi2Warning : fmi2OK;  /* a step that logged a warning says so */
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return c ? refuse((Instance *)c, "fmi2CancelStep", "not supported (steps are never asynchronous)") : fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return c ? refuse((Instance *)c, "fmi2GetStatus", "not supported (steps are never asynchronous)") : fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (s != fmi2LastSuccessfulTime || value == NULL)
        return refuse(inst, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime is available");
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return c ? refuse((Instance *)c, "fmi2GetIntegerStatus", "no integer status is defined") : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (s != fmi2Terminated || value == NULL) return refuse(inst, "fmi2GetBooleanStatus", "only fmi2Terminated is available");
    *value = fmi2False;  /* the FMU never asks the master to stop */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return c ? refuse((Instance *)c, "fmi2GetStringStatus", "not supported (steps are never asynchronous)") : fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return c ? refuse((Instance *)c, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs is false)")
             : fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return c ? refuse((Instance *)c, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder is 0)")
             : fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return c ? refuse((Instance *)c, "fmi2GetDirectionalDerivative", "not supported "
                      "(providesDirectionalDerivative is false)") : fmi2Error;
}

/* ------------------------------------------------------------------------------------------- FMU state */
#define SNAPSHOT_MAGIC 0x53545643u  /* "CVTS" */
#define SNAPSHOT_VERSION 1u

typedef struct {
    uint32_t magic, guid;
    int nvars, state, built;
    double time, start_time;
    double *values;
    char **strings;
    void *blob;
    size_t blob_size;
} Snapshot;

static uint32_t guid_hash(const Instance *inst) {
    size_t n;
    const char *g = (const char *)cvtb_find(&inst->config, "fmu.guid", CVTB_BYTES, &n);
    return cvtb_crc32((const unsigned char *)g, n);
}

static void free_snapshot(const Instance *inst, Snapshot *s) {
    int i;
    if (s == NULL) return;
    if (s->strings != NULL)
        for (i = 0; i < s->nvars; i++) inst_free(inst, s->strings[i]);
    inst_free(inst, s->strings);
    inst_free(inst, s->values);
    inst_free(inst, s->blob);
    s->magic = 0;
    inst_free(inst, s);
}

static Snapshot *new_snapshot(const Instance *inst) {
    Snapshot *s = (Snapshot *)inst_alloc(inst, sizeof(Snapshot));
    if (s == NULL) return NULL;
    memset(s, 0, sizeof(*s));
    s->magic = SNAPSHOT_MAGIC;
    s->guid = guid_hash(inst);
    s->nvars = inst->nvars;
    s->values = (double *)inst_alloc(inst, inst->nvars * sizeof(double));
    s->strings = (char **)inst_alloc(inst, inst->nvars * sizeof(char *));
    if (s->values == NULL || s->strings == NULL) { free_snapshot(inst, s); return NULL; }
    memset(s->strings, 0, inst->nvars * sizeof(char *));
    return s;
}

static fmi2Status valid_snapshot(const Instance *inst, const char *call, const Snapshot *s) {
    if (s == NULL || s->magic != SNAPSHOT_MAGIC)
        return refuse(inst, call, "the FMU state is not a state of this FMU (or was freed)");
    if (s->guid != guid_hash(inst) || s->nvars != inst->nvars)
        return refuse(inst, call, "the FMU state was saved by another FMU");
    return fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    Snapshot *s;
    char msg[MSG];
    int i;
    if (inst == NULL) return fmi2Error;
    if (FMUstate == NULL) return refuse(inst, "fmi2GetFMUstate", "FMUstate is NULL");
    if (*FMUstate != NULL) {  /* overwrite an earlier state of this FMU */
        if (valid_snapshot(inst, "fmi2GetFMUstate", (Snapshot *)*FMUstate) != fmi2OK) return fmi2Error;
        free_snapshot(inst, (Snapshot *)*FMUstate);
        *FMUstate = NULL;
    }
    if ((s = new_snapshot(inst)) == NULL) return refuse(inst, "fmi2GetFMUstate", "out of memory");
    if (inst->built && inst->backend->complete != NULL) inst->backend->complete(inst, NULL, 0);  /* every output saved */
    s->state = inst->state;
    s->built = inst->built;
    s->time = inst->time;
    s->start_time = inst->start_time;
    memcpy(s->values, inst->values, inst->nvars * sizeof(double));
    for (i = 0; i < inst->nvars; i++)
        if (inst->strings[i] != NULL && (s->strings[i] = copy_string(inst, inst->strings[i])) == NULL) {
            free_snapshot(inst, s);
            return refuse(inst, "fmi2GetFMUstate", "out of memory");
        }
    if (inst->built && inst->backend->get_state(inst, &s->blob, &s->blob_size, msg, sizeof(msg)) != 0) {
        free_snapshot(inst, s);
        return refuse(inst, "fmi2GetFMUstate", "%s", msg);
    }
    *FMUstate = s;
    return fmi2OK;
}

/* do the parameters of the snapshot equal the instance's (then the built model can take the state as it is)? */
static int same_parameters(const Instance *inst, const Snapshot *s) {
    int i;
    for (i = 0; i < inst->nvars; i++) {
        const Variable *v = &inst->vars[i];
        if (v->causality != CAUSALITY_PARAMETER) continue;
        if (v->type == VAR_STRING ? strcmp(inst->strings[i], s->strings[i]) != 0
                                  : memcmp(&inst->values[i], &s->values[i], sizeof(double)) != 0) return 0;
    }
    return 1;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *inst = (Instance *)c;
    const Snapshot *s = (const Snapshot *)FMUstate;
    char msg[MSG] = "";
    int i, rebuild;
    if (inst == NULL) return fmi2Error;
    if (valid_snapshot(inst, "fmi2SetFMUstate", s) != fmi2OK) return fmi2Error;
    rebuild = s->built && !(inst->built && same_parameters(inst, s));
    for (i = 0; i < inst->nvars; i++)
        if (s->strings[i] != NULL) {
            char *copy = copy_string(inst, s->strings[i]);
            if (copy == NULL) return refuse(inst, "fmi2SetFMUstate", "out of memory");
            inst_free(inst, inst->strings[i]);
            inst->strings[i] = copy;
        }
    memcpy(inst->values, s->values, inst->nvars * sizeof(double));
    if ((rebuild || !s->built) && inst->built) {
        inst->backend->release(inst);
        inst->built = 0;
    }
    if (rebuild && inst->backend->initialize(inst, msg, sizeof(msg)) != 0) {
        fail(inst, msg);
        return refuse(inst, "fmi2SetFMUstate", "the model of the saved state cannot be built: %s", msg);
    }
    if (s->built) {
        inst->built = 1;
        if (inst->backend->set_state(inst, s->blob, s->blob_size, msg, sizeof(msg)) != 0) {
            fail(inst, msg);
            return refuse(inst, "fmi2SetFMUstate", "%s", msg);
        }
        memcpy(inst->values, s->values, inst->nvars * sizeof(double));  /* the outputs as they were saved */
    }
    inst->state = s->state;
    inst->time = s->time;
    inst->start_time = s->start_time;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (FMUstate == NULL || *FMUstate == NULL) return fmi2OK;
    if (valid_snapshot(inst, "fmi2FreeFMUstate", (Snapshot *)*FMUstate) != fmi2OK) return fmi2Error;
    free_snapshot(inst, (Snapshot *)*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

/* serialized: u32 magic, version, guid hash, nvars; i32 state, built; f64 time, start; f64 values[nvars];
   for each String variable u32 length + bytes; u64 blob size + blob; u32 CRC-32 of everything before it */
static size_t serialized_size(const Instance *inst, const Snapshot *s) {
    size_t n = 4 * 4 + 2 * 4 + 2 * 8 + 8 * (size_t)s->nvars + 8 + s->blob_size + 4;
    int i;
    for (i = 0; i < inst->nvars; i++)
        if (inst->vars[i].type == VAR_STRING) n += 4 + (s->strings[i] ? strlen(s->strings[i]) : 0);
    return n;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *inst = (Instance *)c;
    if (inst == NULL) return fmi2Error;
    if (size == NULL) return refuse(inst, "fmi2SerializedFMUstateSize", "size is NULL");
    if (valid_snapshot(inst, "fmi2SerializedFMUstateSize", (Snapshot *)FMUstate) != fmi2OK) return fmi2Error;
    *size = serialized_size(inst, (Snapshot *)FMUstate);
    return fmi2OK;
}

static void put(unsigned char **p, const void *data, size_t n) { memcpy(*p, data, n); *p += n; }

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *inst = (Instance *)c;
    const Snapshot *s = (const Snapshot *)FMUstate;
    unsigned char *p = (unsigned char *)serializedState;
    uint32_t head[4], crc;
    int32_t flags[2];
    uint64_t blob = 0;
    int i;
    if (inst == NULL) return fmi2Error;
    if (valid_snapshot(inst, "fmi2SerializeFMUstate", s) != fmi2OK) return fmi2Error;
    if (serializedState == NULL || size != serialized_size(inst, s))
        return refuse(inst, "fmi2SerializeFMUstate", "the buffer must have the size of fmi2SerializedFMUstateSize");
    head[0] = SNAPSHOT_MAGIC; head[1] = SNAPSHOT_VERSION; head[2] = s->guid; head[3] = (uint32_t)s->nvars;
    flags[0] = s->state; flags[1] = s->built;
    put(&p, head, sizeof(head));
    put(&p, flags, sizeof(flags));
    put(&p, &s->time, 8);
    put(&p, &s->start_time, 8);
    put(&p, s->values, 8 * (size_t)s->nvars);
    for (i = 0; i < inst->nvars; i++)
        if (inst->vars[i].type == VAR_STRING) {
            uint32_t n = s->strings[i] ? (uint32_t)strlen(s->strings[i]) : 0;
            put(&p, &n, 4);
            if (n) put(&p, s->strings[i], n);
        }
    blob = s->blob_size;
    put(&p, &blob, 8);
    if (blob) put(&p, s->blob, s->blob_size);
    crc = cvtb_crc32((const unsigned char *)serializedState, (size_t)(p - (unsigned char *)serializedState));
    put(&p, &crc, 4);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    Instance *inst = (Instance *)c;
    const unsigned char *p = (const unsigned char *)serializedState, *end = p + size;
    uint32_t head[4], crc;
    int32_t flags[2];
    uint64_t blob;
    Snapshot *s;
    int i;
    const char *call = "fmi2DeSerializeFMUstate";
    if (inst == NULL) return fmi2Error;
    if (serializedState == NULL || FMUstate == NULL) return refuse(inst, call, "NULL argument");
    if (size < 4 * 4 + 2 * 4 + 16 + 8 + 4) return refuse(inst, call, "the state (%lu bytes) is too short", (unsigned long)size);
    memcpy(&crc, end - 4, 4);
    if (cvtb_crc32(p, size - 4) != crc) return refuse(inst, call, "the state is corrupted (checksum mismatch)");
    memcpy(head, p, sizeof(head));
    p += sizeof(head);
    if (head[0] != SNAPSHOT_MAGIC || head[1] != SNAPSHOT_VERSION)
        return refuse(inst, call, "not a serialized state of a cvt-fmu FMU of this version");
    if (head[2] != guid_hash(inst) || head[3] != (uint32_t)inst->nvars)
        return refuse(inst, call, "the state was saved by another FMU");
    memcpy(flags, p, sizeof(flags));
    p += sizeof(flags);
    if (flags[0] < STATE_INSTANTIATED || flags[0] > STATE_ERROR || (flags[1] != 0 && flags[1] != 1))
        return refuse(inst, call, "the state is malformed");
    if ((size_t)(end - p) < 16 + 8 * (size_t)inst->nvars + 12) return refuse(inst, call, "the state is truncated");
    if ((s = new_snapshot(inst)) == NULL) return refuse(inst, call, "out of memory");
    s->state = flags[0];
    s->built = flags[1];
    memcpy(&s->time, p, 8);
    memcpy(&s->start_time, p + 8, 8);
    p += 16;
    memcpy(s->values, p, 8 * (size_t)inst->nvars);
    p += 8 * (size_t)inst->nvars;
    for (i = 0; i < inst->nvars; i++) {
        const Variable *v = &inst->vars[i];
        if (v->type != VAR_STRING) {
            if (v->causality != CAUSALITY_OUTPUT && !check_value(v, s->values[i], NULL, 0)) {
                free_snapshot(inst, s);
                return refuse(inst, call, "the state holds an invalid value of %s", v->name);
            }
            continue;
        }
        {
            uint32_t n;
            if ((size_t)(end - p) < 4 + 12) { free_snapshot(inst, s); return refuse(inst, call, "the state is truncated"); }
            memcpy(&n, p, 4);
            p += 4;
            if ((size_t)(end - p) < (size_t)n + 12 || (s->strings[i] = (char *)inst_alloc(inst, (size_t)n + 1)) == NULL) {
                free_snapshot(inst, s);
                return refuse(inst, call, "the state is truncated");
            }
            memcpy(s->strings[i], p, n);
            s->strings[i][n] = 0;
            p += n;
        }
    }
    memcpy(&blob, p, 8);
    p += 8;
    if (blob != (uint64_t)(end - 4 - p) || (blob > 0 && (s->blob = inst_alloc(inst, (size_t)blob)) == NULL)) {
        free_snapshot(inst, s);
        return refuse(inst, call, "the state is truncated or malformed");
    }
    if (blob) memcpy(s->blob, p, (size_t)blob);
    s->blob_size = (size_t)blob;
    if (*FMUstate != NULL && valid_snapshot(inst, call, (Snapshot *)*FMUstate) == fmi2OK)
        free_snapshot(inst, (Snapshot *)*FMUstate);
    *FMUstate = s;
    return fmi2OK;
}
