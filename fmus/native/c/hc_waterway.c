/*
 * A plant's Waterway: headrace tunnel (rigid, or elastic by the MOC), surge tank and a manifold
 * with up to HC_WATERWAY_MAX_OUTLETS outlets (fmus/physics/waterway.py; docs/plant.md).
 *
 * Each function names its Python counterpart; every expression is written in the order Python
 * (and numpy, element by element) evaluates it. The tank and the characteristics are those of
 * hc_elastic.c (hc_tank_step, hc_moc_interior_nodes, hc_tunnel_tank_derivatives).
 */
#include <math.h>
#include <string.h>

#include "hc_kernel.h"

#define HC_PI 3.14159265358979323846 /* math.pi */

const char *hc_waterway_parameter_names(void) { return HC_WATERWAY_PARAMETER_NAMES; }

size_t hc_waterway_size(void) { return sizeof(HcWaterway); }

/* WaterwayParameters.check */
static int check(const HcWaterway *m, HcError *err)
{
    if (hc_positive("rated head H_r", m->H_r, "m", err) ||
        hc_positive("rated flow Q_r", m->Q_r, "m^3/s", err) ||
        hc_positive("tunnel length L_t", m->L_t, "m", err) ||
        hc_positive("tunnel diameter D_t", m->D_t, "m", err))
        return HC_INVALID;
    if (hc_non_negative("tunnel friction factor f_t", m->f_t, "", err)) return HC_INVALID;
    if (m->elastic_tunnel && hc_positive("tunnel wave speed a_t", m->a_t, "m/s", err))
        return HC_INVALID;
    if (!m->surge_tank) {
        if (!m->elastic_tunnel)
            return hc_invalid(err,
                              "a rigid tunnel needs the surge tank: without it the tunnel and "
                              "the penstocks are one water column (set surge_tank = true or "
                              "elastic_tunnel = true)");
        return HC_OK;
    }
    if (hc_positive("surge tank area A_s", m->A_s, "m^2", err)) return HC_INVALID;
    if (hc_non_negative("throttle loss k_s", m->k_s, "s^2/m^5", err)) return HC_INVALID;
    if (!(m->z_min < m->H_r && m->H_r < m->z_max))
        return hc_invalid(
            err,
            "the rated tank level %.4g m must lie between the tunnel crown z_min = "
            "%g m and the overflow level z_max = %g m",
            m->H_r, m->z_min, m->z_max);
    return HC_OK;
}

/* WaterwayParameters.from_mapping, the derived values, then WaterwayModel.__init__ */
int hc_waterway_init(HcWaterway *m, const double v[HC_WATERWAY_N_PARAMETERS], double outlets,
                     int surge_tank, int elastic_tunnel, int formulation, double start_time,
                     HcError *err)
{
    double n = v[10], q, tunnel_loss;
    char buf[32];
    int i, per_unit;
    if (!(n >= 1.0 && isfinite(n) && n == floor(n)))
        return hc_invalid(err, "number of reaches N_t must be a whole number >= 1, got %s",
                          hc_repr(n, buf, 32));
    if (!(1.0 <= outlets && outlets <= HC_WATERWAY_MAX_OUTLETS && outlets == floor(outlets)))
        return hc_invalid(err, "outlets must be a whole number in [1, %d], got %s",
                          HC_WATERWAY_MAX_OUTLETS, hc_repr(outlets, buf, 32));
    if (elastic_tunnel && n > HC_MOC_MAX_REACHES)
        return hc_invalid(err,
                          "number of reaches N_t = %s is more than the native FMU's maximum "
                          "of %d (HC_MOC_MAX_REACHES)",
                          hc_repr(n, buf, 32), HC_MOC_MAX_REACHES);
    m->H_r = v[0];
    m->Q_r = v[1];
    m->L_t = v[2];
    m->D_t = v[3];
    m->f_t = v[4];
    m->A_s = v[5];
    m->k_s = v[6];
    m->z_max = v[7];
    m->z_min = v[8];
    m->a_t = v[9];
    m->N_t = (int)n;
    m->outlets = (int)outlets;
    m->surge_tank = surge_tank != 0;
    m->elastic_tunnel = elastic_tunnel != 0;
    if (check(m, err)) return HC_INVALID;
    if (hc_formulation(formulation, &per_unit, err)) return HC_INVALID;
    m->per_unit = per_unit;
    /* the properties: tunnel area, reach resistance, tunnel loss, reservoir level, tank */
    m->tunnel_area = HC_PI * hc_pow(m->D_t, 2.0) / 4.0;
    m->R = hc_friction_coefficient(m->f_t, m->L_t / (double)m->N_t, m->D_t, m->tunnel_area);
    tunnel_loss = m->elastic_tunnel
                      ? (double)m->N_t * m->R
                      : hc_friction_coefficient(m->f_t, m->L_t, m->D_t, m->tunnel_area);
    q = (double)m->outlets * m->Q_r; /* rated_outflow */
    m->tank_params.reservoir_level = m->H_r + tunnel_loss * hc_pow(q, 2.0);
    m->tank_params.tunnel_inertance = m->L_t / (HC_GRAVITY * m->tunnel_area);
    m->tank_params.tunnel_loss = tunnel_loss;
    m->tank_params.tank_area = m->A_s;
    m->tank_params.throttle_loss = m->k_s;
    m->tank_params.level_min = m->z_min;
    m->tank_params.level_max = m->z_max;
    m->start_time = start_time;
    m->time = start_time;
    m->level_index = 0;
    hc_tank_steady_state(&m->tank_params, q, &m->tank);
    if (m->elastic_tunnel) {
        m->dt = m->L_t / ((double)m->N_t * m->a_t);    /* moc_time_step */
        m->B = m->a_t / (HC_GRAVITY * m->tunnel_area); /* characteristic_impedance */
        for (i = 0; i <= m->N_t; ++i) {                /* moc.steady_state */
            m->H[i] = m->tank_params.reservoir_level - (double)i * m->R * q * fabs(q);
            m->Q[i] = q;
        }
        m->c_plus = m->H[m->N_t] + m->B * m->Q[m->N_t];
    } else {
        m->dt = m->B = m->c_plus = 0.0;
    }
    return HC_OK;
}

/* manifold_outflow: the sum of Q_r Q_k over the outlets */
double hc_waterway_outflow(const HcWaterway *m, const double flows[HC_WATERWAY_MAX_OUTLETS])
{
    double total = 0.0;
    int k;
    for (k = 0; k < m->outlets; ++k) total += m->Q_r * (m->per_unit ? flows[k] : 1.0 + flows[k]);
    return total;
}

static double level_time(const HcWaterway *m)
{
    return m->start_time + (double)m->level_index * m->dt;
}

/* outputs(): manifold head [pu], tank level, tunnel flow, tank flow, outflow */
void hc_waterway_outputs(const HcWaterway *m, const double flows[HC_WATERWAY_MAX_OUTLETS],
                         double out[5])
{
    double outflow = hc_waterway_outflow(m, flows), head, level, tunnel, tank;
    if (m->elastic_tunnel) { /* _junction_now */
        double c = hc_moc_incoming_c_plus(m->c_plus, m->H, m->Q, m->N_t, m->B, m->R, m->time,
                                          level_time(m), m->dt);
        if (!m->surge_tank) { /* moc.flow_boundary */
            head = c - m->B * outflow;
            tunnel = outflow;
            level = head;
            tank = 0.0;
        } else {
            double a0 = c / m->B, a1 = 1.0 / m->B, step[3];
            hc_tank_step(&m->tank, a0 - outflow, a1, 0.0, &m->tank_params, step);
            tank = step[0];
            head = step[1];
            level = step[2];
            tunnel = a0 - a1 * head;
        }
    } else {
        tunnel = m->tank.tunnel_flow;
        level = m->tank.level;
        tank = tunnel - outflow;
        head = hc_tank_junction_head(level, tank, &m->tank_params);
    }
    out[0] = head / m->H_r;
    out[1] = level;
    out[2] = tunnel;
    out[3] = tank;
    out[4] = outflow;
}

/* _advance_level: one MOC step of the elastic tunnel, the outflow held */
static int advance_level(HcWaterway *m, double outflow, HcError *err)
{
    const int n = m->N_t;
    const double B = m->B, R = m->R, *H = m->H, *Q = m->Q;
    double *Hn = m->H_next, *Qn = m->Q_next, cm0, cp_last, t_new;
    double reservoir = m->tank_params.reservoir_level;
    HcTankState tank = m->tank;
    int i;
    hc_moc_interior_nodes(H, Q, n, B, R, Hn, Qn);
    cm0 = H[1] - B * Q[1] + R * Q[1] * fabs(Q[1]);
    Hn[0] = reservoir; /* reservoir_boundary */
    Qn[0] = (reservoir - cm0) / B;
    cp_last = H[n - 1] + B * Q[n - 1] - R * Q[n - 1] * fabs(Q[n - 1]);
    if (!m->surge_tank) { /* flow_boundary */
        Hn[n] = cp_last - B * outflow;
        Qn[n] = outflow;
    } else {
        double a0 = cp_last / B, a1 = 1.0 / B, step[3];
        hc_tank_step(&m->tank, a0 - outflow, a1, m->dt, &m->tank_params, step);
        tank.tunnel_flow = a0 - a1 * step[1];
        tank.level = step[2];
        tank.tank_flow = step[0];
        tank.junction_head = step[1];
        Hn[n] = step[1];
        Qn[n] = tank.tunnel_flow;
    }
    t_new = level_time(m) + m->dt;
    for (i = 0; i <= n; ++i)
        if (!(isfinite(Hn[i]) && isfinite(Qn[i])))
            return hc_fail(err, "non-finite head or flow in the tunnel at t = %.6g s", t_new);
    if (m->surge_tank) {
        if (hc_tank_check_level(tank.level, t_new, &m->tank_params, err)) return HC_RANGE;
    } else {
        tank.tunnel_flow = Qn[n];
        tank.level = Hn[n];
        tank.tank_flow = 0.0;
        tank.junction_head = Hn[n];
    }
    memcpy(m->H, Hn, (size_t)(n + 1) * sizeof(double));
    memcpy(m->Q, Qn, (size_t)(n + 1) * sizeof(double));
    m->c_plus = cp_last;
    m->tank = tank;
    ++m->level_index;
    return HC_OK;
}

typedef struct {
    const HcTankParameters *p;
    double outflow;
} TunnelRhs;

static int tunnel_rhs(const void *ctx, double t, const double *y, double *dydt, HcError *err)
{
    const TunnelRhs *c = (const TunnelRhs *)ctx;
    (void)t;
    (void)err;
    hc_tunnel_tank_derivatives(y[0], y[1], c->outflow, c->p, dydt);
    return HC_OK;
}

/* step(): to m->time + dt with the flows held; the state is kept on failure (rigid tunnel),
   or the levels before the failing one stay done (elastic), as in Python */
int hc_waterway_step(HcWaterway *m, const double flows[HC_WATERWAY_MAX_OUTLETS], double dt,
                     double substep, HcError *err)
{
    double outflow = hc_waterway_outflow(m, flows), t_end = m->time + dt, y[2], tank;
    TunnelRhs ctx;
    int code;
    if (m->elastic_tunnel) {
        double levels = hc_moc_levels_due(t_end, m->start_time, m->dt);
        if (levels - (double)m->level_index > 1e9) /* Python would loop for hours: refused */
            return hc_invalid(err, "a step of %.6g s is %.6g MOC steps of %.6g s: too many", dt,
                              levels - (double)m->level_index, m->dt);
        while ((double)m->level_index < levels)
            if ((code = advance_level(m, outflow, err)) != HC_OK) return code;
        m->time = t_end;
        return HC_OK;
    }
    ctx.p = &m->tank_params;
    ctx.outflow = outflow;
    y[0] = m->tank.tunnel_flow;
    y[1] = m->tank.level;
    if ((code = hc_rk4_integrate(tunnel_rhs, &ctx, 0.0, y, 2, dt, substep, err)) != HC_OK)
        return code;
    if (!(isfinite(y[0]) && isfinite(y[1])))
        return hc_fail(err, "non-finite tunnel flow or tank level at t = %.6g s", t_end);
    if (hc_tank_check_level(y[1], t_end, &m->tank_params, err)) return HC_RANGE;
    tank = y[0] - outflow;
    m->tank.tunnel_flow = y[0];
    m->tank.level = y[1];
    m->tank.tank_flow = tank;
    m->tank.junction_head = hc_tank_junction_head(y[1], tank, &m->tank_params);
    m->time = t_end;
    return HC_OK;
}
