/*
 * A small FMI 2.0 co-simulation host in C, for the tests (tests/test_native_fmu.py): it loads an extracted FMU's
 * binary with dlopen, with no Python in the process, and either runs it or attacks it.
 *
 *   fmi_host run  DIR IDENTIFIER GUID TYPES CAUSALITIES VR_TORQUE VR_LOAD VR_RATIO VR_SPEED VR_RESIDUAL VR_ENERGY
 *                 SECONDS [STEP]
 *       1800 s (or SECONDS) at 10 ms with constant torque and load speed and a ratio ramp; halfway the state is
 *       saved, serialized, and later restored (also into a second, fresh instance) and the rerun compared
 *       bit for bit; prints "ok <steps> <seconds of wall time per step> <speed> <residual> <energy>".
 *   fmi_host fuzz DIR IDENTIFIER GUID TYPES CAUSALITIES
 *       NaN, +-inf, +-1e30 and 0 on every variable before and after initialization; steps of 0, -0.01, 10 and
 *       1000 s; calls out of order; a bad state blob; 50 instances. Prints "ok <calls> <refused>" unless a
 *       non-finite output came with fmi2OK or fmi2Fatal was answered (then "FAIL ...", exit 1).
 * TYPES is one letter per value reference (R, I, B, S), CAUSALITIES one of p (parameter), i, o, l (local).
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2FunctionTypes.h"

#define F(name) static name##TYPE *name;
F(fmi2Instantiate) F(fmi2FreeInstance) F(fmi2SetupExperiment) F(fmi2EnterInitializationMode)
F(fmi2ExitInitializationMode) F(fmi2Terminate) F(fmi2Reset) F(fmi2GetReal) F(fmi2SetReal) F(fmi2GetInteger)
F(fmi2SetInteger) F(fmi2GetBoolean) F(fmi2SetBoolean) F(fmi2DoStep) F(fmi2GetFMUstate) F(fmi2SetFMUstate)
F(fmi2FreeFMUstate) F(fmi2SerializedFMUstateSize) F(fmi2SerializeFMUstate) F(fmi2DeSerializeFMUstate)
F(fmi2GetRealStatus) F(fmi2GetBooleanStatus)
#undef F

static int quiet = 1, fatal = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env; (void)name;
    if (status == fmi2Fatal) fatal++;
    if (!quiet) printf("  log [%d %s] %s\n", (int)status, category ? category : "", message);
}

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
static char uri[4200], guid[256];

static void load(const char *dir, const char *identifier) {
    char path[4096];
    void *lib;
    snprintf(path, sizeof(path), "%s/binaries/linux64/%s.so", dir, identifier);
    if ((lib = dlopen(path, RTLD_NOW | RTLD_LOCAL)) == NULL) { fprintf(stderr, "dlopen: %s\n", dlerror()); exit(2); }
#define F(name) if ((*(void **)&name = dlsym(lib, #name)) == NULL) { fprintf(stderr, "no %s\n", #name); exit(2); }
    F(fmi2Instantiate) F(fmi2FreeInstance) F(fmi2SetupExperiment) F(fmi2EnterInitializationMode)
    F(fmi2ExitInitializationMode) F(fmi2Terminate) F(fmi2Reset) F(fmi2GetReal) F(fmi2SetReal) F(fmi2GetInteger)
    F(fmi2SetInteger) F(fmi2GetBoolean) F(fmi2SetBoolean) F(fmi2DoStep) F(fmi2GetFMUstate) F(fmi2SetFMUstate)
    F(fmi2FreeFMUstate) F(fmi2SerializedFMUstateSize) F(fmi2SerializeFMUstate) F(fmi2DeSerializeFMUstate)
    F(fmi2GetRealStatus) F(fmi2GetBooleanStatus)
#undef F
    snprintf(uri, sizeof(uri), "file://%s/resources", dir);
}

static fmi2Component instance(const char *name) {
    fmi2Component c = fmi2Instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2True);
    if (c == NULL) { fprintf(stderr, "fmi2Instantiate failed\n"); exit(3); }
    return c;
}

static int check(fmi2Status s, const char *what) {
    if (s != fmi2OK) { fprintf(stderr, "%s: status %d\n", what, (int)s); exit(4); }
    return 0;
}

static double wall(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* ------------------------------------------------------------------------------------------------- run */
static void inputs(fmi2Component c, const fmi2ValueReference *vr, long k) {  /* a function of the step index */
    double v[3] = {20.0, 209.4, 1.0 + 0.4 * sin(k / 6000.0)};
    check(fmi2SetReal(c, vr, 3, v), "fmi2SetReal");
}

static int run(int argc, char **argv) {
    fmi2ValueReference in[3], out[3];
    double seconds, dt, t = 0.0, y[3], again[3], began, per_step;
    long n, k, half;
    fmi2Component c, fresh;
    fmi2FMUstate state = NULL, restored = NULL;
    size_t size;
    fmi2Byte *blob = NULL;
    if (argc < 14) return 2;
    in[0] = atoi(argv[7]); in[1] = atoi(argv[8]); in[2] = atoi(argv[9]);
    out[0] = atoi(argv[10]); out[1] = atoi(argv[11]); out[2] = atoi(argv[12]);
    seconds = atof(argv[13]);
    dt = argc > 14 ? atof(argv[14]) : 0.01;
    n = (long)(seconds / dt + 0.5);
    half = n / 2;
    c = instance("run");
    check(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "setup");
    check(fmi2EnterInitializationMode(c), "enter");
    inputs(c, in, 0);
    check(fmi2ExitInitializationMode(c), "exit");
    began = wall();
    for (k = 0; k < n; k++) {
        if (k == half) {
            check(fmi2GetFMUstate(c, &state), "getFMUstate");
            check(fmi2SerializedFMUstateSize(c, state, &size), "size");
            blob = (fmi2Byte *)malloc(size);
            check(fmi2SerializeFMUstate(c, state, blob, size), "serialize");
        }
        inputs(c, in, k);
        check(fmi2DoStep(c, t, dt, fmi2True), "doStep");
        t += dt;
    }
    per_step = (wall() - began) / n;
    check(fmi2GetReal(c, out, 3, y), "getReal");
    /* back to the middle, and again to the end: bit for bit */
    check(fmi2SetFMUstate(c, state), "setFMUstate");
    for (k = half, t = half * dt; k < n; k++, t += dt) {
        inputs(c, in, k);
        check(fmi2DoStep(c, t, dt, fmi2True), "doStep (again)");
    }
    check(fmi2GetReal(c, out, 3, again), "getReal");
    if (memcmp(y, again, sizeof(y)) != 0) { printf("FAIL rollback differs\n"); return 1; }
    /* the serialized state in a fresh instance */
    fresh = instance("fresh");
    check(fmi2DeSerializeFMUstate(fresh, blob, size, &restored), "deserialize");
    check(fmi2SetFMUstate(fresh, restored), "setFMUstate (fresh)");
    for (k = half, t = half * dt; k < n; k++, t += dt) {
        inputs(fresh, in, k);
        check(fmi2DoStep(fresh, t, dt, fmi2True), "doStep (fresh)");
    }
    check(fmi2GetReal(fresh, out, 3, again), "getReal");
    if (memcmp(y, again, sizeof(y)) != 0) { printf("FAIL fresh instance differs\n"); return 1; }
    check(fmi2FreeFMUstate(c, &state), "free state");
    check(fmi2FreeFMUstate(fresh, &restored), "free state");
    check(fmi2Terminate(c), "terminate");
    fmi2FreeInstance(c);
    fmi2FreeInstance(fresh);
    free(blob);
    printf("ok %ld %.3e %.17g %.17g %.17g\n", n, per_step, y[0], y[1], y[2]);
    return fatal ? 1 : 0;
}

/* ------------------------------------------------------------------------------------------------- fuzz */
static const char *types, *causes;
static long calls = 0, refused = 0;

static void count(fmi2Status s) {
    calls++;
    if (s != fmi2OK) refused++;
    if (s == fmi2Fatal) { printf("FAIL fmi2Fatal answered\n"); exit(1); }
}

/* every output readable and finite whenever the FMU says OK */
static void outputs_finite(fmi2Component c, const char *when) {
    fmi2ValueReference vr;
    for (vr = 0; types[vr]; vr++) {
        double x;
        fmi2Status s;
        if (types[vr] != 'R') continue;
        s = fmi2GetReal(c, &vr, 1, &x);
        count(s);
        if (s == fmi2OK && !isfinite(x) && causes[vr] == 'o') {
            printf("FAIL output %u = %g with fmi2OK %s\n", (unsigned)vr, x, when);
            exit(1);
        }
    }
}

static void hammer(fmi2Component c) {
    static const double bad[] = {NAN, INFINITY, -INFINITY, 1e30, -1e30, 0.0};
    fmi2ValueReference vr;
    size_t k;
    for (vr = 0; types[vr]; vr++)
        for (k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
            if (types[vr] == 'R') count(fmi2SetReal(c, &vr, 1, &bad[k]));
            if (types[vr] == 'I') { fmi2Integer i = k % 2 ? 2147483647 : -1; count(fmi2SetInteger(c, &vr, 1, &i)); }
            if (types[vr] == 'B') { fmi2Boolean b = (fmi2Boolean)k; count(fmi2SetBoolean(c, &vr, 1, &b)); }
        }
    vr = 100000;  /* an unknown value reference, twice */
    {
        double x;
        count(fmi2GetReal(c, &vr, 1, &x));
        count(fmi2GetReal(c, &vr, 1, &x));
        count(fmi2SetReal(c, &vr, 1, &x));
    }
}

static int fuzz(char **argv) {
    static const double steps[] = {0.0, -0.01, 10.0, 1000.0, NAN, 0.01};
    fmi2Component c, many[50];
    fmi2FMUstate state = NULL;
    fmi2Byte junk[64];
    size_t k;
    int i;
    double t = 0.0;
    types = argv[5];
    causes = argv[6];
    c = instance("fuzz");
    /* out of order */
    count(fmi2DoStep(c, 0.0, 0.01, fmi2True));
    count(fmi2ExitInitializationMode(c));
    count(fmi2Terminate(c));
    hammer(c);
    count(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    count(fmi2EnterInitializationMode(c));
    count(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    hammer(c);
    count(fmi2ExitInitializationMode(c));
    outputs_finite(c, "after initialization");
    hammer(c);
    for (k = 0; k < sizeof(steps) / sizeof(steps[0]); k++) {
        fmi2Status s = fmi2DoStep(c, t, steps[k], fmi2True);
        count(s);
        if (s == fmi2OK) t += steps[k];
        outputs_finite(c, "after a step");
    }
    for (i = 0; i < 200; i++) {  /* random steps with random inputs */
        fmi2ValueReference vr = (fmi2ValueReference)(rand() % (int)strlen(types));
        double x = (rand() / (double)RAND_MAX - 0.5) * pow(10.0, rand() % 8), dt = 0.001 + 0.05 * rand() / RAND_MAX;
        if (types[vr] == 'R') count(fmi2SetReal(c, &vr, 1, &x));
        {
            fmi2Status s = fmi2DoStep(c, t, dt, fmi2True);
            count(s);
            if (s == fmi2OK) t += dt;
        }
        outputs_finite(c, "after a random step");
    }
    memset(junk, 0x5a, sizeof(junk));
    count(fmi2DeSerializeFMUstate(c, junk, sizeof(junk), &state));
    count(fmi2DeSerializeFMUstate(c, junk, 3, &state));
    count(fmi2SetFMUstate(c, NULL));
    count(fmi2Terminate(c));
    count(fmi2DoStep(c, t, 0.01, fmi2True));
    hammer(c);
    count(fmi2Reset(c));
    count(fmi2EnterInitializationMode(c));
    count(fmi2ExitInitializationMode(c));
    count(fmi2DoStep(c, 0.0, 0.01, fmi2True));
    fmi2FreeInstance(c);
    for (i = 0; i < 50; i++) {
        many[i] = instance("many");
        count(fmi2SetupExperiment(many[i], fmi2False, 0.0, 0.0, fmi2False, 0.0));
        count(fmi2EnterInitializationMode(many[i]));
        count(fmi2ExitInitializationMode(many[i]));
        count(fmi2DoStep(many[i], 0.0, 0.01, fmi2True));
    }
    for (i = 0; i < 50; i++) fmi2FreeInstance(many[i]);
    fmi2FreeInstance(NULL);
    printf("ok %ld %ld\n", calls, refused);
    return fatal ? 1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: fmi_host run|fuzz DIR IDENTIFIER GUID TYPES CAUSALITIES ...\n");
        return 2;
    }
    quiet = getenv("FMI_HOST_VERBOSE") == NULL;
    snprintf(guid, sizeof(guid), "%s", argv[4]);
    load(argv[2], argv[3]);
    if (strcmp(argv[1], "run") == 0) return run(argc, argv);
    if (strcmp(argv[1], "fuzz") == 0) return fuzz(argv);
    return 2;
}
