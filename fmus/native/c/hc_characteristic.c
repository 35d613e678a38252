/*
 * The characteristic turbine on a Suter table: head and torque, the nozzle law below the
 * smallest opening, the safeguarded Newton iteration, the rigid column's SDIRK step, the
 * elastic penstock's turbine node and the rigid block (fmus/physics/characteristic.py,
 * characteristic_blocks.py; docs/characteristic.md, The characteristic turbine).
 */
#include <math.h>

#include "hc_kernel.h"

#define HC_PI 3.14159265358979323846 /* math.pi */
#define ROOT_TOLERANCE 1e-13
#define ROOT_ITERATIONS 100
#define STIFF_STEP 1.0
#define MAX_COLUMN_SUBSTEPS 1000
#define CLOSED_OPENING 1e-9 /* characteristic.CLOSED_OPENING */

static double suter_angle(double q, double n) { return HC_PI + atan2(q, n); }

/* _row_head: (h, dh/dq) at an opening >= Y_0 */
static void row_head(const HcSuter *t, double q, double n, double opening, double out[2])
{
    double v[4];
    hc_suter_values(t, suter_angle(q, n), opening, 1, v);
    out[0] = v[0] * (q * q + n * n);
    out[1] = n * v[2] + 2.0 * q * v[0];
}

static double row_torque(const HcSuter *t, double q, double n, double opening)
{
    double v[4];
    hc_suter_values(t, suter_angle(q, n), opening, 0, v);
    return v[1] * (q * q + n * n);
}

void hc_char_head_and_slope(const HcSuter *t, double q, double n, double opening, double out[2])
{
    double y0 = t->openings[0], s;
    if (opening >= y0) {
        row_head(t, q, n, opening, out);
        return;
    }
    s = opening / y0;
    row_head(t, q / s, n, y0, out);
    out[1] = out[1] / s;
}

double hc_char_zero_flow_torque(const HcSuter *t, double n)
{
    return row_torque(t, 0.0, n, t->openings[0]);
}

double hc_char_torque(const HcSuter *t, double q, double n, double opening)
{
    double y0 = t->openings[0], m0, s;
    if (opening >= y0) return row_torque(t, q, n, opening);
    m0 = hc_char_zero_flow_torque(t, n);
    if (opening <= CLOSED_OPENING) return m0;
    s = opening / y0;
    return m0 + s * (row_torque(t, q / s, n, y0) - m0);
}

/* the increasing functions whose roots are sought: a stage of the column, the turbine node */
typedef struct {
    const HcSuter *t;
    double n, opening, c, gh, inlet_head, T_w, Z, cp;
    int node;
} RootFn;

static void root_fn(const RootFn *f, double x, double out[2])
{
    double hs[2];
    hc_char_head_and_slope(f->t, x, f->n, f->opening, hs);
    if (f->node) {
        out[0] = f->Z * x + hs[0] - f->cp;
        out[1] = f->Z + hs[1];
    } else {
        out[0] = x - f->c - f->gh * (f->inlet_head - hs[0]) / f->T_w;
        out[1] = 1.0 + f->gh * hs[1] / f->T_w;
    }
}

/* monotone_root: Newton from guess, each point a bound; a step leaving the bounds is a
   bisection, or with one side open a step towards it doubling from max(1, |guess|)/8 */
static int monotone_root(const RootFn *f, double guess, const char *what, double *root,
                         HcError *err)
{
    double vs[2], value, slope, lo = -INFINITY, hi = INFINITY, x = guess, nxt, step;
    int i;
    root_fn(f, x, vs);
    value = vs[0];
    slope = vs[1];
    step = 0.125 * (fabs(guess) > 1.0 ? fabs(guess) : 1.0); /* max(1.0, abs(guess)) */
    for (i = 0; i < ROOT_ITERATIONS; ++i) {
        if (value == 0.0) {
            *root = x;
            return HC_OK;
        }
        if (value < 0.0)
            lo = x;
        else
            hi = x;
        nxt = slope > 0.0 ? x - value / slope : NAN;
        if (fabs(nxt - x) <= ROOT_TOLERANCE * (1.0 + fabs(x))) {
            *root = nxt;
            return HC_OK;
        }
        if (!(lo < nxt && nxt < hi)) {
            if (lo > -INFINITY && hi < INFINITY)
                nxt = 0.5 * (lo + hi);
            else {
                nxt = value > 0.0 ? x - step : x + step;
                step *= 2.0;
            }
        }
        if (fabs(nxt - x) <= ROOT_TOLERANCE * (1.0 + fabs(x))) {
            *root = nxt;
            return HC_OK;
        }
        x = nxt;
        root_fn(f, x, vs);
        value = vs[0];
        slope = vs[1];
    }
    return hc_fail(err, "the %s did not converge near %.6g", what, x);
}

int hc_char_column_step(const HcSuter *t, double q, double n, double opening, double inlet_head,
                        double T_w, double h, double *q_new, HcError *err)
{
    const double gamma = 1.0 - 1.0 / sqrt(2.0); /* SDIRK_GAMMA */
    const char *what = "flow of the rigid column";
    RootFn f;
    double q1, k1;
    if (opening <= CLOSED_OPENING) {
        *q_new = 0.0;
        return HC_OK;
    }
    f.t = t;
    f.n = n;
    f.opening = opening;
    f.gh = gamma * h;
    f.inlet_head = inlet_head;
    f.T_w = T_w;
    f.node = 0;
    f.c = q;
    if (monotone_root(&f, q, what, &q1, err)) return HC_RANGE;
    k1 = (q1 - q) / f.gh;
    f.c = q + (1.0 - gamma) * h * k1;
    if (monotone_root(&f, f.c, what, q_new, err)) return HC_RANGE;
    return HC_OK;
}

long hc_char_column_substeps(double dt, double substep, const HcSuter *t, double q, double n,
                             double opening, double T_w, double *h, HcError *err)
{
    long count = hc_substeps(dt, substep, h, err);
    double hs[2], stiffness;
    if (count <= 0 || opening <= CLOSED_OPENING) return count;
    hc_char_head_and_slope(t, q, n, opening, hs);
    stiffness = hs[1] / T_w;
    if (stiffness * *h > STIFF_STEP) {
        double ratio = dt * stiffness / STIFF_STEP;
        count = ratio < MAX_COLUMN_SUBSTEPS ? (long)ceil(ratio) : MAX_COLUMN_SUBSTEPS;
        *h = dt / (double)count;
    }
    return count;
}

int hc_char_turbine_node(const HcSuter *t, double c_plus, double B, double n, double opening,
                         double H_r, double Q_r, double guess, double out[2], HcError *err)
{
    RootFn f;
    double q, Q;
    if (opening <= CLOSED_OPENING) {
        out[0] = c_plus;
        out[1] = 0.0;
        return HC_OK;
    }
    f.t = t;
    f.n = n;
    f.opening = opening;
    f.Z = B * Q_r / H_r;
    f.cp = c_plus / H_r;
    f.node = 1;
    if (monotone_root(&f, guess, "flow at the turbine node", &q, err)) return HC_RANGE;
    Q = Q_r * q;
    out[0] = c_plus - B * Q;
    out[1] = Q;
    return HC_OK;
}

/* ---- characteristic_blocks.CharacteristicPenstockTurbineModel -------------------------- */

int hc_char_turbine_init(HcCharTurbine *m, double T_w, int per_unit, HcError *err)
{
    char buf[32];
    if (!(T_w > 0.0)) return hc_invalid(err, "T_w must be > 0 s, got %s", hc_repr(T_w, buf, 32));
    m->T_w = T_w;
    m->per_unit = per_unit;
    m->flow = per_unit ? 1.0 : 0.0;
    m->inlet_head = 1.0;
    m->stepped = 0;
    m->mean_head = 0.0;
    return HC_OK;
}

static double to_pu(const HcCharTurbine *m, double value)
{
    return m->per_unit ? value : 1.0 + value;
}

static double from_pu(const HcCharTurbine *m, double value)
{
    return m->per_unit ? value : value - 1.0;
}

void hc_char_turbine_outputs(const HcCharTurbine *m, const HcSuter *t, double speed,
                             double opening, double out[3])
{
    double flow = m->flow, y, h, hs[2];
    out[0] = from_pu(m, hc_char_torque(t, to_pu(m, flow), to_pu(m, speed), to_pu(m, opening)));
    out[1] = flow;
    y = to_pu(m, opening);
    if (m->stepped)
        h = m->mean_head;
    else if (y <= CLOSED_OPENING)
        h = m->inlet_head;
    else {
        hc_char_head_and_slope(t, to_pu(m, flow), to_pu(m, speed), y, hs);
        h = hs[0];
    }
    out[2] = from_pu(m, h);
}

int hc_char_turbine_step(HcCharTurbine *m, const HcSuter *t, double speed, double opening,
                         double dt, double substep, double inlet_head, HcError *err)
{
    double h, q = to_pu(m, m->flow), n = to_pu(m, speed), y = to_pu(m, opening), start = q;
    long count = hc_char_column_substeps(dt, substep, t, q, n, y, m->T_w, &h, err), i;
    if (count < 0) return HC_INVALID;
    m->inlet_head = inlet_head;
    for (i = 0; i < count; ++i)
        if (hc_char_column_step(t, q, n, y, m->inlet_head, m->T_w, h, &q, err)) return HC_RANGE;
    if (dt > 0.0) {
        m->mean_head = m->inlet_head - m->T_w * (q - start) / dt;
        m->stepped = 1;
    }
    m->flow = from_pu(m, q);
    return HC_OK;
}
