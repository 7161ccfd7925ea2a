/* A small co-simulation host writing an FMU's outputs as text, the same source for Linux
 * (dlopen) and Windows (LoadLibrary; cross-compiled with MinGW-w64 and run under Wine by
 * tests/fmu/test_fmu_win64.py), so the linux64 and win64 binaries of one FMU are run by the same
 * calls on the same time grid and their outputs can be compared.
 *
 *   text_host VERSION LIBRARY RESOURCES TOKEN H N NIN [VR VALUE TIME]... OUT_VR...
 *
 * VERSION 2 or 3; LIBRARY the FMU's binary; RESOURCES its resources folder as the version wants
 * it (FMI 2.0: a file URI, FMI 3.0: a path); TOKEN the GUID / instantiation token.  Instantiates,
 * initialises at t = 0, then makes N steps of H seconds (communication point k at t = k H); the
 * k-th input VR is set to VALUE from the first communication point at or after TIME on (a TIME
 * below 0: before initialisation, e.g. a trim parameter; the FMU then trims in C).  Prints
 * one line per communication point, from t = 0 after initialisation: t and the OUT_VR outputs,
 * each with 17 significant digits.  Exit 0 on success; the FMU's log goes to stderr.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(_WIN32)
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#define FAIL(...) do { fprintf(stderr, __VA_ARGS__); fprintf(stderr, "\n"); exit(1); } while (0)

static void *open_library(const char *path)
{
#if defined(_WIN32)
    return (void *)LoadLibraryA(path);
#else
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
#endif
}

static void *sym(void *lib, const char *name)
{
#if defined(_WIN32)
    void *p = (void *)GetProcAddress((HMODULE)lib, name);
#else
    void *p = dlsym(lib, name);
#endif
    if (!p) FAIL("the library exports no %s", name);
    return p;
}

static void close_library(void *lib)
{
#if defined(_WIN32)
    FreeLibrary((HMODULE)lib);
#else
    dlclose(lib);
#endif
}

static void host_log2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String cat, fmi2String msg, ...)
{
    (void)env; (void)cat;
    fprintf(stderr, "[%s %d] %s\n", name, (int)status, msg);
}

static void host_log3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String cat, fmi3String msg)
{
    (void)env; (void)cat;
    fprintf(stderr, "[%d] %s\n", (int)status, msg);
}

typedef struct {
    unsigned int vr;
    double value, time;
} input_change;

/* One instance of either version: the calls the stepping loop makes. */
typedef struct {
    int version;
    void *c;
    fmi2GetRealTYPE *get2;
    fmi2SetRealTYPE *set2;
    fmi2DoStepTYPE *step2;
    fmi3GetFloat64TYPE *get3;
    fmi3SetFloat64TYPE *set3;
    fmi3DoStepTYPE *step3;
} instance;

static int set_input(const instance *f, unsigned int vr, double value)
{
    if (f->version == 2) return f->set2(f->c, &vr, 1, &value) == fmi2OK;
    return f->set3(f->c, &vr, 1, &value, 1) == fmi3OK;
}

static int get_outputs(const instance *f, const unsigned int *vr, size_t n, double *y)
{
    if (f->version == 2) return f->get2(f->c, vr, n, y) == fmi2OK;
    return f->get3(f->c, vr, n, y, n) == fmi3OK;
}

static int do_step(const instance *f, double t, double h)
{
    if (f->version == 2) return f->step2(f->c, t, h, fmi2True) == fmi2OK;
    fmi3Boolean event = fmi3False, stop = fmi3False, early = fmi3False;
    fmi3Float64 last = 0.0;
    return f->step3(f->c, t, h, fmi3True, &event, &stop, &early, &last) == fmi3OK;
}

static void print_row(double t, const double *y, size_t n)
{
    printf("%.17g", t);
    for (size_t i = 0; i < n; i++) printf(" %.17g", y[i]);
    printf("\n");
}

int main(int argc, char **argv)
{
    if (argc < 8) FAIL("usage: text_host VERSION LIBRARY RESOURCES TOKEN H N NIN [VR VALUE TIME]... OUT_VR...");
    int version = atoi(argv[1]);
    const char *library = argv[2], *resources = argv[3], *token = argv[4];
    double h = atof(argv[5]);
    long n = atol(argv[6]);
    int nin = atoi(argv[7]);
    if ((version != 2 && version != 3) || h <= 0 || n < 1 || nin < 0 || argc < 8 + 3 * nin + 1)
        FAIL("bad arguments");
    input_change *in = calloc((size_t)nin + 1, sizeof *in);
    int *done = calloc((size_t)nin + 1, sizeof *done);
    size_t nout = (size_t)(argc - 8 - 3 * nin);
    unsigned int *vr = calloc(nout, sizeof *vr);
    double *y = calloc(nout, sizeof *y);
    if (!in || !done || !vr || !y) FAIL("out of memory");
    for (int i = 0; i < nin; i++) {
        in[i].vr = (unsigned int)strtoul(argv[8 + 3 * i], NULL, 10);
        in[i].value = atof(argv[9 + 3 * i]);
        in[i].time = atof(argv[10 + 3 * i]);
    }
    for (size_t i = 0; i < nout; i++) vr[i] = (unsigned int)strtoul(argv[8 + 3 * nin + (int)i], NULL, 10);

    void *lib = open_library(library);
    if (!lib) FAIL("cannot load %s", library);
    instance f = {version, NULL, NULL, NULL, NULL, NULL, NULL, NULL};
    fmi2CallbackFunctions cb = {host_log2, calloc, free, NULL, NULL};
    if (version == 2) {
        f.get2 = (fmi2GetRealTYPE *)sym(lib, "fmi2GetReal");
        f.set2 = (fmi2SetRealTYPE *)sym(lib, "fmi2SetReal");
        f.step2 = (fmi2DoStepTYPE *)sym(lib, "fmi2DoStep");
        f.c = ((fmi2InstantiateTYPE *)sym(lib, "fmi2Instantiate"))("text_host", fmi2CoSimulation, token, resources, &cb,
                                                                  fmi2False, fmi2False);
    } else {
        f.get3 = (fmi3GetFloat64TYPE *)sym(lib, "fmi3GetFloat64");
        f.set3 = (fmi3SetFloat64TYPE *)sym(lib, "fmi3SetFloat64");
        f.step3 = (fmi3DoStepTYPE *)sym(lib, "fmi3DoStep");
        f.c = ((fmi3InstantiateCoSimulationTYPE *)sym(lib, "fmi3InstantiateCoSimulation"))(
            "text_host", token, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, host_log3, NULL);
    }
    if (!f.c) FAIL("instantiation failed");
    for (int i = 0; i < nin; i++)
        if (in[i].time < 0) {
            if (!set_input(&f, in[i].vr, in[i].value)) FAIL("setting %u before initialisation failed", in[i].vr);
            done[i] = 1;
        }
    int init_ok;
    if (version == 2) {
        init_ok = ((fmi2SetupExperimentTYPE *)sym(lib, "fmi2SetupExperiment"))(f.c, fmi2False, 0.0, 0.0, fmi2False, 0.0)
                      == fmi2OK
                  && ((fmi2EnterInitializationModeTYPE *)sym(lib, "fmi2EnterInitializationMode"))(f.c) == fmi2OK
                  && ((fmi2ExitInitializationModeTYPE *)sym(lib, "fmi2ExitInitializationMode"))(f.c) == fmi2OK;
    } else {
        init_ok = ((fmi3EnterInitializationModeTYPE *)sym(lib, "fmi3EnterInitializationMode"))(f.c, fmi3False, 0.0, 0.0,
                                                                                            fmi3False, 0.0) == fmi3OK
                  && ((fmi3ExitInitializationModeTYPE *)sym(lib, "fmi3ExitInitializationMode"))(f.c) == fmi3OK;
    }
    if (!init_ok) FAIL("initialisation failed");
    for (long k = 0; k <= n; k++) {
        double t = (double)k * h;
        if (!get_outputs(&f, vr, nout, y)) FAIL("getting the outputs failed at t = %g", t);
        print_row(t, y, nout);
        if (k == n) break;
        for (int i = 0; i < nin; i++)
            if (!done[i] && t >= in[i].time) {
                if (!set_input(&f, in[i].vr, in[i].value)) FAIL("setting %u failed at t = %g", in[i].vr, t);
                done[i] = 1;
            }
        if (!do_step(&f, t, h)) FAIL("doStep failed at t = %g", t);
    }
    if (version == 2) {
        ((fmi2TerminateTYPE *)sym(lib, "fmi2Terminate"))(f.c);
        ((fmi2FreeInstanceTYPE *)sym(lib, "fmi2FreeInstance"))(f.c);
    } else {
        ((fmi3TerminateTYPE *)sym(lib, "fmi3Terminate"))(f.c);
        ((fmi3FreeInstanceTYPE *)sym(lib, "fmi3FreeInstance"))(f.c);
    }
    close_library(lib);
    free(in); free(done); free(vr); free(y);
    return 0;
}
