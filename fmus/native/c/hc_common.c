/*
 * Kernel basics: error messages, the formulation switch and the fixed-step RK4 integrator
 * (fmus/physics/formulation.py, integrators.py).
 */
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hc_kernel.h"

static int set_error(HcError *err, int code, const char *fmt, va_list args)
{
    if (err != NULL) {
        err->code = code;
        vsnprintf(err->message, sizeof err->message, fmt, args);
    }
    return code;
}

int hc_fail(HcError *err, const char *fmt, ...)
{
    va_list args;
    int code;
    va_start(args, fmt);
    code = set_error(err, HC_RANGE, fmt, args);
    va_end(args);
    return code;
}

int hc_invalid(HcError *err, const char *fmt, ...)
{
    va_list args;
    int code;
    va_start(args, fmt);
    code = set_error(err, HC_INVALID, fmt, args);
    va_end(args);
    return code;
}

void hc_error_clear(HcError *err)
{
    if (err != NULL) {
        err->code = HC_OK;
        err->message[0] = '\0';
    }
}

const char *hc_repr(double v, char *buf, size_t size)
{
    int digits;
    if (isnan(v)) {
        snprintf(buf, size, "nan");
        return buf;
    }
    if (isinf(v)) {
        snprintf(buf, size, v > 0 ? "inf" : "-inf");
        return buf;
    }
    /* the fewest digits that read back as the same double (printed and read back in the
       same C locale), then positional between 1e-4 and 1e16 as Python's repr */
    for (digits = 1; digits < 17; ++digits) {
        snprintf(buf, size, "%.*g", digits, v);
        if (strtod(buf, NULL) == v) break;
    }
    if (v != 0.0 && fabs(v) >= 1e-4 && fabs(v) < 1e16) {
        int e = (int)floor(log10(fabs(v)));
        snprintf(buf, size, "%.*g", digits > e + 1 ? digits : e + 1, v);
    }
    if (strpbrk(buf, ".e") == NULL && strlen(buf) + 2 < size) strcat(buf, ".0");
    return buf;
}

static double (*volatile libm_pow)(double, double) = pow; /* opaque to the optimiser */

double hc_pow(double x, double y) { return libm_pow(x, y); }

/* the numbers and blanks of a characteristic table's text (hc_suter.c) */
static int is_digit(char c) { return c >= '0' && c <= '9'; }

static int same_word(const char *a, const char *word) /* ASCII, any case */
{
    for (; *word; ++a, ++word)
        if (*a == '\0' || (*a | 0x20) != *word) return 0;
    return *a == '\0';
}

/* text_fields.parse_number's grammar: [+-](digits[.digits]|.digits)[e[+-]digits], or inf,
   infinity, nan in any case (nothing else strtod reads: hex, nan(...), a locale's point) */
static int is_number(const char *p)
{
    int digits = 0;
    if (*p == '+' || *p == '-') ++p;
    if (same_word(p, "inf") || same_word(p, "infinity") || same_word(p, "nan")) return 1;
    while (is_digit(*p)) ++p, ++digits;
    if (*p == '.')
        for (++p; is_digit(*p); ++p) ++digits;
    if (digits == 0) return 0;
    if (*p == 'e' || *p == 'E') {
        ++p;
        if (*p == '+' || *p == '-') ++p;
        if (!is_digit(*p)) return 0;
        while (is_digit(*p)) ++p;
    }
    return *p == '\0';
}

int hc_parse_double(const char *text, double *value)
{
    /* strtod follows the host's LC_NUMERIC (a host may run in a locale with ',' as decimal
       point): write the locale's point in place of '.' before converting */
    char copy[256], point = localeconv()->decimal_point[0], *stop;
    size_t i, n = strlen(text);
    if (n == 0 || n >= sizeof copy || !is_number(text)) return 1;
    for (i = 0; i <= n; ++i) copy[i] = text[i] == '.' ? point : text[i];
    *value = strtod(copy, &stop);
    return stop == copy || *stop != '\0';
}

int hc_is_space(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

void hc_strip(const char **a, const char **b)
{
    while (*a < *b && hc_is_space(**a)) ++*a;
    while (*b > *a && hc_is_space((*b)[-1])) --*b;
}

/* the formulation Enumeration (fmus/interface.py FORMULATION): 1 deviation, 2 per-unit */
int hc_formulation(int value, int *per_unit, HcError *err)
{
    if (value == 1 || value == 2) {
        *per_unit = value == 2 ? HC_PER_UNIT : HC_DEVIATION;
        return HC_OK;
    }
    return hc_invalid(err, "unknown formulation %d; expected 1 (deviation) or 2 (per-unit)",
                      value);
}

/* integrators.substeps: n = max(1, ceil(step/max_substep - 1e-9)), h = step/n */
long hc_substeps(double step, double max_substep, double *h, HcError *err)
{
    double ratio, n;
    if (step <= 0.0) {
        *h = 0.0;
        return 0;
    }
    if (max_substep == 0.0) { /* Python: ZeroDivisionError */
        hc_invalid(err, "float division by zero (substep = 0)");
        return -1;
    }
    ratio = ceil(step / max_substep - 1e-9);
    if (!(ratio < HC_MAX_SUBSTEPS)) { /* also NaN: integrators.substeps refuses it too */
        hc_invalid(err, "substep %.6g s gives too many substeps for a step of %.6g s",
                   max_substep, step);
        return -1;
    }
    n = ratio < 1.0 ? 1.0 : ratio;
    *h = step / n;
    return (long)n;
}

/* integrators.rk4_step: y2 = y + 0.5 h k1 ... y + h/6 (k1 + 2 k2 + 2 k3 + k4) */
int hc_rk4_step(HcRhs f, const void *ctx, double t, double *y, int n, double h, HcError *err)
{
    double k1[HC_MAX_DIM], k2[HC_MAX_DIM], k3[HC_MAX_DIM], k4[HC_MAX_DIM], s[HC_MAX_DIM];
    double h6;
    int i, code;
    if ((code = f(ctx, t, y, k1, err)) != HC_OK) return code;
    for (i = 0; i < n; ++i) s[i] = y[i] + 0.5 * h * k1[i];
    if ((code = f(ctx, t + 0.5 * h, s, k2, err)) != HC_OK) return code;
    for (i = 0; i < n; ++i) s[i] = y[i] + 0.5 * h * k2[i];
    if ((code = f(ctx, t + 0.5 * h, s, k3, err)) != HC_OK) return code;
    for (i = 0; i < n; ++i) s[i] = y[i] + h * k3[i];
    if ((code = f(ctx, t + h, s, k4, err)) != HC_OK) return code;
    h6 = h / 6.0;
    for (i = 0; i < n; ++i) y[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return HC_OK;
}

/* integrators.rk4_integrate: equal substeps of at most max_substep; y unchanged on failure
   (Python raises before assigning the result) */
int hc_rk4_integrate(HcRhs f, const void *ctx, double t, double *y, int n, double step,
                     double max_substep, HcError *err)
{
    double out[HC_MAX_DIM], h;
    long steps = hc_substeps(step, max_substep, &h, err), i;
    int j, code;
    if (steps < 0) return HC_INVALID;
    for (j = 0; j < n; ++j) out[j] = y[j];
    for (i = 0; i < steps; ++i) {
        code = hc_rk4_step(f, ctx, t + (double)i * h, out, n, h, err);
        if (code) return code;
    }
    for (j = 0; j < n; ++j) y[j] = out[j];
    return HC_OK;
}
