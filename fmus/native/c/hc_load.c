/*
 * The load torque schedule of the LoadSchedule FMU: initial value, then steps or linear ramps
 * (fmus/physics/load_schedule.py, LoadTable; the master's manipulator has the same semantics).
 */
#include <math.h>
#include <stdio.h>

#include "hc_kernel.h"

#define TIME_TOLERANCE 1e-9 /* load_schedule.TIME_TOLERANCE */

/* repr(LoadChange(time, value, ramp)) */
static const char *change_repr(double t, double v, double r, char *buf, size_t size)
{
    char a[32], b[32], c[32];
    snprintf(buf, size, "LoadChange(time=%s, value=%s, ramp=%s)", hc_repr(t, a, 32),
             hc_repr(v, b, 32), hc_repr(r, c, 32));
    return buf;
}

/* LoadTable(initial, changes).__post_init__: n changes of the FMU's arrays */
int hc_load_from_arrays(double initial, const double *times, const double *values,
                        const double *ramps, int n, HcLoadTable *table, HcError *err)
{
    char shown[HC_MESSAGE_SIZE / 2];
    double end = -HUGE_VAL;
    int i;
    table->initial = initial;
    table->n = 0;
    if (n < 0 || n > HC_LOAD_MAX_CHANGES)
        return hc_invalid(err, "the load schedule has more than %d changes",
                          HC_LOAD_MAX_CHANGES);
    for (i = 0; i < n; ++i) {
        double t = times[i], v = values[i], r = ramps[i];
        char a[32], b[32];
        if (!(isfinite(t) && isfinite(v) && r >= 0.0))
            return hc_invalid(err, "load change %s needs a finite time and value and ramp >= 0",
                              change_repr(t, v, r, shown, sizeof shown));
        if (t < end)
            return hc_invalid(err,
                              "load change at t = %s s starts before the previous one has "
                              "ended (t = %s s)",
                              hc_repr(t, a, 32), hc_repr(end, b, 32));
        end = t + r;
        table->times[i] = t;
        table->values[i] = v;
        table->ramps[i] = r;
    }
    table->n = n;
    return HC_OK;
}

/* LoadTable.value: right-continuous, a change taken at t >= time - 1e-9 max(1, |t|) */
double hc_load_value(const HcLoadTable *table, double time)
{
    double scale = fabs(time) > 1.0 ? fabs(time) : 1.0; /* max(1.0, abs(time)) */
    double reached = time + TIME_TOLERANCE * scale, before, elapsed;
    int lo = 0, hi = table->n, i;
    while (lo < hi) { /* bisect.bisect_right(times, reached) */
        int mid = (lo + hi) / 2;
        if (reached < table->times[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    i = lo;
    if (i == 0) return table->initial;
    before = i >= 2 ? table->values[i - 2] : table->initial;
    if (table->ramps[i - 1] > 0.0 && time < table->times[i - 1] + table->ramps[i - 1]) {
        elapsed = time - table->times[i - 1];
        if (!(elapsed > 0.0)) elapsed = 0.0; /* max(0.0, elapsed) */
        return before + (table->values[i - 1] - before) * elapsed / table->ramps[i - 1];
    }
    return table->values[i - 1];
}
