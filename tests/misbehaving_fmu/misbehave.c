/*
 * An FMI 2.0 co-simulation FMU that misbehaves at t >= at (parameter "at", default 1 s), as a
 * broken FMU of another tool might: compiled with -DMISBEHAVE=0 it is well behaved (its output
 * y is the time), 1 calls exit(0), 2 abort(), 3 writes through a null pointer, 4 never returns
 * from fmi2DoStep. Test material of tests/test_reliability_hosts.py, not part of hydrocosim.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef MISBEHAVE
#define MISBEHAVE 0
#endif

typedef struct {
    double time, at;
} Instance;

static void misbehave(void)
{
#if MISBEHAVE == 1
    exit(0);
#elif MISBEHAVE == 2
    abort();
#elif MISBEHAVE == 3
    *(volatile int *)0 = 1;
#elif MISBEHAVE == 4
    for (;;) {
    }
#endif
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    (void)c, (void)on, (void)n, (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *f, fmi2Boolean vis, fmi2Boolean log)
{
    Instance *s = (Instance *)calloc(1, sizeof(Instance));
    (void)name, (void)type, (void)guid, (void)res, (void)f, (void)vis, (void)log;
    if (s != NULL) s->at = 1.0;
    return s;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                               fmi2Boolean sd, fmi2Real stop)
{
    (void)td, (void)tol, (void)sd, (void)stop;
    ((Instance *)c)->time = start;
    return fmi2OK;
}

#define NOTHING(name)                                                                          \
    fmi2Status name(fmi2Component c)                                                          \
    {                                                                                          \
        (void)c;                                                                               \
        return fmi2OK;                                                                         \
    }
NOTHING(fmi2EnterInitializationMode)
NOTHING(fmi2ExitInitializationMode)
NOTHING(fmi2Terminate)
NOTHING(fmi2Reset)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Instance *s = (Instance *)c;
    size_t i;
    for (i = 0; i < n; ++i) v[i] = vr[i] == 0 ? s->time : s->at;
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[])
{
    size_t i;
    for (i = 0; i < n; ++i)
        if (vr[i] == 1) ((Instance *)c)->at = v[i];
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no)
{
    Instance *s = (Instance *)c;
    (void)no;
    if (t >= s->at - 1e-9) misbehave();
    s->time = t + h;
    return fmi2OK;
}

/* the rest of the FMI 2.0 co-simulation interface: not supported */
#define REFUSE(name, ...)                                                                      \
    fmi2Status name(__VA_ARGS__) { return fmi2Error; }
REFUSE(fmi2GetInteger, fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Integer v[])
REFUSE(fmi2GetBoolean, fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2Boolean v[])
REFUSE(fmi2GetString, fmi2Component c, const fmi2ValueReference r[], size_t n, fmi2String v[])
REFUSE(fmi2SetInteger, fmi2Component c, const fmi2ValueReference r[], size_t n,
       const fmi2Integer v[])
REFUSE(fmi2SetBoolean, fmi2Component c, const fmi2ValueReference r[], size_t n,
       const fmi2Boolean v[])
REFUSE(fmi2SetString, fmi2Component c, const fmi2ValueReference r[], size_t n,
       const fmi2String v[])
REFUSE(fmi2GetFMUstate, fmi2Component c, fmi2FMUstate *s)
REFUSE(fmi2SetFMUstate, fmi2Component c, fmi2FMUstate s)
REFUSE(fmi2FreeFMUstate, fmi2Component c, fmi2FMUstate *s)
REFUSE(fmi2SerializedFMUstateSize, fmi2Component c, fmi2FMUstate s, size_t *n)
REFUSE(fmi2SerializeFMUstate, fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
REFUSE(fmi2DeSerializeFMUstate, fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
REFUSE(fmi2GetDirectionalDerivative, fmi2Component c, const fmi2ValueReference u[], size_t nu,
       const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[])
REFUSE(fmi2SetRealInputDerivatives, fmi2Component c, const fmi2ValueReference r[], size_t n,
       const fmi2Integer o[], const fmi2Real v[])
REFUSE(fmi2GetRealOutputDerivatives, fmi2Component c, const fmi2ValueReference r[], size_t n,
       const fmi2Integer o[], fmi2Real v[])
REFUSE(fmi2CancelStep, fmi2Component c)
REFUSE(fmi2GetStatus, fmi2Component c, const fmi2StatusKind k, fmi2Status *v)
REFUSE(fmi2GetRealStatus, fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
REFUSE(fmi2GetIntegerStatus, fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)
REFUSE(fmi2GetBooleanStatus, fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
REFUSE(fmi2GetStringStatus, fmi2Component c, const fmi2StatusKind k, fmi2String *v)
