/* A small FMI master for the platform tests: loads one FMU binary (dlopen on Linux,
 * LoadLibrary on Windows), runs Co-Simulation or a Model Exchange explicit Euler loop, and
 * prints the requested outputs after every step as "t y1 y2 ..." with 17 significant digits.
 * Compiled as it is, it is an FMI 2.0 master; with -DFMI3, an FMI 3.0 one (the same loops over
 * the version layer below).
 *
 *   master LIB TOKEN cs|me H N SETS OUTS [--save K FILE] [--load K FILE]
 *
 * TOKEN: the GUID (FMI 2.0) or instantiation token (FMI 3.0).
 * SETS: "vr=value,vr=value" set before initialization ("-" for none); OUTS: "vr,vr,...".
 * --save K FILE: after step K, writes the serialized FMU state to FILE (the run goes on).
 * --load K FILE: after initialization, restores the state serialized in FILE and runs steps
 *                K+1..N (CS only).
 * With MASTER_TIMING set (CS), prints nothing to stdout and the mean wall time per step of the
 * loop (doStep and one get of the outputs) to stderr: one clock reading before the loop and one
 * after, so that the clock's own cost (a system call under Wine) does not count.
 * The exit code is 0 only if every FMI call returned OK. */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L
#endif
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *p) { return LoadLibraryExA(p, NULL, LOAD_WITH_ALTERED_SEARCH_PATH); }
static void *lib_sym(lib_t h, const char *n) { return (void *)GetProcAddress(h, n); }
static double now(void)
{
    LARGE_INTEGER c, f;
    QueryPerformanceCounter(&c);
    QueryPerformanceFrequency(&f);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <dlfcn.h>
typedef void *lib_t;
static lib_t lib_open(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t h, const char *n) { return dlsym(h, n); }
#include <time.h>
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
#endif

typedef void *comp_t;
typedef void *state_t;
typedef unsigned int vr_t;
typedef int status_t;

static lib_t lib;
static comp_t c;

static void *sym(const char *name)
{
    void *f = lib_sym(lib, name);
    if (!f) {
        fprintf(stderr, "missing symbol %s\n", name);
        exit(3);
    }
    return f;
}

static void ok(status_t s, const char *what)
{
    if (s != 0) {
        fprintf(stderr, "%s returned %d\n", what, s);
        exit(4);
    }
}

/* Calls the FMU function NAME of type T (declared below) and checks its status. */
#define CALL(T, NAME, ...) ok(((T)sym(NAME))(c, __VA_ARGS__), NAME)

typedef status_t (*comp_fn_t)(comp_t);
typedef status_t (*get_state_t)(comp_t, state_t *);
typedef status_t (*set_state_t)(comp_t, state_t);
typedef status_t (*size_state_t)(comp_t, state_t, size_t *);
typedef status_t (*ser_t)(comp_t, state_t, char *, size_t);
typedef status_t (*deser_t)(comp_t, const char *, size_t, state_t *);
typedef status_t (*vec_t)(comp_t, double *, size_t);
typedef status_t (*set_vec_t)(comp_t, const double *, size_t);
typedef status_t (*time_fn_t)(comp_t, double);

/* The version layer: the names and calls that differ between FMI 2.0 and FMI 3.0. */
#ifdef FMI3
#define FMI(name) "fmi3" name
#define GET_STATE FMI("GetFMUState")
#define SET_STATE FMI("SetFMUState")
#define FREE_STATE FMI("FreeFMUState")
#define STATE_SIZE FMI("SerializedFMUStateSize")
#define SERIALIZE FMI("SerializeFMUState")
#define DESERIALIZE FMI("DeserializeFMUState")
#define GET_DERIVATIVES FMI("GetContinuousStateDerivatives")

static void logger(void *env, status_t s, const char *cat, const char *msg)
{
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", s, cat ? cat : "?", msg ? msg : "");
}

static void fmu_instantiate(const char *token, int cs)
{
    typedef comp_t (*inst_me_t)(const char *, const char *, const char *, bool, bool, void *,
                                void (*)(void *, status_t, const char *, const char *));
    typedef comp_t (*inst_cs_t)(const char *, const char *, const char *, bool, bool, bool, bool,
                                const vr_t *, size_t, void *,
                                void (*)(void *, status_t, const char *, const char *), void *);
    c = cs ? ((inst_cs_t)sym(FMI("InstantiateCoSimulation")))("m", token, NULL, false, false,
                                                               false, false, NULL, 0, NULL,
                                                               logger, NULL)
           : ((inst_me_t)sym(FMI("InstantiateModelExchange")))("m", token, NULL, false, false,
                                                                NULL, logger);
}

static void fmu_set(const vr_t *vr, size_t n, const double *v)
{
    typedef status_t (*t)(comp_t, const vr_t *, size_t, const double *, size_t);
    CALL(t, FMI("SetFloat64"), vr, n, v, n);
}

static void fmu_get(const vr_t *vr, size_t n, double *v)
{
    typedef status_t (*t)(comp_t, const vr_t *, size_t, double *, size_t);
    CALL(t, FMI("GetFloat64"), vr, n, v, n);
}

static void fmu_initialize(void)
{
    typedef status_t (*t)(comp_t, bool, double, double, bool, double);
    CALL(t, FMI("EnterInitializationMode"), false, 0.0, 0.0, false, 0.0);
    ok(((comp_fn_t)sym(FMI("ExitInitializationMode")))(c), FMI("ExitInitializationMode"));
}

static void fmu_do_step(double t, double h)
{
    typedef status_t (*t_)(comp_t, double, double, bool, bool *, bool *, bool *, double *);
    bool event = false, terminate = false, early = false;
    double last = 0.0;
    CALL(t_, FMI("DoStep"), t, h, true, &event, &terminate, &early, &last);
    if (early || last != t + h) {
        fprintf(stderr, "fmi3DoStep returned early at %.17g\n", last);
        exit(4);
    }
}

/* After initialization an FMI 3.0 Model Exchange FMU is in Event Mode. */
static void fmu_enter_continuous_time(void)
{
    typedef status_t (*t)(comp_t, bool *, bool *, bool *, bool *, bool *, double *);
    bool again = true, terminate, nominals, values, next_defined;
    double next;
    while (again)
        CALL(t, FMI("UpdateDiscreteStates"), &again, &terminate, &nominals, &values,
             &next_defined, &next);
    ok(((comp_fn_t)sym(FMI("EnterContinuousTimeMode")))(c), FMI("EnterContinuousTimeMode"));
}

static void fmu_completed_step(void)
{
    typedef status_t (*t)(comp_t, bool, bool *, bool *);
    bool enter_event = false, terminate = false;
    CALL(t, FMI("CompletedIntegratorStep"), true, &enter_event, &terminate);
}

static void fmu_free(void) { ((void (*)(comp_t))sym(FMI("FreeInstance")))(c); }

#else
#define FMI(name) "fmi2" name
#define GET_STATE FMI("GetFMUstate")
#define SET_STATE FMI("SetFMUstate")
#define FREE_STATE FMI("FreeFMUstate")
#define STATE_SIZE FMI("SerializedFMUstateSize")
#define SERIALIZE FMI("SerializeFMUstate")
#define DESERIALIZE FMI("DeSerializeFMUstate")
#define GET_DERIVATIVES FMI("GetDerivatives")

typedef struct {
    void (*logger)(void *, const char *, status_t, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, status_t);
    void *env;
} callbacks_t;

static void logger(void *env, const char *name, status_t s, const char *cat, const char *msg, ...)
{
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name ? name : "?", s, cat ? cat : "?");
    va_start(ap, msg);
    vfprintf(stderr, msg, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static const callbacks_t callbacks = {logger, calloc, free, NULL, NULL};

static void fmu_instantiate(const char *token, int cs)
{
    typedef comp_t (*t)(const char *, int, const char *, const char *, const callbacks_t *, int, int);
    c = ((t)sym(FMI("Instantiate")))("m", cs ? 1 : 0, token, NULL, &callbacks, 0, 0);
}

static void fmu_set(const vr_t *vr, size_t n, const double *v)
{
    typedef status_t (*t)(comp_t, const vr_t *, size_t, const double *);
    CALL(t, FMI("SetReal"), vr, n, v);
}

static void fmu_get(const vr_t *vr, size_t n, double *v)
{
    typedef status_t (*t)(comp_t, const vr_t *, size_t, double *);
    CALL(t, FMI("GetReal"), vr, n, v);
}

static void fmu_initialize(void)
{
    typedef status_t (*t)(comp_t, int, double, double, int, double);
    CALL(t, FMI("SetupExperiment"), 0, 0.0, 0.0, 0, 0.0);
    ok(((comp_fn_t)sym(FMI("EnterInitializationMode")))(c), FMI("EnterInitializationMode"));
    ok(((comp_fn_t)sym(FMI("ExitInitializationMode")))(c), FMI("ExitInitializationMode"));
}

static void fmu_do_step(double t, double h)
{
    typedef status_t (*t_)(comp_t, double, double, int);
    CALL(t_, FMI("DoStep"), t, h, 1);
}

static void fmu_enter_continuous_time(void)
{
    typedef struct { int a, b, c, d, e; double f; } event_info_t;
    typedef status_t (*t)(comp_t, event_info_t *);
    event_info_t ev = {1, 0, 0, 0, 0, 0.0};
    while (ev.a) CALL(t, FMI("NewDiscreteStates"), &ev);
    ok(((comp_fn_t)sym(FMI("EnterContinuousTimeMode")))(c), FMI("EnterContinuousTimeMode"));
}

static void fmu_completed_step(void)
{
    typedef status_t (*t)(comp_t, int, int *, int *);
    int enter_event = 0, terminate = 0;
    CALL(t, FMI("CompletedIntegratorStep"), 1, &enter_event, &terminate);
}

static void fmu_free(void) { ((void (*)(comp_t))sym(FMI("FreeInstance")))(c); }
#endif

/* The serialized state of the instance, written to `file`. */
static void save_state(const char *file)
{
    state_t st = NULL;
    size_t size = 0;
    char *buf;
    FILE *f = fopen(file, "wb");
    CALL(get_state_t, GET_STATE, &st);
    CALL(size_state_t, STATE_SIZE, st, &size);
    buf = malloc(size);
    CALL(ser_t, SERIALIZE, st, buf, size);
    if (!f || fwrite(buf, 1, size, f) != size) { fprintf(stderr, "cannot write %s\n", file); exit(2); }
    fclose(f);
    free(buf);
    CALL(get_state_t, FREE_STATE, &st);
}

/* Restores the state serialized in `file`. */
static void load_state(const char *file)
{
    FILE *f = fopen(file, "rb");
    long len;
    char *buf;
    state_t st = NULL;
    if (!f) { fprintf(stderr, "cannot open %s\n", file); exit(2); }
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)len);
    if (fread(buf, 1, (size_t)len, f) != (size_t)len) { fprintf(stderr, "short read\n"); exit(2); }
    fclose(f);
    CALL(deser_t, DESERIALIZE, buf, (size_t)len, &st);
    CALL(set_state_t, SET_STATE, st);
    CALL(get_state_t, FREE_STATE, &st);
    free(buf);
}

#define MAX_VARS 64

static size_t parse_sets(const char *arg, vr_t *vr, double *val)
{
    size_t n = 0;
    const char *p = arg;
    if (strcmp(arg, "-") == 0) return 0;
    while (*p && n < MAX_VARS) {
        char *end;
        vr[n] = (vr_t)strtoul(p, &end, 10);
        if (*end != '=') { fprintf(stderr, "bad SETS %s\n", arg); exit(2); }
        val[n++] = strtod(end + 1, &end);
        p = (*end == ',') ? end + 1 : end;
    }
    return n;
}

static size_t parse_vrs(const char *arg, vr_t *vr)
{
    size_t n = 0;
    const char *p = arg;
    while (*p && n < MAX_VARS) {
        char *end;
        vr[n++] = (vr_t)strtoul(p, &end, 10);
        p = (*end == ',') ? end + 1 : end;
    }
    return n;
}

static void print_row(double t, const double *y, size_t n)
{
    size_t i;
    printf("%.17g", t);
    for (i = 0; i < n; i++) printf(" %.17g", y[i]);
    printf("\n");
}

int main(int argc, char **argv)
{
    vr_t set_vr[MAX_VARS], out_vr[MAX_VARS];
    double set_val[MAX_VARS], y[MAX_VARS];
    size_t n_set, n_out;
    int cs, save_k = -1, load_k = -1, i, n, k0 = 0;
    const char *save_file = NULL, *load_file = NULL;
    double h;

    if (argc < 8) {
        fprintf(stderr, "usage: master LIB TOKEN cs|me H N SETS OUTS [--save K FILE] [--load K FILE]\n");
        return 2;
    }
    cs = strcmp(argv[3], "cs") == 0;
    h = strtod(argv[4], NULL);
    n = atoi(argv[5]);
    n_set = parse_sets(argv[6], set_vr, set_val);
    n_out = parse_vrs(argv[7], out_vr);
    for (i = 8; i + 2 < argc; i += 3) {
        if (strcmp(argv[i], "--save") == 0) { save_k = atoi(argv[i + 1]); save_file = argv[i + 2]; }
        else if (strcmp(argv[i], "--load") == 0) { load_k = atoi(argv[i + 1]); load_file = argv[i + 2]; }
        else { fprintf(stderr, "unknown option %s\n", argv[i]); return 2; }
    }

    lib = lib_open(argv[1]);
    if (!lib) {
        fprintf(stderr, "cannot load %s\n", argv[1]);
        return 3;
    }
    fmu_instantiate(argv[2], cs);
    if (!c) {
        fprintf(stderr, "instantiation failed\n");
        return 4;
    }
    if (n_set) fmu_set(set_vr, n_set, set_val);
    fmu_initialize();
    if (load_file) {
        load_state(load_file);
        k0 = load_k;
    }

    if (cs) {
        int timing = getenv("MASTER_TIMING") != NULL;
        double t0 = now();
        for (i = k0 + 1; i <= n; i++) {
            fmu_do_step((i - 1) * h, h);
            fmu_get(out_vr, n_out, y);
            if (!timing) print_row(i * h, y, n_out);
            if (i == save_k) save_state(save_file);
        }
        if (timing && n > k0)
            fprintf(stderr, "seconds per doStep and get: %.6e\n", (now() - t0) / (n - k0));
    } else {
        /* Model Exchange: event iteration once, then explicit Euler on the continuous states. */
        double x[16], dx[16];
        size_t nx = (size_t)atoi(getenv("MASTER_NX") ? getenv("MASTER_NX") : "0"), j;
        if (nx == 0 || nx > 16) { fprintf(stderr, "set MASTER_NX to the number of states\n"); return 2; }
        fmu_enter_continuous_time();
        for (i = 1; i <= n; i++) {
            CALL(vec_t, FMI("GetContinuousStates"), x, nx);
            CALL(vec_t, GET_DERIVATIVES, dx, nx);
            for (j = 0; j < nx; j++) x[j] += h * dx[j];
            CALL(time_fn_t, FMI("SetTime"), i * h);
            CALL(set_vec_t, FMI("SetContinuousStates"), x, nx);
            fmu_completed_step();
            fmu_get(out_vr, n_out, y);
            print_row(i * h, y, n_out);
        }
    }
    ok(((comp_fn_t)sym(FMI("Terminate")))(c), FMI("Terminate"));
    fmu_free();
    return 0;
}
