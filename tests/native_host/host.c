/*
 * A minimal FMI co-simulation host, as Simulink, Dymola, OMSimulator or fmusim load an FMU:
 * load the binary, instantiate, set parameters, initialise, step on a fixed grid, print the
 * outputs. No Python anywhere; the tests start it with an empty environment.
 *
 *   host FMI LIBRARY TOKEN STOP STEP ITEM...
 *     FMI       2 or 3
 *     LIBRARY   path of binaries/<platform>/<model>.so|.dll of an extracted FMU
 *     ITEM      r:VR=VALUE   set a Real (parameter or input) before initialisation
 *               b:VR=0|1     set a Boolean parameter      s:VR=TEXT  set a String parameter
 *               n:VR=INT     set an Integer parameter (FMI 3.0: Int32)
 *               e:VR=INT     set an Enumeration parameter (FMI 2.0: as Integer, 3.0: Int64)
 *               a:VR=V,V,... set a Float64 array parameter whole (FMI 3.0)
 *               i:VR@T=VALUE set the Real input VR to VALUE at the first point t >= T
 *               o:VR         print this Real output
 *               save@T, restore@T  save the FMU state at t = T; restore it once at t = T
 *               reload@T     at t = T: get the FMU state, serialise it (its size printed as
 *                            "STATE n"), apply the patches, deserialise it and set it
 *               patch:OFFSET=HEX   overwrite the serialised state at OFFSET with these bytes
 *               foreign@T    at t = T: get the FMU state into a 64-byte buffer that is not one
 *                            of the FMU's states (as a state of another, smaller FMU)
 *               start=T0     the start time (default 0; nan, inf accepted)
 *               stepsize@T=H at t = T: one doStep of H (nan, inf accepted) instead of STEP
 *
 * Output lines: "ROW t v..." (%.17g) after initialisation and after every step, "LOG status
 * category: message" for every log message, "FAIL function status" when a call fails. Exit
 * status 0 when the run reached STOP, 2 after Discard, 3 after Error or a load failure.
 */
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
#else
#include <dlfcn.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(Library lib, const char *name) { return dlsym(lib, name); }
#endif

#define MAX_ITEMS 4096
#define MAX_ARRAY_VALUES 4096

typedef struct {
    char kind; /* r b s n e a i o */
    unsigned vr;
    double time, value;
    const char *text;
    double *array; /* kind a: its values */
    size_t n_array;
    int done;
} Item;

static double array_values[MAX_ARRAY_VALUES];
static size_t n_array_values;

static char resources2[4200], resources3[4200]; /* the FMU's resources/ as URI and path */
static Item items[MAX_ITEMS];
static double values[MAX_ITEMS];
static int n_items;
static double save_time = -1.0, restore_time = -1.0, reload_time = -1.0, foreign_time = -1.0;
static double start_time = 0.0, odd_step_time = -1.0, odd_step = 0.0;
#define MAX_PATCHES 16
static struct {
    size_t offset, n;
    unsigned char bytes[64];
} patches[MAX_PATCHES];
static int n_patches;

static int parse_patch(const char *a)
{
    const char *eq = strchr(a, '=');
    size_t n = 0;
    if (eq == NULL || n_patches >= MAX_PATCHES) return 0;
    patches[n_patches].offset = (size_t)strtoul(a + 6, NULL, 10);
    for (eq = eq + 1; eq[0] && eq[1] && n < sizeof patches[0].bytes; eq += 2) {
        char hex[3] = {eq[0], eq[1], '\0'};
        patches[n_patches].bytes[n++] = (unsigned char)strtoul(hex, NULL, 16);
    }
    patches[n_patches++].n = n;
    return 1;
}

/* the state serialised, patched and deserialised: what a tool reading a state file does */
static void apply_patches(char *buffer, size_t size)
{
    int i;
    printf("STATE %lu\n", (unsigned long)size);
    for (i = 0; i < n_patches; ++i)
        if (patches[i].offset + patches[i].n <= size)
            memcpy(buffer + patches[i].offset, patches[i].bytes, patches[i].n);
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    (void)name;
    printf("LOG %d %s: ", (int)status, category ? category : "");
    va_start(args, message);
    vprintf(message, args);
    va_end(args);
    printf("\n");
    fflush(stdout);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    (void)env;
    printf("LOG %d %s: %s\n", (int)status, category ? category : "", message ? message : "");
    fflush(stdout);
}

/* <fmu>/binaries/<platform>/<model>.so -> <fmu>/resources (FMI 2.0: a file URI) */
static void find_resources(const char *library)
{
    char root[4096];
    int cut = 0;
    size_t n = strlen(library);
    if (n >= sizeof root) n = sizeof root - 1;
    memcpy(root, library, n);
    root[n] = '\0';
    while (n > 0 && cut < 3) {
        --n;
        if (root[n] == '/' || root[n] == '\\') {
            root[n] = '\0';
            ++cut;
        }
    }
    snprintf(resources2, sizeof resources2, "file://%s/resources", root);
    snprintf(resources3, sizeof resources3, "%s/resources/", root);
}

static int parse_items(int argc, char **argv)
{
    int k;
    for (k = 0; k < argc && n_items < MAX_ITEMS; ++k) {
        Item *it = &items[n_items];
        const char *a = argv[k];
        memset(it, 0, sizeof *it);
        if (strncmp(a, "save@", 5) == 0) {
            save_time = atof(a + 5);
            continue;
        }
        if (strncmp(a, "restore@", 8) == 0) {
            restore_time = atof(a + 8);
            continue;
        }
        if (strncmp(a, "reload@", 7) == 0) {
            reload_time = atof(a + 7);
            continue;
        }
        if (strncmp(a, "foreign@", 8) == 0) {
            foreign_time = atof(a + 8);
            continue;
        }
        if (strncmp(a, "start=", 6) == 0) {
            start_time = strtod(a + 6, NULL);
            continue;
        }
        if (strncmp(a, "stepsize@", 9) == 0) {
            const char *eq = strchr(a, '=');
            if (eq == NULL) return 0;
            odd_step_time = atof(a + 9);
            odd_step = strtod(eq + 1, NULL);
            continue;
        }
        if (strncmp(a, "patch:", 6) == 0) {
            if (!parse_patch(a)) return 0;
            continue;
        }
        it->kind = a[0];
        it->vr = (unsigned)strtoul(a + 2, NULL, 10);
        if (it->kind == 'i') {
            const char *at = strchr(a, '@'), *eq = strchr(a, '=');
            if (at == NULL || eq == NULL) return 0;
            it->time = atof(at + 1);
            it->value = atof(eq + 1);
        } else if (it->kind == 'a') {
            const char *p = strchr(a, '=');
            if (p == NULL) return 0;
            it->array = &array_values[n_array_values];
            do {
                if (n_array_values == MAX_ARRAY_VALUES) return 0;
                array_values[n_array_values++] = atof(p + 1);
                ++it->n_array;
            } while ((p = strchr(p + 1, ',')) != NULL);
        } else if (it->kind != 'o') {
            const char *eq = strchr(a, '=');
            if (eq == NULL) return 0;
            it->text = eq + 1;
            it->value = atof(eq + 1);
        }
        ++n_items;
    }
    return 1;
}

#define LOAD(T, name)                                                                           \
    T name = (T)symbol(lib, #name);                                                             \
    if (name == NULL) {                                                                         \
        printf("FAIL load %s\n", #name);                                                        \
        return 3;                                                                               \
    }

static int run2(Library lib, const char *token, double stop, double step)
{
    LOAD(fmi2InstantiateTYPE *, fmi2Instantiate)
    LOAD(fmi2FreeInstanceTYPE *, fmi2FreeInstance)
    LOAD(fmi2SetupExperimentTYPE *, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE *, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE *, fmi2ExitInitializationMode)
    LOAD(fmi2TerminateTYPE *, fmi2Terminate)
    LOAD(fmi2SetRealTYPE *, fmi2SetReal)
    LOAD(fmi2GetRealTYPE *, fmi2GetReal)
    LOAD(fmi2SetBooleanTYPE *, fmi2SetBoolean)
    LOAD(fmi2SetStringTYPE *, fmi2SetString)
    LOAD(fmi2SetIntegerTYPE *, fmi2SetInteger)
    LOAD(fmi2DoStepTYPE *, fmi2DoStep)
    LOAD(fmi2GetFMUstateTYPE *, fmi2GetFMUstate)
    LOAD(fmi2SetFMUstateTYPE *, fmi2SetFMUstate)
    LOAD(fmi2FreeFMUstateTYPE *, fmi2FreeFMUstate)
    LOAD(fmi2SerializedFMUstateSizeTYPE *, fmi2SerializedFMUstateSize)
    LOAD(fmi2SerializeFMUstateTYPE *, fmi2SerializeFMUstate)
    LOAD(fmi2DeSerializeFMUstateTYPE *, fmi2DeSerializeFMUstate)
    fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, token, resources2, &callbacks,
                                      fmi2False, fmi2False);
    fmi2FMUstate state = NULL, copy = NULL, foreign = NULL;
    fmi2Status status = fmi2OK;
    long n = (long)(stop / step + 0.5), k;
    int i, restored = 0, reloaded = 0, odd = 0;
    size_t size = 0;
    char *buffer = NULL;
#define CALL(f, ...)                                                                            \
    if ((status = f(__VA_ARGS__)) > fmi2Warning) {                                              \
        printf("FAIL %s %d\n", #f, (int)status);                                                \
        goto END;                                                                               \
    }
    if (c == NULL) {
        printf("FAIL fmi2Instantiate 3\n");
        return 3;
    }
    CALL(fmi2SetupExperiment, c, fmi2False, 0.0, start_time, fmi2True, start_time + stop)
    for (i = 0; i < n_items; ++i) {
        Item *it = &items[i];
        fmi2Boolean b = it->value != 0.0;
        fmi2Integer integer = (fmi2Integer)it->value;
        if (it->kind == 'n' || it->kind == 'e') CALL(fmi2SetInteger, c, &it->vr, 1, &integer)
        if (it->kind == 'r') CALL(fmi2SetReal, c, &it->vr, 1, &it->value)
        if (it->kind == 'b') CALL(fmi2SetBoolean, c, &it->vr, 1, &b)
        if (it->kind == 's') CALL(fmi2SetString, c, &it->vr, 1, &it->text)
    }
    CALL(fmi2EnterInitializationMode, c)
    for (k = 0; k <= n; ++k) {
        double t = start_time + k * step;
        for (i = 0; i < n_items; ++i) {
            Item *it = &items[i];
            if (it->kind == 'i' && !it->done && it->time <= t + 1e-9) {
                CALL(fmi2SetReal, c, &it->vr, 1, &it->value)
                it->done = 1;
            }
        }
        if (k == 0) CALL(fmi2ExitInitializationMode, c)
        for (i = 0; i < n_items; ++i) /* read all first: the logger prints lines too */
            if (items[i].kind == 'o') CALL(fmi2GetReal, c, &items[i].vr, 1, &values[i])
        printf("ROW %.17g", t);
        for (i = 0; i < n_items; ++i)
            if (items[i].kind == 'o') printf(" %.17g", values[i]);
        printf("\n");
        if (k == n) break;
        if (save_time >= 0.0 && t > save_time - 1e-9 && state == NULL)
            CALL(fmi2GetFMUstate, c, &state)
        if (restore_time >= 0.0 && !restored && t > restore_time - 1e-9 && state != NULL) {
            CALL(fmi2SetFMUstate, c, state)
            restored = 1;
            printf("RESTORED\n");
        }
        if (reload_time >= 0.0 && !reloaded && t > reload_time - 1e-9) {
            reloaded = 1;
            CALL(fmi2GetFMUstate, c, &copy)
            CALL(fmi2SerializedFMUstateSize, c, copy, &size)
            if ((buffer = (char *)malloc(size)) == NULL) goto END;
            CALL(fmi2SerializeFMUstate, c, copy, (fmi2Byte *)buffer, size)
            fmi2FreeFMUstate(c, &copy);
            apply_patches(buffer, size);
            CALL(fmi2DeSerializeFMUstate, c, (fmi2Byte *)buffer, size, &copy)
            CALL(fmi2SetFMUstate, c, copy)
            printf("RELOADED\n");
        }
        if (foreign_time >= 0.0 && foreign == NULL && t > foreign_time - 1e-9) {
            fmi2FMUstate given = foreign = calloc(1, 64);
            CALL(fmi2GetFMUstate, c, &given)
        }
        if (odd_step_time >= 0.0 && !odd && t > odd_step_time - 1e-9) {
            odd = 1;
            CALL(fmi2DoStep, c, t, odd_step, fmi2True)
            continue;
        }
        CALL(fmi2DoStep, c, t, step, fmi2True)
    }
END:
    free(buffer);
    free(foreign);
    if (copy != NULL) fmi2FreeFMUstate(c, &copy);
    if (state != NULL) fmi2FreeFMUstate(c, &state);
    if (status <= fmi2Discard) fmi2Terminate(c);
    fmi2FreeInstance(c);
    return status <= fmi2Warning ? 0 : status == fmi2Discard ? 2 : 3;
#undef CALL
}

static int run3(Library lib, const char *token, double stop, double step)
{
    LOAD(fmi3InstantiateCoSimulationTYPE *, fmi3InstantiateCoSimulation)
    LOAD(fmi3FreeInstanceTYPE *, fmi3FreeInstance)
    LOAD(fmi3EnterInitializationModeTYPE *, fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationModeTYPE *, fmi3ExitInitializationMode)
    LOAD(fmi3TerminateTYPE *, fmi3Terminate)
    LOAD(fmi3SetFloat64TYPE *, fmi3SetFloat64)
    LOAD(fmi3GetFloat64TYPE *, fmi3GetFloat64)
    LOAD(fmi3SetBooleanTYPE *, fmi3SetBoolean)
    LOAD(fmi3SetStringTYPE *, fmi3SetString)
    LOAD(fmi3SetInt32TYPE *, fmi3SetInt32)
    LOAD(fmi3SetInt64TYPE *, fmi3SetInt64)
    LOAD(fmi3DoStepTYPE *, fmi3DoStep)
    LOAD(fmi3GetFMUStateTYPE *, fmi3GetFMUState)
    LOAD(fmi3SetFMUStateTYPE *, fmi3SetFMUState)
    LOAD(fmi3FreeFMUStateTYPE *, fmi3FreeFMUState)
    LOAD(fmi3SerializedFMUStateSizeTYPE *, fmi3SerializedFMUStateSize)
    LOAD(fmi3SerializeFMUStateTYPE *, fmi3SerializeFMUState)
    LOAD(fmi3DeserializeFMUStateTYPE *, fmi3DeserializeFMUState)
    fmi3Instance c =
        fmi3InstantiateCoSimulation("host", token, resources3, fmi3False, fmi3False, fmi3False,
                                    fmi3False, NULL, 0, NULL, logger3, NULL);
    fmi3FMUState state = NULL, copy = NULL, foreign = NULL;
    fmi3Status status = fmi3OK;
    long n = (long)(stop / step + 0.5), k;
    int i, restored = 0, reloaded = 0, odd = 0;
    size_t size = 0;
    char *buffer = NULL;
#define CALL(f, ...)                                                                            \
    if ((status = f(__VA_ARGS__)) > fmi3Warning) {                                              \
        printf("FAIL %s %d\n", #f, (int)status);                                                \
        goto END;                                                                               \
    }
    if (c == NULL) {
        printf("FAIL fmi3InstantiateCoSimulation 3\n");
        return 3;
    }
    for (i = 0; i < n_items; ++i) {
        Item *it = &items[i];
        fmi3Boolean b = it->value != 0.0;
        fmi3Int32 int32 = (fmi3Int32)it->value;
        fmi3Int64 int64 = (fmi3Int64)it->value;
        if (it->kind == 'n') CALL(fmi3SetInt32, c, &it->vr, 1, &int32, 1)
        if (it->kind == 'e') CALL(fmi3SetInt64, c, &it->vr, 1, &int64, 1)
        if (it->kind == 'a') CALL(fmi3SetFloat64, c, &it->vr, 1, it->array, it->n_array)
        if (it->kind == 'r') CALL(fmi3SetFloat64, c, &it->vr, 1, &it->value, 1)
        if (it->kind == 'b') CALL(fmi3SetBoolean, c, &it->vr, 1, &b, 1)
        if (it->kind == 's') CALL(fmi3SetString, c, &it->vr, 1, &it->text, 1)
    }
    CALL(fmi3EnterInitializationMode, c, fmi3False, 0.0, start_time, fmi3True, start_time + stop)
    for (k = 0; k <= n; ++k) {
        double t = start_time + k * step;
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        for (i = 0; i < n_items; ++i) {
            Item *it = &items[i];
            if (it->kind == 'i' && !it->done && it->time <= t + 1e-9) {
                CALL(fmi3SetFloat64, c, &it->vr, 1, &it->value, 1)
                it->done = 1;
            }
        }
        if (k == 0) CALL(fmi3ExitInitializationMode, c)
        for (i = 0; i < n_items; ++i) /* read all first: the logger prints lines too */
            if (items[i].kind == 'o') CALL(fmi3GetFloat64, c, &items[i].vr, 1, &values[i], 1)
        printf("ROW %.17g", t);
        for (i = 0; i < n_items; ++i)
            if (items[i].kind == 'o') printf(" %.17g", values[i]);
        printf("\n");
        if (k == n) break;
        if (save_time >= 0.0 && t > save_time - 1e-9 && state == NULL)
            CALL(fmi3GetFMUState, c, &state)
        if (restore_time >= 0.0 && !restored && t > restore_time - 1e-9 && state != NULL) {
            CALL(fmi3SetFMUState, c, state)
            restored = 1;
            printf("RESTORED\n");
        }
        if (reload_time >= 0.0 && !reloaded && t > reload_time - 1e-9) {
            reloaded = 1;
            CALL(fmi3GetFMUState, c, &copy)
            CALL(fmi3SerializedFMUStateSize, c, copy, &size)
            if ((buffer = (char *)malloc(size)) == NULL) goto END;
            CALL(fmi3SerializeFMUState, c, copy, (fmi3Byte *)buffer, size)
            fmi3FreeFMUState(c, &copy);
            apply_patches(buffer, size);
            CALL(fmi3DeserializeFMUState, c, (fmi3Byte *)buffer, size, &copy)
            CALL(fmi3SetFMUState, c, copy)
            printf("RELOADED\n");
        }
        if (foreign_time >= 0.0 && foreign == NULL && t > foreign_time - 1e-9) {
            fmi3FMUState given = foreign = calloc(1, 64);
            CALL(fmi3GetFMUState, c, &given)
        }
        if (odd_step_time >= 0.0 && !odd && t > odd_step_time - 1e-9) {
            odd = 1;
            CALL(fmi3DoStep, c, t, odd_step, fmi3True, &event, &terminate, &early, &last)
            continue;
        }
        CALL(fmi3DoStep, c, t, step, fmi3True, &event, &terminate, &early, &last)
    }
END:
    free(buffer);
    free(foreign);
    if (copy != NULL) fmi3FreeFMUState(c, &copy);
    if (state != NULL) fmi3FreeFMUState(c, &state);
    if (status <= fmi3Discard) fmi3Terminate(c);
    fmi3FreeInstance(c);
    return status <= fmi3Warning ? 0 : status == fmi3Discard ? 2 : 3;
#undef CALL
}

int main(int argc, char **argv)
{
    Library lib;
    int fmi, rc;
    if (argc < 6 || !parse_items(argc - 6, argv + 6)) {
        fprintf(stderr, "usage: host FMI LIBRARY TOKEN STOP STEP ITEM...\n");
        return 64;
    }
    fmi = atoi(argv[1]);
    find_resources(argv[2]);
    lib = open_library(argv[2]);
    if (lib == NULL) {
#ifdef _WIN32
        printf("FAIL load %s (error %lu)\n", argv[2], (unsigned long)GetLastError());
#else
        printf("FAIL load %s (%s)\n", argv[2], dlerror());
#endif
        return 3;
    }
    rc = fmi == 3 ? run3(lib, argv[3], atof(argv[4]), atof(argv[5]))
                  : run2(lib, argv[3], atof(argv[4]), atof(argv[5]));
    fflush(stdout);
    return rc;
}
