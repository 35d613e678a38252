/*
 * Block A: surface-cluster turbine and rigid penstock (fmus/physics/turbine.py, penstock.py,
 * blocks.PenstockTurbineModel; paper Eq. 2-4, 8, 28; docs/model.md, Turbine; Region
 * switches; Penstock).
 */
#include <math.h>

#include "hc_kernel.h"

static const double REGION_LIMITS[2] = {0.6, 0.85};
static const double REGION_COEFFICIENTS[3] = {1.548, 1.2, 0.385};

/* opening_region: NaN falls through both tests into region 2, as in Python */
int hc_opening_region(double opening)
{
    if (opening < REGION_LIMITS[0]) return 0;
    if (opening < REGION_LIMITS[1]) return 1;
    return 2;
}

double hc_head_flow_coefficient(double opening) { return 0.17 + 0.4 * opening; }

double hc_flow_at_rated_head(double speed, double opening)
{
    return 1.65 * opening - 0.5 * opening * opening - 0.15 * speed;
}

/* turbine_head: h = (q - q_s)/e_qh, H = 1 + h in per-unit; singular where e_qh <= 0 */
int hc_turbine_head(double flow, double speed, double opening, int per_unit, double *head,
                    HcError *err)
{
    double a = hc_head_flow_coefficient(opening), h;
    if (a <= 0.0)
        return hc_fail(err,
                       "flow-head coefficient e_qh = 0.17 + 0.4 y = %.4g <= 0 at opening y = "
                       "%.6g: the head equation (Eq. 3) is singular",
                       a, opening);
    h = (flow - hc_flow_at_rated_head(speed, opening)) / a;
    *head = per_unit ? 1.0 + h : h;
    return HC_OK;
}

/* opening_term_factor g: (1 - 0.6x) y, or (1 - 0.6X)(Y - 1) (only Y re-based:
   docs/model.md, Repairs G5) */
double hc_opening_term_factor(double speed, double opening, int per_unit)
{
    if (!per_unit) return (1.0 - 0.6 * speed) * opening;
    return (1.0 - 0.6 * speed) * (opening - 1.0);
}

double hc_turbine_torque(double speed, double opening, double head, double offset, int per_unit,
                         int region)
{
    double c = REGION_COEFFICIENTS[region < 0 ? hc_opening_region(opening) : region];
    double g = hc_opening_term_factor(speed, opening, per_unit);
    if (!per_unit)
        return -0.08 * speed * speed - 0.3 * speed + 1.67 * opening * head + c * g + offset;
    return 1.0 - 0.08 * (speed * speed - 1.0) - 0.3 * (speed - 1.0) +
           1.67 * (opening * head - 1.0) + c * g + offset;
}

/* region_change_offset: D+ = D- + (c- - c+) g(x, y_b) for each limit y_b crossed, in order */
double hc_region_change_offset(double offset, double speed, int old_region, int new_region,
                               int per_unit)
{
    int step = new_region > old_region ? 1 : -1, region = old_region;
    while (region != new_region) {
        int nxt = region + step;
        double limit = REGION_LIMITS[region < nxt ? region : nxt];
        double g = hc_opening_term_factor(speed, limit, per_unit);
        offset += (REGION_COEFFICIENTS[region] - REGION_COEFFICIENTS[nxt]) * g;
        region = nxt;
    }
    return offset;
}

/* penstock.flow_derivative: T_w dq/dt = h_in - h (Eq. 4); inlet_head per unit, 1 from a
   reservoir (h - 0.0 and H - 1.0: the paper's expressions to the bit) */
double hc_flow_derivative(double head, double T_w, int per_unit, double inlet_head)
{
    double h = per_unit ? head - inlet_head : head - (inlet_head - 1.0);
    return -h / T_w;
}

/* ---- blocks.PenstockTurbineModel ------------------------------------------------------ */

int hc_turbine_init(HcTurbine *m, double T_w, int per_unit, HcError *err)
{
    double rated = per_unit ? 1.0 : 0.0;
    char buf[32];
    if (!(T_w > 0.0)) return hc_invalid(err, "T_w must be > 0 s, got %s", hc_repr(T_w, buf, 32));
    m->T_w = T_w;
    m->per_unit = per_unit;
    m->flow = rated;
    m->offset = 0.0;
    m->region_opening = rated;
    m->region_speed = rated;
    return HC_OK;
}

/* update_region: the speed at each limit crossed is interpolated between the last inputs and
   these (the inputs change only at communication points), as in Python */
void hc_turbine_update_region(HcTurbine *m, double speed, double opening)
{
    double old_opening = m->region_opening, old_speed = m->region_speed;
    int region = hc_opening_region(old_opening), new_region = hc_opening_region(opening);
    while (region != new_region) {
        int nxt = region + (new_region > region ? 1 : -1);
        double limit = REGION_LIMITS[region < nxt ? region : nxt];
        double frac = (limit - old_opening) / (opening - old_opening);
        double speed_at_limit = old_speed + frac * (speed - old_speed);
        m->offset = hc_region_change_offset(m->offset, speed_at_limit, region, nxt, m->per_unit);
        region = nxt;
    }
    m->region_opening = opening;
    m->region_speed = speed;
}

int hc_turbine_outputs(HcTurbine *m, double speed, double opening, double out[3], HcError *err)
{
    double h = 0.0;
    hc_turbine_update_region(m, speed, opening);
    if (hc_turbine_head(m->flow, speed, opening, m->per_unit, &h, err)) return HC_RANGE;
    out[0] = hc_turbine_torque(speed, opening, h, m->offset, m->per_unit, -1);
    out[1] = m->flow;
    out[2] = h;
    return HC_OK;
}

typedef struct {
    const HcTurbine *m;
    double speed, opening, inlet_head;
} FlowRhs;

static int flow_rhs(const void *ctx, double t, const double *y, double *dydt, HcError *err)
{
    const FlowRhs *c = (const FlowRhs *)ctx;
    double head = 0.0;
    (void)t;
    if (hc_turbine_head(y[0], c->speed, c->opening, c->m->per_unit, &head, err)) return HC_RANGE;
    dydt[0] = hc_flow_derivative(head, c->m->T_w, c->m->per_unit, c->inlet_head);
    return HC_OK;
}

/* step: the region is brought up to date first, then the flow integrated (kept on failure) */
int hc_turbine_step(HcTurbine *m, double speed, double opening, double dt, double substep,
                    double inlet_head, HcError *err)
{
    FlowRhs ctx;
    double y[1];
    int code;
    hc_turbine_update_region(m, speed, opening);
    ctx.m = m;
    ctx.speed = speed;
    ctx.opening = opening;
    ctx.inlet_head = inlet_head;
    y[0] = m->flow;
    code = hc_rk4_integrate(flow_rhs, &ctx, 0.0, y, 1, dt, substep, err);
    if (code) return code;
    m->flow = y[0];
    return HC_OK;
}
