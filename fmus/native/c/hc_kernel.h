/*
 * hydrocosim physics kernel: the equations of fmus/physics/ in C, shared by every native FMU.
 *
 * This is the second (and last) implementation of the model equations; the first, readable one
 * is the Python of fmus/physics/ (turbine.py, penstock.py, governor.py, shaft_forces.py,
 * shafting.py, initial_state.py, integrators.py, blocks.py, moc.py, surge_tank.py, elastic.py,
 * waterway.py, load_schedule.py). Each function names its Python counterpart, and every
 * floating-point expression is written in the order Python evaluates it (left to right, the same
 * intermediate products), so that without fused multiply-adds and without -ffast-math the
 * results agree with Python to the last bit or two (math.hypot is CPython's own and may differ
 * from the C library's in the last bit). tests/test_native_kernel.py holds the two together.
 *
 * Nothing here knows FMI. Functions return HC_OK (0), or HC_RANGE / HC_INVALID and fill an
 * HcError with the message the Python function would raise; nothing aborts or exits.
 */
#ifndef HC_KERNEL_H
#define HC_KERNEL_H

/* The floating-point contract, in the source: no contraction of a * b + c into a fused
   multiply-add (which rounds once where Python rounds twice), whatever flags an importer
   compiles sources/ with (-O2 -mfma -march=native, GNU C's default -ffp-contract=fast).
   Every file with floating-point code includes this header before its first function. clang
   honours C99's pragma; GCC ignores it (with a warning) and takes its own optimize pragma,
   which applies to every function defined after it: -ffp-contract=off, and no SLP
   vectorisation, whose add-subtract pairs GCC 12 fuses into vfmaddsub with -mfma even under
   -ffp-contract=off (in the oil-film and seal forces); MSVC has fp_contract. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off", "no-tree-slp-vectorize")
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#else
#pragma STDC FP_CONTRACT OFF
#endif

#include <stddef.h>

#if defined(HC_KERNEL_EXPORT) && !defined(_WIN32)
#define HC_API __attribute__((visibility("default")))
#else
#define HC_API
#endif

#include "hc_limits.h" /* generated from [limits] of fmus/physics/parameters.toml */

#define HC_OK 0
#define HC_RANGE 1   /* the state is outside a model equation's range (ModelRangeError) */
#define HC_INVALID 2 /* another error Python raises (a bad parameter, a division by zero) */

#define HC_MESSAGE_SIZE 512

typedef struct {
    int code;                      /* HC_OK, HC_RANGE or HC_INVALID */
    char message[HC_MESSAGE_SIZE]; /* what the Python reference raises, without the type */
} HcError;

/* set err (code HC_RANGE) and return HC_RANGE; hc_invalid: the same with HC_INVALID */
HC_API int hc_fail(HcError *err, const char *fmt, ...);
HC_API int hc_invalid(HcError *err, const char *fmt, ...);
HC_API void hc_error_clear(HcError *err);
/* x ** y as Python computes it: the C library's pow, called so that no compiler replaces
   pow(x, 2.0) by x * x (which differs from glibc's pow in the last bit now and then) */
HC_API double hc_pow(double x, double y);
/* float(text) of Python (text_fields.parse_number's grammar): the whole text, '.' as decimal
   point whatever the C locale, no hex; 0 on success */
HC_API int hc_parse_double(const char *text, double *value);
/* str.isspace of ASCII; hc_strip moves [*a, *b) inward past blanks */
HC_API int hc_is_space(char c);
HC_API void hc_strip(const char **a, const char **b);
/* Shortest round-tripping decimal form of v, as Python's repr(float) [buf >= 32 chars]. */
HC_API const char *hc_repr(double v, char *buf, size_t size);

/* ---- formulation.py ------------------------------------------------------------------- */
#define HC_DEVIATION 0
#define HC_PER_UNIT 1
/* the formulation Enumeration's value (1 deviation, 2 per-unit) into HC_DEVIATION/HC_PER_UNIT */
HC_API int hc_formulation(int value, int *per_unit, HcError *err);

/* ---- integrators.py ------------------------------------------------------------------- */
/* Right-hand side y' = f(t, y) of dimension n <= HC_MAX_DIM. */
#define HC_MAX_DIM 8
typedef int (*HcRhs)(const void *ctx, double t, const double *y, double *dydt, HcError *err);
/* substeps(step, max_substep): number n (returned) and size *h; -1 where Python raises. */
HC_API long hc_substeps(double step, double max_substep, double *h, HcError *err);
HC_API int hc_rk4_step(HcRhs f, const void *ctx, double t, double *y, int n, double h,
                       HcError *err);
/* rk4_integrate: y is left unchanged on failure. */
HC_API int hc_rk4_integrate(HcRhs f, const void *ctx, double t, double *y, int n, double step,
                            double max_substep, HcError *err);

/* ---- turbine.py, penstock.py ---------------------------------------------------------- */
/* turbine.SurfaceCluster: one runner's transfer coefficients of Eq. 2 and its region limits,
   the catalogue parameters of the same names in this order (HC_SURFACE_CLUSTER_NAMES) */
#define HC_SURFACE_CLUSTER_N 14
#define HC_SURFACE_CLUSTER_NAMES                                                                \
    "e_x1 e_x0 e_h1 c_y1 c_y2 c_y3 c_yx y_b1 y_b2 e_qx e_qy0 e_qy1 e_qh0 e_qh1"
typedef struct {
    double e_x1, e_x0;       /* e_x = e_x1 x + e_x0 */
    double e_h1;             /* e_h = e_h1 y */
    double c_y1, c_y2, c_y3; /* e_y = c (1 - c_yx x), c of each opening region */
    double c_yx;
    double y_b1, y_b2;   /* the region limits */
    double e_qx;         /* e_qx */
    double e_qy0, e_qy1; /* e_qy = e_qy0 + e_qy1 y */
    double e_qh0, e_qh1; /* e_qh = e_qh0 + e_qh1 y */
} HcSurfaceCluster;
HC_API const char *hc_surface_cluster_names(void);
/* SurfaceCluster.from_mapping: the values in HC_SURFACE_CLUSTER_NAMES order */
HC_API void hc_surface_cluster_from_values(HcSurfaceCluster *p,
                                           const double values[HC_SURFACE_CLUSTER_N]);
/* SurfaceCluster.problem: HC_INVALID with its message (the parameter first) */
HC_API int hc_surface_cluster_check(const HcSurfaceCluster *p, int per_unit, HcError *err);
HC_API int hc_opening_region(const HcSurfaceCluster *p, double opening);
HC_API double hc_region_limit(const HcSurfaceCluster *p, int index);        /* 0 or 1 */
HC_API double hc_region_coefficient(const HcSurfaceCluster *p, int region); /* 0, 1, 2 */
HC_API double hc_head_flow_coefficient(const HcSurfaceCluster *p, double opening);
HC_API double hc_flow_at_rated_head(const HcSurfaceCluster *p, double speed, double opening);
HC_API int hc_turbine_head(const HcSurfaceCluster *p, double flow, double speed, double opening,
                           int per_unit, double *head, HcError *err);
HC_API double hc_opening_term_factor(const HcSurfaceCluster *p, double speed, double opening,
                                     int per_unit);
/* region < 0: the region of the opening (Python's region=None). */
HC_API double hc_turbine_torque(const HcSurfaceCluster *p, double speed, double opening,
                                double head, double offset, int per_unit, int region);
HC_API double hc_region_change_offset(const HcSurfaceCluster *p, double offset, double speed,
                                      int old_region, int new_region, int per_unit);
/* inlet_head: per-unit head at the penstock inlet, 1 from a reservoir */
HC_API double hc_flow_derivative(double head, double T_w, int per_unit, double inlet_head);

/* blocks.PenstockTurbineModel (and TorqueRegionState, the elastic block's region state) */
typedef struct {
    HcSurfaceCluster runner;
    double T_w;
    int per_unit;
    double flow, offset;
    double region_opening, region_speed; /* inputs when D was last brought up to date */
} HcTurbine;
/* checks T_w (PenstockTurbineModel checks the runner after the formulation: the caller calls
   hc_surface_cluster_check then) */
HC_API int hc_turbine_init(HcTurbine *m, const HcSurfaceCluster *runner, double T_w,
                           int per_unit, HcError *err);
HC_API void hc_turbine_update_region(HcTurbine *m, double speed, double opening);
/* outputs(): torque, flow, head (updates the region first, as Python does) */
HC_API int hc_turbine_outputs(HcTurbine *m, double speed, double opening, double out[3],
                              HcError *err);
HC_API int hc_turbine_step(HcTurbine *m, double speed, double opening, double dt, double substep,
                           double inlet_head, HcError *err);

/* ---- governor.py ---------------------------------------------------------------------- */
HC_API double hc_pid_output(double x, double z, double acceleration, double k_p, double k_i,
                            double k_d);
HC_API double hc_servo_rate(double u, double y, double T_y);
HC_API void hc_governor_exact_step(double z, double y, double x, double acceleration, double k_p,
                                   double k_i, double k_d, double T_y, double dt, double out[2]);

/* a closure law of GovernorServo's arrays; HC_LAW_MAX_POINTS (hc_limits.h) is their size */
typedef struct { /* ClosureLaw, fixed capacity (limits.law_points) so that an FMU state is a
                   plain copy */
    int n;
    double times[HC_LAW_MAX_POINTS];
    double openings[HC_LAW_MAX_POINTS];
} HcLaw;
/* ClosureLaw(times[:n], openings[:n]) with its checks and messages */
HC_API int hc_law_from_points(const double *times, const double *openings, int n, HcLaw *law,
                              HcError *err);
HC_API double hc_law_opening(const HcLaw *law, double t);
HC_API double hc_law_slope(const HcLaw *law, double t);

/* blocks.GovernorServoModel */
typedef struct {
    double k_p, k_i, k_d, T_y;
    int per_unit, law_mode;
    HcLaw law;
    double z, y, time;
} HcGovernor;
/* formulation and mode are the Enumerations' values (mode 1 pid, 2 law); law (built by
   hc_law_from_points) is read only in mode law */
HC_API int hc_governor_init(HcGovernor *m, double k_p, double k_i, double k_d, double T_y,
                            int formulation, int mode, const HcLaw *law, HcError *err);
HC_API double hc_governor_opening(const HcGovernor *m);
HC_API double hc_governor_opening_rate(const HcGovernor *m, double speed, double acceleration);
HC_API void hc_governor_step(HcGovernor *m, double speed, double acceleration, double dt,
                             double t_end);

/* ---- shaft_forces.py: each force (F_x, F_y) [N] on the rotor node --------------------- */
HC_API void hc_damping_force(double vx, double vy, double c, double out[2]);
HC_API void hc_rub_force(double x, double y, double k_r, double f, double delta, double out[2]);
HC_API int hc_ump_stiffness(double r1, double R, double L, double k_j, double I_j, double mu0,
                            double delta0, double *kappa, HcError *err);
HC_API int hc_ump_force(double x, double y, double R, double L, double k_j, double I_j,
                        double mu0, double delta0, double out[2], HcError *err);
HC_API double hc_oil_film_sommerfeld(double omega, double mu, double R_b, double L_b,
                                     double h_oil);
HC_API int hc_oil_film_force(double x, double y, double vx, double vy, double sigma,
                             double out[2], HcError *err);
HC_API void hc_hydraulic_imbalance_force(double theta, double flow_pu, double K_h,
                                         double out[2]);
HC_API void hc_blade_force(double flow_pu, double B0, double C_y, double C_x, double alpha_b_deg,
                           double out[2]);
HC_API void hc_pressure_pulsation_force(double x, double y, double theta, double head_pu,
                                        double k_w, double xi_deg, double out[2]);
HC_API int hc_seal_coefficients(double r1, double head_pu, double K0, double D0, double tau0,
                                double n_seal, double b_seal, double c_s, double out[3],
                                HcError *err);
HC_API int hc_seal_force(double x, double y, double vx, double vy, double omega, double head_pu,
                         double K0, double D0, double m_f, double tau0, double n_seal,
                         double b_seal, double c_s, double out[2], HcError *err);

/* ---- shafting.py: ShaftingParameters and ShaftingModel -------------------------------- */
#define HC_SHAFT_N_PARAMETERS 41
/* the fields of ShaftingParameters, in order: hc_shaft_init takes the values in this order */
#define HC_SHAFT_PARAMETER_NAMES                                                                \
    "T_ab e_n M_gB omega_r k1 k2 m1 m2 e1 e2 c k_r f delta k_j I_j mu0 delta0 R L mu h_oil "    \
    "R_b L_b K_h B0 C_y C_x alpha_b k_w xi K0 D0 m_f tau0 n_seal b_seal c_s d l a"
typedef struct {
    double T_ab, e_n, M_gB, omega_r, k1, k2, m1, m2, e1, e2, c, k_r, f, delta, k_j, I_j, mu0,
        delta0, R, L, mu, h_oil, R_b, L_b, K_h, B0, C_y, C_x, alpha_b, k_w, xi, K0, D0, m_f,
        tau0, n_seal, b_seal, c_s, d, l, a;
    int per_unit;
    /* derived in ShaftingModel.__init__ */
    double r, Ms, Ue, J, J_reduced, k12, k2r, sigma_per_omega, blade_unit[2], speed_offset;
} HcShaft;
HC_API const char *hc_shaft_parameter_names(void);
HC_API size_t hc_shaft_size(void);
HC_API void hc_shaft_init(HcShaft *m, const double values[HC_SHAFT_N_PARAMETERS], int per_unit);
HC_API int hc_shaft_external_force(const HcShaft *m, double theta, double omega, double x,
                                   double y, double vx, double vy, double flow_pu,
                                   double head_pu, double out[2], HcError *err);
HC_API int hc_shaft_lateral_forces(const HcShaft *m, double theta, double omega, double x,
                                   double y, double vx, double vy, double flow_pu,
                                   double head_pu, double out[2], HcError *err);
/* (theta'', x1'', y1'') from the closed-form Lagrange solve (reference_accelerations) */
HC_API int hc_shaft_accelerations(const HcShaft *m, const double state[6], double torque,
                                  double load_torque, double flow_pu, double head_pu,
                                  double out[3], HcError *err);
HC_API int hc_shaft_derivatives(const HcShaft *m, const double state[6], double torque,
                                double load_torque, double flow_pu, double head_pu,
                                double out[6], HcError *err);
HC_API double hc_shaft_reaction_torque(const HcShaft *m, const double state[6], double xdd,
                                       double ydd);
HC_API int hc_shaft_check_state(const HcShaft *m, const double state[6], HcError *err);

/* ---- initial_state.py: the rated periodic orbit --------------------------------------- */
#define HC_ORBIT_SUBSTEP 1e-3 /* blocks.ORBIT_SUBSTEP */
HC_API int hc_shaft_one_revolution(const HcShaft *m, const double s0[4], long n, double out[4],
                                   HcError *err);
HC_API void hc_shaft_linear_estimate(const HcShaft *m, double out[4]);
/* Solve a x = b (4x4, row-major a) by Gaussian elimination with partial pivoting; 1 if the
   matrix is singular (a zero pivot), then x holds NaN. */
HC_API int hc_solve4(const double a[16], const double b[4], double x[4]);
HC_API int hc_shaft_periodic_orbit(const HcShaft *m, double max_substep, double tol,
                                   int max_iterations, double out[4], HcError *err);

/* ---- blocks.ShaftingBlock ------------------------------------------------------------- */
/* the start state: the rated orbit (start_on_rated_orbit) or centred at rest */
HC_API int hc_shaft_start_state(const HcShaft *m, int on_orbit, double state[6], HcError *err);
/* ShaftingBlock.start_failure: why the rated orbit could not be found, naming the parameter */
HC_API void hc_shaft_start_failure(const double values[HC_SHAFT_N_PARAMETERS], int per_unit,
                                   const char *cause, char *message, size_t size);
/* ShaftingBlock.step: RK4 over dt with the inputs held, theta wrapped (state kept on failure);
   flow and head are the block's inputs (deviation or per-unit) */
HC_API int hc_shaft_step(const HcShaft *m, double state[6], double torque, double load_torque,
                         double flow, double head, double dt, double substep, HcError *err);

/* ---- moc.py, surge_tank.py: the elastic waterway (SI: heads in m, flows in m^3/s) ---- */
#define HC_GRAVITY 9.81 /* moc.GRAVITY */
/* HC_MOC_MAX_REACHES (limits.moc_reaches, the catalogue's max of N_p): the node arrays have
   a fixed size, so that an FMU state is a plain copy; more is refused. */

/* friction_coefficient: Darcy-Weisbach loss k = f L/(2 g D A^2) [s^2/m^5] */
HC_API double hc_friction_coefficient(double f, double length, double diameter, double area);
/* the parameter checks of elastic.py and waterway.py: "NAME must be > 0 UNIT, got VALUE"
   (hc_positive) or ">= 0" (hc_non_negative), HC_INVALID unless finite and in range */
HC_API int hc_positive(const char *name, double value, const char *unit, HcError *err);
HC_API int hc_non_negative(const char *name, double value, const char *unit, HcError *err);
/* check_grid: the MOC step L/(N a) into *dt after checking the grid (time_step 0: derived) */
HC_API int hc_moc_check_grid(double length, double wave_speed, double reaches, double time_step,
                             double *dt, HcError *err);
/* levels_due: the last MOC level reached at t_end (a whole number, as a double) */
HC_API double hc_moc_levels_due(double t_end, double start_time, double dt);
/* incoming_c_plus: the C+ value at the last node (n) at time, interpolated between the level
   t_k (c_plus) and t_k + dt (from node n-1 at t_k) */
HC_API double hc_moc_incoming_c_plus(double c_plus, const double *H, const double *Q, int n,
                                     double B, double R, double time, double level_time,
                                     double dt);
/* interior_nodes: the new heads and flows of nodes 1 ... n-1 into Hn, Qn */
HC_API void hc_moc_interior_nodes(const double *H, const double *Q, int n, double B, double R,
                                  double *Hn, double *Qn);
/* turbine_boundary: (H, Q) of the turbine node from the C+ value arriving there */
HC_API int hc_moc_turbine_boundary(const HcSurfaceCluster *p, double c_plus, double B,
                                   double speed, double opening, double rated_head,
                                   double rated_flow, int per_unit, double out[2], HcError *err);

typedef struct { /* surge_tank.SurgeTankParameters */
    double reservoir_level, tunnel_inertance, tunnel_loss, tank_area, throttle_loss, level_min,
        level_max;
} HcTankParameters;
typedef struct { /* surge_tank.SurgeTankState */
    double tunnel_flow, level, tank_flow, junction_head;
} HcTankState;
HC_API void hc_tank_steady_state(const HcTankParameters *p, double flow, HcTankState *out);
/* junction_head: z + k_s Q_s|Q_s| */
HC_API double hc_tank_junction_head(double level, double tank_flow, const HcTankParameters *p);
/* tunnel_tank_derivatives: (dQ_t/dt, dz/dt) of the rigid tunnel and tank, outflow given */
HC_API void hc_tunnel_tank_derivatives(double tunnel_flow, double level, double outflow,
                                       const HcTankParameters *p, double out[2]);
/* tank_step: (Q_s', H_j', z') over dt at a junction of net inflow Q_s' = b0 - b1 H_j' */
HC_API void hc_tank_step(const HcTankState *s, double b0, double b1, double dt,
                         const HcTankParameters *p, double out[3]);
/* tank_junction_step: the new state into *out, the penstock inflow Q_p returned */
HC_API double hc_tank_junction_step(const HcTankState *s, double c_minus, double B, double dt,
                                    const HcTankParameters *p, HcTankState *out);
/* check_tank_level: HC_RANGE with SurgeTankLevelError's message outside [z_min, z_max] */
HC_API int hc_tank_check_level(double level, double time, const HcTankParameters *p,
                               HcError *err);

/* ---- suter.py, suter_file.py: the complete characteristic in Suter form --------------- */
#define HC_SUTER_MAX_OPENINGS 64 /* the most openings (rows) of a table */
#define HC_SUTER_RATED_X (1.25 * 3.14159265358979323846) /* suter.RATED_X */
typedef struct { /* suter.SuterTable: one allocation, freed by hc_suter_free */
    int n_open, n_x;
    const double *openings; /* [n_open], increasing */
    const double *v;        /* [n_open], 1/openings reversed (increasing) */
    const double *x;        /* [n_x], 0 ... 2 pi */
    const double *wh, *wb;  /* [n_open * n_x], row k = openings[k] */
    const double *dwh, *dwb;
    const double *weights; /* [3 n_open]: node_slope_weights of each node of v */
    const int *first;      /* [n_open]: their first node */
    char source[256];      /* the file, for messages */
} HcSuter;
/* parse_table / read_table: HC_INVALID with the Python message (file, row, column) */
HC_API int hc_suter_parse(const char *text, size_t size, const char *file, HcSuter **table,
                          HcError *err);
HC_API int hc_suter_read_file(const char *path, HcSuter **table, HcError *err);
HC_API void hc_suter_free(HcSuter *table);
/* SuterTable.values: (WH, WB, dWH/dx, dWB/dx) at x and an opening >= the smallest; with
   head_only WB and dWB/dx are not computed (the others are the same to the bit) */
HC_API void hc_suter_values(const HcSuter *table, double x, double opening, int head_only,
                            double out[4]);

/* ---- characteristic.py: the characteristic turbine (per-unit) --------------------------- */
/* head_and_slope: (h, dh/dq) at an opening > 0 */
HC_API void hc_char_head_and_slope(const HcSuter *t, double q, double n, double opening,
                                   double out[2]);
HC_API double hc_char_zero_flow_torque(const HcSuter *t, double n);
HC_API double hc_char_torque(const HcSuter *t, double q, double n, double opening);
/* column_step: one SDIRK step of the rigid column; HC_RANGE where the root is not found */
HC_API int hc_char_column_step(const HcSuter *t, double q, double n, double opening,
                               double inlet_head, double T_w, double h, double *q_new,
                               HcError *err);
/* column_substeps: their number (returned, -1 where Python raises) and size *h */
HC_API long hc_char_column_substeps(double dt, double substep, const HcSuter *t, double q,
                                    double n, double opening, double T_w, double *h,
                                    HcError *err);
/* turbine_node: (H, Q) at the MOC turbine node */
HC_API int hc_char_turbine_node(const HcSuter *t, double c_plus, double B, double n,
                                double opening, double H_r, double Q_r, double guess,
                                double out[2], HcError *err);

/* characteristic_blocks.CharacteristicPenstockTurbineModel (the table is the caller's) */
typedef struct {
    double T_w;
    int per_unit;
    double flow, inlet_head;
    int stepped;      /* mean_head is not None */
    double mean_head; /* per-unit mean head over the last step */
} HcCharTurbine;
HC_API int hc_char_turbine_init(HcCharTurbine *m, double T_w, int per_unit, HcError *err);
/* outputs(): torque, flow, head */
HC_API void hc_char_turbine_outputs(const HcCharTurbine *m, const HcSuter *t, double speed,
                                    double opening, double out[3]);
/* inlet_head: per-unit head at the column's inlet, 1 from a reservoir */
HC_API int hc_char_turbine_step(HcCharTurbine *m, const HcSuter *t, double speed, double opening,
                                double dt, double substep, double inlet_head, HcError *err);

/* ---- elastic.ElasticPenstockTurbineModel ---------------------------------------------- */
#define HC_ELASTIC_N_PARAMETERS 14
/* the catalogue parameters of ElasticPenstockTurbine in order (T_w, then
   elastic.PARAMETER_NAMES): hc_elastic_init takes the values in this order */
#define HC_ELASTIC_PARAMETER_NAMES "T_w L_p a_p f_p N_p H_r Q_r L_t D_t f_t A_s k_s z_max z_min"
typedef struct {
    /* ElasticPenstockParameters */
    double T_w, L_p, a_p, f_p;
    int N_p;
    double H_r, Q_r;
    int surge_tank;
    double L_t, D_t, f_t, A_s, k_s, z_max, z_min, moc_step;
    int per_unit;
    /* derived in ElasticPenstockTurbineModel.__init__ */
    double dt, B, R, reservoir_level;
    HcTankParameters tank_params;
    /* state: the region state (the runner and offset D; the flow and T_w of HcTurbine are not
       used), the
       master's time, the last MOC level k at t_k = start_time + k dt with its nodes, the C+
       value that reached the turbine there and the tunnel and tank */
    HcTurbine region;
    /* the characteristic turbine's table (ElasticCharacteristicTurbineModel), NULL for the
       surface cluster: not the model's data, set by the model file before every call */
    const HcSuter *table;
    double start_time, time;
    long long level_index;
    double c_plus;
    HcTankState tank;
    double H[HC_MOC_MAX_REACHES + 1], Q[HC_MOC_MAX_REACHES + 1];
    double H_next[HC_MOC_MAX_REACHES + 1], Q_next[HC_MOC_MAX_REACHES + 1]; /* scratch */
} HcElastic;
HC_API const char *hc_elastic_parameter_names(void);
HC_API size_t hc_elastic_size(void);
/* ElasticPenstockParameters.from_mapping + the model: every check of the Python reference in
   its order (HC_INVALID with its message), the formulation and the runner after them; the
   rated steady state */
HC_API int hc_elastic_init(HcElastic *m, const double values[HC_ELASTIC_N_PARAMETERS],
                           const HcSurfaceCluster *runner, int surge_tank, double moc_step,
                           int formulation, double start_time, HcError *err);
/* outputs(): torque, flow, head at m->time (the region brought up to date first) */
HC_API int hc_elastic_outputs(HcElastic *m, double speed, double opening, double out[3],
                              HcError *err);
/* tank_level: the tank's level, the reservoir level without a tank [m] */
HC_API double hc_elastic_tank_level(const HcElastic *m);
/* upstream_level: the head upstream [m] for the per-unit inlet head (1: the reservoir) */
HC_API double hc_elastic_upstream_level(const HcElastic *m, double inlet_head);
/* inlet_flow: q (Q) at the penstock inlet (node 0) at the last MOC level */
HC_API double hc_elastic_inlet_flow(const HcElastic *m);
/* one MOC level from t_k to t_k + dt with the inputs held (nothing changes on failure) */
HC_API int hc_elastic_advance_level(HcElastic *m, double speed, double opening,
                                    double inlet_head, HcError *err);
/* step(): every MOC level up to m->time + dt, then m->time = m->time + dt; on failure the
   levels before the failing one stay done and m->time is unchanged, as in Python */
HC_API int hc_elastic_step(HcElastic *m, double speed, double opening, double dt,
                           double inlet_head, HcError *err);

/* ---- waterway.WaterwayModel: a plant's tunnel, surge tank and manifold ---------------- */
#define HC_WATERWAY_N_PARAMETERS 11
/* the catalogue parameters of the Waterway in order (waterway.PARAMETER_NAMES):
   hc_waterway_init takes the values in this order */
#define HC_WATERWAY_PARAMETER_NAMES "H_r Q_r L_t D_t f_t A_s k_s z_max z_min a_t N_t"
#define HC_WATERWAY_MAX_OUTLETS 8 /* waterway.MAX_OUTLETS: the flow inputs */
typedef struct {
    /* WaterwayParameters */
    double H_r, Q_r, L_t, D_t, f_t, A_s, k_s, z_max, z_min, a_t;
    int N_t, outlets, surge_tank, elastic_tunnel, per_unit;
    /* derived; the elastic tunnel's MOC step, impedance and reach resistance */
    double tunnel_area, dt, B, R;
    HcTankParameters tank_params;
    /* state: the master's time, the tunnel and tank (at the last MOC level k, at
       t_k = start_time + k dt, with the elastic tunnel's nodes and the C+ value that reached
       the junction there) */
    double start_time, time;
    long long level_index;
    double c_plus;
    HcTankState tank;
    double H[HC_MOC_MAX_REACHES + 1], Q[HC_MOC_MAX_REACHES + 1];
    double H_next[HC_MOC_MAX_REACHES + 1], Q_next[HC_MOC_MAX_REACHES + 1]; /* scratch */
} HcWaterway;
HC_API const char *hc_waterway_parameter_names(void);
HC_API size_t hc_waterway_size(void);
/* WaterwayParameters.from_mapping + the model: the checks of the Python reference in its
   order (HC_INVALID with its message), the formulation after them; the rated steady state */
HC_API int hc_waterway_init(HcWaterway *m, const double values[HC_WATERWAY_N_PARAMETERS],
                            double outlets, int surge_tank, int elastic_tunnel, int formulation,
                            double start_time, HcError *err);
/* manifold_outflow over the outlets [m^3/s] */
HC_API double hc_waterway_outflow(const HcWaterway *m,
                                  const double flows[HC_WATERWAY_MAX_OUTLETS]);
/* outputs(): manifold head [pu], tank level [m], tunnel flow, tank flow, outflow [m^3/s] */
HC_API void hc_waterway_outputs(const HcWaterway *m, const double flows[HC_WATERWAY_MAX_OUTLETS],
                                double out[5]);
/* step(): to m->time + dt with the flows held (substep: the rigid tunnel's RK4 substep) */
HC_API int hc_waterway_step(HcWaterway *m, const double flows[HC_WATERWAY_MAX_OUTLETS],
                            double dt, double substep, HcError *err);

/* ---- load_schedule.LoadTable ---------------------------------------------------------- */
typedef struct { /* fixed capacity (HC_LOAD_MAX_CHANGES): an FMU state is a plain copy */
    double initial;
    int n;
    double times[HC_LOAD_MAX_CHANGES], values[HC_LOAD_MAX_CHANGES], ramps[HC_LOAD_MAX_CHANGES];
} HcLoadTable;
/* LoadTable(initial, changes[:n]).__post_init__ with its checks and messages */
HC_API int hc_load_from_arrays(double initial, const double *times, const double *values,
                               const double *ramps, int n, HcLoadTable *table, HcError *err);
HC_API double hc_load_value(const HcLoadTable *table, double time);

#endif
