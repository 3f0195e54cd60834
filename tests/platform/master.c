/* A small FMI 2.0 master for the platform tests: loads one FMU binary (dlopen on Linux,
 * LoadLibrary on Windows), runs Co-Simulation or a Model Exchange explicit Euler loop, and
 * prints the requested outputs after every step as "t y1 y2 ..." with 17 significant digits.
 *
 *   master LIB GUID cs|me H N SETS OUTS [--save K FILE] [--load K FILE]
 *
 * SETS: "vr=value,vr=value" set before initialization ("-" for none); OUTS: "vr,vr,...".
 * --save K FILE: after step K, writes the serialized FMU state to FILE (the run goes on).
 * --load K FILE: after initialization, restores the state serialized in FILE and runs steps
 *                K+1..N (CS only).
 * With MASTER_TIMING set, prints the mean wall time per fmi2DoStep to stderr.
 * The exit code is 0 only if every FMI call returned fmi2OK. */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L
#endif
#include <stdarg.h>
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

static lib_t lib;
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
    typedef comp_t (*instantiate_t)(const char *, int, const char *, const char *, const callbacks_t *, int, int);
    typedef status_t (*setup_t)(comp_t, int, double, double, int, double);
    typedef status_t (*comp_fn_t)(comp_t);
    typedef void (*free_t)(comp_t);
    typedef status_t (*reals_t)(comp_t, const vr_t *, size_t, double *);
    typedef status_t (*set_reals_t)(comp_t, const vr_t *, size_t, const double *);
    typedef status_t (*do_step_t)(comp_t, double, double, int);
    typedef status_t (*get_state_t)(comp_t, state_t *);
    typedef status_t (*size_state_t)(comp_t, state_t, size_t *);
    typedef status_t (*ser_t)(comp_t, state_t, char *, size_t);
    typedef status_t (*deser_t)(comp_t, const char *, size_t, state_t *);
    typedef status_t (*vec_t)(comp_t, double *, size_t);
    typedef status_t (*set_vec_t)(comp_t, const double *, size_t);
    typedef status_t (*time_t_)(comp_t, double);
    typedef status_t (*completed_t)(comp_t, int, int *, int *);
    typedef struct { int a, b, c, d, e; double f; } event_info_t;
    typedef status_t (*new_discrete_t)(comp_t, event_info_t *);

    callbacks_t cb = {logger, calloc, free, NULL, NULL};
    vr_t set_vr[MAX_VARS], out_vr[MAX_VARS];
    double set_val[MAX_VARS], y[MAX_VARS];
    size_t n_set, n_out;
    int cs, save_k = -1, load_k = -1, i, n, k0 = 0;
    const char *save_file = NULL, *load_file = NULL;
    double h;
    comp_t c;

    if (argc < 8) {
        fprintf(stderr, "usage: master LIB GUID cs|me H N SETS OUTS [--save K FILE] [--load K FILE]\n");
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
    c = ((instantiate_t)sym("fmi2Instantiate"))("m", cs ? 1 : 0, argv[2], NULL, &cb, 0, 0);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        return 4;
    }
    if (n_set) ok(((set_reals_t)sym("fmi2SetReal"))(c, set_vr, n_set, set_val), "fmi2SetReal");
    ok(((setup_t)sym("fmi2SetupExperiment"))(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    ok(((comp_fn_t)sym("fmi2EnterInitializationMode"))(c), "fmi2EnterInitializationMode");
    ok(((comp_fn_t)sym("fmi2ExitInitializationMode"))(c), "fmi2ExitInitializationMode");

    if (load_file) {
        FILE *f = fopen(load_file, "rb");
        long len;
        char *buf;
        state_t st = NULL;
        if (!f) { fprintf(stderr, "cannot open %s\n", load_file); return 2; }
        fseek(f, 0, SEEK_END);
        len = ftell(f);
        fseek(f, 0, SEEK_SET);
        buf = malloc((size_t)len);
        if (fread(buf, 1, (size_t)len, f) != (size_t)len) { fprintf(stderr, "short read\n"); return 2; }
        fclose(f);
        ok(((deser_t)sym("fmi2DeSerializeFMUstate"))(c, buf, (size_t)len, &st), "fmi2DeSerializeFMUstate");
        ok(((get_state_t)sym("fmi2SetFMUstate"))(c, st), "fmi2SetFMUstate");
        ok(((get_state_t)sym("fmi2FreeFMUstate"))(c, &st), "fmi2FreeFMUstate");
        free(buf);
        k0 = load_k;
    }

    if (cs) {
        do_step_t do_step = (do_step_t)sym("fmi2DoStep");
        reals_t get_real = (reals_t)sym("fmi2GetReal");
        double step_time = 0.0;
        for (i = k0 + 1; i <= n; i++) {
            double t0 = now();
            status_t s = do_step(c, (i - 1) * h, h, 1);
            step_time += now() - t0;
            ok(s, "fmi2DoStep");
            ok(get_real(c, out_vr, n_out, y), "fmi2GetReal");
            print_row(i * h, y, n_out);
            if (i == save_k) {
                state_t st = NULL;
                size_t size = 0;
                char *buf;
                FILE *f = fopen(save_file, "wb");
                ok(((get_state_t)sym("fmi2GetFMUstate"))(c, &st), "fmi2GetFMUstate");
                ok(((size_state_t)sym("fmi2SerializedFMUstateSize"))(c, st, &size), "fmi2SerializedFMUstateSize");
                buf = malloc(size);
                ok(((ser_t)sym("fmi2SerializeFMUstate"))(c, st, buf, size), "fmi2SerializeFMUstate");
                if (!f || fwrite(buf, 1, size, f) != size) { fprintf(stderr, "cannot write %s\n", save_file); return 2; }
                fclose(f);
                free(buf);
                ok(((get_state_t)sym("fmi2FreeFMUstate"))(c, &st), "fmi2FreeFMUstate");
            }
        }
        if (getenv("MASTER_TIMING") && n > k0)
            fprintf(stderr, "seconds per fmi2DoStep: %.6e\n", step_time / (n - k0));
        ok(((comp_fn_t)sym("fmi2Terminate"))(c), "fmi2Terminate");
    } else {
        /* Model Exchange: event iteration once, then explicit Euler on the continuous states. */
        event_info_t ev = {1, 0, 0, 0, 0, 0.0};
        vec_t get_x = (vec_t)sym("fmi2GetContinuousStates");
        vec_t get_dx = (vec_t)sym("fmi2GetDerivatives");
        set_vec_t set_x = (set_vec_t)sym("fmi2SetContinuousStates");
        time_t_ set_time = (time_t_)sym("fmi2SetTime");
        completed_t completed = (completed_t)sym("fmi2CompletedIntegratorStep");
        reals_t get_real = (reals_t)sym("fmi2GetReal");
        double x[16], dx[16];
        size_t nx = (size_t)atoi(getenv("MASTER_NX") ? getenv("MASTER_NX") : "0"), j;
        if (nx == 0 || nx > 16) { fprintf(stderr, "set MASTER_NX to the number of states\n"); return 2; }
        while (ev.a) ok(((new_discrete_t)sym("fmi2NewDiscreteStates"))(c, &ev), "fmi2NewDiscreteStates");
        ok(((comp_fn_t)sym("fmi2EnterContinuousTimeMode"))(c), "fmi2EnterContinuousTimeMode");
        for (i = 1; i <= n; i++) {
            int enter_event = 0, terminate = 0;
            ok(get_x(c, x, nx), "fmi2GetContinuousStates");
            ok(get_dx(c, dx, nx), "fmi2GetDerivatives");
            for (j = 0; j < nx; j++) x[j] += h * dx[j];
            ok(set_time(c, i * h), "fmi2SetTime");
            ok(set_x(c, x, nx), "fmi2SetContinuousStates");
            ok(completed(c, 1, &enter_event, &terminate), "fmi2CompletedIntegratorStep");
            ok(get_real(c, out_vr, n_out, y), "fmi2GetReal");
            print_row(i * h, y, n_out);
        }
        ok(((comp_fn_t)sym("fmi2Terminate"))(c), "fmi2Terminate");
    }
    ((free_t)sym("fmi2FreeInstance"))(c);
    return 0;
}
