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
    if (time_step != 0.0) {                /* Python: "if time_step:" (NaN is true) */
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
double hc_friction_coefficient(double f, double length, double diameter, double area)
{
    return f * length / (2.0 * HC_GRAVITY * diameter * area * area);
}

/* levels_due: the last MOC level k reached at t_end */
double hc_moc_levels_due(double t_end, double start_time, double dt)
{
    return floor((t_end - start_time) / dt + 1e-9);
}

/* incoming_c_plus: C+ at the last node (N) at time, between the levels t_k and t_k + dt */
double hc_moc_incoming_c_plus(double c_plus, const double *H, const double *Q, int n, double B,
                              double R, double time, double level_time, double dt)
{
    double r = (time - level_time) / dt, Ha, Qa, c_next;
    if (0.0 > r) r = 0.0; /* min(max(r, 0.0), 1.0) as Python's (NaN stays NaN) */
    if (1.0 < r) r = 1.0;
    if (r == 0.0) return c_plus;
    Ha = H[n - 1];
    Qa = Q[n - 1];
    c_next = Ha + B * Qa - R * Qa * fabs(Qa);
    return (1.0 - r) * c_plus + r * c_next;
}

/* interior_nodes: C+ from node i-1, C- from node i+1, nodes 1 ... n-1 */
void hc_moc_interior_nodes(const double *H, const double *Q, int n, double B, double R,
                           double *Hn, double *Qn)
{
    int i;
    for (i = 1; i < n; ++i) {
        double Qa = Q[i - 1], Qb = Q[i + 1];
        double cp = H[i - 1] + B * Qa - R * Qa * fabs(Qa);
        double cm = H[i + 1] - B * Qb + R * Qb * fabs(Qb);
        Hn[i] = 0.5 * (cp + cm);
        Qn[i] = (cp - cm) / (2.0 * B);
    }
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

/* junction_head: H_j = z + k_s Q_s|Q_s| */
double hc_tank_junction_head(double level, double tank_flow, const HcTankParameters *p)
{
    return level + p->throttle_loss * tank_flow * fabs(tank_flow);
}

/* tunnel_tank_derivatives: the rigid tunnel and the tank feeding a manifold's outflow */
void hc_tunnel_tank_derivatives(double tunnel_flow, double level, double outflow,
                                const HcTankParameters *p, double out[2])
{
    double tank_flow = tunnel_flow - outflow;
    double head = hc_tank_junction_head(level, tank_flow, p);
    double loss = p->tunnel_loss * tunnel_flow * fabs(tunnel_flow);
    out[0] = (p->reservoir_level - head - loss) / p->tunnel_inertance;
    out[1] = tank_flow / p->tank_area;
}

/* tank_step: (Q_s', H_j', z') at a junction whose net inflow is Q_s' = b0 - b1 H_j' */
void hc_tank_step(const HcTankState *s, double b0, double b1, double dt,
                  const HcTankParameters *p, double out[3])
{
    double beta = 0.5 * dt / p->tank_area;
    double tank_flow = signed_quadratic_root(p->throttle_loss, beta + 1.0 / b1,
                                             b0 / b1 - s->level - beta * s->tank_flow);
    out[0] = tank_flow;
    out[1] = (b0 - tank_flow) / b1;                        /* head */
    out[2] = s->level + beta * (s->tank_flow + tank_flow); /* level */
}

double hc_tank_junction_step(const HcTankState *s, double c_minus, double B, double dt,
                             const HcTankParameters *p, HcTankState *out)
{
    double alpha = 0.5 * dt / p->tunnel_inertance;
    double lin = 1.0 + alpha * p->tunnel_loss * fabs(s->tunnel_flow);
    double old_rhs = p->reservoir_level - s->junction_head -
                     p->tunnel_loss * s->tunnel_flow * fabs(s->tunnel_flow);
    double a0 = (s->tunnel_flow + alpha * (old_rhs + p->reservoir_level)) / lin; /* Q_t' = */
    double a1 = alpha / lin; /* a0 - a1 H_j' */
    double tank[3], head;
    hc_tank_step(s, a0 + c_minus / B, a1 + 1.0 / B, dt, p, tank); /* Q_s' = b0 - b1 H_j' */
    head = tank[1];
    out->tunnel_flow = a0 - a1 * head;
    out->level = tank[2];
    out->tank_flow = tank[0];
    out->junction_head = head;
    return (head - c_minus) / B;
}

int hc_tank_check_level(double level, double time, const HcTankParameters *p, HcError *err)
{
    if (level > p->level_max)
        return hc_fail(err,
                       "surge tank overflows at t = %.6g s: level z = %.4f m above the overflow "
                       "level z_max = %g m",
                       time, level, p->level_max);
    if (!(level >= p->level_min)) /* also NaN */
        return hc_fail(
            err,
            "surge tank drains at t = %.6g s: level z = %.4f m below the tunnel crown "
            "z_min = %g m (air would enter the tunnel)",
            time, level, p->level_min);
    return HC_OK;
}

/* ---- elastic.py --------------------------------------------------------------------------- */

const char *hc_elastic_parameter_names(void) { return HC_ELASTIC_PARAMETER_NAMES; }

size_t hc_elastic_size(void) { return sizeof(HcElastic); }

int hc_positive(const char *name, double value, const char *unit, HcError *err)
{
    char buf[32];
    if (value > 0.0 && isfinite(value)) return HC_OK;
    return hc_invalid(err, "%s must be > 0 %s, got %s", name, unit, hc_repr(value, buf, 32));
}

int hc_non_negative(const char *name, double value, const char *unit, HcError *err)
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
    if (hc_positive("T_w", m->T_w, "s", err) ||
        hc_positive("rated head H_r", m->H_r, "m", err) ||
        hc_positive("rated flow Q_r", m->Q_r, "m^3/s", err) ||
        hc_non_negative("friction factor f_p", m->f_p, "", err) ||
        hc_non_negative("moc_step", m->moc_step, "s", err) ||
        hc_moc_check_grid(m->L_p, m->a_p, (double)m->N_p, m->moc_step, &m->dt, err))
        return HC_INVALID;
    if (m->surge_tank && (hc_positive("tunnel length L_t", m->L_t, "m", err) ||
                          hc_positive("tunnel diameter D_t", m->D_t, "m", err) ||
                          hc_non_negative("tunnel friction factor f_t", m->f_t, "", err) ||
                          hc_positive("surge tank area A_s", m->A_s, "m^2", err) ||
                          hc_non_negative("throttle loss k_s", m->k_s, "s^2/m^5", err)))
        return HC_INVALID;
    /* the properties: area, diameter, impedance, reach resistance, tunnel, reservoir level */
    area = m->L_p * m->Q_r / (HC_GRAVITY * m->H_r * m->T_w); /* area_for_water_starting_time */
    diameter = sqrt(4.0 * area / HC_PI);                     /* area_diameter */
    m->B = m->a_p / (HC_GRAVITY * area);                     /* characteristic_impedance */
    m->R = hc_friction_coefficient(m->f_p, m->L_p / (double)m->N_p, diameter, area);
    tunnel_area = HC_PI * hc_pow(m->D_t, 2.0) / 4.0;
    m->tank_params.tunnel_loss =
        m->surge_tank ? hc_friction_coefficient(m->f_t, m->L_t, m->D_t, tunnel_area) : 0.0;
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
    m->table = NULL;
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
    return hc_moc_incoming_c_plus(m->c_plus, m->H, m->Q, m->N_p, m->B, m->R, m->time,
                                  level_time(m), m->dt);
}

/* upstream_level: the reservoir level plus (inlet_head - 1) H_r */
double hc_elastic_upstream_level(const HcElastic *m, double inlet_head)
{
    return m->reservoir_level + (inlet_head - 1.0) * m->H_r;
}

/* inlet_flow: q (Q) at node 0 at the last MOC level */
double hc_elastic_inlet_flow(const HcElastic *m)
{
    double q = m->Q[0] / m->Q_r;
    return m->per_unit ? q : q - 1.0;
}

/* _turbine_node: the surface cluster's, or the characteristic's (ElasticCharacteristic-
   TurbineModel: per-unit speed and opening, the last node flow as the guess) */
static int turbine_node(const HcElastic *m, double c_plus, double speed, double opening,
                        double node[2], HcError *err)
{
    if (m->table != NULL) {
        double n = m->per_unit ? speed : 1.0 + speed, y = m->per_unit ? opening : 1.0 + opening;
        return hc_char_turbine_node(m->table, c_plus, m->B, n, y, m->H_r, m->Q_r,
                                    m->Q[m->N_p] / m->Q_r, node, err);
    }
    return hc_moc_turbine_boundary(&m->region.runner, c_plus, m->B, speed, opening, m->H_r,
                                   m->Q_r, m->per_unit, node, err);
}

int hc_elastic_outputs(HcElastic *m, double speed, double opening, double out[3], HcError *err)
{
    double node[2], h, q;
    if (m->table != NULL) { /* ElasticCharacteristicTurbineModel.outputs: no region state */
        double n = m->per_unit ? speed : 1.0 + speed, y = m->per_unit ? opening : 1.0 + opening;
        double torque;
        if (turbine_node(m, incoming(m), speed, opening, node, err)) return HC_RANGE;
        h = node[0] / m->H_r;
        q = node[1] / m->Q_r;
        torque = hc_char_torque(m->table, node[1] / m->Q_r, n, y);
        if (!m->per_unit) {
            h = h - 1.0;
            q = q - 1.0;
            torque = torque - 1.0;
        }
        out[0] = torque;
        out[1] = q;
        out[2] = h;
        return HC_OK;
    }
    hc_turbine_update_region(&m->region, speed, opening);
    if (turbine_node(m, incoming(m), speed, opening, node, err)) return HC_RANGE;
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
int hc_elastic_advance_level(HcElastic *m, double speed, double opening, double inlet_head,
                             HcError *err)
{
    const int n = m->N_p;
    const double B = m->B, R = m->R, *H = m->H, *Q = m->Q;
    double *Hn = m->H_next, *Qn = m->Q_next, cm0, cp_last, node[2], t_new;
    double level = hc_elastic_upstream_level(m, inlet_head);
    HcTankState tank = m->tank;
    HcTankParameters tank_params = m->tank_params;
    int i;
    tank_params.reservoir_level = level;
    hc_moc_interior_nodes(H, Q, n, B, R, Hn, Qn);
    cm0 = H[1] - B * Q[1] + R * Q[1] * fabs(Q[1]);
    if (m->surge_tank) {
        Qn[0] = hc_tank_junction_step(&m->tank, cm0, B, m->dt, &tank_params, &tank);
        Hn[0] = tank.junction_head;
    } else { /* reservoir_boundary */
        Hn[0] = level;
        Qn[0] = (level - cm0) / B;
    }
    cp_last = H[n - 1] + B * Q[n - 1] - R * Q[n - 1] * fabs(Q[n - 1]);
    if (turbine_node(m, cp_last, speed, opening, node, err)) return HC_RANGE;
    Hn[n] = node[0];
    Qn[n] = node[1];
    t_new = level_time(m) + m->dt;
    for (i = 0; i <= n; ++i)
        if (!(isfinite(Hn[i]) && isfinite(Qn[i])))
            return hc_fail(err, "non-finite head or flow in the penstock at t = %.6g s", t_new);
    if (m->surge_tank && hc_tank_check_level(tank.level, t_new, &tank_params, err))
        return HC_RANGE;
    memcpy(m->H, Hn, (size_t)(n + 1) * sizeof(double));
    memcpy(m->Q, Qn, (size_t)(n + 1) * sizeof(double));
    m->c_plus = cp_last;
    m->tank = tank;
    ++m->level_index;
    return HC_OK;
}

int hc_elastic_step(HcElastic *m, double speed, double opening, double dt, double inlet_head,
                    HcError *err)
{
    double t_end, levels;
    int code;
    hc_turbine_update_region(&m->region, speed, opening);
    t_end = m->time + dt;
    levels = hc_moc_levels_due(t_end, m->start_time, m->dt);
    if (levels - (double)m->level_index > 1e9) /* Python would loop for hours: refused */
        return hc_invalid(err, "a step of %.6g s is %.6g MOC steps of %.6g s: too many", dt,
                          levels - (double)m->level_index, m->dt);
    while ((double)m->level_index < levels)
        if ((code = hc_elastic_advance_level(m, speed, opening, inlet_head, err)) != HC_OK)
            return code;
    m->time = t_end;
    return HC_OK;
}
