/*
 * Backend of the native CVT FMU: the dynamics kernel (cvt_fmu/_kernel) and the design's contact tables, no Python.
 *
 * The kernel's parameters, inputs and outputs (cvt_kernel.h) are found among the FMU's variables by name when the
 * FMU is instantiated, so that the two declarations cannot drift apart unnoticed. The variable container carries
 * the design scalars (block cvt.design, named by cvt.design_names) and the file name of the tables in resources/
 * (cvt.tables).
 */
#include "cvt_kernel.h"
#include "fmu.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    void *tables;
    size_t tables_size;
    const double *design;
    const double *clamping;  /* the capacity table of clamping mode 3 (config block cvt.clamping), or NULL */
    size_t clamping_size;
    int parameter[CVT_N_PARAMETER], input[CVT_N_INPUT], output[CVT_N_OUTPUT], speed, ratio;
    CvtModel *model;
    CvtStep *last;           /* the last step, for its deferred outputs (cvt_kernel.h: CVT_DEFERRED) */
    int deferred[CVT_N_OUTPUT], n_deferred;  /* their kernel output indices */
    double state[CVT_N_STATE], inputs[CVT_N_INPUT], outputs[CVT_N_OUTPUT];
} CvtData;

static int map_variables(Instance *inst, CvtData *d, int kind, int n, int *index, int causality, char *msg, size_t len) {
    int i;
    for (i = 0; i < n; i++) {
        const char *name = cvt_layout(kind, i);
        int k = inst_find(inst, name);
        /* a structural parameter of the design is a constant of the native FMU; a kernel parameter never is */
        if (k < 0 || inst->vars[k].causality != causality) {
            snprintf(msg, len, "the FMU has no %s %s that the dynamics kernel needs (built by another version)",
                     causality == CAUSALITY_PARAMETER ? "parameter" : causality == CAUSALITY_INPUT ? "input" : "output",
                     name);
            return 1;
        }
        index[i] = k;
    }
    (void)d;
    return 0;
}

static int cvt_create(Instance *inst, char *msg, size_t len) {
    CvtData *d = (CvtData *)inst_alloc(inst, sizeof(CvtData));
    size_t n, n_design;
    const char *tables, *names;
    char path[256];
    if (d == NULL) { snprintf(msg, len, "out of memory"); return 1; }
    memset(d, 0, sizeof(*d));
    inst->model = d;
    if (map_variables(inst, d, CVT_LAYOUT_PARAMETER, CVT_N_PARAMETER, d->parameter, CAUSALITY_PARAMETER, msg, len)
        || map_variables(inst, d, CVT_LAYOUT_INPUT, CVT_N_INPUT, d->input, CAUSALITY_INPUT, msg, len)
        || map_variables(inst, d, CVT_LAYOUT_OUTPUT, CVT_N_OUTPUT, d->output, CAUSALITY_OUTPUT, msg, len))
        return 1;
    {   /* the outputs the kernel may leave until they are read (each one an output: its compiler checked) */
        const char *name;
        while ((name = cvt_layout(CVT_LAYOUT_DEFERRED, d->n_deferred)) != NULL) {
            int i = 0;
            while (strcmp(cvt_layout(CVT_LAYOUT_OUTPUT, i), name) != 0) i++;
            d->deferred[d->n_deferred++] = i;
        }
    }
    d->speed = inst_find(inst, "initial_input_speed_rad_s");
    d->ratio = inst_find(inst, "initial_ideal_ratio");
    if (d->speed < 0 || d->ratio < 0) { snprintf(msg, len, "the FMU has no initial speed and ratio parameters"); return 1; }
    d->design = (const double *)cvtb_find(&inst->config, "cvt.design", CVTB_FLOAT64, &n_design);
    names = (const char *)cvtb_find(&inst->config, "cvt.design_names", CVTB_BYTES, &n);
    if (d->design == NULL || n_design != CVT_N_DESIGN || !cvt_layout_matches(CVT_LAYOUT_DESIGN, names, n)) {
        snprintf(msg, len, "the FMU's design scalars do not match this kernel (built by another version)");
        return 1;
    }
    d->clamping = (const double *)cvtb_find(&inst->config, "cvt.clamping", CVTB_FLOAT64, &d->clamping_size);
    tables = (const char *)cvtb_find(&inst->config, "cvt.tables", CVTB_BYTES, &n);
    if (tables == NULL || n == 0 || n >= sizeof(path)) { snprintf(msg, len, "the FMU names no contact tables"); return 1; }
    memcpy(path, tables, n);
    path[n] = 0;
    if ((d->tables = inst_read_resource(inst, path, &d->tables_size, msg, len)) == NULL) return 1;
    {   /* the tables' checksum, once: every initialization opens them again without it (cvt_kernel.h) */
        CvtbFile f;
        char err[200];
        if (cvtb_open(&f, d->tables, d->tables_size, 1, err, sizeof(err)) != 0) {
            snprintf(msg, len, "contact tables %s: %s", path, err);
            return 1;
        }
    }
    if ((d->model = (CvtModel *)inst_alloc(inst, cvt_model_size())) == NULL
        || (d->last = (CvtStep *)inst_alloc(inst, cvt_step_size())) == NULL) {
        snprintf(msg, len, "out of memory");
        return 1;
    }
    return 0;
}

static void cvt_outputs(Instance *inst, CvtData *d) {
    int i;
    for (i = 0; i < CVT_N_OUTPUT; i++) inst->values[d->output[i]] = d->outputs[i];
}

static int cvt_initialize(Instance *inst, char *msg, size_t len) {
    CvtData *d = (CvtData *)inst->model;
    double p[CVT_N_PARAMETER];
    int i;
    for (i = 0; i < CVT_N_PARAMETER; i++) p[i] = inst->values[d->parameter[i]];
    if (cvt_model_init(d->model, d->tables, d->tables_size, d->design, p, d->clamping,
                       d->clamping ? d->clamping_size : 0, msg, (int)len) != 0) return 1;
    cvt_initial_state(d->model, d->state, inst->values[d->speed], inst->values[d->ratio]);
    for (i = 0; i < CVT_N_INPUT; i++) d->inputs[i] = inst->values[d->input[i]];
    cvt_step_reset(d->last);  /* nothing deferred yet (the first step's comes with it) */
    if (cvt_step(d->model, d->state, d->inputs, 0.0, d->outputs, NULL, msg, (int)len) != 0) return 1;
    cvt_outputs(inst, d);
    return 0;
}

static int cvt_do_step(Instance *inst, double t, double dt, char *msg, size_t len) {
    CvtData *d = (CvtData *)inst->model;
    double before[CVT_N_OUTPUT];
    int i;
    for (i = 0; i < CVT_N_INPUT; i++) d->inputs[i] = inst->values[d->input[i]];
    memcpy(before, d->outputs, sizeof(before));
    if (cvt_step(d->model, d->state, d->inputs, dt, d->outputs, d->last, msg, (int)len) != 0) return STEP_DISCARD;
    cvt_outputs(inst, d);
    if (cvt_notice(before, d->outputs, d->inputs, msg, (int)len))
        inst_log(inst, fmi2Warning, "logStatusWarning", "t = %g s: %s", t + dt, msg);
    return STEP_OK;
}

static int cvt_get_state(Instance *inst, void **blob, size_t *size, char *msg, size_t len) {
    CvtData *d = (CvtData *)inst->model;
    if ((*blob = inst_alloc(inst, sizeof(d->state))) == NULL) { snprintf(msg, len, "out of memory"); return 1; }
    memcpy(*blob, d->state, sizeof(d->state));
    *size = sizeof(d->state);
    return 0;
}

static int cvt_set_state(Instance *inst, const void *blob, size_t size, char *msg, size_t len) {
    CvtData *d = (CvtData *)inst->model;
    double s[CVT_N_STATE];
    int i;
    if (size != sizeof(s)) { snprintf(msg, len, "the saved model state has %lu bytes, not %lu", (unsigned long)size,
                                      (unsigned long)sizeof(s)); return 1; }
    memcpy(s, blob, sizeof(s));
    for (i = 0; i < CVT_N_STATE; i++)
        if (!isfinite(s[i])) { snprintf(msg, len, "the saved model state is not finite"); return 1; }
    memcpy(d->state, s, sizeof(s));
    cvt_step_reset(d->last);  /* the layer restores the outputs saved with the state */
    return 0;
}

/* the deferred outputs of the last step, when one of them is read (vr NULL: any) and they are not computed yet */
static void cvt_complete(Instance *inst, const fmi2ValueReference *vr, size_t nvr) {
    CvtData *d = (CvtData *)inst->model;
    size_t i;
    int k, wanted = vr == NULL;
    for (i = 0; i < nvr && !wanted; i++)
        for (k = 0; k < d->n_deferred; k++) wanted |= (int)vr[i] == d->output[d->deferred[k]];
    if (wanted && cvt_deferred(d->model, d->last, d->outputs))
        for (k = 0; k < d->n_deferred; k++) inst->values[d->output[d->deferred[k]]] = d->outputs[d->deferred[k]];
}

static void cvt_release(Instance *inst) { (void)inst; }

static void cvt_destroy(Instance *inst) {
    CvtData *d = (CvtData *)inst->model;
    if (d == NULL) return;
    inst_free(inst, d->tables);
    inst_free(inst, d->model);
    inst_free(inst, d->last);
    inst_free(inst, d);
    inst->model = NULL;
}

const Backend CVTFMU_BACKEND = {cvt_create, cvt_initialize, cvt_do_step, cvt_get_state, cvt_set_state, cvt_complete,
                                cvt_release, cvt_destroy};
