/* A minimal FMI 2.0 co-simulation host that does not embed Python, as OMSimulator or fmuCheck
 * load an FMU: dlopen(RTLD_NOW | RTLD_LOCAL), instantiate, setup, initialise, N steps, get,
 * terminate, free. Compiled by tests/fmus/test_c_host.py.
 *
 * usage: c_host [-k] BINARY RESOURCE_URI GUID STEP_S STEPS VR=VALUE... -- VR...
 *   sets the Real VR=VALUE pairs in initialization mode, then after every step prints the
 *   Real outputs VR... as one line of %.17g numbers. Exit 0 when every call returned fmi2OK;
 *   a call that returned fmi2Warning is named on stderr and the run goes on (exit 3 at the
 *   end, as a tool that reports warnings); any worse status exits 1 naming the call. FMU log
 *   messages go to stderr.
 *   -k: keep going, as a host that ignores statuses (Ecos 0.7.2 ignores even a NULL from
 *   fmi2Instantiate): every call is made whatever the last returned, and after each step the
 *   same VR... are read with fmi2GetString too and printed as a line "strings: s|s|...".
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void* lib;

static void* bind(const char* name)
{
    void* f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "c_host: no symbol %s\n", name);
        exit(1);
    }
    return f;
}

static int keep_going, failed, warned;

#define CHECK(call)                                                                           \
    switch (call) {                                                                           \
    case fmi2OK:                                                                              \
        break;                                                                                \
    case fmi2Warning:                                                                         \
        warned = 1;                                                                           \
        fprintf(stderr, "c_host: %s returned fmi2Warning\n", #call);                         \
        break;                                                                                \
    default:                                                                                  \
        fprintf(stderr, "c_host: %s did not return fmi2OK\n", #call);                        \
        failed = 1;                                                                           \
        if (!keep_going)                                                                      \
            return 1;                                                                         \
    }

int main(int argc, char** argv)
{
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference vr[512];
    fmi2Real value[512];
    fmi2String text[512];
    int n_set = 0, n_out = 0, i = 6;
    if (argc > 1 && strcmp(argv[1], "-k") == 0) {
        keep_going = 1;
        argv++;
        argc--;
    }
    if (argc < 6)
        return fprintf(stderr, "usage: see the source\n"), 2;
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib)
        return fprintf(stderr, "c_host: dlopen: %s\n", dlerror()), 1;
    fmi2InstantiateTYPE* instantiate = bind("fmi2Instantiate");
    fmi2SetupExperimentTYPE* setup = bind("fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE* enter = bind("fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE* leave = bind("fmi2ExitInitializationMode");
    fmi2SetRealTYPE* set_real = bind("fmi2SetReal");
    fmi2GetRealTYPE* get_real = bind("fmi2GetReal");
    fmi2GetStringTYPE* get_string = bind("fmi2GetString");
    fmi2DoStepTYPE* do_step = bind("fmi2DoStep");
    fmi2TerminateTYPE* terminate = bind("fmi2Terminate");
    fmi2FreeInstanceTYPE* free_instance = bind("fmi2FreeInstance");
    double h = atof(argv[4]);
    int steps = atoi(argv[5]);

    fmi2Component c = instantiate("c_host", fmi2CoSimulation, argv[3], argv[2], &callbacks,
                                  fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "c_host: fmi2Instantiate returned NULL\n");
        failed = 1;
        if (!keep_going)
            return 1;
    }
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(enter(c));
    for (; i < argc && strcmp(argv[i], "--") != 0; i++, n_set++) {
        char* eq = strchr(argv[i], '=');
        if (!eq || n_set >= 512)
            return fprintf(stderr, "c_host: bad VR=VALUE %s\n", argv[i]), 2;
        vr[n_set] = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        value[n_set] = strtod(eq + 1, NULL);
    }
    if (n_set)
        CHECK(set_real(c, vr, (size_t)n_set, value));
    CHECK(leave(c));
    for (i++; i < argc && n_out < 512; i++)
        vr[n_out++] = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
    for (int k = 0; k < steps; k++) {
        CHECK(do_step(c, k * h, h, fmi2True));
        CHECK(get_real(c, vr, (size_t)n_out, value));
        for (int j = 0; j < n_out; j++)
            printf(j ? " %.17g" : "%.17g", value[j]);
        printf("\n");
        if (keep_going) {
            get_string(c, vr, (size_t)n_out, text);
            printf("strings:");
            for (int j = 0; j < n_out; j++)
                printf(j ? "|%s" : " %s", text[j]);
            printf("\n");
        }
    }
    CHECK(terminate(c));
    free_instance(c);
    return failed ? 1 : warned ? 3 : 0;
}
