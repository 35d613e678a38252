/*
 * Native Waterway: a plant's tunnel, surge tank and manifold over the kernel's HcWaterway, with
 * the behaviour of fmus/waterway_shell.py WaterwayCore: bad parameters are Error where the
 * shell raises, a step that leaves the model's range (a tank level outside [z_min, z_max], a
 * non-finite state) is Discard with the reason logged where the shell returns False.
 */
#include <math.h>
#include <stdio.h>

#include "fmu.h"
#include "hc_kernel.h"

/* the catalogue parameters in the kernel's order (HC_WATERWAY_PARAMETER_NAMES) */
static const unsigned PARAMETERS[HC_WATERWAY_N_PARAMETERS] = {
    VR_H_r, VR_Q_r, VR_L_t, VR_D_t, VR_f_t, VR_A_s, VR_k_s, VR_z_max, VR_z_min, VR_a_t, VR_N_t};
static const unsigned FLOWS[HC_WATERWAY_MAX_OUTLETS] = {
    VR_flow_1, VR_flow_2, VR_flow_3, VR_flow_4, VR_flow_5, VR_flow_6, VR_flow_7, VR_flow_8};

typedef struct {
    HcWaterway waterway;
} Model;

size_t model_data_size(void) { return sizeof(Model); }

int model_check(const void *model, char *why, size_t size)
{
    const HcWaterway *w = &((const Model *)model)->waterway;
    if (w->outlets < 1 || w->outlets > HC_WATERWAY_MAX_OUTLETS) {
        snprintf(why, size, "%d outlets (1 to %d)", w->outlets, HC_WATERWAY_MAX_OUTLETS);
        return 1;
    }
    if (w->elastic_tunnel && (w->N_t < 1 || w->N_t > HC_MOC_MAX_REACHES)) {
        snprintf(why, size, "N_t = %d reaches (1 to %d)", w->N_t, HC_MOC_MAX_REACHES);
        return 1;
    }
    if ((w->per_unit != HC_DEVIATION && w->per_unit != HC_PER_UNIT) ||
        (w->surge_tank != 0 && w->surge_tank != 1) ||
        (w->elastic_tunnel != 0 && w->elastic_tunnel != 1) ||
        (!w->surge_tank && !w->elastic_tunnel)) {
        snprintf(why, size, "a switch that is not 0 or 1, or a rigid tunnel without a tank");
        return 1;
    }
    if (w->elastic_tunnel && (w->level_index < 0 || !(w->dt > 0.0 && isfinite(w->dt)))) {
        snprintf(why, size, "MOC level %lld of step %g s", w->level_index, w->dt);
        return 1;
    }
    return 0;
}

static void flows(const Instance *S, double out[HC_WATERWAY_MAX_OUTLETS])
{
    int k;
    for (k = 0; k < HC_WATERWAY_MAX_OUTLETS; ++k) out[k] = S->reals[FLOWS[k]];
}

Status model_reset(Instance *S)
{
    Model *m = (Model *)S->model;
    double values[HC_WATERWAY_N_PARAMETERS];
    HcError err;
    int i;
    for (i = 0; i < HC_WATERWAY_N_PARAMETERS; ++i) values[i] = S->reals[PARAMETERS[i]];
    if (hc_waterway_init(&m->waterway, values, (double)S->integers[VR_outlets],
                         S->booleans[VR_surge_tank], S->booleans[VR_elastic_tunnel],
                         S->integers[VR_formulation], S->start_time, &err)) {
        hc_log(S, Error, "Waterway: %s", err.message);
        return Error;
    }
    return OK;
}

Status model_get_output(Instance *S, unsigned vr, double *value)
{
    Model *m = (Model *)S->model;
    double q[HC_WATERWAY_MAX_OUTLETS], out[5];
    int k;
    switch (vr) {
        case VR_manifold_head: k = 0; break;
        case VR_tank_level: k = 1; break;
        case VR_tunnel_flow: k = 2; break;
        case VR_tank_flow: k = 3; break;
        case VR_outflow: k = 4; break;
        default: hc_log(S, Error, "Waterway: %u is not an output", vr); return Error;
    }
    flows(S, q);
    hc_waterway_outputs(&m->waterway, q, out);
    *value = out[k];
    return OK;
}

Status model_do_step(Instance *S, double t, double h)
{
    Model *m = (Model *)S->model;
    double q[HC_WATERWAY_MAX_OUTLETS];
    HcError err;
    int code;
    m->waterway.time = t; /* the model's clock follows the master's */
    flows(S, q);
    code = hc_waterway_step(&m->waterway, q, h, S->reals[VR_substep], &err);
    if (code == HC_RANGE) { /* the shell returns False: Discard */
        hc_log(S, Error, "Waterway: %s in the step to t = %.6g s", err.message, t + h);
        return Discard;
    }
    if (code) {
        hc_log(S, Error, "Waterway: %s", err.message);
        return Error;
    }
    return OK;
}
