/*
 * Native LoadSchedule: the load torque source of SSP packages (docs/interop.md) over the
 * kernel's HcLoadTable, with the behaviour of fmus/load_schedule_shell.py LoadScheduleCore:
 * the output is the table's value at the FMU's time (the start time, then the end of the
 * last step); changes that make no table (out of order, overlapping) fail leaving
 * initialisation mode (and reading the output while in it) with the reason logged, as the
 * Python shell builds the table there.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmu.h"
#include "hc_kernel.h"

typedef struct {
    HcLoadTable table;
    int invalid;                   /* the changes make no table (reported when it is used) */
    char message[HC_MESSAGE_SIZE]; /* why */
} Model;

size_t model_data_size(void) { return sizeof(Model); }

int model_check(const void *model, char *why, size_t size)
{
    const Model *m = (const Model *)model;
    if (m->table.n < 0 || m->table.n > HC_LOAD_MAX_CHANGES) {
        snprintf(why, size, "a load schedule of %d changes (0 to %d)", m->table.n,
                 HC_LOAD_MAX_CHANGES);
        return 1;
    }
    if ((m->invalid != 0 && m->invalid != 1) ||
        memchr(m->message, '\0', sizeof m->message) == NULL) {
        snprintf(why, size, "a corrupt parse result");
        return 1;
    }
    return 0;
}

Status model_reset(Instance *S)
{
    Model *m = (Model *)S->model;
    HcError err;
    m->invalid = 0;
    if (hc_load_from_arrays(S->reals[VR_initial], &S->reals[VR_change_time],
                            &S->reals[VR_change_value], &S->reals[VR_change_ramp],
                            S->integers[VR_change_count], &m->table, &err) == HC_OK)
        return OK;
    m->invalid = 1;
    strncpy(m->message, err.message, sizeof m->message - 1);
    m->message[sizeof m->message - 1] = '\0';
    if (S->phase == INITIALIZATION) return OK; /* the Python shell builds it on use, not here */
    hc_log(S, Error, "LoadSchedule: %s", m->message);
    return Error;
}

Status model_get_output(Instance *S, unsigned vr, double *value)
{
    Model *m = (Model *)S->model;
    if (vr != VR_load_torque) {
        hc_log(S, Error, "LoadSchedule: %u is not an output", vr);
        return Error;
    }
    if (m->invalid) {
        hc_log(S, Error, "LoadSchedule: %s", m->message);
        *value = NAN;
        return Error;
    }
    *value = hc_load_value(&m->table, S->time);
    return OK;
}

Status model_do_step(Instance *S, double t, double h)
{
    (void)S;
    (void)t;
    (void)h;
    return OK;
}
