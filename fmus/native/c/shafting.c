/*
 * Native Shafting: block C (rotor dynamics and the speed equation) over the kernel's HcShaft,
 * with the behaviour of fmus/shells.py ShaftingCore: the rated-orbit start, outputs that are
 * NaN with a warning outside the model's range, Discard where a step leaves it.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmu.h"
#include "hc_kernel.h"

/* the catalogue parameters in the kernel's order (HC_SHAFT_PARAMETER_NAMES) */
static const unsigned PARAMETERS[HC_SHAFT_N_PARAMETERS] = {
    VR_T_ab,   VR_e_n,     VR_M_gB, VR_omega_r, VR_k1,    VR_k2,  VR_m1,  VR_m2,   VR_e1,
    VR_e2,     VR_c,       VR_k_r,  VR_f,       VR_delta, VR_k_j, VR_I_j, VR_mu0,  VR_delta0,
    VR_R,      VR_L,       VR_mu,   VR_h_oil,   VR_R_b,   VR_L_b, VR_K_h, VR_B0,   VR_C_y,
    VR_C_x,    VR_alpha_b, VR_k_w,  VR_xi,      VR_K0,    VR_D0,  VR_m_f, VR_tau0, VR_n_seal,
    VR_b_seal, VR_c_s,     VR_d,    VR_l,       VR_a};

typedef struct {
    HcShaft shaft;
    double state[6];
    /* the orbit is found once per parameter set (Python: an lru_cache), not at every
       output read in initialisation mode */
    int orbit_known;
    double orbit_values[HC_SHAFT_N_PARAMETERS], orbit_state[6];
    /* accelerations at the current state and inputs (Python: a cache keyed the same way) */
    int cache_valid;
    unsigned long cache_inputs;
    double acc[3];
} Model;

size_t model_data_size(void) { return sizeof(Model); }

int model_check(const void *model, char *why, size_t size)
{
    const Model *m = (const Model *)model;
    if ((m->shaft.per_unit != HC_DEVIATION && m->shaft.per_unit != HC_PER_UNIT) ||
        (m->orbit_known != 0 && m->orbit_known != 1) ||
        (m->cache_valid != 0 && m->cache_valid != 1)) {
        snprintf(why, size, "a switch that is not 0 or 1");
        return 1;
    }
    return 0;
}

Status model_reset(Instance *S)
{
    Model *m = (Model *)S->model;
    double values[HC_SHAFT_N_PARAMETERS];
    int per_unit, on_orbit = S->booleans[VR_start_on_rated_orbit], i, code;
    HcError err;
    for (i = 0; i < HC_SHAFT_N_PARAMETERS; ++i) values[i] = S->reals[PARAMETERS[i]];
    if (hc_formulation(S->integers[VR_formulation], &per_unit, &err)) {
        hc_log(S, Error, "Shafting: %s", err.message);
        return Error;
    }
    hc_shaft_init(&m->shaft, values, per_unit);
    m->cache_valid = 0;
    if (on_orbit && m->orbit_known && memcmp(values, m->orbit_values, sizeof values) == 0) {
        memcpy(m->state, m->orbit_state, sizeof m->state);
        m->state[0] = per_unit ? 1.0 : 0.0;
        return OK;
    }
    code = hc_shaft_start_state(&m->shaft, on_orbit, m->state, &err);
    if (code == HC_RANGE) {
        char message[1024];
        hc_shaft_start_failure(values, per_unit, err.message, message, sizeof message);
        hc_log(S, Error, "Shafting: %s", message);
        return Error;
    }
    if (code) {
        hc_log(S, Error, "Shafting: %s", err.message);
        return Error;
    }
    if (on_orbit) {
        memcpy(m->orbit_values, values, sizeof values);
        memcpy(m->orbit_state, m->state, sizeof m->state);
        m->orbit_known = 1;
    }
    return OK;
}

/* (theta'', x1'', y1'') at the current state and inputs; HC_RANGE outside the model's range */
static int accelerations(Instance *S, Model *m, HcError *err)
{
    int code;
    if (m->cache_valid && m->cache_inputs == S->inputs_version) return HC_OK;
    code = hc_shaft_accelerations(&m->shaft, m->state, S->reals[VR_torque],
                                  S->reals[VR_load_torque],
                                  S->reals[VR_flow] + m->shaft.speed_offset,
                                  S->reals[VR_head] + m->shaft.speed_offset, m->acc, err);
    m->cache_valid = code == HC_OK;
    m->cache_inputs = S->inputs_version;
    return code;
}

static Status undefined(Instance *S, const char *name, const HcError *err, double *value)
{
    hc_log(S, Warning, "Shafting: output %s is undefined at the current state: %s", name,
           err->message);
    *value = NAN;
    return Warning;
}

Status model_get_output(Instance *S, unsigned vr, double *value)
{
    Model *m = (Model *)S->model;
    const HcShaft *p = &m->shaft;
    const double *s = m->state;
    HcError err;
    switch (vr) {
        case VR_speed: *value = s[0]; return OK;
        case VR_angular_acceleration:
            if (accelerations(S, m, &err))
                return undefined(S, "angular_acceleration", &err, value);
            *value = m->acc[0] / p->omega_r;
            return OK;
        case VR_omega: *value = p->omega_r * (s[0] + p->speed_offset); return OK;
        case VR_theta: *value = s[1]; return OK;
        case VR_x1: *value = s[2]; return OK;
        case VR_y1: *value = s[3]; return OK;
        case VR_x2: *value = s[2] + p->r * cos(s[1]); return OK;
        case VR_y2: *value = s[3] + p->r * sin(s[1]); return OK;
        case VR_r1: *value = hypot(s[2], s[3]); return OK;
        case VR_r2: *value = hypot(s[2] + p->r * cos(s[1]), s[3] + p->r * sin(s[1])); return OK;
        case VR_reaction_torque:
            if (accelerations(S, m, &err)) return undefined(S, "reaction_torque", &err, value);
            *value = hc_shaft_reaction_torque(p, s, m->acc[1], m->acc[2]) / p->M_gB;
            return OK;
        default: hc_log(S, Error, "Shafting: %u is not an output", vr); return Error;
    }
}

Status model_do_step(Instance *S, double t, double h)
{
    Model *m = (Model *)S->model;
    double state[6];
    HcError err;
    int code;
    memcpy(state, m->state, sizeof state);
    code = hc_shaft_step(&m->shaft, state, S->reals[VR_torque], S->reals[VR_load_torque],
                         S->reals[VR_flow], S->reals[VR_head], h, S->reals[VR_substep], &err);
    /* RK4 never evaluates the end of its step: it may end past a singularity */
    if (code == HC_OK) code = hc_shaft_check_state(&m->shaft, state, &err);
    if (code) { /* the state stays that of the last good communication point */
        hc_log(S, Discard, "Shafting: %s in the step to t = %.6g s", err.message, t + h);
        return Discard;
    }
    memcpy(m->state, state, sizeof state);
    m->cache_valid = 0;
    return OK;
}
