/*
 * Block A with an elastic waterway: the MOC penstock (Courant number 1, steady Darcy friction)
 * fed by a reservoir or by a tunnel and surge tank, and the surface-cluster turbine at its
 * downstream node (fmus/physics/moc.py, surge_tank.py, elastic.py; docs/elastic.md).
 *
 * Each function names its Python counterpart; every expression is written in the order Python
 * (and numpy, element by element) evaluates it. The turbine is the kernel's (hc_turbine.c):
 * the same functions as the rigid block, at the penstock's last node.
 */
#include <math.h>
#include <string.h>

#include "hc_kernel.h"

#define HC_PI 3.14159265358979323846 /* math.pi */

/* ---- moc.py ----------------------------------------------------------------------------- */

/* check_grid (the whole number of reaches is checked by the caller, as from_mapping does) */
int hc_moc_check_grid(double length, double wave_speed, double reaches, double time_step,
                      double *dt, HcError *err)
{
    char a[32];
    if (!(length > 0.0 && isfinite(length)))
        return hc_invalid(err, "penstock length L_p must be > 0 m, got %s",
                          hc_repr(length, a, 32));
    if (!(wave_speed > 0.0 && isfinite(wave_speed)))
        return hc_invalid(err, "wave speed a_p must be > 0 m/s, got %s",
                          hc_repr(wave_speed, a, 32));
    if (!(reaches >= 1.0 && isfinite(reaches) && reaches == floor(reaches)))
        return hc_invalid(err, "number of reaches N_p must be a whole number >= 1, got %s",
                          hc_repr(reaches, a, 32));
    *dt = length / (reaches * wave_speed); /* moc_time_step */
    if (time_step != 0.0) {                 /* Python: "if time_step:" (NaN is true) */
        double cr = wave_speed * time_step / (length / reaches); /* courant_number */
        if (!(fabs(cr - 1.0) <= 1e-6))
            return hc_invalid(err,
                              "Courant number a_p*moc_step*N_p/L_p = %.6g must be 1 (the MOC "
                              "does not interpolate): expected moc_step = L_p/(N_p*a_p) = "
                              "%.6g s, or 0 to derive it",
                              cr, *dt);
    }
    return HC_OK;
}

/* turbine_boundary: Q/Q_r = (q_0 + e_qh (C_P/H_r - 1))/(1 + e_qh Z), Z = B Q_r/H_r */
int hc_moc_turbine_boundary(const HcSurfaceCluster *p, double c_plus, double B, double speed,
                            double opening, double rated_head, double rated_flow, int per_unit,
                            double out[2], HcError *err)
{
    double e = hc_head_flow_coefficient(p, opening), rated = per_unit ? 1.0 : 0.0;
    double h, flow, q0, Z, q, Q;
    if (e <= 0.0)
        return hc_fail(err,
                       "flow-head coefficient e_qh = %g + %g y = %.4g <= 0 at opening y = %.6g: "
                       "the turbine's flow-head relation (Eq. 3) is singular",
                       p->e_qh0, p->e_qh1, e, opening);
    /* turbine.turbine_flow(rated_value, speed, opening), then to_per_unit */
    h = per_unit ? rated - 1.0 : rated;
    flow = hc_flow_at_rated_head(p, speed, opening) + hc_head_flow_coefficient(p, opening) * h;
    q0 = per_unit ? flow : 1.0 + flow;
    Z = B * rated_flow / rated_head;
    q = (q0 + e * (c_plus / rated_head - 1.0)) / (1.0 + e * Z);
    Q = rated_flow * q;
    out[0] = c_plus - B * Q;
    out[1] = Q;
    return HC_OK;
}

/* friction_coefficient: f L/(2 g D A^2) */
static double friction_coefficient(double f, double length, double diameter, double area)
{
    return f * length / (2.0 * HC_GRAVITY * diameter * area * area);
}

/* ---- surge_tank.py ---------------------------------------------------------------------- */

void hc_tank_steady_state(const HcTankParameters *p, double flow, HcTankState *out)
{
    double level = p->reservoir_level - p->tunnel_loss * flow * fabs(flow);
    out->tunnel_flow = flow;
    out->level = level;
    out->tank_flow = 0.0;
    out->junction_head = level;
}

/* _signed_quadratic_root: the root of k x|x| + c x = d */
static double signed_quadratic_root(double k, double c, double d)
{
    return 2.0 * d / (c + sqrt(c * c + 4.0 * k * fabs(d)));
}

double hc_tank_junction_step(const HcTankState *s, double c_minus, double B, double dt,
                             const HcTankParameters *p, HcTankState *out)
{
    double alpha = 0.5 * dt / p->tunnel_inertance;
    double lin = 1.0 + alpha * p->tunnel_loss * fabs(s->tunnel_flow);
    double old_rhs = p->reservoir_level - s->junction_head -
                     p->tunnel_loss * s->tunnel_flow * fabs(s->tunnel_flow);
    double a0 = (s->tunnel_flow + alpha * (old_rhs + p->reservoir_level)) / lin; /* Q_t' = */
    double a1 = alpha / lin;                                                    /* a0 - a1 H_j' */
    double b0 = a0 + c_minus / B; /* Q_s' = b0 - b1 H_j' */
    double b1 = a1 + 1.0 / B;
    double beta = 0.5 * dt / p->tank_area;
    double tank_flow = signed_quadratic_root(p->throttle_loss, beta + 1.0 / b1,
                                             b0 / b1 - s->level - beta * s->tank_flow);
    double head = (b0 - tank_flow) / b1;
    double level = s->level + beta * (s->tank_flow + tank_flow);
    double tunnel_flow = a0 - a1 * head;
    double inflow = (head - c_minus) / B;
    out->tunnel_flow = tunnel_flow;
    out->level = level;
    out->tank_flow = tank_flow;
    out->junction_head = head;
    return inflow;
}

int hc_tank_check_level(double level, double time, const HcTankParameters *p, HcError *err)
{
    if (level > p->level_max)
        return hc_fail(err,
                       "surge tank overflows at t = %.6g s: level z = %.4f m above the overflow "
                       "level z_max = %g m",
                       time, level, p->level_max);
    if (!(level >= p->level_min)) /* also NaN */
        return hc_fail(err,
                       "surge tank drains at t = %.6g s: level z = %.4f m below the tunnel crown "
                       "z_min = %g m (air would enter the tunnel)",
                       time, level, p->level_min);
    return HC_OK;
}

/* ---- elastic.py --------------------------------------------------------------------------- */

const char *hc_elastic_parameter_names(void) { return HC_ELASTIC_PARAMETER_NAMES; }

size_t hc_elastic_size(void) { return sizeof(HcElastic); }

static int positive(const char *name, double value, const char *unit, HcError *err)
{
    char buf[32];
    if (value > 0.0 && isfinite(value)) return HC_OK;
    return hc_invalid(err, "%s must be > 0 %s, got %s", name, unit, hc_repr(value, buf, 32));
}

static int non_negative(const char *name, double value, const char *unit, HcError *err)
{
    char buf[32];
    if (value >= 0.0 && isfinite(value)) return HC_OK;
    return hc_invalid(err, "%s must be >= 0 %s, got %s", name, unit, hc_repr(value, buf, 32));
}

/* ElasticPenstockParameters.from_mapping and .check, the derived values, then the model:
   formulation, region state and runner, the rated steady state */
int hc_elastic_init(HcElastic *m, const double v[HC_ELASTIC_N_PARAMETERS],
                    const HcSurfaceCluster *runner, int surge_tank, double moc_step,
                    int formulation, double start_time, HcError *err)
{
    double n = v[4], area, diameter, tunnel_area, penstock_loss, inlet;
    char buf[32];
    int i, per_unit;
    if (!(n >= 1.0 && isfinite(n) && n == floor(n)))
        return hc_invalid(err, "number of reaches N_p must be a whole number >= 1, got %s",
                          hc_repr(n, buf, 32));
    if (n > HC_MOC_MAX_REACHES)
        return hc_invalid(err,
                          "number of reaches N_p = %s is more than the native FMU's maximum "
                          "of %d (HC_MOC_MAX_REACHES)",
                          hc_repr(n, buf, 32), HC_MOC_MAX_REACHES);
    m->T_w = v[0];
    m->L_p = v[1];
    m->a_p = v[2];
    m->f_p = v[3];
    m->N_p = (int)n;
    m->H_r = v[5];
    m->Q_r = v[6];
    m->L_t = v[7];
    m->D_t = v[8];
    m->f_t = v[9];
    m->A_s = v[10];
    m->k_s = v[11];
    m->z_max = v[12];
    m->z_min = v[13];
    m->surge_tank = surge_tank != 0;
    m->moc_step = moc_step;
    /* check() */
    if (positive("T_w", m->T_w, "s", err) || positive("rated head H_r", m->H_r, "m", err) ||
        positive("rated flow Q_r", m->Q_r, "m^3/s", err) ||
        non_negative("friction factor f_p", m->f_p, "", err) ||
        non_negative("moc_step", m->moc_step, "s", err) ||
        hc_moc_check_grid(m->L_p, m->a_p, (double)m->N_p, m->moc_step, &m->dt, err))
        return HC_INVALID;
    if (m->surge_tank &&
        (positive("tunnel length L_t", m->L_t, "m", err) ||
         positive("tunnel diameter D_t", m->D_t, "m", err) ||
         non_negative("tunnel friction factor f_t", m->f_t, "", err) ||
         positive("surge tank area A_s", m->A_s, "m^2", err) ||
         non_negative("throttle loss k_s", m->k_s, "s^2/m^5", err)))
        return HC_INVALID;
    /* the properties: area, diameter, impedance, reach resistance, tunnel, reservoir level */
    area = m->L_p * m->Q_r / (HC_GRAVITY * m->H_r * m->T_w); /* area_for_water_starting_time */
    diameter = sqrt(4.0 * area / HC_PI);                      /* area_diameter */
    m->B = m->a_p / (HC_GRAVITY * area);                      /* characteristic_impedance */
    m->R = friction_coefficient(m->f_p, m->L_p / (double)m->N_p, diameter, area);
    tunnel_area = HC_PI * hc_pow(m->D_t, 2.0) / 4.0;
    m->tank_params.tunnel_loss =
        m->surge_tank ? friction_coefficient(m->f_t, m->L_t, m->D_t, tunnel_area) : 0.0;
    penstock_loss = (double)m->N_p * m->R;
    m->reservoir_level =
        m->H_r + (penstock_loss + m->tank_params.tunnel_loss) * hc_pow(m->Q_r, 2.0);
    m->tank_params.reservoir_level = m->reservoir_level;
    m->tank_params.tunnel_inertance = m->L_t / (HC_GRAVITY * tunnel_area); /* tunnel_inertance */
    m->tank_params.tank_area = m->A_s;
    m->tank_params.throttle_loss = m->k_s;
    m->tank_params.level_min = m->z_min;
    m->tank_params.level_max = m->z_max;
    if (m->surge_tank) {
        HcTankState steady;
        hc_tank_steady_state(&m->tank_params, m->Q_r, &steady);
        if (!(m->z_min < steady.level && steady.level < m->z_max))
            return hc_invalid(err,
                              "the rated tank level %.4g m must lie between the tunnel crown "
                              "z_min = %g m and the overflow level z_max = %g m",
                              steady.level, m->z_min, m->z_max);
    }
    /* ElasticPenstockTurbineModel.__init__: the formulation (TorqueRegionState) first */
    if (hc_formulation(formulation, &per_unit, err)) return HC_INVALID;
    m->per_unit = per_unit;
    if (hc_turbine_init(&m->region, runner, m->T_w, per_unit, err) ||
        hc_surface_cluster_check(runner, per_unit, err))
        return HC_INVALID;
    m->start_time = start_time;
    m->time = start_time;
    m->level_index = 0;
    if (m->surge_tank) {
        hc_tank_steady_state(&m->tank_params, m->Q_r, &m->tank);
        inlet = m->tank.junction_head;
    } else {
        memset(&m->tank, 0, sizeof m->tank);
        inlet = m->reservoir_level;
    }
    for (i = 0; i <= m->N_p; ++i) { /* moc.steady_state */
        m->H[i] = inlet - (double)i * m->R * m->Q_r * fabs(m->Q_r);
        m->Q[i] = m->Q_r;
    }
    m->c_plus = m->H[m->N_p] + m->B * m->Q[m->N_p];
    return HC_OK;
}

double hc_elastic_tank_level(const HcElastic *m)
{
    return m->surge_tank ? m->tank.level : m->reservoir_level;
}

static double level_time(const HcElastic *m)
{
    return m->start_time + (double)m->level_index * m->dt;
}

/* _incoming: the C+ value reaching the turbine now, interpolated between t_k and t_k + dt */
static double incoming(const HcElastic *m)
{
    double r = (m->time - level_time(m)) / m->dt, Ha, Qa, c_next;
    if (0.0 > r) r = 0.0; /* min(max(r, 0.0), 1.0) as Python's (NaN stays NaN) */
    if (1.0 < r) r = 1.0;
    if (r == 0.0) return m->c_plus;
    Ha = m->H[m->N_p - 1];
    Qa = m->Q[m->N_p - 1];
    c_next = Ha + m->B * Qa - m->R * Qa * fabs(Qa);
    return (1.0 - r) * m->c_plus + r * c_next;
}

int hc_elastic_outputs(HcElastic *m, double speed, double opening, double out[3], HcError *err)
{
    double node[2], h, q;
    hc_turbine_update_region(&m->region, speed, opening);
    if (hc_moc_turbine_boundary(&m->region.runner, incoming(m), m->B, speed, opening, m->H_r,
                                m->Q_r, m->per_unit, node, err))
        return HC_RANGE;
    h = node[0] / m->H_r; /* _relative */
    q = node[1] / m->Q_r;
    if (!m->per_unit) {
        h = h - 1.0;
        q = q - 1.0;
    }
    out[0] = hc_turbine_torque(&m->region.runner, speed, opening, h, m->region.offset,
                               m->per_unit, -1);
    out[1] = q;
    out[2] = h;
    return HC_OK;
}

/* _advance_level via moc.moc_step: characteristics, interior nodes, the upstream boundary
   (reservoir or tank junction), the turbine node; then the checks; then the new level */
int hc_elastic_advance_level(HcElastic *m, double speed, double opening, HcError *err)
{
    const int n = m->N_p;
    const double B = m->B, R = m->R, *H = m->H, *Q = m->Q;
    double *Hn = m->H_next, *Qn = m->Q_next, cm0, cp_last, node[2], t_new;
    HcTankState tank = m->tank;
    int i;
    for (i = 1; i < n; ++i) { /* interior_nodes: C+ from node i-1, C- from node i+1 */
        double Qa = Q[i - 1], Qb = Q[i + 1];
        double cp = H[i - 1] + B * Qa - R * Qa * fabs(Qa);
        double cm = H[i + 1] - B * Qb + R * Qb * fabs(Qb);
        Hn[i] = 0.5 * (cp + cm);
        Qn[i] = (cp - cm) / (2.0 * B);
    }
    cm0 = H[1] - B * Q[1] + R * Q[1] * fabs(Q[1]);
    if (m->surge_tank) {
        Qn[0] = hc_tank_junction_step(&m->tank, cm0, B, m->dt, &m->tank_params, &tank);
        Hn[0] = tank.junction_head;
    } else { /* reservoir_boundary */
        Hn[0] = m->reservoir_level;
        Qn[0] = (m->reservoir_level - cm0) / B;
    }
    cp_last = H[n - 1] + B * Q[n - 1] - R * Q[n - 1] * fabs(Q[n - 1]);
    if (hc_moc_turbine_boundary(&m->region.runner, cp_last, B, speed, opening, m->H_r, m->Q_r,
                                m->per_unit, node, err))
        return HC_RANGE;
    Hn[n] = node[0];
    Qn[n] = node[1];
    t_new = level_time(m) + m->dt;
    for (i = 0; i <= n; ++i)
        if (!(isfinite(Hn[i]) && isfinite(Qn[i])))
            return hc_fail(err, "non-finite head or flow in the penstock at t = %.6g s", t_new);
    if (m->surge_tank && hc_tank_check_level(tank.level, t_new, &m->tank_params, err))
        return HC_RANGE;
    memcpy(m->H, Hn, (size_t)(n + 1) * sizeof(double));
    memcpy(m->Q, Qn, (size_t)(n + 1) * sizeof(double));
    m->c_plus = cp_last;
    m->tank = tank;
    ++m->level_index;
    return HC_OK;
}

int hc_elastic_step(HcElastic *m, double speed, double opening, double dt, HcError *err)
{
    double t_end, levels;
    int code;
    hc_turbine_update_region(&m->region, speed, opening);
    t_end = m->time + dt;
    levels = floor((t_end - m->start_time) / m->dt + 1e-9);
    if (levels - (double)m->level_index > 1e9) /* Python would loop for hours: refused */
        return hc_invalid(err, "a step of %.6g s is %.6g MOC steps of %.6g s: too many", dt,
                          levels - (double)m->level_index, m->dt);
    while ((double)m->level_index < levels)
        if ((code = hc_elastic_advance_level(m, speed, opening, err)) != HC_OK) return code;
    m->time = t_end;
    return HC_OK;
}
