/*
 * The FMI 2.0 co-simulation layer of every cvt-fmu FMU (fmi2.c) and the interface of its model backends:
 * cvt_fmu/_kernel/fmi_backend.c (the dynamics kernel, no Python) and backend_python.c (a Python model in the host's or an
 * embedded interpreter).
 *
 * The layer owns the variables: their values, their declared types, causalities, variabilities and ranges come
 * from the FMU's variable container resources/fmu.cvtb (written by cvt_fmu/fmi/build.py from the model's schema);
 * value reference i is variable i. It checks every call against the FMI state machine and every value against
 * its declaration, logs the reason of every refusal and returns fmi2Error (never fmi2Fatal for a host's mistake).
 * A backend only builds its model from the parameters, steps it with the inputs, writes the outputs and saves and
 * restores its state.
 */
#ifndef CVTFMU_FMU_H
#define CVTFMU_FMU_H

#include <stddef.h>

#include "cvtb.h"
#include "fmi2Functions.h"

enum { VAR_REAL = 0, VAR_INTEGER = 1, VAR_BOOLEAN = 2, VAR_STRING = 3 };
enum { CAUSALITY_PARAMETER = 0, CAUSALITY_INPUT = 1, CAUSALITY_OUTPUT = 2, CAUSALITY_LOCAL = 3 };
enum { VARIABILITY_FIXED = 0, VARIABILITY_TUNABLE = 1, VARIABILITY_CONTINUOUS = 2, VARIABILITY_CONSTANT = 3 };
enum { FLAG_MIN_OPEN = 1, FLAG_MAX_OPEN = 2, FLAG_ALLOW_INF = 4, FLAG_STRUCTURAL = 8 };
enum { STATE_INSTANTIATED, STATE_INIT, STATE_STEP, STATE_TERMINATED, STATE_ERROR };
enum { STEP_OK = 0, STEP_DISCARD = 1, STEP_ERROR = 2 };

typedef struct {
    const char *name;
    int type, causality, variability, flags;
    double start, min, max;
    const int *choices;   /* allowed Integer values (nchoices > 0) */
    int nchoices;
    const char *start_string;
} Variable;

typedef struct Instance Instance;

typedef struct {
    /* at instantiation: read what the resources hold (nothing may depend on parameters yet) */
    int (*create)(Instance *inst, char *msg, size_t len);
    /* at exitInitializationMode: build the model from the parameter values; set the outputs */
    int (*initialize)(Instance *inst, char *msg, size_t len);
    /* advance from t by dt with the inputs; set the outputs; STEP_DISCARD leaves the state unchanged */
    int (*step)(Instance *inst, double t, double dt, char *msg, size_t len);
    /* the model's state as bytes (allocated with inst_alloc), and its restoration into a built model */
    int (*get_state)(Instance *inst, void **blob, size_t *size, char *msg, size_t len);
    int (*set_state)(Instance *inst, const void *blob, size_t size, char *msg, size_t len);
    /* make the outputs among vr[0..nvr) (every output when vr is NULL) current before they are read or saved: a
       backend may leave outputs that are costly and seldom read to be computed then (NULL: it leaves none) */
    void (*complete)(Instance *inst, const fmi2ValueReference *vr, size_t nvr);
    /* drop the built model (reset), and everything at freeInstance */
    void (*release)(Instance *inst);
    void (*destroy)(Instance *inst);
} Backend;

struct Instance {
    fmi2CallbackFunctions cb;
    char *name;
    char *resources;          /* path of the resources folder, without a trailing slash */
    int logging, log_events;  /* debug logging switched on; category logEvents enabled */
    int state, built;         /* FMI state machine; the backend's model exists */
    int outputs_current;      /* in initialization mode: the outputs hold the model of the values set so far */
    int warned;               /* a warning was logged since the call began (the call then answers fmi2Warning) */
    double time, start_time;
    void *config_buffer;
    CvtbFile config;
    int nvars;
    Variable *vars;
    double *values;           /* every variable's value (Integer and Boolean as doubles) */
    char **strings;           /* String values (NULL for other types) */
    const Backend *backend;
    void *model;              /* the backend's data */
    char *failure;            /* why initialization failed (STATE_ERROR) */
};

extern const Backend CVTFMU_BACKEND;  /* the backend this binary is linked with */

void *inst_alloc(const Instance *inst, size_t n);
void inst_free(const Instance *inst, void *p);
/* log a message with a status and category (always for warnings and worse, else when debug logging is on); a
   warning makes the present call answer fmi2Warning */
void inst_log(const Instance *inst, fmi2Status status, const char *category, const char *fmt, ...);
/* the whole file resources/<relative> in a new 8-byte aligned buffer, or NULL with a message */
void *inst_read_resource(const Instance *inst, const char *relative, size_t *size, char *msg, size_t len);
/* index of the variable called name, or -1 */
int inst_find(const Instance *inst, const char *name);

#endif
