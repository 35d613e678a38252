/*
 * The load torque schedule of the LoadSchedule FMU: initial value, then steps or linear ramps
 * (fmus/physics/load_schedule.py, LoadTable; the master's manipulator has the same semantics).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hc_kernel.h"

#define TIME_TOLERANCE 1e-9 /* load_schedule.TIME_TOLERANCE */

/* repr(text) of a Python str without escapes to make: '...', or "..." if it holds a ' */
static const char *quoted(const char *text, char *buf, size_t size)
{
    char q = strchr(text, '\'') != NULL && strchr(text, '"') == NULL ? '"' : '\'';
    snprintf(buf, size, "%c%s%c", q, text, q);
    return buf;
}

/* repr(LoadChange(time, value, ramp)) */
static const char *change_repr(double t, double v, double r, char *buf, size_t size)
{
    char a[32], b[32], c[32];
    snprintf(buf, size, "LoadChange(time=%s, value=%s, ramp=%s)", hc_repr(t, a, 32),
             hc_repr(v, b, 32), hc_repr(r, c, 32));
    return buf;
}

int hc_load_parse(double initial, const char *text, HcLoadTable *table, HcError *err)
{
    char item[HC_MESSAGE_SIZE / 2], shown[HC_MESSAGE_SIZE / 2 + 8]; /* item and quotes */
    const char *p = text == NULL ? "" : text;
    double end = -HUGE_VAL;
    int i;
    table->initial = initial;
    table->n = 0;
    for (;;) { /* for item in text.split(";") */
        const char *stop = strchr(p, ';');
        size_t len = stop == NULL ? strlen(p) : (size_t)(stop - p);
        const char *a = p, *b = p + len;
        char tokens[3][HC_TOKEN_SIZE];
        size_t lengths[3];
        double values[3] = {0.0, 0.0, 0.0};
        int count, k;
        hc_strip(&a, &b); /* item.strip(), for the message */
        len = (size_t)(b - a) < sizeof item ? (size_t)(b - a) : sizeof item - 1;
        memcpy(item, a, len);
        item[len] = '\0';
        count = hc_split_fields(a, b, tokens, 3, lengths); /* text_fields.split_fields */
        if (count != 0) {
            if (count != 2 && count != 3)
                return hc_invalid(err, "load change %s is not 'time value [ramp]'",
                                  quoted(item, shown, sizeof shown));
            for (k = 0; k < count; ++k) { /* text_fields.parse_number */
                int code =
                    hc_field_number(tokens[k], lengths[k], "load schedule", &values[k], err);
                if (code < 0)
                    return hc_invalid(err, "could not convert string to float: %s",
                                      quoted(tokens[k], shown, sizeof shown));
                if (code) return code;
            }
            if (table->n == HC_LOAD_MAX_CHANGES)
                return hc_invalid(err, "the load schedule has more than %d changes",
                                  HC_LOAD_MAX_CHANGES);
            table->times[table->n] = values[0];
            table->values[table->n] = values[1];
            table->ramps[table->n] = values[2];
            ++table->n;
        }
        if (stop == NULL) break;
        p = stop + 1;
    }
    for (i = 0; i < table->n; ++i) { /* __post_init__ */
        double t = table->times[i], v = table->values[i], r = table->ramps[i];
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
    }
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
        if (reached < table->times[mid]) hi = mid;
        else lo = mid + 1;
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
