/*
 * FMI 2.0 co-simulation functions over fmu.h: argument checks, the loops over value
 * references, fmi2Boolean and the variadic logger. Compiled only for FMI 2.0 FMUs.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu.h"

#if FMI_VERSION != 2
#error fmi2_functions.c is the FMI 2.0 glue: compile it with FMI_VERSION 2
#endif

#include "fmi2Functions.h"

/* The logger of FMI 2.0 takes a printf format: pass the text with its '%' doubled, so that
   loggers that format and loggers that do not both show it. */
static void log_fmi2(Instance *S, Status status, const char *category, const char *text)
{
    char escaped[2048];
    size_t i = 0;
    fmi2CallbackLogger logger = (fmi2CallbackLogger)S->log_callback;
    if (logger == NULL) return;
    for (; *text && i + 2 < sizeof escaped; ++text) {
        if (*text == '%') escaped[i++] = '%';
        escaped[i++] = *text;
    }
    escaped[i] = '\0';
    logger(S->log_environment, S->name, (fmi2Status)status, category, escaped);
}

#define INSTANCE Instance *S = (Instance *)c
#define CHECK_ARRAY(p)                                                                          \
    do {                                                                                        \
        if (nvr > 0 && (vr == NULL || (p) == NULL)) {                                           \
            hc_log(S, Error, "%s: %s called with a NULL array", MODEL_NAME, __func__);          \
            return fmi2Error;                                                                   \
        }                                                                                       \
    } while (0)
#define WORST(s, t) ((s) > (t) ? (s) : (t))

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    INSTANCE;
    (void)nCategories;
    (void)categories;
    if (S == NULL) return fmi2Error;
    S->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance probe, *S;
    char *resources;
    (void)visible;
    if (functions == NULL) return NULL;
    if (fmuType != fmi2CoSimulation) {
        memset(&probe, 0, sizeof probe);
        probe.name = (char *)(instanceName == NULL ? MODEL_NAME : instanceName);
        probe.log = log_fmi2;
        probe.log_callback = (AnyFunction)functions->logger;
        probe.log_environment = functions->componentEnvironment;
        hc_log(&probe, Error, "%s: this FMU supports co-simulation only", MODEL_NAME);
        return NULL;
    }
    /* keep the logger and environment, not the caller's struct (it may not outlive the call) */
    resources = hc_resource_path_from_uri(fmuResourceLocation);
    S = hc_instantiate(instanceName, fmuGUID, resources, log_fmi2,
                       (AnyFunction)functions->logger, functions->componentEnvironment,
                       loggingOn != fmi2False);
    free(resources);
    return S;
}

void fmi2FreeInstance(fmi2Component c) { hc_free_instance((Instance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime)
{
    INSTANCE;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (S == NULL) return fmi2Error;
    S->start_time = S->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    INSTANCE;
    if (S == NULL) return fmi2Error;
    return (fmi2Status)hc_enter_initialization(S, S->start_time);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return (fmi2Status)hc_exit_initialization((Instance *)c);
}

fmi2Status fmi2Terminate(fmi2Component c) { return (fmi2Status)hc_terminate((Instance *)c); }

fmi2Status fmi2Reset(fmi2Component c) { return (fmi2Status)hc_reset((Instance *)c); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_get_real(S, vr[i], &value[i]);
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_set_real(S, vr[i], value[i]);
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        int b = 0;
        Status s = hc_get_boolean(S, vr[i], &b);
        value[i] = b ? fmi2True : fmi2False;
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_set_boolean(S, vr[i], value[i] != fmi2False);
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_get_string(S, vr[i], &value[i]);
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_set_string(S, vr[i], value[i]);
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        int v = 0;
        Status s = hc_get_integer(S, vr[i], &v);
        value[i] = (fmi2Integer)v;
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    INSTANCE;
    Status status = OK;
    size_t i;
    if (S == NULL) return fmi2Error;
    CHECK_ARRAY(value);
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_set_integer(S, vr[i], (int)value[i]);
        status = WORST(status, s);
    }
    return (fmi2Status)status;
}

/* ---- FMU state ------------------------------------------------------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    INSTANCE;
    void *state;
    if (S == NULL || FMUstate == NULL) return fmi2Error;
    state = hc_get_state(S, *FMUstate);
    if (state == NULL) return fmi2Error;
    *FMUstate = state;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    return (fmi2Status)hc_set_state((Instance *)c, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)c;
    if (FMUstate == NULL) return fmi2OK;
    hc_free_state(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)c;
    if (FMUstate == NULL || size == NULL) return fmi2Error;
    *size = hc_serialized_size(FMUstate);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    INSTANCE;
    Status status = hc_serialize(FMUstate, serializedState, size);
    if (status != OK)
        hc_log(S, Error, "%s: the buffer for the FMU state is too small", MODEL_NAME);
    return (fmi2Status)status;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    INSTANCE;
    void *state;
    if (FMUstate == NULL) return fmi2Error;
    state = hc_deserialize(S, serializedState, size);
    if (state == NULL) return fmi2Error;
    if (*FMUstate != NULL) hc_free_state(*FMUstate);
    *FMUstate = state;
    return fmi2OK;
}

/* ---- not provided: derivatives, asynchronous steps -------------------------------------- */

static fmi2Status unsupported(fmi2Component c, const char *function)
{
    INSTANCE;
    hc_log(S, Error, "%s: %s is not supported by this FMU", MODEL_NAME, function);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)hc_do_step((Instance *)c, currentCommunicationPoint,
                                  communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

/* doStep never returns fmi2Pending, so there is no asynchronous status to report */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    INSTANCE;
    if (s == fmi2LastSuccessfulTime && S != NULL && value != NULL) {
        *value = S->time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)c;
    (void)s;
    (void)value;
    return fmi2Discard;
}
