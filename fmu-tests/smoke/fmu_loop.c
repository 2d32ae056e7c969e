/* Smoke harness for the platform binaries of the FMUs: loads the three FMU libraries
 * (TrapezoidReference, KesoAsmc, EhaPlant) with dlopen or LoadLibrary, looks up the FMI 3.0
 * or FMI 2.0 functions by name and runs the closed loop of the docs' coupling order with
 * Ts = 1 ms:
 *
 *   at t_k: read x_ref (reference) and y, x (plant); set x_ref, y on the controller;
 *           step the controller (t_k, Ts); read u; set u on the plant; step plant, reference.
 *
 * Each sample goes to stdout as one line "k x_ref y u x", each double as the 16 hex digits of
 * its bit pattern (exact, and independent of the C runtime's printf). Any status other than
 * OK, a missing function or a library that does not load: a message on stderr, exit 1.
 * fmu-tests/test_platforms.py builds this with gcc, mingw-w64 and aarch64-linux-gnu-gcc and
 * compares the samples of the Windows (wine) and aarch64 (qemu) binaries with Linux's.
 *
 * usage: fmu_loop fmi3|fmi2 STEPS
 *          REF_LIB REF_TOKEN VR_x_ref
 *          CTRL_LIB CTRL_TOKEN VR_x_ref VR_y VR_u
 *          PLANT_LIB PLANT_TOKEN VR_u VR_y VR_x
 *
 * Built with -DKESO_C_LIBRARY (and linked with the C library of crates/keso-control-c), the
 * CTRL_LIB "c-library" runs the controller through that library instead of the FMU (in
 * storage of the caller, the firmware way; the default configuration, the other CTRL
 * arguments unused) and prints max |e| = max |x - x_ref| on stderr at the end:
 * fmu-tests/test_c_library.py compares its samples with the FMU's.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(lib_t lib, const char *name) {
    /* GetProcAddress returns a function pointer; go through memcpy, not a cast. */
    FARPROC f = GetProcAddress(lib, name);
    void *p;
    memcpy(&p, &f, sizeof p);
    return p;
}
static void lib_error(const char *path) {
    fprintf(stderr, "LoadLibrary(%s) failed: error %lu\n", path, (unsigned long)GetLastError());
}
#else
#include <dlfcn.h>
typedef void *lib_t;
static lib_t lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t lib, const char *name) { return dlsym(lib, name); }
static void lib_error(const char *path) { fprintf(stderr, "dlopen(%s): %s\n", path, dlerror()); }
#endif

#ifdef KESO_C_LIBRARY
#include <math.h>
#include "keso_control.h"
#endif

#define TS 1e-3

/* ---- the FMI types used here (as in fmi3PlatformTypes.h / fmi2TypesPlatform.h) ---- */
typedef void *fmiInstance;
typedef uint32_t fmi3ValueReference;
typedef int fmi3Status; /* enum: fmi3OK = 0 */
typedef void (*fmi3LogMessageCallback)(void *env, fmi3Status status, const char *category,
                                       const char *message);
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status; /* enum: fmi2OK = 0 */
typedef int fmi2Boolean;
typedef struct {
    void (*logger)(void *env, const char *instance, fmi2Status status, const char *category,
                   const char *message, ...);
    void *(*allocateMemory)(size_t n, size_t size);
    void (*freeMemory)(void *p);
    void (*stepFinished)(void *env, fmi2Status status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

/* One FMU: its library, its instance and the functions of the version in use. */
typedef struct {
    const char *name;
    lib_t lib;
    fmiInstance inst;
    /* FMI 3.0 */
    fmiInstance (*instantiate3)(const char *, const char *, const char *, bool, bool, bool,
                                bool, const fmi3ValueReference *, size_t, void *,
                                fmi3LogMessageCallback, void *);
    int (*enter_init3)(fmiInstance, bool, double, double, bool, double);
    int (*do_step3)(fmiInstance, double, double, bool, bool *, bool *, bool *, double *);
    int (*set3)(fmiInstance, const fmi3ValueReference *, size_t, const double *, size_t);
    int (*get3)(fmiInstance, const fmi3ValueReference *, size_t, double *, size_t);
    /* FMI 2.0 */
    fmiInstance (*instantiate2)(const char *, int, const char *, const char *,
                                const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    int (*setup2)(fmiInstance, fmi2Boolean, double, double, fmi2Boolean, double);
    int (*enter_init2)(fmiInstance);
    int (*do_step2)(fmiInstance, double, double, fmi2Boolean);
    int (*set2)(fmiInstance, const fmi2ValueReference *, size_t, const double *);
    int (*get2)(fmiInstance, const fmi2ValueReference *, size_t, double *);
    /* both */
    const char *(*get_version)(void);
    int (*exit_init)(fmiInstance);
    int (*terminate)(fmiInstance);
    void (*free_instance)(fmiInstance);
} Fmu;

static int v2; /* 1: FMI 2.0, 0: FMI 3.0 */

static void die(const char *what, const char *fmu) {
    fprintf(stderr, "fmu_loop: %s: %s\n", fmu, what);
    exit(1);
}

static void *need(Fmu *f, const char *name) {
    void *p = lib_sym(f->lib, name);
    if (p == NULL) die(name, f->name);
    return p;
}

/* Assign a symbol to a function pointer without a function/object pointer cast. */
#define LOOKUP(f, field, sym)                    \
    do {                                         \
        void *p_ = need((f), (sym));             \
        memcpy(&(f)->field, &p_, sizeof p_);     \
    } while (0)

static void logger3(void *env, fmi3Status status, const char *category, const char *message) {
    fprintf(stderr, "[%s] status %d %s: %s\n", (const char *)env, status, category, message);
}

static void logger2(void *env, const char *instance, fmi2Status status, const char *category,
                 const char *message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", instance, status, category, message);
}

static void check(int status, const char *what, const Fmu *f) {
    if (status != 0) {
        fprintf(stderr, "fmu_loop: %s: %s returned status %d\n", f->name, what, status);
        exit(1);
    }
}

static void load(Fmu *f, const char *name, const char *path, const char *token) {
    static const fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    f->name = name;
    f->lib = lib_open(path);
    if (f->lib == NULL) {
        lib_error(path);
        exit(1);
    }
    if (v2) {
        LOOKUP(f, get_version, "fmi2GetVersion");
        LOOKUP(f, instantiate2, "fmi2Instantiate");
        LOOKUP(f, setup2, "fmi2SetupExperiment");
        LOOKUP(f, enter_init2, "fmi2EnterInitializationMode");
        LOOKUP(f, exit_init, "fmi2ExitInitializationMode");
        LOOKUP(f, do_step2, "fmi2DoStep");
        LOOKUP(f, set2, "fmi2SetReal");
        LOOKUP(f, get2, "fmi2GetReal");
        LOOKUP(f, terminate, "fmi2Terminate");
        LOOKUP(f, free_instance, "fmi2FreeInstance");
        if (strcmp(f->get_version(), "2.0") != 0) die("fmi2GetVersion is not 2.0", name);
        f->inst = f->instantiate2(name, 1 /* fmi2CoSimulation */, token, NULL, &callbacks, 0, 0);
        if (f->inst == NULL) die("fmi2Instantiate returned NULL", name);
        check(f->setup2(f->inst, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", f);
        check(f->enter_init2(f->inst), "fmi2EnterInitializationMode", f);
    } else {
        LOOKUP(f, get_version, "fmi3GetVersion");
        LOOKUP(f, instantiate3, "fmi3InstantiateCoSimulation");
        LOOKUP(f, enter_init3, "fmi3EnterInitializationMode");
        LOOKUP(f, exit_init, "fmi3ExitInitializationMode");
        LOOKUP(f, do_step3, "fmi3DoStep");
        LOOKUP(f, set3, "fmi3SetFloat64");
        LOOKUP(f, get3, "fmi3GetFloat64");
        LOOKUP(f, terminate, "fmi3Terminate");
        LOOKUP(f, free_instance, "fmi3FreeInstance");
        if (strncmp(f->get_version(), "3.", 2) != 0) die("fmi3GetVersion is not 3.x", name);
        f->inst = f->instantiate3(name, token, NULL, false, false, false, false, NULL, 0,
                                  (void *)name, logger3, NULL);
        if (f->inst == NULL) die("fmi3InstantiateCoSimulation returned NULL", name);
        check(f->enter_init3(f->inst, false, 0.0, 0.0, false, 0.0),
              "fmi3EnterInitializationMode", f);
    }
    check(f->exit_init(f->inst), "ExitInitializationMode", f);
}

static void get(Fmu *f, const uint32_t *vr, size_t n, double *v) {
    if (v2) {
        fmi2ValueReference r[4];
        for (size_t i = 0; i < n; i++) r[i] = vr[i];
        check(f->get2(f->inst, r, n, v), "fmi2GetReal", f);
    } else {
        check(f->get3(f->inst, vr, n, v, n), "fmi3GetFloat64", f);
    }
}

static void set(Fmu *f, const uint32_t *vr, size_t n, const double *v) {
    if (v2) {
        fmi2ValueReference r[4];
        for (size_t i = 0; i < n; i++) r[i] = vr[i];
        check(f->set2(f->inst, r, n, v), "fmi2SetReal", f);
    } else {
        check(f->set3(f->inst, vr, n, v, n), "fmi3SetFloat64", f);
    }
}

static void step(Fmu *f, double t, double h) {
    if (v2) {
        check(f->do_step2(f->inst, t, h, 1), "fmi2DoStep", f);
    } else {
        bool event = false, terminate = false, early = false;
        double last = 0.0;
        check(f->do_step3(f->inst, t, h, true, &event, &terminate, &early, &last), "fmi3DoStep",
              f);
        if (terminate || early) die("fmi3DoStep asked to terminate or returned early", f->name);
    }
}

static uint32_t vr_arg(const char *s) {
    char *end;
    unsigned long v = strtoul(s, &end, 10);
    if (*s == '\0' || *end != '\0') {
        fprintf(stderr, "fmu_loop: bad value reference %s\n", s);
        exit(2);
    }
    return (uint32_t)v;
}

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

int main(int argc, char **argv) {
    if (argc != 16 || (strcmp(argv[1], "fmi3") != 0 && strcmp(argv[1], "fmi2") != 0)) {
        fprintf(stderr,
                "usage: fmu_loop fmi3|fmi2 STEPS REF_LIB REF_TOKEN VR_x_ref CTRL_LIB "
                "CTRL_TOKEN VR_x_ref VR_y VR_u PLANT_LIB PLANT_TOKEN VR_u VR_y VR_x\n");
        return 2;
    }
    v2 = strcmp(argv[1], "fmi2") == 0;
    const long steps = strtol(argv[2], NULL, 10);
    const uint32_t ref_out[1] = {vr_arg(argv[5])};
    const uint32_t ctrl_in[2] = {vr_arg(argv[8]), vr_arg(argv[9])}; /* x_ref, y */
    const uint32_t ctrl_out[1] = {vr_arg(argv[10])};                 /* u */
    const uint32_t plant_in[1] = {vr_arg(argv[13])};                 /* u */
    const uint32_t plant_out[2] = {vr_arg(argv[14]), vr_arg(argv[15])}; /* y, x */

    Fmu ref, ctrl, plant;
    memset(&ref, 0, sizeof ref);
    memset(&ctrl, 0, sizeof ctrl);
    memset(&plant, 0, sizeof plant);
    load(&ref, "TrapezoidReference", argv[3], argv[4]);
    const bool c_library = strcmp(argv[6], "c-library") == 0;
#ifdef KESO_C_LIBRARY
    /* The controller in static storage, as firmware without a heap holds it. */
    static _Alignas(16) unsigned char storage[4096];
    KesoController *keso = NULL;
    if (c_library) {
        KesoConfig config;
        char why[256];
        if (keso_controller_size() > sizeof storage || keso_controller_align() > 16)
            die("the controller needs more storage than fmu_loop has", "c-library");
        if (keso_config_default(&config) != KESO_STATUS_OK ||
            keso_config_check(&config, why, sizeof why) != KESO_STATUS_OK)
            die(why, "c-library");
        if (keso_controller_init(storage, sizeof storage, &config, &keso) != KESO_STATUS_OK)
            die("keso_controller_init failed", "c-library");
    }
    double max_error = 0.0;
#else
    if (c_library) die("built without -DKESO_C_LIBRARY", "c-library");
#endif
    if (!c_library) load(&ctrl, "KesoAsmc", argv[6], argv[7]);
    load(&plant, "EhaPlant", argv[11], argv[12]);

    for (long k = 0; k < steps; k++) {
        const double t = (double)k * TS;
        double x_ref, yx[2], u;
        get(&ref, ref_out, 1, &x_ref);
        get(&plant, plant_out, 2, yx);
        if (c_library) {
#ifdef KESO_C_LIBRARY
            const KesoMeasurement m = {.y = yx[0], .x_ref = x_ref};
            if (keso_controller_step(keso, &m, &u) != KESO_STATUS_OK)
                die("keso_controller_step failed", "c-library");
            if (fabs(yx[1] - x_ref) > max_error) max_error = fabs(yx[1] - x_ref);
#endif
        } else {
            const double in[2] = {x_ref, yx[0]};
            set(&ctrl, ctrl_in, 2, in);
            step(&ctrl, t, TS);
            get(&ctrl, ctrl_out, 1, &u);
        }
        set(&plant, plant_in, 1, &u);
        step(&plant, t, TS);
        step(&ref, t, TS);
        printf("%ld %016" PRIx64 " %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", k,
               bits(x_ref), bits(yx[0]), bits(u), bits(yx[1]));
    }
#ifdef KESO_C_LIBRARY
    if (c_library) fprintf(stderr, "max |e| = %.6e m\n", max_error);
#endif
    Fmu *all[3] = {&ref, &ctrl, &plant};
    for (int i = 0; i < 3; i++) {
        if (all[i]->inst == NULL) continue; /* the controller of the c-library run */
        check(all[i]->terminate(all[i]->inst), "Terminate", all[i]);
        all[i]->free_instance(all[i]->inst);
    }
    return 0;
}
