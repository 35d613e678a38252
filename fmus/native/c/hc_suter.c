/*
 * The complete characteristic in Suter form: its file, read and checked, and its C1
 * interpolation (fmus/physics/suter.py, suter_file.py; docs/characteristic.md, The Suter
 * table). Every check and message is the Python reference's, in its order; every expression
 * is written in the order Python evaluates it.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hc_kernel.h"

#define HC_PI 3.14159265358979323846 /* math.pi */
#define MAX_X_STEP (HC_PI / 12.0)    /* suter_file.MAX_X_STEP */
#define MIN_OPENINGS 2
#define MIN_POINTS 25
#define GRID_TOLERANCE 1e-9
#define RATED_TOLERANCE 1e-3
#define MAX_TABLE_BYTES (16L << 20)
#define FIELD_SIZE 128

/* ---- suter.py: interpolation ---------------------------------------------------------- */

/* periodic_pchip_slopes: the Fritsch-Carlson node derivatives, periodic (n + 1 nodes) */
static void periodic_pchip_slopes(const double *x, const double *f, int count, double *out)
{
    int n = count - 1, i;
    for (i = 0; i <= n; ++i) {
        int left = (i == 0 || i == n) ? n - 1 : i - 1;
        int right = (i == 0 || i == n) ? 0 : i;
        double hl = x[left + 1] - x[left], hr = x[right + 1] - x[right];
        double dl = (f[left + 1] - f[left]) / hl, dr = (f[right + 1] - f[right]) / hr;
        out[i] = 0.0;
        if (dl * dr > 0.0) {
            double w1 = 2.0 * hr + hl, w2 = hr + 2.0 * hl;
            out[i] = (w1 + w2) / (w1 / dl + w2 / dr);
        }
    }
}

/* hermite: value and derivative of the cubic Hermite interpolant at t in [0, 1] */
static void hermite(double t, double h, double f0, double f1, double d0, double d1,
                    double out[2])
{
    double s = 1.0 - t, value, slope;
    value = (1.0 + 2.0 * t) * s * s * f0 + t * t * (3.0 - 2.0 * t) * f1;
    value += h * (t * s * s * d0 - t * t * s * d1);
    slope = 6.0 * t * s * (f1 - f0) / h + (1.0 - 4.0 * t + 3.0 * t * t) * d0;
    slope += t * (3.0 * t - 2.0) * d1;
    out[0] = value;
    out[1] = slope;
}

/* node_slope_weights: the parabola's derivative at node k as weights of three nodes */
static int node_slope_weights(const double *v, int count, int k, double w[3])
{
    int i;
    double h0, h1;
    if (count == 2) {
        double s = 1.0 / (v[1] - v[0]);
        w[0] = -s;
        w[1] = s;
        w[2] = 0.0;
        return 0;
    }
    i = k - 1 < 0 ? 0 : k - 1;
    if (i > count - 3) i = count - 3;
    h0 = v[i + 1] - v[i];
    h1 = v[i + 2] - v[i + 1];
    if (k == i) {
        w[0] = -(2.0 * h0 + h1) / (h0 * (h0 + h1));
        w[1] = (h0 + h1) / (h0 * h1);
        w[2] = -h0 / (h1 * (h0 + h1));
    } else if (k == i + 2) {
        w[0] = h1 / (h0 * (h0 + h1));
        w[1] = -(h0 + h1) / (h0 * h1);
        w[2] = (2.0 * h1 + h0) / (h1 * (h0 + h1));
    } else {
        w[0] = -h1 / (h0 * (h0 + h1));
        w[1] = (h1 - h0) / (h0 * h1);
        w[2] = h0 / (h1 * (h0 + h1));
    }
    return i;
}

/* bisect.bisect_right */
static int bisect_right(const double *a, int n, double x)
{
    int lo = 0, hi = n;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (x < a[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

typedef struct { /* SuterTable.values' rows, evaluated on demand: rows base ... base + 3 */
    const HcSuter *t;
    int i, base, columns, done[4];
    double tx, hx, rows[4][4];
} Rows;

/* row_values of the row of v[j] (WH and dWH/dx only with columns 1) */
static const double *row(Rows *r, int j)
{
    int slot = j - r->base;
    if (!r->done[slot]) {
        const HcSuter *t = r->t;
        int k = t->n_open - 1 - j, i = r->i, n = t->n_x;
        const double *wh = t->wh + k * n, *dwh = t->dwh + k * n;
        double a[2];
        hermite(r->tx, r->hx, wh[i], wh[i + 1], dwh[i], dwh[i + 1], a);
        r->rows[slot][0] = a[0];
        r->rows[slot][2] = a[1];
        if (r->columns == 2) {
            const double *wb = t->wb + k * n, *dwb = t->dwb + k * n;
            hermite(r->tx, r->hx, wb[i], wb[i + 1], dwb[i], dwb[i + 1], a);
            r->rows[slot][1] = a[0];
            r->rows[slot][3] = a[1];
        }
        r->done[slot] = 1;
    }
    return r->rows[slot];
}

static double slope(Rows *r, int j, int c)
{
    const double *w = r->t->weights + 3 * j;
    int first = r->t->first[j];
    double d = w[0] * row(r, first)[c] + w[1] * row(r, first + 1)[c];
    return r->t->n_open == 2 ? d : d + w[2] * row(r, first + 2)[c];
}

void hc_suter_values(const HcSuter *t, double x, double opening, int head_only, double out[4])
{
    Rows r;
    int last = t->n_open - 1, c, j;
    double v, hv, tv, h[2];
    r.t = t;
    r.columns = head_only ? 1 : 2;
    r.done[0] = r.done[1] = r.done[2] = r.done[3] = 0;
    r.i = bisect_right(t->x, t->n_x, x) - 1;
    if (r.i < 0) r.i = 0;
    if (r.i > t->n_x - 2) r.i = t->n_x - 2;
    r.hx = t->x[r.i + 1] - t->x[r.i];
    r.tx = (x - t->x[r.i]) / r.hx;
    v = 1.0 / opening;
    out[1] = out[3] = NAN;
    if (v <= t->v[0]) {
        double dv = v - t->v[0];
        r.base = -1;
        for (c = 0; c < 4; ++c)
            if (!head_only || c % 2 == 0) out[c] = row(&r, 0)[c] + slope(&r, 0, c) * dv;
        return;
    }
    j = bisect_right(t->v, t->n_open, v) - 1;
    if (j < 0) j = 0;
    if (j > last - 1) j = last - 1;
    r.base = j - 1;
    hv = t->v[j + 1] - t->v[j];
    tv = (v - t->v[j]) / hv;
    if (1.0 < tv) tv = 1.0; /* min(tv, 1.0) */
    for (c = 0; c < 4; ++c) {
        if (head_only && c % 2) continue;
        hermite(tv, hv, row(&r, j)[c], row(&r, j + 1)[c], slope(&r, j, c), slope(&r, j + 1, c),
                h);
        out[c] = h[0];
    }
}

/* ---- suter_file.py: the file ---------------------------------------------------------- */

static const char *COLUMNS[4] = {"opening", "x", "WH", "WB"};

typedef struct { /* what parse_table collects */
    const char *file;
    int n_rows, capacity, n_open, first_len;
    double *y, *x, *wh, *wb; /* per data row */
    int *line;               /* its line number */
    int block_start[HC_SUTER_MAX_OPENINGS + 1];
} Parse;

/* CharacteristicTableError: "row R (line L)" for a data row, "line L" for the header */
static int table_error(HcError *err, const char *file, int row, int line, const char *column,
                       const char *fmt, ...)
{
    char text[HC_MESSAGE_SIZE];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    if (row)
        return hc_invalid(err, "%s: row %d (line %d), column %s: %s", file, row, line, column,
                          text);
    if (line) return hc_invalid(err, "%s: line %d, column %s: %s", file, line, column, text);
    return hc_invalid(err, "%s: column %s: %s", file, column, text);
}

/* _close_block: the rows of the last opening reach 2 pi and are periodic */
static int close_block(const Parse *p, HcError *err)
{
    int a = p->block_start[p->n_open - 1], b = p->n_rows - 1, c;
    char s1[32], s2[32];
    if (fabs(p->x[b] - 2.0 * HC_PI) > GRID_TOLERANCE)
        return table_error(err, p->file, b + 1, p->line[b], "x",
                           "a gap in x: the rows of opening %s end at x = %s, expected them "
                           "to reach 2 pi = %s",
                           hc_repr(p->y[b], s1, 32), hc_repr(p->x[b], s2, 32),
                           "6.283185307179586");
    for (c = 0; c < 2; ++c) {
        const double *vals = c == 0 ? p->wh : p->wb;
        if (fabs(vals[b] - vals[a]) > GRID_TOLERANCE * (1.0 + fabs(vals[a])))
            return table_error(err, p->file, b + 1, p->line[b], COLUMNS[2 + c],
                               "expected %s at x = 2 pi equal to %s at x = 0 (%s; x = 0 and 2 "
                               "pi are the same point q = 0, n < 0), got %s",
                               COLUMNS[2 + c], COLUMNS[2 + c], hc_repr(vals[a], s1, 32),
                               hc_repr(vals[b], s2, 32));
    }
    return HC_OK;
}

static int grow(Parse *p)
{
    int n = p->capacity ? 2 * p->capacity : 1024;
    double *y = realloc(p->y, n * sizeof(double)), *x, *wh, *wb;
    int *line;
    if (y) p->y = y;
    x = realloc(p->x, n * sizeof(double));
    if (x) p->x = x;
    wh = realloc(p->wh, n * sizeof(double));
    if (wh) p->wh = wh;
    wb = realloc(p->wb, n * sizeof(double));
    if (wb) p->wb = wb;
    line = realloc(p->line, n * sizeof(int));
    if (line) p->line = line;
    if (!(y && x && wh && wb && line)) return 0;
    p->capacity = n;
    return 1;
}

/* one data row's checks in parse_table's order; fields are stripped */
static int add_row(Parse *p, int number, char fields[4][FIELD_SIZE], HcError *err)
{
    double v[4];
    int c, k;
    char s1[32], s2[32];
    for (c = 0; c < 4; ++c) {
        if (hc_parse_double(fields[c], &v[c]))
            return table_error(err, p->file, p->n_rows + 1, number, COLUMNS[c],
                               "expected a number, got '%s'", fields[c]);
        if (!isfinite(v[c]))
            return table_error(err, p->file, p->n_rows + 1, number, COLUMNS[c],
                               "expected a finite number, got %s", hc_repr(v[c], s1, 32));
    }
    if (!(v[0] > 0.0))
        return table_error(err, p->file, p->n_rows + 1, number, "opening",
                           "expected an opening > 0, got %s", hc_repr(v[0], s1, 32));
    if (p->n_open && v[0] < p->y[p->n_rows - 1])
        return table_error(err, p->file, p->n_rows + 1, number, "opening",
                           "non-monotone opening column: expected the openings in increasing "
                           "order, one block of rows each, got %s after %s",
                           hc_repr(v[0], s1, 32), hc_repr(p->y[p->n_rows - 1], s2, 32));
    if (!p->n_open || v[0] > p->y[p->n_rows - 1]) {
        if (p->n_open && close_block(p, err)) return HC_INVALID;
        if (fabs(v[1]) > GRID_TOLERANCE)
            return table_error(err, p->file, p->n_rows + 1, number, "x",
                               "expected the rows of opening %s to start at x = 0, got %s",
                               hc_repr(v[0], s1, 32), hc_repr(v[1], s2, 32));
        if (p->n_open == HC_SUTER_MAX_OPENINGS)
            return table_error(err, p->file, p->n_rows + 1, number, "opening",
                               "expected at most %d openings (HC_SUTER_MAX_OPENINGS)",
                               HC_SUTER_MAX_OPENINGS);
        if (p->n_open == 1) p->first_len = p->n_rows;
        p->block_start[p->n_open++] = p->n_rows;
    } else {
        double prev = p->x[p->n_rows - 1];
        if (!(v[1] > prev))
            return table_error(err, p->file, p->n_rows + 1, number, "x",
                               "expected x increasing within an opening, got %s after %s",
                               hc_repr(v[1], s1, 32), hc_repr(prev, s2, 32));
        if (v[1] - prev > MAX_X_STEP + GRID_TOLERANCE)
            return table_error(err, p->file, p->n_rows + 1, number, "x",
                               "a gap in x: a step of %.6g rad from %s to %s, expected steps of "
                               "at most pi/12 (15 deg)",
                               v[1] - prev, hc_repr(prev, s1, 32), hc_repr(v[1], s2, 32));
    }
    if (p->n_open > 1) {
        k = p->n_rows - p->block_start[p->n_open - 1];
        if (k >= p->first_len || fabs(v[1] - p->x[k]) > GRID_TOLERANCE) {
            if (k < p->first_len)
                return table_error(err, p->file, p->n_rows + 1, number, "x",
                                   "expected x = %s, the grid of the first opening, got %s",
                                   hc_repr(p->x[k], s1, 32), hc_repr(v[1], s2, 32));
            return table_error(err, p->file, p->n_rows + 1, number, "x",
                               "expected no more than %d rows, the grid of the first opening, "
                               "got %s",
                               p->first_len, hc_repr(v[1], s2, 32));
        }
    }
    if (p->n_rows == p->capacity && !grow(p))
        return hc_invalid(err, "%s: out of memory", p->file);
    p->y[p->n_rows] = v[0];
    p->x[p->n_rows] = v[1];
    p->wh[p->n_rows] = v[2];
    p->wb[p->n_rows] = v[3];
    p->line[p->n_rows] = number;
    ++p->n_rows;
    return HC_OK;
}

/* split a stripped line at ',' into stripped fields; the number of fields returned */
static int split_line(const char *a, const char *b, char fields[4][FIELD_SIZE])
{
    int count = 0;
    for (;;) {
        const char *end = a, *s, *e;
        while (end < b && *end != ',') ++end;
        s = a;
        e = end;
        hc_strip(&s, &e);
        if (count < 4) {
            size_t n = (size_t)(e - s) < FIELD_SIZE - 1 ? (size_t)(e - s) : FIELD_SIZE - 1;
            memcpy(fields[count], s, n);
            fields[count][n] = '\0';
        }
        ++count;
        if (end == b) return count;
        a = end + 1;
    }
}

/* the table from the collected rows: one allocation, freed by hc_suter_free */
static HcSuter *build(const Parse *p, HcError *err)
{
    int K = p->n_open, N = p->first_len ? p->first_len : p->n_rows, k, i;
    size_t bytes = sizeof(HcSuter) + (size_t)(5 * K + N + 4 * K * N) * sizeof(double) +
                   (size_t)K * sizeof(int);
    HcSuter *t = (HcSuter *)malloc(bytes);
    double *d;
    if (t == NULL) {
        hc_invalid(err, "%s: out of memory", p->file);
        return NULL;
    }
    d = (double *)(t + 1);
    t->n_open = K;
    t->n_x = N;
    t->openings = d;
    t->v = d + K;
    t->x = d + 2 * K;
    t->wh = d + 2 * K + N;
    t->wb = t->wh + K * N;
    t->dwh = t->wb + K * N;
    t->dwb = t->dwh + K * N;
    t->weights = t->dwb + K * N;
    t->first = (const int *)(t->weights + 3 * K);
    snprintf(t->source, sizeof t->source, "%s", p->file);
    for (k = 0; k < K; ++k) {
        int a = p->block_start[k];
        d[k] = p->y[a];
        for (i = 0; i < N; ++i) {
            ((double *)t->wh)[k * N + i] = p->wh[a + i];
            ((double *)t->wb)[k * N + i] = p->wb[a + i];
        }
        periodic_pchip_slopes(p->x, t->wh + k * N, N, (double *)t->dwh + k * N);
        periodic_pchip_slopes(p->x, t->wb + k * N, N, (double *)t->dwb + k * N);
    }
    for (k = 0; k < K; ++k) ((double *)t->v)[k] = 1.0 / t->openings[K - 1 - k];
    for (k = 0; k < K; ++k)
        ((int *)t->first)[k] = node_slope_weights(t->v, K, k, (double *)t->weights + 3 * k);
    for (i = 0; i < N; ++i) ((double *)t->x)[i] = p->x[i];
    return t;
}

/* _check_rated_point */
static int check_rated_point(const Parse *p, const HcSuter *t, HcError *err)
{
    int K = t->n_open, nearest = 0, ix = 0, k, i, index, c;
    double out[4];
    char s1[32], s2[32];
    for (k = 1; k < K; ++k)
        if (fabs(t->openings[k] - 1.0) < fabs(t->openings[nearest] - 1.0)) nearest = k;
    for (i = 1; i < t->n_x; ++i)
        if (fabs(t->x[i] - HC_SUTER_RATED_X) < fabs(t->x[ix] - HC_SUTER_RATED_X)) ix = i;
    index = p->block_start[nearest] + ix;
    if (!(t->openings[0] <= 1.0 && 1.0 <= t->openings[K - 1]))
        return table_error(err, p->file, index + 1, p->line[index], "opening",
                           "the table does not contain the rated point: openings %s to %s, "
                           "expected them to include the rated opening 1",
                           hc_repr(t->openings[0], s1, 32), hc_repr(t->openings[K - 1], s2, 32));
    hc_suter_values(t, HC_SUTER_RATED_X, 1.0, 0, out);
    for (c = 0; c < 2; ++c)
        if (!(fabs(2.0 * out[c] - 1.0) <= RATED_TOLERANCE))
            return table_error(err, p->file, index + 1, p->line[index], COLUMNS[2 + c],
                               "the table does not contain the rated point: the %s = 2 %s = "
                               "%.6g at q = n = 1 and opening 1, expected 1 (per-unit of the "
                               "rated point) within %g",
                               c == 0 ? "head h" : "torque m", COLUMNS[2 + c], 2.0 * out[c],
                               RATED_TOLERANCE);
    return HC_OK;
}

int hc_suter_parse(const char *text, size_t size, const char *file, HcSuter **table,
                   HcError *err)
{
    Parse p;
    const char *line = text, *end = text + size;
    int number = 0, header = 0, code = HC_OK, last_row = 0;
    char fields[4][FIELD_SIZE];
    memset(&p, 0, sizeof p);
    p.file = file;
    *table = NULL;
    while (line < end && code == HC_OK) {
        const char *eol = memchr(line, '\n', (size_t)(end - line)), *a = line, *b;
        b = eol ? eol : end;
        line = eol ? eol + 1 : end;
        ++number;
        hc_strip(&a, &b);
        if (a == b || *a == '#') continue;
        {
            int n = split_line(a, b, fields), c;
            if (!header) {
                int same = n == 4;
                for (c = 0; same && c < 4; ++c) same = strcmp(fields[c], COLUMNS[c]) == 0;
                if (!same)
                    code = table_error(err, file, 0, number, "header",
                                       "expected the header opening,x,WH,WB, got '%.*s'",
                                       (int)(b - a), a);
                header = 1;
                continue;
            }
            if (n != 4)
                code = table_error(err, file, p.n_rows + 1, number, COLUMNS[n < 3 ? n : 3],
                                   "expected 4 fields opening,x,WH,WB, got %d", n);
            else {
                last_row = number;
                code = add_row(&p, number, fields, err);
            }
        }
    }
    if (code == HC_OK && !header)
        code = table_error(err, file, 0, 0, "header", "no header opening,x,WH,WB");
    if (code == HC_OK && p.n_open < MIN_OPENINGS)
        code = table_error(err, file, p.n_rows, last_row, "opening",
                           "too few points: %d opening(s), expected at least %d", p.n_open,
                           MIN_OPENINGS);
    if (code == HC_OK) code = close_block(&p, err);
    if (code == HC_OK && p.n_rows - p.block_start[p.n_open - 1] != p.first_len)
        code = table_error(err, file, p.n_rows, last_row, "x",
                           "expected %d rows, the grid of the first opening", p.first_len);
    if (code == HC_OK && p.first_len < MIN_POINTS)
        code = table_error(err, file, p.first_len, p.line[p.first_len - 1], "x",
                           "too few points: %d values of x, expected at least %d", p.first_len,
                           MIN_POINTS);
    if (code == HC_OK && (*table = build(&p, err)) == NULL) code = HC_INVALID;
    if (code == HC_OK && check_rated_point(&p, *table, err)) {
        code = HC_INVALID;
        hc_suter_free(*table);
        *table = NULL;
    }
    free(p.y);
    free(p.x);
    free(p.wh);
    free(p.wb);
    free(p.line);
    return code;
}

int hc_suter_read_file(const char *path, HcSuter **table, HcError *err)
{
    FILE *f = fopen(path, "rb");
    long size;
    char *text;
    int code;
    *table = NULL;
    if (f == NULL) return hc_invalid(err, "cannot read the characteristic table %s", path);
    if (fseek(f, 0, SEEK_END) || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET)) {
        fclose(f);
        return hc_invalid(err, "cannot read the characteristic table %s", path);
    }
    if (size > MAX_TABLE_BYTES) {
        fclose(f);
        return table_error(err, path, 0, 0, "file",
                           "expected at most %ld MiB, the file is larger",
                           MAX_TABLE_BYTES >> 20);
    }
    if ((text = (char *)malloc((size_t)size + 1)) == NULL) {
        fclose(f);
        return hc_invalid(err, "%s: out of memory", path);
    }
    if (fread(text, 1, (size_t)size, f) != (size_t)size) {
        fclose(f);
        free(text);
        return hc_invalid(err, "cannot read the characteristic table %s", path);
    }
    fclose(f);
    text[size] = '\0';
    code = hc_suter_parse(text, (size_t)size, path, table, err);
    free(text);
    return code;
}

void hc_suter_free(HcSuter *table) { free(table); }
