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

/* governor_exact_step: x and dx/dt held, so u(s) = u0 + u1 s and the servo lag has a closed form */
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

/* ClosureLaw.parse + __post_init__: "t0 y0; t1 y1; ..." (',' also separates a pair) */
int hc_law_parse(const char *text, HcLaw *law, HcError *err)
{
    char item[HC_MESSAGE_SIZE / 2], list[HC_MESSAGE_SIZE / 2];
    const char *p = text == NULL ? "" : text;
    int i;
    law->n = 0;
    for (;;) {
        const char *end = strchr(p, ';');
        size_t len = end == NULL ? strlen(p) : (size_t)(end - p);
        const char *a = p, *b = p + len;
        hc_strip(&a, &b); /* item.strip() */
        if (b > a) {
            char tokens[2][HC_TOKEN_SIZE];
            size_t lengths[2];
            double values[2];
            int count, k;
            len = (size_t)(b - a) < sizeof item ? (size_t)(b - a) : sizeof item - 1;
            memcpy(item, a, len);
            item[len] = '\0';
            count = hc_split_fields(a, b, tokens, 2, lengths); /* text_fields.split_fields */
            if (count != 2)
                return hc_invalid(err, "closure law point '%s' is not 'time opening'", item);
            for (k = 0; k < 2; ++k) { /* text_fields.parse_number */
                int code = hc_field_number(tokens[k], lengths[k], "closure law", &values[k], err);
                if (code < 0)
                    return hc_invalid(err, "could not convert string to float: '%s'", tokens[k]);
                if (code) return code;
            }
            if (law->n == HC_LAW_MAX_POINTS)
                return hc_invalid(err, "closure law has more than %d points", HC_LAW_MAX_POINTS);
            law->times[law->n] = values[0];
            law->openings[law->n] = values[1];
            ++law->n;
        }
        if (end == NULL) break;
        p = end + 1;
    }
    if (law->n < 1)
        return hc_invalid(err,
                          "closure law needs as many times as openings, at least one point");
    for (i = 0; i < law->n; ++i) {
        if (!isfinite(law->times[i])) {
            list_repr(law->times, law->n, list, sizeof list);
            return hc_invalid(err, "closure law times must be finite, got %s", list);
        }
    }
    for (i = 1; i < law->n; ++i) {
        if (law->times[i] <= law->times[i - 1]) {
            list_repr(law->times, law->n, list, sizeof list);
            return hc_invalid(err, "closure law times must increase strictly, got %s", list);
        }
    }
    for (i = 0; i < law->n; ++i) {
        if (!(0.0 <= law->openings[i] && law->openings[i] <= 1.0)) {
            list_repr(law->openings, law->n, list, sizeof list);
            return hc_invalid(err, "closure law openings must lie in [0, 1], got %s", list);
        }
    }
    return HC_OK;
}

/* bisect.bisect_right(times, t) - 1: the last point at or before t (t inside the law) */
static int segment(const HcLaw *law, double t)
{
    int lo = 0, hi = law->n;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (t < law->times[mid]) hi = mid;
        else lo = mid + 1;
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
                     const char *formulation, const char *mode, const char *law_text,
                     HcError *err)
{
    char buf[32];
    int law_mode = mode != NULL && strcmp(mode, "law") == 0;
    int per_unit;
    /* the shell parses the law first, then the model checks mode, T_y and the formulation */
    if (law_mode && hc_law_parse(law_text, &m->law, err)) return HC_INVALID;
    if (!law_mode && (mode == NULL || strcmp(mode, "pid") != 0))
        return hc_invalid(err, "unknown governor mode '%s'; expected 'pid' or 'law'",
                          mode == NULL ? "" : mode);
    if (!(T_y > 0.0)) return hc_invalid(err, "T_y must be > 0 s, got %s", hc_repr(T_y, buf, 32));
    if (hc_formulation(formulation, &per_unit, err)) return HC_INVALID;
    if (!law_mode) m->law.n = 0;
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
