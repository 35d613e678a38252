/*
 * Native PenstockTurbine: block A (rigid penstock and surface-cluster turbine) over the
 * kernel's HcTurbine, with the behaviour of fmus/shells.py PenstockTurbineCore.
 */
#include <math.h>
#include <stdio.h>

#include "fmu.h"
#include "hc_kernel.h"

/* the runner's catalogue parameters in the kernel's order (HC_SURFACE_CLUSTER_NAMES) */
static const unsigned RUNNER[HC_SURFACE_CLUSTER_N] = {
    VR_e_x1, VR_e_x0, VR_e_h1, VR_c_y1,  VR_c_y2,  VR_c_y3,  VR_c_yx,
    VR_y_b1, VR_y_b2, VR_e_qx, VR_e_qy0, VR_e_qy1, VR_e_qh0, VR_e_qh1};

typedef struct {
    HcTurbine turbine;
    int characteristic;  /* the characteristic turbine (characteristic_turbine = true) */
    HcCharTurbine chart; /* its block; the table is the instance's (hc_instance_table) */
} Model;

size_t model_data_size(void) { return sizeof(Model); }

int model_check(const void *model, char *why, size_t size)
{
    const Model *m = (const Model *)model;
    if (m->characteristic != 0 && m->characteristic != 1) {
        snprintf(why, size, "turbine switch %d", m->characteristic);
        return 1;
    }
    if (m->characteristic) {
        if ((m->chart.per_unit == HC_DEVIATION || m->chart.per_unit == HC_PER_UNIT) &&
            (m->chart.stepped == 0 || m->chart.stepped == 1))
            return 0;
        snprintf(why, size, "formulation switch %d, step switch %d", m->chart.per_unit,
                 m->chart.stepped);
        return 1;
    }
    if (m->turbine.per_unit == HC_DEVIATION || m->turbine.per_unit == HC_PER_UNIT) return 0;
    snprintf(why, size, "formulation switch %d", m->turbine.per_unit);
    return 1;
}

Status model_reset(Instance *S)
{
    Model *m = (Model *)S->model;
    HcSurfaceCluster runner;
    double values[HC_SURFACE_CLUSTER_N];
    HcError err;
    int per_unit = HC_DEVIATION, i;
    m->characteristic = S->booleans[VR_characteristic_turbine];
    if (m->characteristic) { /* the shell: the table, then T_w, then the formulation */
        if (hc_instance_table(S, "PenstockTurbine") == NULL) return Error;
        if (hc_char_turbine_init(&m->chart, S->reals[VR_T_w], HC_DEVIATION, &err) ||
            hc_formulation(S->integers[VR_formulation], &per_unit, &err) ||
            hc_char_turbine_init(&m->chart, S->reals[VR_T_w], per_unit, &err)) {
            hc_log(S, Error, "PenstockTurbine: %s", err.message);
            return Error;
        }
        return OK;
    }
    for (i = 0; i < HC_SURFACE_CLUSTER_N; ++i) values[i] = S->reals[RUNNER[i]];
    hc_surface_cluster_from_values(&runner, values);
    /* PenstockTurbineModel checks T_w, then the formulation, then the runner */
    if (hc_turbine_init(&m->turbine, &runner, S->reals[VR_T_w], HC_DEVIATION, &err) ||
        hc_formulation(S->integers[VR_formulation], &per_unit, &err) ||
        hc_turbine_init(&m->turbine, &runner, S->reals[VR_T_w], per_unit, &err) ||
        hc_surface_cluster_check(&runner, per_unit, &err)) {
        hc_log(S, Error, "PenstockTurbine: %s", err.message);
        return Error;
    }
    return OK;
}

static Status undefined(Instance *S, const char *name, const HcError *err, double *value)
{
    hc_log(S, Warning, "PenstockTurbine: output %s is undefined at the current state: %s", name,
           err->message);
    *value = NAN;
    return Warning;
}

Status model_get_output(Instance *S, unsigned vr, double *value)
{
    Model *m = (Model *)S->model;
    double speed = S->reals[VR_speed], opening = S->reals[VR_opening], out[3];
    HcError err;
    if (m->characteristic) {
        const HcSuter *table = hc_instance_table(S, "PenstockTurbine");
        if (table == NULL) return Error;
        hc_char_turbine_outputs(&m->chart, table, speed, opening, out);
        switch (vr) {
            case VR_torque: *value = out[0]; return OK;
            case VR_flow: *value = out[1]; return OK;
            case VR_head: *value = out[2]; return OK;
            default: hc_log(S, Error, "PenstockTurbine: %u is not an output", vr); return Error;
        }
    }
    switch (vr) {
        case VR_torque: /* brings the region (offset D) up to date, as the Python output does */
            if (hc_turbine_outputs(&m->turbine, speed, opening, out, &err))
                return undefined(S, "torque", &err, value);
            *value = out[0];
            return OK;
        case VR_flow: *value = m->turbine.flow; return OK;
        case VR_head:
            if (hc_turbine_head(&m->turbine.runner, m->turbine.flow, speed, opening,
                                m->turbine.per_unit, value, &err))
                return undefined(S, "head", &err, value);
            return OK;
        default: hc_log(S, Error, "PenstockTurbine: %u is not an output", vr); return Error;
    }
}

Status model_do_step(Instance *S, double t, double h)
{
    Model *m = (Model *)S->model;
    double t_end = t + h;
    char buf[32];
    HcError err;
    int code;
    double flow, offset;
    if (m->characteristic) {
        const HcSuter *table = hc_instance_table(S, "PenstockTurbine");
        if (table == NULL) return Error;
        code = hc_char_turbine_step(&m->chart, table, S->reals[VR_speed], S->reals[VR_opening],
                                    h, S->reals[VR_substep], S->reals[VR_inlet_head], &err);
        flow = m->chart.flow;
        offset = 0.0;
    } else {
        code = hc_turbine_step(&m->turbine, S->reals[VR_speed], S->reals[VR_opening], h,
                               S->reals[VR_substep], S->reals[VR_inlet_head], &err);
        flow = m->turbine.flow;
        offset = m->turbine.offset;
    }
    if (code == HC_RANGE) { /* the shell returns False: Discard */
        hc_log(S, Discard, "PenstockTurbine: %s in the step to t = %.6g s", err.message, t_end);
        return Discard;
    }
    if (code) { /* the shell raises: Error */
        hc_log(S, Error, "PenstockTurbine: %s", err.message);
        return Error;
    }
    if (!(isfinite(flow) && isfinite(offset))) {
        hc_log(S, Discard, "PenstockTurbine: flow is %s at t = %.6g s",
               hc_repr(flow, buf, sizeof buf), t_end);
        return Discard;
    }
    return OK;
}
