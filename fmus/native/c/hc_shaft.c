/*
 * Block C: the external shaft forces and the Lagrange equations of the rotor with the speed
 * equation (fmus/physics/shaft_forces.py, shafting.py, blocks.ShaftingBlock; paper Eq. 9-27;
 * docs/model.md, Shaft forces; Equations of motion). Forces in N on the generator-rotor node
 * (x1, y1) [m].
 */
#include <math.h>
#include <string.h>

#include "hc_kernel.h"

#define HC_PI 3.14159265358979323846
static const double DEG_TO_RAD = HC_PI / 180.0; /* math.radians multiplies by pi/180 */

static int overflowed(double v, HcError *err)
{
    /* Python's float ** raises OverflowError where C's pow returns inf */
    if (isinf(v)) return hc_fail(err, "(34, 'Numerical result out of range')");
    return HC_OK;
}

/* damping_force (Eq. 9) */
void hc_damping_force(double vx, double vy, double c, double out[2])
{
    out[0] = -c * vx;
    out[1] = -c * vy;
}

/* rub_force (Eq. 10-11): zero inside the clearance, elastic contact with Coulomb friction */
static void rub_at(double r1, double x, double y, double k_r, double f, double delta,
                   double out[2])
{
    double s;
    if (r1 <= delta) {
        out[0] = 0.0;
        out[1] = 0.0;
        return;
    }
    s = (r1 - delta) / r1 * k_r;
    out[0] = -s * (x - f * y);
    out[1] = -s * (y + f * x);
}

void hc_rub_force(double x, double y, double k_r, double f, double delta, double out[2])
{
    rub_at(hypot(x, y), x, y, k_r, f, delta, out);
}

/* ump_stiffness (Eq. 12-13 summed in closed form, regular at r1 = 0) */
int hc_ump_stiffness(double r1, double R, double L, double k_j, double I_j, double mu0,
                     double delta0, double *kappa, HcError *err)
{
    double eps = r1 / delta0, s2, s, p, p2;
    if (eps >= 1.0)
        return hc_fail(err, "rotor eccentricity r1 = %.6g m reaches the air gap delta0 = %.6g m",
                       r1, delta0);
    s2 = 1.0 - eps * eps;
    s = sqrt(s2);
    p = eps / (1.0 + s);
    p2 = p * p;
    *kappa = R * L * HC_PI * k_j * k_j * I_j * I_j * mu0 * (1.0 + p2 + p2 * p2) /
             (hc_pow(delta0, 3.0) * s2 * (1.0 + s));
    return HC_OK;
}

int hc_ump_force(double x, double y, double R, double L, double k_j, double I_j, double mu0,
                 double delta0, double out[2], HcError *err)
{
    double kappa;
    if (hc_ump_stiffness(hypot(x, y), R, L, k_j, I_j, mu0, delta0, &kappa, err)) return HC_RANGE;
    out[0] = kappa * x;
    out[1] = kappa * y;
    return HC_OK;
}

/* oil_film_sommerfeld (Eq. 15) [N] */
double hc_oil_film_sommerfeld(double omega, double mu, double R_b, double L_b, double h_oil)
{
    return mu * omega * R_b * L_b * hc_pow(R_b / h_oil, 2.0) * hc_pow(L_b / (2.0 * R_b), 2.0);
}

/* oil_film_force (Capone short bearing, Eq. 14-15, evaluated literally; alpha by atan2, G15) */
int hc_oil_film_force(double x, double y, double vx, double vy, double sigma, double out[2],
                      HcError *err)
{
    double a = x - 2.0 * vy, b = y + 2.0 * vx, delta = 1.0 - x * x - y * y;
    double rho, alpha, ca, sa, sq, w, g, v, e, s, scale;
    if (delta <= 0.0)
        return hc_fail(err, "oil film singular: x1^2 + y1^2 = %.6g reaches 1 (Eq. 14-15)",
                       1.0 - delta);
    rho = hypot(a, b);
    if (rho == 0.0) {
        out[0] = 0.0;
        out[1] = 0.0;
        return HC_OK;
    }
    alpha = atan2(-b, -a);
    ca = cos(alpha);
    sa = sin(alpha);
    sq = sqrt(delta);
    w = y * ca - x * sa;
    g = 2.0 / sq * (HC_PI / 2.0 + atan(w / sq));
    v = (2.0 + w * g) / delta;
    e = x * ca + y * sa;
    s = e / (1.0 - e * e);
    scale = -sigma * rho / delta;
    out[0] = scale * (3.0 * x * v - g * sa - 2.0 * s * ca);
    out[1] = scale * (3.0 * y * v + g * ca - 2.0 * s * sa);
    return HC_OK;
}

/* hydraulic_imbalance_force (Eq. 16 lumped): -K_h Q^2 (cos theta, sin theta) */
void hc_hydraulic_imbalance_force(double theta, double flow_pu, double K_h, double out[2])
{
    double s = -K_h * flow_pu * flow_pu;
    out[0] = s * cos(theta);
    out[1] = s * sin(theta);
}

/* blade_force (Eq. 17-18 lumped into B0): static in the stationary frame, ~ Q^2 */
void hc_blade_force(double flow_pu, double B0, double C_y, double C_x, double alpha_b_deg,
                    double out[2])
{
    double lam = atan2(C_x, C_y), alpha = alpha_b_deg * DEG_TO_RAD;
    double s = B0 * flow_pu * flow_pu / cos(lam);
    out[0] = s * C_y * fabs(cos(alpha));
    out[1] = s * C_x * fabs(sin(alpha));
}

/* pressure_pulsation_force (Eq. 19): k_w H cos(theta + xi) (x1, y1) */
void hc_pressure_pulsation_force(double x, double y, double theta, double head_pu, double k_w,
                                 double xi_deg, double out[2])
{
    double s = k_w * head_pu * cos(theta + xi_deg * DEG_TO_RAD);
    out[0] = s * x;
    out[1] = s * y;
}

/* seal_coefficients (Muszynska, Eq. 20): K, D_s, tau_f at e = r1/c_s */
int hc_seal_coefficients(double r1, double head_pu, double K0, double D0, double tau0,
                         double n_seal, double b_seal, double c_s, double out[3], HcError *err)
{
    double e = r1 / c_s, w, hp, tau;
    char buf[32];
    if (e >= 1.0)
        return hc_fail(err,
                       "seal eccentricity e = r1/c_s = %.6g reaches 1 (r1 = %.6g m, c_s = %s m)",
                       e, r1, hc_repr(c_s, buf, sizeof buf));
    w = hc_pow(1.0 - e * e, -n_seal);
    if (overflowed(w, err)) return HC_RANGE;
    hp = 0.0 > head_pu ? 0.0 : head_pu; /* max(head_pu, 0.0): NaN kept */
    tau = hc_pow(1.0 - e, b_seal);
    if (overflowed(tau, err)) return HC_RANGE;
    out[0] = K0 * hp * w;
    out[1] = D0 * sqrt(hp) * w;
    out[2] = tau0 * tau;
    return HC_OK;
}

/* seal_force (Eq. 20 without its inertia term, which is in the lateral mass) */
static int seal_at(double r1, double x, double y, double vx, double vy, double omega,
                   double head_pu, double K0, double D0, double m_f, double tau0, double n_seal,
                   double b_seal, double c_s, double out[2], HcError *err)
{
    double k[3], tw, k_eff;
    if (hc_seal_coefficients(r1, head_pu, K0, D0, tau0, n_seal, b_seal, c_s, k, err))
        return HC_RANGE;
    tw = k[2] * omega;
    k_eff = k[0] - m_f * tw * tw;
    out[0] = -k_eff * x - tw * k[1] * y - k[1] * vx - 2.0 * tw * m_f * vy;
    out[1] = -k_eff * y + tw * k[1] * x - k[1] * vy + 2.0 * tw * m_f * vx;
    return HC_OK;
}

int hc_seal_force(double x, double y, double vx, double vy, double omega, double head_pu,
                  double K0, double D0, double m_f, double tau0, double n_seal, double b_seal,
                  double c_s, double out[2], HcError *err)
{
    return seal_at(hypot(x, y), x, y, vx, vy, omega, head_pu, K0, D0, m_f, tau0, n_seal, b_seal,
                   c_s, out, err);
}

/* ---- ShaftingModel -------------------------------------------------------------------- */

const char *hc_shaft_parameter_names(void) { return HC_SHAFT_PARAMETER_NAMES; }

size_t hc_shaft_size(void) { return sizeof(HcShaft); }

/* ShaftingModel.__init__ with the parameter-derived constants */
void hc_shaft_init(HcShaft *m, const double v[HC_SHAFT_N_PARAMETERS], int per_unit)
{
    double *fields[HC_SHAFT_N_PARAMETERS] = {
        &m->T_ab,    &m->e_n,    &m->M_gB, &m->omega_r, &m->k1,  &m->k2,  &m->m1,
        &m->m2,      &m->e1,     &m->e2,   &m->c,       &m->k_r, &m->f,   &m->delta,
        &m->k_j,     &m->I_j,    &m->mu0,  &m->delta0,  &m->R,   &m->L,   &m->mu,
        &m->h_oil,   &m->R_b,    &m->L_b,  &m->K_h,     &m->B0,  &m->C_y, &m->C_x,
        &m->alpha_b, &m->k_w,    &m->xi,   &m->K0,      &m->D0,  &m->m_f, &m->tau0,
        &m->n_seal,  &m->b_seal, &m->c_s,  &m->d,       &m->l,   &m->a};
    int i;
    memset(m, 0, sizeof *m);
    for (i = 0; i < HC_SHAFT_N_PARAMETERS; ++i) *fields[i] = v[i];
    m->per_unit = per_unit;
    m->r = m->d - m->l * sin(m->a * DEG_TO_RAD);
    m->Ms = m->m1 + m->m2 + m->m_f;
    m->Ue = m->m1 * m->e1 + m->m2 * (m->e2 + m->r);
    m->J = m->T_ab * m->M_gB / m->omega_r;
    m->J_reduced = m->J - m->Ue * m->Ue / m->Ms;
    m->k12 = m->k1 + m->k2;
    m->k2r = m->k2 * m->r;
    m->sigma_per_omega = hc_oil_film_sommerfeld(1.0, m->mu, m->R_b, m->L_b, m->h_oil);
    hc_blade_force(1.0, m->B0, m->C_y, m->C_x, m->alpha_b, m->blade_unit);
    m->speed_offset = per_unit ? 0.0 : 1.0;
}

/* external_force: the sum of Eq. 22's forces, in the reference's order. cos, sin of theta and
   r1 = hypot(x1, y1) are computed once and handed to the forces that compute them again in
   Python: the same values, so the same result, at a third of the cost. */
static int external_force(const HcShaft *m, double theta, double ct, double st, double omega,
                          double x, double y, double vx, double vy, double flow_pu,
                          double head_pu, double out[2], HcError *err)
{
    double f[2], g[2], q2, r1 = hypot(x, y), kappa, s;
    hc_damping_force(vx, vy, m->c, f);
    rub_at(r1, x, y, m->k_r, m->f, m->delta, g);
    f[0] += g[0];
    f[1] += g[1];
    if (hc_ump_stiffness(r1, m->R, m->L, m->k_j, m->I_j, m->mu0, m->delta0, &kappa, err))
        return HC_RANGE;
    f[0] += kappa * x;
    f[1] += kappa * y;
    if (hc_oil_film_force(x, y, vx, vy, m->sigma_per_omega * omega, g, err)) return HC_RANGE;
    f[0] += g[0];
    f[1] += g[1];
    s = -m->K_h * flow_pu * flow_pu; /* hydraulic imbalance */
    f[0] += s * ct;
    f[1] += s * st;
    q2 = flow_pu * flow_pu;
    f[0] += m->blade_unit[0] * q2;
    f[1] += m->blade_unit[1] * q2;
    hc_pressure_pulsation_force(x, y, theta, head_pu, m->k_w, m->xi, g);
    f[0] += g[0];
    f[1] += g[1];
    if (seal_at(r1, x, y, vx, vy, omega, head_pu, m->K0, m->D0, m->m_f, m->tau0, m->n_seal,
                m->b_seal, m->c_s, g, err))
        return HC_RANGE;
    out[0] = f[0] + g[0];
    out[1] = f[1] + g[1];
    return HC_OK;
}

int hc_shaft_external_force(const HcShaft *m, double theta, double omega, double x, double y,
                            double vx, double vy, double flow_pu, double head_pu, double out[2],
                            HcError *err)
{
    return external_force(m, theta, cos(theta), sin(theta), omega, x, y, vx, vy, flow_pu,
                          head_pu, out, err);
}

/* lateral_forces: R_x, R_y = external forces + U_e w^2 (cos, sin) - (k1 + k2)(x1, y1)
   - k2 r (cos, sin) */
static int lateral_forces(const HcShaft *m, double theta, double ct, double st, double omega,
                          double x, double y, double vx, double vy, double flow_pu,
                          double head_pu, double out[2], HcError *err)
{
    double f[2], ue_w2;
    if (external_force(m, theta, ct, st, omega, x, y, vx, vy, flow_pu, head_pu, f, err))
        return HC_RANGE;
    ue_w2 = m->Ue * omega * omega;
    out[0] = f[0] + ue_w2 * ct - m->k12 * x - m->k2r * ct;
    out[1] = f[1] + ue_w2 * st - m->k12 * y - m->k2r * st;
    return HC_OK;
}

int hc_shaft_lateral_forces(const HcShaft *m, double theta, double omega, double x, double y,
                            double vx, double vy, double flow_pu, double head_pu, double out[2],
                            HcError *err)
{
    return lateral_forces(m, theta, cos(theta), sin(theta), omega, x, y, vx, vy, flow_pu,
                          head_pu, out, err);
}

/* reference_accelerations: the 3x3 Lagrange system solved in closed form (docs/model.md,
   Equations of motion) */
int hc_shaft_accelerations(const HcShaft *m, const double state[6], double torque,
                           double load_torque, double flow_pu, double head_pu, double out[3],
                           HcError *err)
{
    double speed = state[0], theta = state[1], x = state[2], y = state[3];
    double w = m->omega_r * (speed + m->speed_offset), r[2], ct = cos(theta), st = sin(theta);
    double cc, tau, thdd;
    if (lateral_forces(m, theta, ct, st, w, x, y, state[4], state[5], flow_pu, head_pu, r, err))
        return HC_RANGE;
    cc = m->k2r * (-x * st + y * ct);
    tau = m->M_gB * (torque - load_torque - m->e_n * (speed + m->speed_offset - 1.0));
    thdd = (tau - cc + m->Ue * (r[0] * st - r[1] * ct) / m->Ms) / m->J_reduced;
    out[0] = thdd;
    out[1] = (r[0] + m->Ue * thdd * st) / m->Ms;
    out[2] = (r[1] - m->Ue * thdd * ct) / m->Ms;
    return HC_OK;
}

/* derivatives: d/dt of (speed, theta, x1, y1, dx1/dt, dy1/dt) */
int hc_shaft_derivatives(const HcShaft *m, const double state[6], double torque,
                         double load_torque, double flow_pu, double head_pu, double out[6],
                         HcError *err)
{
    double acc[3];
    if (hc_shaft_accelerations(m, state, torque, load_torque, flow_pu, head_pu, acc, err))
        return HC_RANGE;
    out[0] = acc[0] / m->omega_r;
    out[1] = m->omega_r * (state[0] + m->speed_offset);
    out[2] = state[4];
    out[3] = state[5];
    out[4] = acc[1];
    out[5] = acc[2];
    return HC_OK;
}

/* reaction_torque: tau_r = U_e (-sin theta x1'' + cos theta y1'') + C [N m] */
double hc_shaft_reaction_torque(const HcShaft *m, const double state[6], double xdd, double ydd)
{
    double ct = cos(state[1]), st = sin(state[1]), x = state[2], y = state[3];
    return m->Ue * (-st * xdd + ct * ydd) + m->k2r * (-x * st + y * ct);
}

/* check_state: finite, and inside the air gap, the seal clearance and the oil-film limit */
int hc_shaft_check_state(const HcShaft *m, const double state[6], HcError *err)
{
    static const char *names[6] = {"speed", "theta", "x1", "y1", "dx1/dt", "dy1/dt"};
    char bad[128] = "";
    double r1, kappa, k[3], f[2];
    int i;
    for (i = 0; i < 6; ++i) {
        if (!isfinite(state[i])) {
            if (bad[0]) strcat(bad, ", ");
            strcat(bad, names[i]);
        }
    }
    if (bad[0]) return hc_fail(err, "%s not finite", bad);
    r1 = hypot(state[2], state[3]);
    if (hc_ump_stiffness(r1, m->R, m->L, m->k_j, m->I_j, m->mu0, m->delta0, &kappa, err))
        return HC_RANGE;
    if (hc_seal_coefficients(r1, 1.0, m->K0, m->D0, m->tau0, m->n_seal, m->b_seal, m->c_s, k,
                             err))
        return HC_RANGE;
    return hc_oil_film_force(state[2], state[3], state[4], state[5], 0.0, f, err);
}

/* ---- ShaftingBlock.step --------------------------------------------------------------- */

typedef struct {
    const HcShaft *m;
    double torque, load_torque, flow_pu, head_pu;
} ShaftRhs;

static int shaft_rhs(const void *ctx, double t, const double *y, double *dydt, HcError *err)
{
    const ShaftRhs *c = (const ShaftRhs *)ctx;
    (void)t;
    return hc_shaft_derivatives(c->m, y, c->torque, c->load_torque, c->flow_pu, c->head_pu, dydt,
                                err);
}

int hc_shaft_step(const HcShaft *m, double state[6], double torque, double load_torque,
                  double flow, double head, double dt, double substep, HcError *err)
{
    ShaftRhs ctx;
    double s[6];
    int code;
    ctx.m = m;
    ctx.torque = torque;
    ctx.load_torque = load_torque;
    ctx.flow_pu = flow + m->speed_offset; /* per_unit(): 1 + deviation */
    ctx.head_pu = head + m->speed_offset;
    memcpy(s, state, sizeof s);
    code = hc_rk4_integrate(shaft_rhs, &ctx, 0.0, s, 6, dt, substep, err);
    if (code) return code;
    s[1] = fmod(s[1], 2.0 * HC_PI); /* keep theta small so that cos/sin stay exact */
    memcpy(state, s, sizeof s);
    return HC_OK;
}
