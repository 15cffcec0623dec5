/* The linux64 binary of our FMUs: a thin FMI 2.0 co-simulation layer in front of pythonfmu's.
 *
 * Compiled by fmus/native.py once per FMU with -DMODEL_IDENTIFIER="..." (the FMU's model
 * identifier), the Python the FMU was built with (-DPYTHON_EXECUTABLE, -DPYTHON_STDLIB, its
 * standard library's folder, -DLIBPYTHON, its shared library, -DPYTHON_VERSION) and
 * -DREAL_BINARY="..." (the file name of pythonfmu's binary beside this one). It does six
 * things pythonfmu 0.7's C++ layer does not:
 *
 * 1. A host that does not embed Python can load the FMU: at the first fmi2Instantiate, when
 *    no Python is in the process (Py_IsInitialized is not a global symbol), LIBPYTHON is
 *    loaded RTLD_GLOBAL, so that pythonfmu's binary and every extension module (numpy, …)
 *    find the interpreter's symbols even when the host opened this file RTLD_LOCAL, and the
 *    interpreter is told it is PYTHON_EXECUTABLE (Py_SetProgramName) before pythonfmu starts
 *    it: it takes that Python's standard library and, for a venv, its site-packages. Left to
 *    itself it looked for "python3" on the host's PATH and, with PATH=/usr/bin:/bin and a
 *    build Python from pyenv, took Debian's standard library ("No module named 'math'").
 * 6. A failure to start names its cause at the error level and on stderr (a host such as
 *    Ecos shows the FMI log only at debug level): which Python the FMU looked for, what it
 *    found and the one-line fix. fmi2Instantiate then returns NULL, and a host that ignores
 *    that and calls on (Ecos 0.7.2 does) gets fmi2Error from every call, with NaN for every
 *    Real, 0 for every Integer and Boolean and an empty string for every String: never a
 *    NULL string to crash on (the host's strlen), nor a value left as the host had it. Every
 *    get of a live instance fills its values the same way before pythonfmu answers.
 * 2. Honest statuses: pythonfmu returns fmi2OK whatever the Python side logged. Here every
 *    call returns the worst of pythonfmu's status and the statuses logged during the call, so
 *    a call whose Python side logged an error returns fmi2Error. pythonfmu runs with its
 *    logging always on; messages of status OK reach the host only while it asked for debug
 *    logging (fmi2Instantiate's loggingOn, fmi2SetDebugLogging), the others always.
 * 3. No crash on a stale instance: a call with an instance that is not live (freed twice,
 *    never instantiated) returns fmi2Error, and a second fmi2FreeInstance does nothing.
 * 4. Serialised FMU states carry a header checked before pythonfmu sees the bytes: magic,
 *    format version, model identifier, payload length (see STATE_HEADER). Foreign,
 *    truncated or garbage bytes are an fmi2Error with a message; the payload itself (an npz
 *    archive of named arrays) is checked by the Python side (fmus/state_format.py).
 * 5. In a host that is a Python process, the FMU script (and with it numpy, scipy, numba) is
 *    imported before pythonfmu's first fmi2Instantiate (import_script_first), and one copy of
 *    pythonfmu's binary serves every FMU of ours in the process (loaded_pythonfmu).
 *
 * REAL_SUFFIX (-D, from fmus/native.py) ends the file name of every copy of pythonfmu's
 * binary in our FMUs.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <link.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <wchar.h>

#include "fmi2Functions.h"

#define STATE_MAGIC "SSPS-FMU"     /* 8 bytes */
#define STATE_FORMAT 1u
#define ID_BYTES 64
/* magic [8] | format version, uint32 LE [4] | payload length, uint64 LE [8] | model id [64] */
#define STATE_HEADER (8 + 4 + 8 + ID_BYTES)

typedef struct Instance {
    fmi2Component inner;               /* pythonfmu's instance */
    fmi2CallbackFunctions host;        /* the host's callbacks */
    fmi2CallbackFunctions relay;       /* given to pythonfmu: logger = relay_log */
    char* name;
    int logging_on;
    fmi2Status worst;                  /* worst status logged during the current call */
    char reason[2048];                 /* the last message of status error or worse */
    struct Instance* next;
} Instance;

/* pythonfmu's functions that ours forward to (an X-macro: one list, two uses) */
#define PYTHONFMU_FUNCTIONS(X)                                                                 \
    X(fmi2Instantiate) X(fmi2FreeInstance) X(fmi2SetupExperiment)                             \
    X(fmi2EnterInitializationMode) X(fmi2ExitInitializationMode) X(fmi2Terminate)             \
    X(fmi2Reset) X(fmi2GetReal) X(fmi2GetInteger) X(fmi2GetBoolean) X(fmi2GetString)          \
    X(fmi2SetReal) X(fmi2SetInteger) X(fmi2SetBoolean) X(fmi2SetString) X(fmi2GetFMUstate)    \
    X(fmi2SetFMUstate) X(fmi2FreeFMUstate) X(fmi2SerializedFMUstateSize)                      \
    X(fmi2SerializeFMUstate) X(fmi2DeSerializeFMUstate) X(fmi2DoStep) X(fmi2GetRealStatus)    \
    X(fmi2GetBooleanStatus)

static struct {
#define REAL(f) f##TYPE* f;
    PYTHONFMU_FUNCTIONS(REAL)
#undef REAL
} real;

static pthread_once_t load_once = PTHREAD_ONCE_INIT;
static pthread_once_t import_once = PTHREAD_ONCE_INIT;
static char load_error[4096];          /* empty when pythonfmu's binary is loaded */
static pthread_mutex_t live_lock = PTHREAD_MUTEX_INITIALIZER;
static Instance* live;                 /* every instance not yet freed */
static int embedded;                   /* 1: this FMU started the build's Python (no host one) */
static char last_failure[4096];        /* why the last fmi2Instantiate returned NULL */
static fmi2CallbackFunctions failed_host;   /* ... and the callbacks it was given */

#define FIX_PACKAGES "if a module is missing: " PYTHON_EXECUTABLE " -m pip install numpy " \
    "scipy numba"
#define FIX_HOST "if a module is missing: install numpy, scipy and numba into the host's Python"

/* The first python3 on the host's PATH into ``out`` (what an interpreter left to itself
 * takes), or "none". */
static void python_on_path(char* out, size_t room)
{
    const char* path = getenv("PATH");
    snprintf(out, room, "none");
    while (path && *path) {
        size_t n = strcspn(path, ":");
        char candidate[4200];
        snprintf(candidate, sizeof candidate, "%.*s/python3", (int)n, path);
        if (n && access(candidate, X_OK) == 0) {
            snprintf(out, room, "%s", candidate);
            return;
        }
        path += n + (path[n] == ':');
    }
}

/* load_error := what is looked for, ``found`` and the fix; returns 0. (The paths are
 * arguments, never part of a format: a path may hold a '%'.) */
static int python_unusable(const char* found)
{
    char on_path[4200];
    python_on_path(on_path, sizeof on_path);
    snprintf(load_error, sizeof load_error, "this FMU runs in the Python it was built with "
             "when its host has none: Python %s, %s (standard library %s); found: %s (the "
             "first python3 on PATH, %s, is not used). Fix: rebuild the FMUs on this machine "
             "with a Python >= 3.11 that has numpy, scipy and numba (ssps fmus build), or "
             "restore %s", PYTHON_VERSION, PYTHON_EXECUTABLE, PYTHON_STDLIB, found, on_path,
             PYTHON_EXECUTABLE);
    return 0;
}

/* Load the build's libpython and name its executable to it before pythonfmu starts it (see
 * the header, 1); 0 with load_error set when that Python is not there. */
static int start_build_python(void)
{
    char found[4400];
    void* lib;
    if (access(PYTHON_EXECUTABLE, X_OK) != 0)
        return python_unusable(PYTHON_EXECUTABLE " is not there or not executable");
    if (access(PYTHON_STDLIB "/os.py", R_OK) != 0)
        return python_unusable("no standard library (no " PYTHON_STDLIB "/os.py)");
    if (!(lib = dlopen(LIBPYTHON, RTLD_NOW | RTLD_GLOBAL))) {
        snprintf(found, sizeof found, "cannot load %s: %s", LIBPYTHON, dlerror());
        return python_unusable(found);
    }
    wchar_t* (*decode)(const char*, size_t*) =
        (wchar_t * (*)(const char*, size_t*))dlsym(lib, "Py_DecodeLocale");
    void (*set_name)(const wchar_t*) = (void (*)(const wchar_t*))dlsym(lib, "Py_SetProgramName");
    wchar_t* name = decode ? decode(PYTHON_EXECUTABLE, NULL) : NULL;   /* Python keeps it */
    if (!set_name || !name)
        return python_unusable(LIBPYTHON " has no Py_SetProgramName or Py_DecodeLocale");
    set_name(name);
    embedded = 1;
    return 1;
}

/* pythonfmu's binary as another FMU of ours loaded it already, or NULL. Each copy starts a
 * thread at its first instantiation that is joined only at exit; a host that extracts every
 * load to a new folder held dozens of copies, and its exit aborted on a corrupted heap (1 of
 * 3 runs of our FMU tests). Only a copy of ours (a file ending in REAL_SUFFIX) is taken:
 * another vendor's pythonfmu may be another version. */
static void* loaded_pythonfmu(void)
{
    void* lib = dlopen("libpythonfmu-export.so", RTLD_NOW | RTLD_NOLOAD);   /* its soname */
    struct link_map* map = NULL;
    if (lib && dlinfo(lib, RTLD_DI_LINKMAP, &map) == 0 && map && map->l_name) {
        size_t n = strlen(map->l_name), k = strlen(REAL_SUFFIX);
        if (n >= k && strcmp(map->l_name + n - k, REAL_SUFFIX) == 0)
            return lib;
    }
    if (lib)
        dlclose(lib);
    return NULL;
}

static void load_real(void)
{
    Dl_info self;
    char path[4096];
    void* lib;
    if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized") && !start_build_python())
        return;
    if (!dladdr((void*)&load_real, &self) || !self.dli_fname) {
        snprintf(load_error, sizeof load_error, "cannot find the FMU's binaries folder");
        return;
    }
    snprintf(path, sizeof path, "%s", self.dli_fname);
    char* slash = strrchr(path, '/');
    snprintf(slash ? slash + 1 : path, sizeof path - (size_t)(slash ? slash + 1 - path : 0),
             "%s", REAL_BINARY);
    lib = loaded_pythonfmu();
    if (!lib)
        lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
        return;
    }
#define BIND(f)                                                                               \
    if (!(real.f = (f##TYPE*)dlsym(lib, #f))) {                                               \
        snprintf(load_error, sizeof load_error, "%s has no %s", path, #f);                  \
        return;                                                                               \
    }
    PYTHONFMU_FUNCTIONS(BIND)
#undef BIND
}

/* The folder of a ``file:`` resource URI, percent-decoded, into ``folder``; 0 if not one. */
static int resource_folder(fmi2String uri, char* folder, size_t room)
{
    size_t n = 0;
    if (!uri || strncmp(uri, "file:", 5) != 0)
        return 0;
    const char* at = strncmp(uri, "file://", 7) == 0 ? uri + 7 : uri + 5;
    for (; *at && n + 1 < room; at++) {
        unsigned int byte;
        if (at[0] == '%' && sscanf(at + 1, "%2x", &byte) == 1) {
            folder[n++] = (char)byte;
            at += 2;
        } else {
            folder[n++] = *at;
        }
    }
    folder[n] = '\0';
    return n > 0;
}

/* The FMU script named by ``folder``/slavemodule.txt into ``module``, if it is an identifier
 * and ``folder``/<module>.py exists; else 0. pythonfmu dereferences a null class when the
 * script is missing (a wrong fmuResourceLocation crashed the host). */
static int script_of(const char* folder, char* module, size_t room)
{
    char path[4300];
    snprintf(path, sizeof path, "%s/slavemodule.txt", folder);
    FILE* file = fopen(path, "r");
    if (!file)
        return 0;
    if (!fgets(module, (int)room, file))
        module[0] = '\0';
    fclose(file);
    module[strcspn(module, "\r\n")] = '\0';
    if (!module[0] || strspn(module, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                     "0123456789_") != strlen(module))
        return 0;
    snprintf(path, sizeof path, "%s/%s.py", folder, module);
    file = fopen(path, "r");
    if (file)
        fclose(file);
    return file != NULL;
}

/* ``file://`` + ``folder`` with spaces as %20: the one escape pythonfmu decodes. */
static void pythonfmu_uri(const char* folder, char* uri, size_t room)
{
    size_t n = (size_t)snprintf(uri, room, "file://");
    for (const char* c = folder; *c && n + 4 < room; c++) {
        if (*c == ' ')
            n += (size_t)snprintf(uri + n, room - n, "%%20");
        else
            uri[n++] = *c;
    }
    uri[n] = '\0';
}

static char first_folder[4096], first_module[128];   /* of the first instantiation */

/* Import the FMU script in a Python host before pythonfmu instantiates: pythonfmu then starts
 * a thread (its PyState) that, Python being initialised already, exits at once and is joined
 * only at exit. Shared libraries loaded after that thread (scipy's bundled libgfortran and
 * OpenBLAS, imported by the script) left a corrupted heap at exit in 5-25 % of fmpy runs
 * ("corrupted double-linked list", SIGABRT in libgfortran's destructor), never in 30 runs
 * when they were loaded first. Nothing is done in a host without Python (no such thread). */
static void import_script_first(void)
{
    int (*initialized)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    int (*ensure)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
    void (*release)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "PyGILState_Release");
    int (*run)(const char*) = (int (*)(const char*))dlsym(RTLD_DEFAULT, "PyRun_SimpleString");
    char code[9000], quoted[8400];
    size_t n = 0;
    if (!initialized || !ensure || !release || !run || !initialized() || !first_module[0])
        return;
    for (const char* c = first_folder; *c && n + 2 < sizeof quoted; c++) {
        if ((unsigned char)*c < 0x20)
            return;                    /* a control character: no Python literal of it here */
        if (*c == '\\' || *c == '\'')
            quoted[n++] = '\\';
        quoted[n++] = *c;
    }
    quoted[n] = '\0';
    int length = snprintf(code, sizeof code, "import sys\nif '%s' not in sys.path:\n    "
                          "sys.path.insert(0, '%s')\ntry:\n    import %s\nexcept Exception:\n"
                          "    pass\n", quoted, quoted, first_module);
    if (length < 0 || (size_t)length >= sizeof code)
        return;                        /* a path too long to quote whole: skip the import */
    int gil = ensure();
    run(code);
    release(gil);
}

/* Log ``message`` (plain text) to the host: always if not OK, else only with debug logging. */
static void tell(Instance* w, fmi2Status status, fmi2String category, fmi2String message)
{
    if (status > w->worst)
        w->worst = status;
    if (status >= fmi2Error)
        snprintf(w->reason, sizeof w->reason, "%s", message);
    if (w->host.logger && (status != fmi2OK || w->logging_on))
        w->host.logger(w->host.componentEnvironment, w->name, status,
                       category ? category : "", "%s", message);
}

static void relay_log(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                      fmi2String category, fmi2String message, ...)
{
    (void)instanceName;
    tell((Instance*)env, status, category, message);
}

/* The live instance ``c``, its worst status reset for a new call; NULL if not live. */
static Instance* enter(fmi2Component c)
{
    Instance* w;
    pthread_mutex_lock(&live_lock);
    for (w = live; w && w != c; w = w->next)
        ;
    pthread_mutex_unlock(&live_lock);
    if (w)
        w->worst = fmi2OK;
    return w;
}

static fmi2Status leave(Instance* w, fmi2Status status)
{
    return status > w->worst ? status : w->worst;
}

/* fmi2Error for a call ``f`` on ``c``, not a live instance: said once per process, at the
 * error level to the host of the last failed fmi2Instantiate and on stderr (the header, 6). */
static fmi2Status dead(fmi2Component c, const char* f)
{
    static int said;
    char message[4600];
    if (__atomic_exchange_n(&said, 1, __ATOMIC_SEQ_CST))
        return fmi2Error;
    snprintf(message, sizeof message, "%s on %s, which is not an instance of this FMU "
             "(fmi2Instantiate returned NULL, or it was freed): this and every such call "
             "return fmi2Error, gets NaN, 0 or empty strings%s%s", f, c ? "a pointer" : "NULL",
             last_failure[0] ? ". fmi2Instantiate failed: " : "", last_failure);
    fprintf(stderr, MODEL_IDENTIFIER ": %s\n", message);
    if (failed_host.logger)
        failed_host.logger(failed_host.componentEnvironment, MODEL_IDENTIFIER, fmi2Error,
                           "logStatusError", "%s", message);
    return fmi2Error;
}

/* pythonfmu could not instantiate: its reason (logged already) told again with the Python it
 * ran in and the fix (the header, 6). */
static void model_failed(Instance* w)
{
    char message[sizeof w->reason + 600];
    snprintf(message, sizeof message, "the model could not start in %s: %s. Fix: %s",
             embedded ? "the Python this FMU started (" PYTHON_VERSION ", " PYTHON_EXECUTABLE ")"
                      : "the host's Python (this process's interpreter)",
             w->reason[0] ? w->reason : "(no message)", embedded ? FIX_PACKAGES : FIX_HOST);
    for (char* at = message; *at; at++)
        if (*at == '\n' || *at == '\r')
            *at = ' ';                 /* one line: Python's messages span several */
    tell(w, fmi2Error, "logStatusError", message);
}

/* ``w`` could not be instantiated: its reason on stderr too, kept for ``dead``. */
static void failed_to_start(Instance* w)
{
    pthread_mutex_lock(&live_lock);
    snprintf(last_failure, sizeof last_failure, "%s", w->reason);
    failed_host = w->host;
    pthread_mutex_unlock(&live_lock);
    fprintf(stderr, MODEL_IDENTIFIER ": fmi2Instantiate of '%s' failed: %s\n", w->name,
            w->reason);
}

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

/* pythonfmu's instance behind ``w``, or NULL with the reason logged. */
static fmi2Component instantiate_pythonfmu(Instance* w, fmi2Type fmuType, fmi2String fmuGUID,
                                           fmi2String location, fmi2Boolean visible)
{
    char folder[4096], module[128], uri[12300], message[4400];
    pthread_once(&load_once, load_real);
    if (load_error[0]) {
        tell(w, fmi2Error, "logStatusError", load_error);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        tell(w, fmi2Error, "logStatusError", "only co-simulation (fmi2CoSimulation) is offered");
        return NULL;
    }
    if (!resource_folder(location, folder, sizeof folder)
        || !script_of(folder, module, sizeof module)) {
        snprintf(message, sizeof message, "fmuResourceLocation = '%s' is not the file: URI of "
                 "this FMU's resources folder (no slavemodule.txt naming a script there)",
                 location ? location : "(null)");
        tell(w, fmi2Error, "logStatusError", message);
        return NULL;
    }
    pthread_mutex_lock(&live_lock);
    if (!first_module[0]) {
        snprintf(first_folder, sizeof first_folder, "%s", folder);
        snprintf(first_module, sizeof first_module, "%s", module);
    }
    pthread_mutex_unlock(&live_lock);
    pthread_once(&import_once, import_script_first);
    pythonfmu_uri(folder, uri, sizeof uri);
    fmi2Component inner = real.fmi2Instantiate(w->name, fmuType, fmuGUID, uri, &w->relay,
                                               visible, fmi2True);
    if (!inner)
        model_failed(w);
    return inner;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance* w = calloc(1, sizeof *w);
    if (!w || !functions || !instanceName)
        return free(w), NULL;
    w->host = *functions;
    w->relay = *functions;
    w->relay.logger = relay_log;
    w->relay.componentEnvironment = w;
    w->name = strdup(instanceName);
    w->logging_on = loggingOn;
    w->inner = instantiate_pythonfmu(w, fmuType, fmuGUID, fmuResourceLocation, visible);
    if (!w->inner) {
        failed_to_start(w);
        free(w->name);
        free(w);
        return NULL;
    }
    pthread_mutex_lock(&live_lock);
    w->next = live;
    live = w;
    pthread_mutex_unlock(&live_lock);
    return w;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance** link;
    Instance* w = NULL;
    pthread_mutex_lock(&live_lock);
    for (link = &live; *link; link = &(*link)->next)
        if (*link == c) {
            w = *link;
            *link = w->next;
            break;
        }
    pthread_mutex_unlock(&live_lock);
    if (!w)
        return;                        /* not live: freed already, or never ours */
    real.fmi2FreeInstance(w->inner);
    free(w->name);
    free(w);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance* w = enter(c);
    (void)nCategories;
    (void)categories;
    if (!w)
        return dead(c, "fmi2SetDebugLogging");
    w->logging_on = loggingOn;
    return fmi2OK;
}

/* Forward a call of an instance's function to pythonfmu's and return the honest status. */
#define FORWARD(f, params, args)                                                              \
    fmi2Status f params                                                                        \
    {                                                                                          \
        Instance* w = enter(c);                                                                \
        if (!w)                                                                                \
            return dead(c, #f);                                                                \
        return leave(w, real.f args);                                                          \
    }

/* A get: every value filled with ``blank`` first, so that no failure leaves one unset. */
#define GET(f, type, blank)                                                                    \
    fmi2Status f(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, type value[])    \
    {                                                                                          \
        Instance* w = enter(c);                                                                \
        for (size_t i = 0; value && i < nvr; i++)                                              \
            value[i] = blank;                                                                  \
        if (!w)                                                                                \
            return dead(c, #f);                                                                \
        return leave(w, real.f(w->inner, vr, nvr, value));                                     \
    }

FORWARD(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
        fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime),
        (w->inner, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime))
FORWARD(fmi2EnterInitializationMode, (fmi2Component c), (w->inner))
FORWARD(fmi2ExitInitializationMode, (fmi2Component c), (w->inner))
FORWARD(fmi2Terminate, (fmi2Component c), (w->inner))
FORWARD(fmi2Reset, (fmi2Component c), (w->inner))
GET(fmi2GetReal, fmi2Real, __builtin_nan(""))
GET(fmi2GetInteger, fmi2Integer, 0)
GET(fmi2GetBoolean, fmi2Boolean, fmi2False)
GET(fmi2GetString, fmi2String, "")
FORWARD(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
        const fmi2Real value[]), (w->inner, vr, nvr, value))
FORWARD(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
        const fmi2Integer value[]), (w->inner, vr, nvr, value))
FORWARD(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
        const fmi2Boolean value[]), (w->inner, vr, nvr, value))
FORWARD(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
        const fmi2String value[]), (w->inner, vr, nvr, value))
FORWARD(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate* state), (w->inner, state))
FORWARD(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate state), (w->inner, state))
FORWARD(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate* state), (w->inner, state))
FORWARD(fmi2DoStep, (fmi2Component c, fmi2Real currentCommunicationPoint,
        fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint),
        (w->inner, currentCommunicationPoint, communicationStepSize,
         noSetFMUStatePriorToCurrentPoint))
FORWARD(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real* value),
        (w->inner, s, value))
FORWARD(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value),
        (w->inner, s, value))

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size)
{
    Instance* w = enter(c);
    size_t payload = 0;
    if (!w)
        return dead(c, "fmi2SerializedFMUstateSize");
    fmi2Status status = leave(w, real.fmi2SerializedFMUstateSize(w->inner, state, &payload));
    *size = payload + STATE_HEADER;
    return status;
}

static void put_le(fmi2Byte* at, uint64_t value, int bytes)
{
    for (int i = 0; i < bytes; i++)
        at[i] = (fmi2Byte)((value >> (8 * i)) & 0xff);
}

static uint64_t get_le(const fmi2Byte* at, int bytes)
{
    uint64_t value = 0;
    for (int i = bytes - 1; i >= 0; i--)
        value = (value << 8) | (unsigned char)at[i];
    return value;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    Instance* w = enter(c);
    if (!w)
        return dead(c, "fmi2SerializeFMUstate");
    if (size < STATE_HEADER) {
        tell(w, fmi2Error, "logStatusError", "fmi2SerializeFMUstate: the buffer is smaller "
             "than the state header: pass the size of fmi2SerializedFMUstateSize");
        return fmi2Error;
    }
    memset(bytes, 0, STATE_HEADER);
    memcpy(bytes, STATE_MAGIC, 8);
    put_le(bytes + 8, STATE_FORMAT, 4);
    put_le(bytes + 12, size - STATE_HEADER, 8);
    strncpy((char*)bytes + 20, MODEL_IDENTIFIER, ID_BYTES - 1);
    return leave(w, real.fmi2SerializeFMUstate(w->inner, state, bytes + STATE_HEADER,
                                               size - STATE_HEADER));
}

/* The reason ``bytes`` are not a serialised state of this model (written to ``why``), or 0. */
static int foreign_state(const fmi2Byte bytes[], size_t size, char* why, size_t room)
{
    char id[ID_BYTES];
    if (!bytes || size < STATE_HEADER || memcmp(bytes, STATE_MAGIC, 8) != 0)
        return snprintf(why, room, "%zu bytes that are not a serialised state of these FMUs "
                        "(no " STATE_MAGIC " header)", bytes ? size : 0);
    if (get_le(bytes + 8, 4) != STATE_FORMAT)
        return snprintf(why, room, "state format version %llu, this FMU reads version %u",
                        (unsigned long long)get_le(bytes + 8, 4), STATE_FORMAT);
    memcpy(id, bytes + 20, ID_BYTES);
    id[ID_BYTES - 1] = '\0';
    if (strcmp(id, MODEL_IDENTIFIER) != 0)
        return snprintf(why, room, "a state of the model '%s', not of '%s'", id,
                        MODEL_IDENTIFIER);
    if (get_le(bytes + 12, 8) != size - STATE_HEADER)
        return snprintf(why, room, "the header announces %llu bytes of state, %zu follow "
                        "(truncated or padded)", (unsigned long long)get_le(bytes + 12, 8),
                        size - STATE_HEADER);
    return 0;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate* state)
{
    char why[256], message[320];
    Instance* w = enter(c);
    if (!w)
        return dead(c, "fmi2DeSerializeFMUstate");
    if (foreign_state(bytes, size, why, sizeof why)) {
        snprintf(message, sizeof message, "fmi2DeSerializeFMUstate: %s", why);
        tell(w, fmi2Error, "logStatusError", message);
        return fmi2Error;
    }
    return leave(w, real.fmi2DeSerializeFMUstate(w->inner, bytes + STATE_HEADER,
                                                 size - STATE_HEADER, state));
}

/* Not offered by pythonfmu: an error with a message, as the standard allows. */
#define UNSUPPORTED(f, params)                                                                \
    fmi2Status f params                                                                        \
    {                                                                                          \
        Instance* w = enter(c);                                                                \
        if (!w)                                                                                \
            return dead(c, #f);                                                                \
        tell(w, fmi2Error, "logStatusError", #f " is not supported by this FMU");              \
        return fmi2Error;                                                                      \
    }

UNSUPPORTED(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference vUnknown[],
            size_t nUnknown, const fmi2ValueReference vKnown[], size_t nKnown,
            const fmi2Real dvKnown[], fmi2Real dvUnknown[]))
UNSUPPORTED(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[],
            size_t nvr, const fmi2Integer order[], const fmi2Real value[]))
UNSUPPORTED(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[],
            size_t nvr, const fmi2Integer order[], fmi2Real value[]))
UNSUPPORTED(fmi2CancelStep, (fmi2Component c))
UNSUPPORTED(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status* value))
UNSUPPORTED(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer* value))
UNSUPPORTED(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String* value))
