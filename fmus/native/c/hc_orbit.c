/*
 * The shaft's start state: the rated periodic orbit found by shooting
 * (fmus/physics/initial_state.py, blocks.ShaftingBlock; docs/model.md, Initial state).
 *
 * Newton iteration on the lateral state at theta = 0 with a finite-difference Jacobian of the
 * one-revolution map (rotation held at rated speed, RK4 with a fixed step), started from the
 * linear synchronous response.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "hc_kernel.h"

#define HC_PI 3.14159265358979323846

typedef struct {
    const HcShaft *m;
    double w;
} RevolutionRhs;

/* f of _one_revolution_reference: theta = w t, x1'' = R_x/M_s, y1'' = R_y/M_s */
static int revolution_rhs(const void *ctx, double t, const double *s, double *dsdt, HcError *err)
{
    const RevolutionRhs *c = (const RevolutionRhs *)ctx;
    double r[2];
    if (hc_shaft_lateral_forces(c->m, c->w * t, c->w, s[0], s[1], s[2], s[3], 1.0, 1.0, r, err))
        return HC_RANGE;
    dsdt[0] = s[2];
    dsdt[1] = s[3];
    dsdt[2] = r[0] / c->m->Ms;
    dsdt[3] = r[1] / c->m->Ms;
    return HC_OK;
}

int hc_shaft_one_revolution(const HcShaft *m, const double s0[4], long n, double out[4],
                            HcError *err)
{
    RevolutionRhs ctx;
    double h = 2.0 * HC_PI / m->omega_r / (double)n, s[4];
    long i;
    ctx.m = m;
    ctx.w = m->omega_r;
    memcpy(s, s0, sizeof s);
    for (i = 0; i < n; ++i)
        if (hc_rk4_step(revolution_rhs, &ctx, (double)i * h, s, 4, h, err)) return HC_RANGE;
    memcpy(out, s, sizeof s);
    return HC_OK;
}

/* complex a / b as CPython's _Py_c_quot computes it (scaled by the larger part of b) */
static void complex_divide(double ar, double ai, double br, double bi, double *zr, double *zi)
{
    double abs_br = br < 0 ? -br : br, abs_bi = bi < 0 ? -bi : bi;
    if (abs_br >= abs_bi) {
        if (abs_br == 0.0) {
            *zr = *zi = 0.0;
        } else {
            double ratio = bi / br, denom = br + bi * ratio;
            *zr = (ar + ai * ratio) / denom;
            *zi = (ai - ar * ratio) / denom;
        }
    } else if (abs_bi >= abs_br) {
        double ratio = br / bi, denom = br * ratio + bi;
        *zr = (ar * ratio + ai) / denom;
        *zi = (ai * ratio - ar) / denom;
    } else { /* NaN parts */
        *zr = *zi = NAN;
    }
}

/* linear_synchronous_estimate: z = force / (stiffness - M_s w^2 + i damping w), v = i w z */
void hc_shaft_linear_estimate(const HcShaft *m, double out[4])
{
    double w = m->omega_r, force, stiffness, damping, kappa0 = 0.0, zr, zi, ar, ai;
    force = m->Ue * w * w - m->k2r - m->K_h;
    hc_ump_stiffness(0.0, m->R, m->L, m->k_j, m->I_j, m->mu0, m->delta0, &kappa0, NULL);
    stiffness = m->k12 - kappa0 + m->K0;
    damping = m->c + m->D0 + 2.0 * HC_PI * m->sigma_per_omega * w;
    complex_divide(force, 0.0, stiffness - m->Ms * w * w, damping * w, &zr, &zi);
    /* (1j * w) * z with complex products as Python forms them: 1j * w = (0*w - 1*0, 0*0 + 1*w)
     */
    ar = 0.0 * w - 1.0 * 0.0;
    ai = 0.0 * 0.0 + 1.0 * w;
    out[0] = zr;
    out[1] = zi;
    out[2] = ar * zr - ai * zi;
    out[3] = ar * zi + ai * zr;
}

int hc_solve4(const double a[16], const double b[4], double x[4])
{
    double u[4][4], c[4];
    int i, j, k;
    for (i = 0; i < 4; ++i) {
        for (j = 0; j < 4; ++j) u[i][j] = a[4 * i + j];
        c[i] = b[i];
    }
    for (k = 0; k < 4; ++k) {
        int p = k;
        for (i = k + 1; i < 4; ++i) /* the first row of largest magnitude, as LAPACK's idamax */
            if (fabs(u[i][k]) > fabs(u[p][k])) p = i;
        if (p != k) {
            double t;
            for (j = 0; j < 4; ++j) {
                t = u[k][j];
                u[k][j] = u[p][j];
                u[p][j] = t;
            }
            t = c[k];
            c[k] = c[p];
            c[p] = t;
        }
        if (u[k][k] == 0.0) {
            for (i = 0; i < 4; ++i) x[i] = NAN;
            return 1;
        }
        for (i = k + 1; i < 4; ++i) {
            double l = u[i][k] / u[k][k];
            for (j = k + 1; j < 4; ++j) u[i][j] -= l * u[k][j];
            c[i] -= l * c[k];
        }
    }
    for (i = 3; i >= 0; --i) {
        double s = c[i];
        for (j = i + 1; j < 4; ++j) s -= u[i][j] * x[j];
        x[i] = s / u[i][i];
    }
    return 0;
}

/* periodic_orbit: (x1, y1, dx1/dt, dy1/dt) at theta = 0 on the rated orbit */
int hc_shaft_periodic_orbit(const HcShaft *m, double max_substep, double tol, int max_iterations,
                            double out[4], HcError *err)
{
    double w = m->omega_r, s[4], scale[4], fs[4], jac[16], step[4];
    double n_real = ceil(2.0 * HC_PI / w / max_substep);
    long n;
    int it, i, j;
    if (!(n_real < 1e8)) /* Python would compute for ever */
        return hc_invalid(err, "orbit substep %.6g s is too small for omega_r = %.6g rad/s",
                          max_substep, w);
    n = n_real > 8.0 ? (long)n_real : 8;
    hc_shaft_linear_estimate(m, s);
    scale[0] = scale[1] = 1e-4;
    scale[2] = scale[3] = 1e-4 * w;
    for (it = 0; it < max_iterations; ++it) {
        double worst = 0.0, r[4];
        int nan = 0;
        if (hc_shaft_one_revolution(m, s, n, r, err)) return HC_RANGE;
        for (i = 0; i < 4; ++i) {
            double q;
            fs[i] = r[i] - s[i];
            q = fabs(fs[i] / scale[i]);
            if (isnan(q)) nan = 1; /* np.max propagates NaN: no convergence */
            if (q > worst) worst = q;
        }
        if (!nan && worst < tol) break;
        for (j = 0; j < 4; ++j) {
            double ds[4] = {0.0, 0.0, 0.0, 0.0}, sd[4];
            ds[j] = 1e-6 * scale[j];
            for (i = 0; i < 4; ++i) sd[i] = s[i] + ds[i];
            if (hc_shaft_one_revolution(m, sd, n, r, err)) return HC_RANGE;
            for (i = 0; i < 4; ++i) jac[4 * i + j] = (r[i] - sd[i] - fs[i]) / ds[j];
        }
        if (hc_solve4(jac, fs, step)) return hc_invalid(err, "Singular matrix");
        for (i = 0; i < 4; ++i) s[i] = s[i] - step[i];
    }
    memcpy(out, s, sizeof s);
    return HC_OK;
}

/* ---- ShaftingBlock: start state and the reason it cannot be found --------------------- */

int hc_shaft_start_state(const HcShaft *m, int on_orbit, double state[6], HcError *err)
{
    double orbit[4] = {0.0, 0.0, 0.0, 0.0};
    if (on_orbit && hc_shaft_periodic_orbit(m, HC_ORBIT_SUBSTEP, 1e-13, 12, orbit, err))
        return err != NULL && err->code ? err->code : HC_RANGE;
    state[0] = m->per_unit ? 1.0 : 0.0;
    state[1] = 0.0;
    memcpy(state + 2, orbit, sizeof orbit);
    return HC_OK;
}

void hc_shaft_start_failure(const double values[HC_SHAFT_N_PARAMETERS], int per_unit,
                            const char *cause, char *message, size_t size)
{
    enum { C_S = 37 }; /* position of c_s in HC_SHAFT_PARAMETER_NAMES */
    double free_values[HC_SHAFT_N_PARAMETERS], c_s = values[C_S], state[6], big;
    HcShaft free_shaft;
    HcError err;
    int found;
    memcpy(free_values, values, sizeof free_values);
    big = 1e3 * c_s;
    free_values[C_S] = big > 1.0 ? big : 1.0; /* max(1.0, 1e3 c_s): the seal out of the way */
    hc_shaft_init(&free_shaft, free_values, per_unit);
    found = hc_shaft_start_state(&free_shaft, 1, state, &err) == HC_OK;
    if (found) {
        double radius = hypot(state[2], state[3]);
        if (radius >= 0.5 * c_s) {
            snprintf(message, size,
                     "cannot start on the rated orbit: the seal clearance parameter c_s = %g m "
                     "is too small for the rated orbit of radius r1 = %.4g m; raise c_s or set "
                     "start_on_rated_orbit = false (%s)",
                     c_s, radius, cause);
            return;
        }
    }
    snprintf(message, size,
             "cannot start on the rated orbit: %s; check the parameters delta0 (air gap), c_s "
             "(seal clearance) and the forcing, or set start_on_rated_orbit = false",
             cause);
}
