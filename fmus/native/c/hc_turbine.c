/*
 * Block A: surface-cluster turbine and rigid penstock (fmus/physics/turbine.py, penstock.py,
 * blocks.PenstockTurbineModel; paper Eq. 2-4, 8, 28; docs/model.md, Turbine; Region
 * switches; Penstock; docs/turbine.md). Every function takes the runner's coefficients
 * (HcSurfaceCluster) first, and keeps the operations of Python's expressions in their order.
 */
#include <math.h>

#include "hc_kernel.h"

const char *hc_surface_cluster_names(void) { return HC_SURFACE_CLUSTER_NAMES; }

void hc_surface_cluster_from_values(HcSurfaceCluster *p,
                                    const double values[HC_SURFACE_CLUSTER_N])
{
    p->e_x1 = values[0];
    p->e_x0 = values[1];
    p->e_h1 = values[2];
    p->c_y1 = values[3];
    p->c_y2 = values[4];
    p->c_y3 = values[5];
    p->c_yx = values[6];
    p->y_b1 = values[7];
    p->y_b2 = values[8];
    p->e_qx = values[9];
    p->e_qy0 = values[10];
    p->e_qy1 = values[11];
    p->e_qh0 = values[12];
    p->e_qh1 = values[13];
}

/* SurfaceCluster.problem: the limits in order, e_qh > 0 on [0, 1], a steady per-unit rated
   point (RATED_FLOW_TOLERANCE) */
int hc_surface_cluster_check(const HcSurfaceCluster *p, int per_unit, HcError *err)
{
    double top = p->e_qh0 + p->e_qh1;
    if (!(p->y_b1 < p->y_b2))
        return hc_invalid(
            err,
            "y_b2: expected a region limit above y_b1 = %g (the opening regions of "
            "Eq. 2 in order), got %g",
            p->y_b1, p->y_b2);
    if (!(top > 0.0))
        return hc_invalid(err,
                          "e_qh1: expected e_qh = e_qh0 + e_qh1 y > 0 over the openings [0, 1] "
                          "(Eq. 3 divides by it), got e_qh = %g at y = 1 with e_qh1 = %g",
                          top, p->e_qh1);
    if (per_unit) {
        double rated = hc_flow_at_rated_head(p, 1.0, 1.0);
        if (!(fabs(rated - 1.0) <= 1e-9))
            return hc_invalid(err,
                              "e_qy0: expected a steady per-unit rated point, e_qy0 + e_qy1/2 + "
                              "e_qx = 1 (e_qy0 = %.10g), got %.10g with e_qy0 = %g",
                              1.0 - 0.5 * p->e_qy1 - p->e_qx, rated, p->e_qy0);
    }
    return HC_OK;
}

/* opening_region: NaN falls through both tests into region 2, as in Python */
int hc_opening_region(const HcSurfaceCluster *p, double opening)
{
    if (opening < p->y_b1) return 0;
    if (opening < p->y_b2) return 1;
    return 2;
}

double hc_region_limit(const HcSurfaceCluster *p, int index)
{
    return index ? p->y_b2 : p->y_b1;
}

double hc_region_coefficient(const HcSurfaceCluster *p, int region)
{
    return region == 0 ? p->c_y1 : region == 1 ? p->c_y2 : p->c_y3;
}

double hc_head_flow_coefficient(const HcSurfaceCluster *p, double opening)
{
    return p->e_qh0 + p->e_qh1 * opening;
}

double hc_flow_at_rated_head(const HcSurfaceCluster *p, double speed, double opening)
{
    return p->e_qy0 * opening + 0.5 * p->e_qy1 * opening * opening + p->e_qx * speed;
}

/* turbine_head: h = (q - q_s)/e_qh, H = 1 + h in per-unit; singular where e_qh <= 0 */
int hc_turbine_head(const HcSurfaceCluster *p, double flow, double speed, double opening,
                    int per_unit, double *head, HcError *err)
{
    double a = hc_head_flow_coefficient(p, opening), h;
    if (a <= 0.0)
        return hc_fail(err,
                       "flow-head coefficient e_qh = %g + %g y = %.4g <= 0 at opening y = %.6g: "
                       "the head equation (Eq. 3) is singular",
                       p->e_qh0, p->e_qh1, a, opening);
    h = (flow - hc_flow_at_rated_head(p, speed, opening)) / a;
    *head = per_unit ? 1.0 + h : h;
    return HC_OK;
}

/* opening_term_factor g: (1 - c_yx x) y, or (1 - c_yx X)(Y - 1) (only Y re-based:
   docs/model.md, Repairs G5) */
double hc_opening_term_factor(const HcSurfaceCluster *p, double speed, double opening,
                              int per_unit)
{
    if (!per_unit) return (1.0 - p->c_yx * speed) * opening;
    return (1.0 - p->c_yx * speed) * (opening - 1.0);
}

double hc_turbine_torque(const HcSurfaceCluster *p, double speed, double opening, double head,
                         double offset, int per_unit, int region)
{
    double c = hc_region_coefficient(p, region < 0 ? hc_opening_region(p, opening) : region);
    double g = hc_opening_term_factor(p, speed, opening, per_unit);
    double half = 0.5 * p->e_x1; /* the paper's -0.08 (exact: halving is) */
    if (!per_unit)
        return half * speed * speed + p->e_x0 * speed + p->e_h1 * opening * head + c * g +
               offset;
    return 1.0 + half * (speed * speed - 1.0) + p->e_x0 * (speed - 1.0) +
           p->e_h1 * (opening * head - 1.0) + c * g + offset;
}

/* region_change_offset: D+ = D- + (c- - c+) g(x, y_b) for each limit y_b crossed, in order */
double hc_region_change_offset(const HcSurfaceCluster *p, double offset, double speed,
                               int old_region, int new_region, int per_unit)
{
    int step = new_region > old_region ? 1 : -1, region = old_region;
    while (region != new_region) {
        int nxt = region + step;
        double limit = hc_region_limit(p, region < nxt ? region : nxt);
        double g = hc_opening_term_factor(p, speed, limit, per_unit);
        offset += (hc_region_coefficient(p, region) - hc_region_coefficient(p, nxt)) * g;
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

int hc_turbine_init(HcTurbine *m, const HcSurfaceCluster *runner, double T_w, int per_unit,
                    HcError *err)
{
    double rated = per_unit ? 1.0 : 0.0;
    char buf[32];
    if (!(T_w > 0.0)) return hc_invalid(err, "T_w must be > 0 s, got %s", hc_repr(T_w, buf, 32));
    m->runner = *runner;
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
    const HcSurfaceCluster *p = &m->runner;
    double old_opening = m->region_opening, old_speed = m->region_speed;
    int region = hc_opening_region(p, old_opening), new_region = hc_opening_region(p, opening);
    while (region != new_region) {
        int nxt = region + (new_region > region ? 1 : -1);
        double limit = hc_region_limit(p, region < nxt ? region : nxt);
        double frac = (limit - old_opening) / (opening - old_opening);
        double speed_at_limit = old_speed + frac * (speed - old_speed);
        m->offset =
            hc_region_change_offset(p, m->offset, speed_at_limit, region, nxt, m->per_unit);
        region = nxt;
    }
    m->region_opening = opening;
    m->region_speed = speed;
}

int hc_turbine_outputs(HcTurbine *m, double speed, double opening, double out[3], HcError *err)
{
    double h = 0.0;
    hc_turbine_update_region(m, speed, opening);
    if (hc_turbine_head(&m->runner, m->flow, speed, opening, m->per_unit, &h, err))
        return HC_RANGE;
    out[0] = hc_turbine_torque(&m->runner, speed, opening, h, m->offset, m->per_unit, -1);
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
    if (hc_turbine_head(&c->m->runner, y[0], c->speed, c->opening, c->m->per_unit, &head, err))
        return HC_RANGE;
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
