/*
 * FMI 3.0 co-simulation functions over fmu.h. Every function of the standard is exported (an
 * importer such as fmpy looks all of them up); those of other interface types and other
 * variable types return fmi3Error with a message. Compiled only for FMI 3.0 FMUs.
 */
#include <stdio.h>
#include <string.h>

#include "fmu.h"

#if FMI_VERSION != 3
#error fmi3_functions.c is the FMI 3.0 glue: compile it with FMI_VERSION 3
#endif

#include "fmi3Functions.h"

static void log_fmi3(Instance *S, Status status, const char *category, const char *text)
{
    fmi3LogMessageCallback logger = (fmi3LogMessageCallback)S->log_callback;
    if (logger != NULL) logger(S->log_environment, (fmi3Status)status, category, text);
}

#define INSTANCE Instance *S = (Instance *)instance
#define WORST(s, t) ((s) > (t) ? (s) : (t))

static fmi3Status arrays(Instance *S, const fmi3ValueReference vr[], size_t nvr,
                         const void *values, size_t nValues, const char *function)
{
    if (S == NULL) return fmi3Error;
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        hc_log(S, Error, "%s: %s called with a NULL array", MODEL_NAME, function);
        return fmi3Error;
    }
    if (nValues != nvr) { /* every variable here is a scalar */
        hc_log(S, Error, "%s: %s expected nValues = %lu, got %lu", MODEL_NAME, function,
               (unsigned long)nvr, (unsigned long)nValues);
        return fmi3Error;
    }
    return fmi3OK;
}

static fmi3Status unsupported(fmi3Instance instance, const char *function)
{
    INSTANCE;
    if (S != NULL) hc_log(S, Error, "%s: %s is not supported by this FMU", MODEL_NAME, function);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    INSTANCE;
    (void)nCategories;
    (void)categories;
    if (S == NULL) return fmi3Error;
    S->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *S;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    S = hc_instantiate(instanceName, instantiationToken, resourcePath, log_fmi3,
                       (AnyFunction)logMessage, instanceEnvironment, loggingOn);
    if (S != NULL && eventModeUsed) {
        hc_log(S, Error, "%s: this FMU has no event mode (hasEventMode = false)", MODEL_NAME);
        hc_free_instance(S);
        return NULL;
    }
    return S;
}

static fmi3Instance other_interface(fmi3String instanceName, fmi3InstanceEnvironment environment,
                                    fmi3LogMessageCallback logMessage)
{
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(instanceName == NULL ? MODEL_NAME : instanceName);
    probe.log = log_fmi3;
    probe.log_callback = (AnyFunction)logMessage;
    probe.log_environment = environment;
    hc_log(&probe, Error, "%s: this FMU supports co-simulation only", MODEL_NAME);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    return other_interface(instanceName, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return other_interface(instanceName, instanceEnvironment, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance) { hc_free_instance((Instance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    return (fmi3Status)hc_enter_initialization((Instance *)instance, startTime);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return (fmi3Status)hc_exit_initialization((Instance *)instance);
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    return (fmi3Status)hc_terminate((Instance *)instance);
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    return (fmi3Status)hc_reset((Instance *)instance);
}

/* the loop over the variables of a get or set: each takes hc_values_at() values (an array's
   elements are its value reference and the ones after it), nValues must be their sum */
#define VALUES_LOOP(TYPES, FUNCTION, BODY)                                                      \
    do {                                                                                        \
        size_t i, j, k = 0;                                                                     \
        for (i = 0; i < nvr && status <= Warning; ++i) {                                        \
            size_t n = hc_values_at(S, vr[i], TYPES, FUNCTION);                                 \
            if (n == 0 || k + n > nValues) {                                                    \
                if (n != 0) values_mismatch(S, FUNCTION, nValues);                              \
                return fmi3Error;                                                               \
            }                                                                                   \
            for (j = 0; j < n && status <= Warning; ++j, ++k) {                                 \
                const unsigned at = vr[i] + (unsigned)j;                                        \
                Status s = BODY;                                                                \
                status = WORST(status, s);                                                      \
            }                                                                                   \
        }                                                                                       \
        if (status <= Warning && k != nValues) {                                                \
            values_mismatch(S, FUNCTION, nValues);                                              \
            return fmi3Error;                                                                   \
        }                                                                                       \
    } while (0)

static void values_mismatch(Instance *S, const char *function, size_t nValues)
{
    hc_log(S, Error, "%s: %s: nValues = %lu is not the number of values of the variables",
           MODEL_NAME, function, (unsigned long)nValues);
}

static fmi3Status pointers(Instance *S, const fmi3ValueReference vr[], size_t nvr,
                           const void *values, const char *function)
{
    if (S == NULL) return fmi3Error;
    if (nvr > 0 && (vr == NULL || values == NULL)) {
        hc_log(S, Error, "%s: %s called with a NULL array", MODEL_NAME, function);
        return fmi3Error;
    }
    return fmi3OK;
}

#define REAL (1u << TYPE_REAL)

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)pointers(S, vr, nvr, values, "fmi3GetFloat64");
    if (status != OK) return fmi3Error;
    VALUES_LOOP(REAL, "fmi3GetFloat64", hc_get_real(S, at, &values[k]));
    return (fmi3Status)status;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)pointers(S, vr, nvr, values, "fmi3SetFloat64");
    if (status != OK) return fmi3Error;
    VALUES_LOOP(REAL, "fmi3SetFloat64", hc_set_real(S, at, values[k]));
    return (fmi3Status)status;
}

/* Integer variables are Int32, Enumerations Int64 (FMI 3.0) */
static Status get_int32(Instance *S, unsigned vr, fmi3Int32 *value)
{
    int v = 0;
    Status status = hc_get_integer(S, vr, &v);
    *value = (fmi3Int32)v;
    return status;
}

static Status get_int64(Instance *S, unsigned vr, fmi3Int64 *value)
{
    int v = 0;
    Status status = hc_get_integer(S, vr, &v);
    *value = (fmi3Int64)v;
    return status;
}

static Status set_int(Instance *S, unsigned vr, long long value)
{
    if (value < -2147483647LL - 1 || value > 2147483647LL) {
        hc_log(S, Error, "%s: %s = %lld is outside its range [%.0f, %.0f]", MODEL_NAME,
               VARIABLES[vr].name, value, VARIABLES[vr].min, VARIABLES[vr].max);
        return Error;
    }
    return hc_set_integer(S, vr, (int)value);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)pointers(S, vr, nvr, values, "fmi3GetInt32");
    if (status != OK) return fmi3Error;
    VALUES_LOOP(1u << TYPE_INTEGER, "fmi3GetInt32", get_int32(S, at, &values[k]));
    return (fmi3Status)status;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)pointers(S, vr, nvr, values, "fmi3SetInt32");
    if (status != OK) return fmi3Error;
    VALUES_LOOP(1u << TYPE_INTEGER, "fmi3SetInt32", set_int(S, at, values[k]));
    return (fmi3Status)status;
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int64 values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)pointers(S, vr, nvr, values, "fmi3GetInt64");
    if (status != OK) return fmi3Error;
    VALUES_LOOP(1u << TYPE_ENUMERATION, "fmi3GetInt64", get_int64(S, at, &values[k]));
    return (fmi3Status)status;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int64 values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)pointers(S, vr, nvr, values, "fmi3SetInt64");
    if (status != OK) return fmi3Error;
    VALUES_LOOP(1u << TYPE_ENUMERATION, "fmi3SetInt64", set_int(S, at, values[k]));
    return (fmi3Status)status;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)arrays(S, vr, nvr, values, nValues, "fmi3GetBoolean");
    size_t i;
    for (i = 0; i < nvr && status <= Warning; ++i) {
        int b = 0;
        Status s = hc_get_boolean(S, vr[i], &b);
        values[i] = b ? fmi3True : fmi3False;
        status = WORST(status, s);
    }
    return (fmi3Status)status;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)arrays(S, vr, nvr, values, nValues, "fmi3SetBoolean");
    size_t i;
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_set_boolean(S, vr[i], values[i] ? 1 : 0);
        status = WORST(status, s);
    }
    return (fmi3Status)status;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)arrays(S, vr, nvr, values, nValues, "fmi3GetString");
    size_t i;
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_get_string(S, vr[i], &values[i]);
        status = WORST(status, s);
    }
    return (fmi3Status)status;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues)
{
    INSTANCE;
    Status status = (Status)arrays(S, vr, nvr, values, nValues, "fmi3SetString");
    size_t i;
    for (i = 0; i < nvr && status <= Warning; ++i) {
        Status s = hc_set_string(S, vr[i], values[i]);
        status = WORST(status, s);
    }
    return (fmi3Status)status;
}

/* the variable types this FMU does not have: an empty call is fine, any variable an error */
#define NO_VARIABLES(NAME, T, CONST)                                                            \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,           \
                    CONST T values[], size_t nValues)                                           \
    {                                                                                           \
        (void)vr;                                                                               \
        (void)values;                                                                           \
        (void)nValues;                                                                          \
        return nvr == 0 ? fmi3OK : unsupported(instance, #NAME " (no variable of this type)");  \
    }
#define GET_SET(T, TYPE)                                                                        \
    NO_VARIABLES(fmi3Get##T, TYPE, )                                                            \
    NO_VARIABLES(fmi3Set##T, TYPE, const)

GET_SET(Float32, fmi3Float32)
GET_SET(Int8, fmi3Int8)
GET_SET(UInt8, fmi3UInt8)
GET_SET(Int16, fmi3Int16)
GET_SET(UInt16, fmi3UInt16)
GET_SET(UInt32, fmi3UInt32)
GET_SET(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi3OK : unsupported(instance, "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return nvr == 0 ? fmi3OK : unsupported(instance, "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)vr;
    (void)values;
    return nvr == 0 ? fmi3OK : unsupported(instance, "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)vr;
    (void)values;
    return nvr == 0 ? fmi3OK : unsupported(instance, "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies");
}

/* ---- FMU state ------------------------------------------------------------------------ */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    INSTANCE;
    void *state;
    if (S == NULL || FMUState == NULL) return fmi3Error;
    if ((state = hc_get_state(S, *FMUState)) == NULL) return fmi3Error;
    *FMUState = state;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    return (fmi3Status)hc_set_state((Instance *)instance, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState == NULL) return fmi3OK;
    hc_free_state(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)instance;
    if (FMUState == NULL || size == NULL) return fmi3Error;
    *size = hc_serialized_size(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    INSTANCE;
    Status status = hc_serialize(FMUState, (char *)serializedState, size);
    if (status != OK)
        hc_log(S, Error, "%s: the buffer for the FMU state is too small", MODEL_NAME);
    return (fmi3Status)status;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    INSTANCE;
    void *state;
    if (FMUState == NULL) return fmi3Error;
    if ((state = hc_deserialize(S, (const char *)serializedState, size)) == NULL)
        return fmi3Error;
    if (*FMUState != NULL) hc_free_state(*FMUState);
    *FMUState = state;
    return fmi3OK;
}

/* ---- not provided: derivatives, configuration, clocks, model exchange ------------------- */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)nvr, (void)intervals, (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions, (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{
    (void)vr, (void)nvr, (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{
    (void)vr, (void)nvr, (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr, (void)nvr, (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate, (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged, (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined, (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates");
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterEventMode");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return unsupported(instance, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates, (void)nContinuousStates;
    return unsupported(instance, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives, (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    (void)eventIndicators, (void)nEventIndicators;
    return unsupported(instance, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates, (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    (void)nominals, (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode (no event mode)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)vr, (void)nvr, (void)orders, (void)values, (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    INSTANCE;
    Status status;
    (void)noSetFMUStatePriorToCurrentPoint;
    status = hc_do_step(S, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded != NULL) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation != NULL) *terminateSimulation = fmi3False;
    if (earlyReturn != NULL) *earlyReturn = fmi3False;
    /* after Discard the state is that of the last communication point */
    if (lastSuccessfulTime != NULL && S != NULL) *lastSuccessfulTime = S->time;
    return (fmi3Status)status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition");
}
