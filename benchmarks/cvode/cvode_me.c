/*
 * (i) A native Model Exchange master over an FMI 2.0 shared library, integrated by SUNDIALS
 * CVODE (6.x): BDF, Newton iteration (CVODE's default nonlinear solver), dense direct linear
 * solver, the Jacobian either from fmi2GetDirectionalDerivative (one call per column) or from
 * CVODE's internal difference quotients. rtol from the command line, atol_i = rtol * nominal_i
 * with the nominals of fmi2GetNominalsOfContinuousStates, as OMSimulator and Dymola set them.
 *
 * One configuration per invocation (benchmarks/python/cvode_runs.py supplies the scenario and
 * the value references from modelDescription.xml):
 *
 *   cvode_me --lib SO --guid GUID --resources URI --t-end T --rtol R --h-out H --jac fmu|dq
 *            --states VR,VR,.. --derivatives VR,VR,.. [--set VR=VALUE ...] [--reps N]
 *            [--traj FILE] [--sample H]
 *
 * --h-out 0 integrates to t_end in one CVode call (no output grid); --sample H then adds one
 * untimed run with the same steps that samples them on the grid of step H, for the error.
 * The library is loaded once; each timed run instantiates, sets the parameters, initializes,
 * integrates and frees, as the Co-Simulation loop of group b does. Runs: one warm-up, then at
 * least N and, for fast cases, more until 0.3 s have been spent (at most 1000), as
 * benchmarks::time_runs. The states of every output point (the start included) of the last run
 * (or of the sampled run) go to FILE as raw little-endian f64 rows. Prints one JSON object:
 * the wall times (CLOCK_MONOTONIC) and the counts of the last run.
 *
 * The models have no event indicators and no time events; the master checks that and stops
 * otherwise, rather than handling events it cannot test.
 */
#define _POSIX_C_SOURCE 199309L

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

/* The few FMI 2.0 types this master needs (fmi2TypesPlatform.h, fmi2FunctionTypes.h). */
typedef void *fmi2Component;
typedef int fmi2Status; /* 0 = fmi2OK, 1 = fmi2Warning */
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;
enum { fmi2ModelExchange = 0 };

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    fmi2Boolean newDiscreteStatesNeeded;
    fmi2Boolean terminateSimulation;
    fmi2Boolean nominalsOfContinuousStatesChanged;
    fmi2Boolean valuesOfContinuousStatesChanged;
    fmi2Boolean nextEventTimeDefined;
    double nextEventTime;
} fmi2EventInfo;

typedef struct {
    fmi2Component (*instantiate)(const char *, int, const char *, const char *,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*free_instance)(fmi2Component);
    fmi2Status (*setup_experiment)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean,
                                   double);
    fmi2Status (*enter_init)(fmi2Component);
    fmi2Status (*exit_init)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
    fmi2Status (*new_discrete_states)(fmi2Component, fmi2EventInfo *);
    fmi2Status (*enter_continuous)(fmi2Component);
    fmi2Status (*set_time)(fmi2Component, double);
    fmi2Status (*set_states)(fmi2Component, const double *, size_t);
    fmi2Status (*get_states)(fmi2Component, double *, size_t);
    fmi2Status (*get_nominals)(fmi2Component, double *, size_t);
    fmi2Status (*get_derivatives)(fmi2Component, double *, size_t);
    fmi2Status (*directional_derivative)(fmi2Component, const fmi2ValueReference *, size_t,
                                         const fmi2ValueReference *, size_t, const double *,
                                         double *);
} Api;

#define MAX_N 16
#define MAX_SET 64
#define MAX_RUNS 1000

/* One configuration (the command line). */
typedef struct {
    const char *lib, *guid, *resources, *traj;
    double t_end, rtol, h_out, sample_h;
    int fmu_jac, reps;
    size_t n;
    fmi2ValueReference states[MAX_N], derivatives[MAX_N];
    size_t n_set;
    fmi2ValueReference set_vr[MAX_SET];
    double set_value[MAX_SET];
} Config;

/* What one run hands to the callbacks, and its counts. */
typedef struct {
    const Api *api;
    fmi2Component c;
    const Config *cfg;
    long rhs_calls, jac_calls, dirder_calls;
    int failed;
} Run;

static void die(const char *what) {
    printf("{\"error\": \"%s\"}\n", what);
    exit(1);
}

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...) {
    (void)env;
    fprintf(stderr, "[%s] %d %s: %s\n", name ? name : "", status, category ? category : "",
            message ? message : "");
}

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing symbol %s\n", name);
        die("missing FMI symbol");
    }
    return p;
}

/* Function pointers are assigned from dlsym's void * through memcpy: ISO C has no
 * conversion between the two, POSIX guarantees the representation. */
#define LOAD(field, name)                                                                      \
    do {                                                                                       \
        void *p_ = sym(lib, name);                                                             \
        memcpy(&api->field, &p_, sizeof p_);                                                   \
    } while (0)

static void load(Api *api, const char *path) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        die("dlopen failed");
    }
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(free_instance, "fmi2FreeInstance");
    LOAD(setup_experiment, "fmi2SetupExperiment");
    LOAD(enter_init, "fmi2EnterInitializationMode");
    LOAD(exit_init, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(set_real, "fmi2SetReal");
    LOAD(new_discrete_states, "fmi2NewDiscreteStates");
    LOAD(enter_continuous, "fmi2EnterContinuousTimeMode");
    LOAD(set_time, "fmi2SetTime");
    LOAD(set_states, "fmi2SetContinuousStates");
    LOAD(get_states, "fmi2GetContinuousStates");
    LOAD(get_nominals, "fmi2GetNominalsOfContinuousStates");
    LOAD(get_derivatives, "fmi2GetDerivatives");
    LOAD(directional_derivative, "fmi2GetDirectionalDerivative");
}

/* y' = f(t, y): the FMU's derivatives at (t, y). */
static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *data) {
    Run *r = data;
    const Api *a = r->api;
    size_t n = r->cfg->n;
    r->rhs_calls++;
    if (a->set_time(r->c, t) > 1 || a->set_states(r->c, N_VGetArrayPointer(y), n) > 1 ||
        a->get_derivatives(r->c, N_VGetArrayPointer(ydot), n) > 1) {
        r->failed = 1;
        return -1; /* unrecoverable */
    }
    return 0;
}

/* The dense Jacobian column by column from fmi2GetDirectionalDerivative with unit seeds. */
static int jacobian(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *data,
                    N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) {
    (void)fy, (void)tmp1, (void)tmp2, (void)tmp3;
    Run *r = data;
    const Api *a = r->api;
    const Config *cfg = r->cfg;
    size_t n = cfg->n;
    double seed[MAX_N] = {0};
    r->jac_calls++;
    if (a->set_time(r->c, t) > 1 || a->set_states(r->c, N_VGetArrayPointer(y), n) > 1) {
        r->failed = 1;
        return -1;
    }
    for (size_t j = 0; j < n; j++) {
        seed[j] = 1.0;
        r->dirder_calls++;
        if (a->directional_derivative(r->c, cfg->derivatives, n, cfg->states, n, seed,
                                      SUNDenseMatrix_Column(J, (sunindextype)j)) > 1) {
            r->failed = 1;
            return -1;
        }
        seed[j] = 0.0;
    }
    return 0;
}

/* CVODE's counts of the last run. */
typedef struct {
    long steps, rhs_evals, lin_rhs_evals, jac_evals, lin_setups, nonlin_iters,
        nonlin_conv_fails, err_test_fails;
} Stats;

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One simulation from instantiation to freeing the instance; the states of every output point
 * into out (n_out rows). With sample_h > 0 (for a run to t_end only, whose first CVode call
 * sees tout = t_end and so chooses a larger initial step than a run on a grid does), the same
 * steps as that run, sampled on the grid of step sample_h (n_out rows) for its error.
 * Returns NULL, or a message on failure. */
static const char *simulate(const Api *a, const Config *cfg, SUNContext ctx, double sample_h,
                            double *out, size_t n_out, Run *r, Stats *st) {
    static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const char *err = NULL;
    size_t n = cfg->n;
    double nominal[MAX_N];
    void *mem = NULL;
    N_Vector y = NULL, atol = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    fmi2EventInfo ev;

    memset(r, 0, sizeof *r);
    r->api = a;
    r->cfg = cfg;
    r->c = a->instantiate("cvode", fmi2ModelExchange, cfg->guid, cfg->resources, &callbacks, 0,
                          0);
    if (!r->c)
        return "fmi2Instantiate failed";
    if (cfg->n_set && a->set_real(r->c, cfg->set_vr, cfg->n_set, cfg->set_value) > 1) {
        err = "fmi2SetReal failed";
        goto free_instance;
    }
    if (a->setup_experiment(r->c, 1, cfg->rtol, 0.0, 1, cfg->t_end) > 1 ||
        a->enter_init(r->c) > 1 || a->exit_init(r->c) > 1) {
        err = "initialization failed";
        goto free_instance;
    }
    /* The event iteration at the initial time, then continuous-time mode. */
    do {
        if (a->new_discrete_states(r->c, &ev) > 1) {
            err = "fmi2NewDiscreteStates failed";
            goto free_instance;
        }
    } while (ev.newDiscreteStatesNeeded && !ev.terminateSimulation);
    if (ev.terminateSimulation || ev.nextEventTimeDefined) {
        err = "the FMU asks for termination or a time event, which this master does not handle";
        goto free_instance;
    }
    if (a->enter_continuous(r->c) > 1) {
        err = "fmi2EnterContinuousTimeMode failed";
        goto free_instance;
    }

    y = N_VNew_Serial((sunindextype)n, ctx);
    atol = N_VNew_Serial((sunindextype)n, ctx);
    A = SUNDenseMatrix((sunindextype)n, (sunindextype)n, ctx);
    LS = SUNLinSol_Dense(y, A, ctx);
    mem = CVodeCreate(CV_BDF, ctx);
    if (!y || !atol || !A || !LS || !mem) {
        err = "CVODE allocation failed";
        goto free_all;
    }
    if (a->get_states(r->c, N_VGetArrayPointer(y), n) > 1 ||
        a->get_nominals(r->c, nominal, n) > 1) {
        err = "fmi2GetContinuousStates/fmi2GetNominalsOfContinuousStates failed";
        goto free_all;
    }
    for (size_t i = 0; i < n; i++)
        NV_Ith_S(atol, i) = cfg->rtol * nominal[i];
    /* The stop time keeps CVODE from stepping past t_end, where the FMU (stopTimeDefined)
     * need not evaluate; the output points are interpolated (CV_NORMAL), so the steps are the
     * same with or without a grid. */
    if (CVodeInit(mem, rhs, 0.0, y) || CVodeSetUserData(mem, r) ||
        CVodeSVtolerances(mem, cfg->rtol, atol) || CVodeSetLinearSolver(mem, LS, A) ||
        (cfg->fmu_jac && CVodeSetJacFn(mem, jacobian)) || CVodeSetMaxNumSteps(mem, 100000000L) ||
        CVodeSetStopTime(mem, cfg->t_end)) {
        err = "CVODE setup failed";
        goto free_all;
    }
    memcpy(out, N_VGetArrayPointer(y), n * sizeof(double));
    if (sample_h > 0) {
        /* The steps of one CV_NORMAL call to t_end, taken one at a time, each followed by
         * CVODE's interpolant at the grid points it passed. */
        size_t k = 1;
        double t = 0.0;
        while (k < n_out) {
            if (CVode(mem, cfg->t_end, y, &t, CV_ONE_STEP) < 0) {
                err = r->failed ? "an FMI call failed during integration" : "CVode failed";
                goto free_all;
            }
            for (; k < n_out; k++) {
                double tk = k + 1 == n_out ? cfg->t_end : (double)k * sample_h;
                if (tk > t)
                    break;
                N_Vector row = N_VMake_Serial((sunindextype)n, out + k * n, ctx);
                int flag = CVodeGetDky(mem, tk, 0, row);
                N_VDestroy(row);
                if (flag) {
                    err = "CVodeGetDky failed";
                    goto free_all;
                }
            }
        }
    } else {
        for (size_t k = 1; k < n_out; k++) {
            double t, tout = k + 1 == n_out ? cfg->t_end : (double)k * cfg->h_out;
            if (CVode(mem, tout, y, &t, CV_NORMAL) < 0) {
                err = r->failed ? "an FMI call failed during integration" : "CVode failed";
                goto free_all;
            }
            memcpy(out + k * n, N_VGetArrayPointer(y), n * sizeof(double));
        }
    }
    CVodeGetNumSteps(mem, &st->steps);
    CVodeGetNumRhsEvals(mem, &st->rhs_evals);
    CVodeGetNumLinRhsEvals(mem, &st->lin_rhs_evals);
    CVodeGetNumJacEvals(mem, &st->jac_evals);
    CVodeGetNumLinSolvSetups(mem, &st->lin_setups);
    CVodeGetNumNonlinSolvIters(mem, &st->nonlin_iters);
    CVodeGetNumNonlinSolvConvFails(mem, &st->nonlin_conv_fails);
    CVodeGetNumErrTestFails(mem, &st->err_test_fails);
    if (a->terminate(r->c) > 1)
        err = "fmi2Terminate failed";
free_all:
    CVodeFree(&mem);
    SUNLinSolFree(LS);
    SUNMatDestroy(A);
    N_VDestroy(atol);
    N_VDestroy(y);
free_instance:
    a->free_instance(r->c);
    return err;
}

/* "1,2,3" -> value references; returns the count. */
static size_t parse_vrs(const char *s, fmi2ValueReference *vr) {
    size_t n = 0;
    char *end;
    while (*s) {
        if (n == MAX_N)
            die("too many states");
        vr[n++] = (fmi2ValueReference)strtoul(s, &end, 10);
        if (end == s)
            die("bad value reference list");
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

static void parse(int argc, char **argv, Config *cfg) {
    memset(cfg, 0, sizeof *cfg);
    cfg->reps = 5;
    cfg->fmu_jac = 1;
    size_t n_der = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        const char *k = argv[i], *v = argv[i + 1];
        if (!strcmp(k, "--lib"))
            cfg->lib = v;
        else if (!strcmp(k, "--guid"))
            cfg->guid = v;
        else if (!strcmp(k, "--resources"))
            cfg->resources = v;
        else if (!strcmp(k, "--traj"))
            cfg->traj = v;
        else if (!strcmp(k, "--t-end"))
            cfg->t_end = atof(v);
        else if (!strcmp(k, "--rtol"))
            cfg->rtol = atof(v);
        else if (!strcmp(k, "--h-out"))
            cfg->h_out = atof(v);
        else if (!strcmp(k, "--sample"))
            cfg->sample_h = atof(v);
        else if (!strcmp(k, "--reps"))
            cfg->reps = atoi(v);
        else if (!strcmp(k, "--jac")) {
            if (strcmp(v, "fmu") && strcmp(v, "dq"))
                die("--jac is fmu or dq");
            cfg->fmu_jac = !strcmp(v, "fmu");
        } else if (!strcmp(k, "--states"))
            cfg->n = parse_vrs(v, cfg->states);
        else if (!strcmp(k, "--derivatives"))
            n_der = parse_vrs(v, cfg->derivatives);
        else if (!strcmp(k, "--set")) {
            char *end;
            if (cfg->n_set == MAX_SET)
                die("too many --set");
            cfg->set_vr[cfg->n_set] = (fmi2ValueReference)strtoul(v, &end, 10);
            if (*end != '=')
                die("--set VR=VALUE");
            cfg->set_value[cfg->n_set++] = atof(end + 1);
        } else
            die("unknown option");
    }
    if (!cfg->lib || !cfg->guid || !cfg->resources || cfg->t_end <= 0 || cfg->rtol <= 0 ||
        cfg->h_out < 0 || !cfg->n || n_der != cfg->n)
        die("missing or inconsistent options");
    if (cfg->reps < 1 || cfg->reps > MAX_RUNS)
        cfg->reps = cfg->reps < 1 ? 1 : MAX_RUNS;
}

int main(int argc, char **argv) {
    Config cfg;
    Api api;
    SUNContext ctx;
    Run run;
    Stats st = {0};
    parse(argc, argv, &cfg);
    load(&api, cfg.lib);
    /* Created once per process, like the dlopen: it holds no simulation state. */
    if (SUNContext_Create(NULL, &ctx))
        die("SUNContext_Create failed");

    size_t n_out = cfg.h_out > 0 ? (size_t)(cfg.t_end / cfg.h_out + 0.5) + 1 : 2;
    double *out = malloc(n_out * cfg.n * sizeof(double));
    double *times = malloc(MAX_RUNS * sizeof(double));
    if (!out || !times)
        die("out of memory");

    const char *err = simulate(&api, &cfg, ctx, 0.0, out, n_out, &run, &st); /* warm-up */
    size_t runs = 0;
    double start = now();
    while (!err && (runs < (size_t)cfg.reps || (now() - start < 0.3 && runs < MAX_RUNS))) {
        double t0 = now();
        err = simulate(&api, &cfg, ctx, 0.0, out, n_out, &run, &st);
        times[runs++] = now() - t0;
    }
    if (err)
        die(err);

    /* A run to t_end only: its steps once more, untimed, sampled on the --sample grid. The
     * counts and the end state must be those of the timed runs. */
    if (cfg.h_out == 0 && cfg.sample_h > 0) {
        Stats st_s = {0};
        Run run_s;
        double end[MAX_N];
        memcpy(end, out + cfg.n, cfg.n * sizeof(double));
        n_out = (size_t)(cfg.t_end / cfg.sample_h + 0.5) + 1;
        free(out);
        out = malloc(n_out * cfg.n * sizeof(double));
        if (!out)
            die("out of memory");
        err = simulate(&api, &cfg, ctx, cfg.sample_h, out, n_out, &run_s, &st_s);
        if (err)
            die(err);
        if (st_s.steps != st.steps || run_s.rhs_calls != run.rhs_calls ||
            memcmp(end, out + (n_out - 1) * cfg.n, cfg.n * sizeof(double)))
            die("the sampled run differs from the timed one");
    }

    if (cfg.traj) {
        FILE *f = fopen(cfg.traj, "wb");
        if (!f || fwrite(out, sizeof(double), n_out * cfg.n, f) != n_out * cfg.n || fclose(f))
            die("cannot write the trajectory");
    }
    printf("{\"times\": [");
    for (size_t i = 0; i < runs; i++)
        printf("%s%.9e", i ? ", " : "", times[i]);
    printf("], \"sundials\": \"%s\", \"n_out\": %zu, \"n_states\": %zu, \"steps\": %ld, "
           "\"rhs_calls\": %ld, \"cvode_rhs_evals\": %ld, \"dq_rhs_evals\": %ld, "
           "\"jac_evals\": %ld, \"fmu_jac_calls\": %ld, \"dirder_calls\": %ld, "
           "\"lin_setups\": %ld, \"nonlin_iters\": %ld, \"nonlin_conv_fails\": %ld, "
           "\"err_test_fails\": %ld}\n",
           SUNDIALS_VERSION, n_out, cfg.n, st.steps, run.rhs_calls, st.rhs_evals,
           st.lin_rhs_evals, st.jac_evals, run.jac_calls, run.dirder_calls, st.lin_setups,
           st.nonlin_iters, st.nonlin_conv_fails, st.err_test_fails);
    free(times);
    free(out);
    SUNContext_Free(&ctx);
    return 0;
}
