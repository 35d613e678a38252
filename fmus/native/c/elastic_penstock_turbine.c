/*
 * Native ElasticPenstockTurbine: block A with the elastic waterway (MOC penstock, reservoir or
 * tunnel and surge tank) over the kernel's HcElastic, with the behaviour of
 * fmus/elastic_shell.py ElasticPenstockTurbineCore: bad parameters are Error where the shell
 * raises, a step that leaves the model's range (e_qh <= 0, a non-finite penstock, a tank level
 * outside [z_min, z_max]) is Discard with the reason logged where the shell returns False.
 *
 * The penstock's node arrays have room for HC_MOC_MAX_REACHES reaches (hc_kernel.h), so that
 * the FMU state stays a plain copy of the model data; more reaches are refused.
 */
#include <math.h>
#include <stdio.h>

#include "fmu.h"
#include "hc_kernel.h"

/* the catalogue parameters in the kernel's order (HC_ELASTIC_PARAMETER_NAMES) */
static const unsigned PARAMETERS[HC_ELASTIC_N_PARAMETERS] = {
    VR_T_w, VR_L_p, VR_a_p, VR_f_p, VR_N_p, VR_H_r,   VR_Q_r,
    VR_L_t, VR_D_t, VR_f_t, VR_A_s, VR_k_s, VR_z_max, VR_z_min};
/* the runner's catalogue parameters in the kernel's order (HC_SURFACE_CLUSTER_NAMES) */
static const unsigned RUNNER[HC_SURFACE_CLUSTER_N] = {
    VR_e_x1, VR_e_x0, VR_e_h1, VR_c_y1,  VR_c_y2,  VR_c_y3,  VR_c_yx,
    VR_y_b1, VR_y_b2, VR_e_qx, VR_e_qy0, VR_e_qy1, VR_e_qh0, VR_e_qh1};

typedef struct {
    HcElastic elastic;
    int characteristic; /* the characteristic turbine (characteristic_turbine = true) */
} Model;

/* the table before every kernel call (it is the instance's, not in the model data) */
static int attach_table(Instance *S, Model *m)
{
    m->elastic.table = NULL;
    if (!m->characteristic) return 1;
    return (m->elastic.table = hc_instance_table(S, "ElasticPenstockTurbine")) != NULL;
}

size_t model_data_size(void) { return sizeof(Model); }

int model_check(const void *model, char *why, size_t size)
{
    const HcElastic *e = &((const Model *)model)->elastic;
    if (e->N_p < 1 || e->N_p > HC_MOC_MAX_REACHES) {
        snprintf(why, size, "N_p = %d reaches (1 to %d)", e->N_p, HC_MOC_MAX_REACHES);
        return 1;
    }
    int characteristic = ((const Model *)model)->characteristic;
    if ((e->per_unit != HC_DEVIATION && e->per_unit != HC_PER_UNIT) ||
        (e->surge_tank != 0 && e->surge_tank != 1) ||
        (characteristic != 0 && characteristic != 1) ||
        (e->region.per_unit != HC_DEVIATION && e->region.per_unit != HC_PER_UNIT)) {
        snprintf(why, size, "a switch that is not 0 or 1");
        return 1;
    }
    if (e->level_index < 0 || !(e->dt > 0.0 && isfinite(e->dt))) {
        snprintf(why, size, "MOC level %lld of step %g s", e->level_index, e->dt);
        return 1;
    }
    return 0;
}

Status model_reset(Instance *S)
{
    Model *m = (Model *)S->model;
    double values[HC_ELASTIC_N_PARAMETERS], runner_values[HC_SURFACE_CLUSTER_N];
    HcSurfaceCluster runner;
    HcError err;
    int i;
    for (i = 0; i < HC_ELASTIC_N_PARAMETERS; ++i) values[i] = S->reals[PARAMETERS[i]];
    for (i = 0; i < HC_SURFACE_CLUSTER_N; ++i) runner_values[i] = S->reals[RUNNER[i]];
    hc_surface_cluster_from_values(&runner, runner_values);
    m->characteristic = S->booleans[VR_characteristic_turbine];
    if (hc_elastic_init(&m->elastic, values, &runner, S->booleans[VR_surge_tank],
                        S->reals[VR_moc_step], S->integers[VR_formulation], S->start_time,
                        &err)) {
        hc_log(S, Error, "ElasticPenstockTurbine: %s", err.message);
        return Error;
    }
    if (!attach_table(S, m)) return Error;
    return OK;
}

Status model_get_output(Instance *S, unsigned vr, double *value)
{
    Model *m = (Model *)S->model;
    double out[3];
    HcError err;
    int k;
    switch (vr) {
        case VR_torque: k = 0; break;
        case VR_flow: k = 1; break;
        case VR_head: k = 2; break;
        case VR_tank_level: *value = hc_elastic_tank_level(&m->elastic); return OK;
        case VR_inlet_flow: *value = hc_elastic_inlet_flow(&m->elastic); return OK;
        default:
            hc_log(S, Error, "ElasticPenstockTurbine: %u is not an output", vr);
            return Error;
    }
    if (!attach_table(S, m)) return Error;
    /* every one of the three brings the region (offset D) up to date, as Python's outputs() */
    if (hc_elastic_outputs(&m->elastic, S->reals[VR_speed], S->reals[VR_opening], out, &err)) {
        hc_log(S, Warning,
               "ElasticPenstockTurbine: output %s is undefined at the current state: %s",
               VARIABLES[vr].name, err.message);
        *value = NAN;
        return Warning;
    }
    *value = out[k];
    return OK;
}

Status model_do_step(Instance *S, double t, double h)
{
    Model *m = (Model *)S->model;
    HcError err;
    int code;
    m->elastic.time = t; /* the model's clock follows the master's */
    if (!attach_table(S, m)) return Error;
    code = hc_elastic_step(&m->elastic, S->reals[VR_speed], S->reals[VR_opening], h,
                           S->reals[VR_inlet_head], &err);
    if (code == HC_RANGE) { /* the shell returns False: Discard */
        hc_log(S, Discard, "ElasticPenstockTurbine: %s in the step to t = %.6g s", err.message,
               t + h);
        return Discard;
    }
    if (code) {
        hc_log(S, Error, "ElasticPenstockTurbine: %s", err.message);
        return Error;
    }
    return OK;
}
