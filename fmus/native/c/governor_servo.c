/*
 * Native GovernorServo: block B (PID governor and servomotor, or a closure law) over the
 * kernel's HcGovernor, with the behaviour of fmus/shells.py GovernorServoCore.
 */
#include <math.h>
#include <stdio.h>

#include "fmu.h"
#include "hc_kernel.h"

typedef struct {
    HcGovernor governor;
} Model;

size_t model_data_size(void) { return sizeof(Model); }

int model_check(const void *model, char *why, size_t size)
{
    const HcGovernor *g = &((const Model *)model)->governor;
    int i;
    if ((g->per_unit != HC_DEVIATION && g->per_unit != HC_PER_UNIT) ||
        (g->law_mode != 0 && g->law_mode != 1)) {
        snprintf(why, size, "formulation or mode switch %d, %d", g->per_unit, g->law_mode);
        return 1;
    }
    if (g->law.n < (g->law_mode ? 1 : 0) || g->law.n > HC_LAW_MAX_POINTS) {
        snprintf(why, size, "a closure law of %d points (1 to %d)", g->law.n, HC_LAW_MAX_POINTS);
        return 1;
    }
    for (i = 1; i < g->law.n; ++i)
        if (!(g->law.times[i] > g->law.times[i - 1])) {
            snprintf(why, size, "closure law times that do not increase");
            return 1;
        }
    return 0;
}

Status model_reset(Instance *S)
{
    Model *m = (Model *)S->model;
    HcLaw law;
    HcError err;
    int mode = S->integers[VR_mode];
    /* the shell builds the law from its arrays in mode law only (2), then the model */
    if ((mode == 2 &&
         hc_law_from_points(&S->reals[VR_closure_law_time], &S->reals[VR_closure_law_opening],
                            S->integers[VR_closure_law_points], &law, &err)) ||
        hc_governor_init(&m->governor, S->reals[VR_k_p], S->reals[VR_k_i], S->reals[VR_k_d],
                         S->reals[VR_T_y], S->integers[VR_formulation], mode, &law, &err)) {
        hc_log(S, Error, "GovernorServo: %s", err.message);
        return Error;
    }
    m->governor.time = S->start_time; /* the law's clock starts at the experiment's start */
    return OK;
}

Status model_get_output(Instance *S, unsigned vr, double *value)
{
    Model *m = (Model *)S->model;
    switch (vr) {
        case VR_opening: *value = hc_governor_opening(&m->governor); return OK;
        case VR_opening_rate:
            *value = hc_governor_opening_rate(&m->governor, S->reals[VR_speed],
                                              S->reals[VR_angular_acceleration]);
            return OK;
        default: hc_log(S, Error, "GovernorServo: %u is not an output", vr); return Error;
    }
}

Status model_do_step(Instance *S, double t, double h)
{
    Model *m = (Model *)S->model;
    char z[32], y[32];
    m->governor.time = t; /* the law's clock follows the master's */
    hc_governor_step(&m->governor, S->reals[VR_speed], S->reals[VR_angular_acceleration], h,
                     t + h);
    if (!(isfinite(m->governor.z) && isfinite(m->governor.y))) {
        hc_log(S, Discard, "GovernorServo: servo state [%s, %s] at t = %.6g s",
               hc_repr(m->governor.z, z, sizeof z), hc_repr(m->governor.y, y, sizeof y), t + h);
        return Discard;
    }
    return OK;
}
