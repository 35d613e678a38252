/*
 * Block B: PID governor in integrated form, servomotor and the prescribed closure laws
 * (fmus/physics/governor.py, blocks.GovernorServoModel; paper Eq. 6-7; docs/model.md,
 * Governor and servomotor; Closure laws).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hc_kernel.h"

/* pid_output: u = -k_p x - k_i z - k_d dx/dt (Eq. 7 integrated once,
   docs/model.md, Repairs G7) */
double hc_pid_output(double x, double z, double acceleration, double k_p, double k_i, double k_d)
{
    return -k_p * x - k_i * z - k_d * acceleration;
}

double hc_servo_rate(double u, double y, double T_y) { return (u - y) / T_y; }

/* governor_exact_step: x and dx/dt held, so u(s) = u0 + u1 s and the servo lag has a closed form
 */
void hc_governor_exact_step(double z, double y, double x, double acceleration, double k_p,
                            double k_i, double k_d, double T_y, double dt, double out[2])
{
    double u0 = hc_pid_output(x, z, acceleration, k_p, k_i, k_d);
    double u1 = -k_i * x;
    double decay = exp(-dt / T_y);
    double y_new = u0 + u1 * (dt - T_y) + (y - u0 + u1 * T_y) * decay;
    out[0] = z + x * dt;
    out[1] = y_new;
}

/* ---- ClosureLaw ----------------------------------------------------------------------- */

/* "[a, b, ...]" of a list of floats, as Python prints it (truncated to fit) */
static void list_repr(const double *v, int n, char *buf, size_t size)
{
    size_t used;
    int i;
    char item[32];
    snprintf(buf, size, "[");
    for (i = 0; i < n; ++i) {
        used = strlen(buf);
        snprintf(buf + used, size - used, "%s%s", i ? ", " : "", hc_repr(v[i], item, 32));
    }
    used = strlen(buf);
    snprintf(buf + used, size - used, "]");
}

/* ClosureLaw(times, openings).__post_init__: n points of the FMU's arrays */
int hc_law_from_points(const double *times, const double *openings, int n, HcLaw *law,
                       HcError *err)
{
    char list[HC_MESSAGE_SIZE / 2];
    int i;
    law->n = 0;
    if (n < 1)
        return hc_invalid(err,
                          "closure law needs as many times as openings, at least one point");
    if (n > HC_LAW_MAX_POINTS)
        return hc_invalid(err, "closure law has more than %d points", HC_LAW_MAX_POINTS);
    for (i = 0; i < n; ++i) {
        if (!isfinite(times[i])) {
            list_repr(times, n, list, sizeof list);
            return hc_invalid(err, "closure law times must be finite, got %s", list);
        }
    }
    for (i = 1; i < n; ++i) {
        if (times[i] <= times[i - 1]) {
            list_repr(times, n, list, sizeof list);
            return hc_invalid(err, "closure law times must increase strictly, got %s", list);
        }
    }
    for (i = 0; i < n; ++i) {
        if (!(0.0 <= openings[i] && openings[i] <= 1.0)) {
            list_repr(openings, n, list, sizeof list);
            return hc_invalid(err, "closure law openings must lie in [0, 1], got %s", list);
        }
    }
    for (i = 0; i < n; ++i) {
        law->times[i] = times[i];
        law->openings[i] = openings[i];
    }
    law->n = n;
    return HC_OK;
}

/* bisect.bisect_right(times, t) - 1: the last point at or before t (t inside the law) */
static int segment(const HcLaw *law, double t)
{
    int lo = 0, hi = law->n;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (t < law->times[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    lo -= 1;
    if (lo > law->n - 2) lo = law->n - 2; /* only for t = NaN, where Python fails */
    return lo < 0 ? 0 : lo;
}

/* ClosureLaw.opening: first value before the first point, last after the last, linear between */
double hc_law_opening(const HcLaw *law, double t)
{
    int i;
    double t0, t1, y0, y1;
    if (t <= law->times[0]) return law->openings[0];
    if (t >= law->times[law->n - 1]) return law->openings[law->n - 1];
    i = segment(law, t);
    t0 = law->times[i];
    t1 = law->times[i + 1];
    y0 = law->openings[i];
    y1 = law->openings[i + 1];
    return y0 + (y1 - y0) * (t - t0) / (t1 - t0);
}

/* ClosureLaw.slope: dY/dt of the segment that starts at or before t, 0 outside */
double hc_law_slope(const HcLaw *law, double t)
{
    int i;
    if (t < law->times[0] || t >= law->times[law->n - 1]) return 0.0;
    i = segment(law, t);
    return (law->openings[i + 1] - law->openings[i]) / (law->times[i + 1] - law->times[i]);
}

/* ---- blocks.GovernorServoModel -------------------------------------------------------- */

int hc_governor_init(HcGovernor *m, double k_p, double k_i, double k_d, double T_y,
                     int formulation, int mode, const HcLaw *law, HcError *err)
{
    char buf[32];
    int law_mode = mode == 2;
    int per_unit;
    /* the shell builds the law first (hc_law_from_points), then the model checks the mode,
       T_y and the formulation */
    if (!law_mode && mode != 1)
        return hc_invalid(err, "unknown governor mode %d; expected 1 (pid) or 2 (law)", mode);
    if (!(T_y > 0.0)) return hc_invalid(err, "T_y must be > 0 s, got %s", hc_repr(T_y, buf, 32));
    if (hc_formulation(formulation, &per_unit, err)) return HC_INVALID;
    if (law_mode)
        m->law = *law;
    else
        m->law.n = 0;
    m->k_p = k_p;
    m->k_i = k_i;
    m->k_d = k_d;
    m->T_y = T_y;
    m->per_unit = per_unit;
    m->law_mode = law_mode;
    m->z = 0.0;
    m->y = 0.0;
    m->time = 0.0;
    return HC_OK;
}

static double speed_deviation(const HcGovernor *m, double speed)
{
    return m->per_unit ? speed - 1.0 : speed;
}

/* opening(): the law Y(t) (minus 1 in deviation), or the servo state */
double hc_governor_opening(const HcGovernor *m)
{
    if (m->law_mode) {
        double y = hc_law_opening(&m->law, m->time);
        return m->per_unit ? y : y - 1.0;
    }
    return m->per_unit ? 1.0 + m->y : m->y;
}

/* opening_rate(): the law's slope, or (u - y)/T_y with the current inputs (derivative kick) */
double hc_governor_opening_rate(const HcGovernor *m, double speed, double acceleration)
{
    double u;
    if (m->law_mode) return hc_law_slope(&m->law, m->time);
    u = hc_pid_output(speed_deviation(m, speed), m->z, acceleration, m->k_p, m->k_i, m->k_d);
    return hc_servo_rate(u, m->y, m->T_y);
}

/* step(): the exact solution (no substeps needed); the clock is set to t_end exactly */
void hc_governor_step(HcGovernor *m, double speed, double acceleration, double dt, double t_end)
{
    if (!m->law_mode) {
        double out[2];
        hc_governor_exact_step(m->z, m->y, speed_deviation(m, speed), acceleration, m->k_p,
                               m->k_i, m->k_d, m->T_y, dt, out);
        m->z = out[0];
        m->y = out[1];
    }
    m->time = t_end;
}
