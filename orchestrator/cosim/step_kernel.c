/*
 * The master's step loop in C: the transfer of consistent values at a communication point,
 * the input extrapolation and the Jacobi and Gauss-Seidel sweeps of
 * orchestrator/cosim/algorithms.py, for FMI 2.0 FMUs called through their function pointers.
 *
 * It is the same algorithm as the Python code, operation for operation and in the same
 * order (compiled with -ffp-contract=off: no fused multiply-add), so that the results are
 * the same bits (tests/test_step_kernel.py). The Python code builds the plan (which value
 * goes where); this file only executes it. Nothing here knows what the blocks are.
 *
 * Every function returns 0, or -1 with the failing block, the kind of call and its FMI status
 * in the plan (the Python side turns them into the same FMUError as its own loop).
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#else
#define EXPORT __attribute__((visibility("default")))
#endif

typedef int (*RealFunction)(void *component, const unsigned int *vr, size_t n, double *value);
typedef int (*StepFunction)(void *component, double time, double step, int no_prior);
typedef int (*StateFunction)(void *component, void **state); /* fmi2Get/FreeFMUstate */
typedef int (*SetStateFunction)(void *component, void *state);

enum { KIND_GET = 0, KIND_SET = 1, KIND_STEP = 2, KIND_NAN = 3, KIND_SAVE = 4, KIND_RESTORE = 5 };

typedef struct {
    void *component;
    RealFunction set, get;
    StepFunction step;
    int no_rollback;
    const unsigned int *in_vr;
    int n_in;
    double *in;
    const unsigned int *out_vr;
    int n_out;
    double *out;
    double *cur, *prev, *used; /* n_in values each: extrapolation and the error estimate */
    double *before, *kept;     /* the start of the step before; prev kept for an undo */
    const int *judged;         /* inputs judged by the error estimate (not master-driven) */
    int n_judged;
    StateFunction get_state, free_state;
    SetStateFunction set_state;
    void **state; /* the simulator's saved FMU state (its ctypes c_void_p) */
    int state_reuse; /* 0: free the old state before getting a new one (pythonfmu) */
} Block;

typedef struct {
    int target, target_index, source, source_index;
} Link;

typedef struct {
    int block;
    const unsigned int *vr;
    int n;
    const int *positions; /* where each value goes in the block's outputs */
    double *values;
    int covered; /* read right after the block's Gauss-Seidel step */
} Read;

typedef struct {
    int n_blocks;
    Block *blocks;
    int n_pre;
    Read *pre;
    const int *transfer_start; /* links into block i: transfer[transfer_start[i] .. [i+1]) */
    const Link *transfer;
    const int *derivative_start;
    const Link *derivative; /* source_index: the derivative output */
    const int *fresh_start;
    const Link *fresh;
    Read *after; /* per block; n = 0: not read after its step */
    int fail_block, fail_kind, fail_status;
} Plan;

static int fail(Plan *p, int block, int kind, int status)
{
    p->fail_block = block;
    p->fail_kind = kind;
    p->fail_status = status;
    return -1;
}

static int set_inputs(Plan *p, int i)
{
    Block *b = &p->blocks[i];
    int status;
    if (b->n_in == 0) return 0;
    status = b->set(b->component, b->in_vr, (size_t)b->n_in, b->in);
    return status > 1 ? fail(p, i, KIND_SET, status) : 0;
}

static int get_outputs(Plan *p, int i)
{
    Block *b = &p->blocks[i];
    int status, k;
    if (b->n_out == 0) return 0;
    status = b->get(b->component, b->out_vr, (size_t)b->n_out, b->out);
    if (status > 1) return fail(p, i, KIND_GET, status);
    for (k = 0; k < b->n_out; k++)
        if (!isfinite(b->out[k])) return fail(p, i, KIND_NAN, 0);
    return 0;
}

static int read_subset(Plan *p, Read *r, int check)
{
    Block *b = &p->blocks[r->block];
    int status, k;
    status = b->get(b->component, r->vr, (size_t)r->n, r->values);
    if (status > 1) return fail(p, r->block, KIND_GET, status);
    for (k = 0; k < r->n; k++) b->out[r->positions[k]] = r->values[k];
    if (check)
        for (k = 0; k < r->n; k++)
            if (!isfinite(r->values[k])) return fail(p, r->block, KIND_NAN, 0);
    return 0;
}

/* CouplingAlgorithm.transfer after the manipulators (applied by the caller) */
EXPORT int hc_transfer(Plan *p, int fresh_reads)
{
    int i, k;
    for (k = 0; k < p->n_pre; k++) {
        Read *r = &p->pre[k];
        if (fresh_reads && r->covered) continue;
        if (read_subset(p, r, 0)) return -1;
    }
    for (i = 0; i < p->n_blocks; i++) {
        double *in = p->blocks[i].in;
        for (k = p->transfer_start[i]; k < p->transfer_start[i + 1]; k++) {
            const Link *l = &p->transfer[k];
            in[l->target_index] = p->blocks[l->source].out[l->source_index];
        }
        if (set_inputs(p, i) || get_outputs(p, i)) return -1;
    }
    return 0;
}

/* CouplingAlgorithm._extrapolate, without the manipulators at the midpoint */
EXPORT void hc_extrapolate(Plan *p, double half, double ratio, int fresh_start)
{
    int i, k;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        memcpy(b->cur, b->in, (size_t)b->n_in * sizeof(double));
        if (fresh_start) memcpy(b->prev, b->cur, (size_t)b->n_in * sizeof(double));
        for (k = 0; k < b->n_in; k++) {
            double c = b->cur[k];
            b->in[k] = c + (c - b->prev[k]) * ratio;
        }
        for (k = p->derivative_start[i]; k < p->derivative_start[i + 1]; k++) {
            const Link *l = &p->derivative[k];
            b->in[l->target_index] = b->cur[l->target_index] +
                                     p->blocks[l->source].out[l->source_index] * half;
        }
        memcpy(b->prev, b->cur, (size_t)b->n_in * sizeof(double));
    }
}

/* the inputs at the start of a step without extrapolation (CouplingAlgorithm._start_inputs) */
EXPORT void hc_start_inputs(Plan *p)
{
    int i;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        memcpy(b->cur, b->in, (size_t)b->n_in * sizeof(double));
    }
}

static void keep_used(Block *b) { memcpy(b->used, b->in, (size_t)b->n_in * sizeof(double)); }

/* GaussSeidelAlgorithm.do_step after the extrapolation */
EXPORT int hc_gauss_seidel(Plan *p, double time, double step, int linear, int track)
{
    int i, k, status;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        int has_fresh = p->fresh_start[i + 1] > p->fresh_start[i];
        Read *after = &p->after[i];
        for (k = p->fresh_start[i]; k < p->fresh_start[i + 1]; k++) {
            const Link *l = &p->fresh[k];
            double value = p->blocks[l->source].out[l->source_index];
            b->in[l->target_index] = linear ? 0.5 * (b->cur[l->target_index] + value) : value;
        }
        if ((has_fresh || linear) && set_inputs(p, i)) return -1;
        if (track) keep_used(b);
        status = b->step(b->component, time, step, b->no_rollback);
        if (status > 1) return fail(p, i, KIND_STEP, status);
        if (after->n > 0) {
            if (linear) {
                /* end = 2·mid − start: feedthrough outputs read now see the inputs at t + h */
                for (k = 0; k < b->n_in; k++) b->in[k] = b->in[k] * 2.0 - b->cur[k];
                if (set_inputs(p, i)) return -1;
            }
            if (read_subset(p, after, 1)) return -1;
        }
    }
    return 0;
}

/* JacobiAlgorithm.do_step after the extrapolation: every block steps; the failures are in
 * statuses (one per block, 0 if it stepped), the first of them in the plan */
EXPORT int hc_jacobi(Plan *p, double time, double step, int linear, int track, int *statuses)
{
    int i, status, failed = 0;
    if (linear)
        for (i = 0; i < p->n_blocks; i++)
            if (set_inputs(p, i)) return -1;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        if (track) keep_used(b);
        status = b->step(b->component, time, step, b->no_rollback);
        statuses[i] = status > 1 ? status : 0;
        if (status > 1 && !failed) {
            fail(p, i, KIND_STEP, status);
            failed = 1;
        }
    }
    return failed ? -1 : 0;
}

/* -- adaptive steps: the blocks' states, the extrapolation's history, the error estimate -- */

/* every block's fmi2GetFMUstate into its slot (Simulator.save_state) */
EXPORT int hc_save_states(Plan *p)
{
    int i, status;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        if (!b->state_reuse && *b->state != NULL) {
            status = b->free_state(b->component, b->state);
            if (status > 1) return fail(p, i, KIND_SAVE, status);
            *b->state = NULL;
        }
        status = b->get_state(b->component, b->state);
        if (status > 1) return fail(p, i, KIND_SAVE, status);
    }
    return 0;
}

/* every block's fmi2SetFMUstate from its slot (Simulator.restore_state) */
EXPORT int hc_restore_states(Plan *p)
{
    int i, status;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        if (*b->state == NULL) return fail(p, i, KIND_RESTORE, 3);
        status = b->set_state(b->component, *b->state);
        if (status > 1) return fail(p, i, KIND_RESTORE, status);
    }
    return 0;
}

/* CouplingAlgorithm.history / set_history / accept */
EXPORT void hc_keep_history(Plan *p)
{
    int i;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        memcpy(b->kept, b->prev, (size_t)b->n_in * sizeof(double));
    }
}

EXPORT void hc_restore_history(Plan *p)
{
    int i;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        memcpy(b->prev, b->kept, (size_t)b->n_in * sizeof(double));
    }
}

EXPORT void hc_accept(Plan *p)
{
    int i;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        memcpy(b->before, b->cur, (size_t)b->n_in * sizeof(double));
    }
}

/* CouplingAlgorithm.input_error: the largest relative error and where (block, input) */
EXPORT double hc_input_error(Plan *p, double rtol, double atol, double h, double step_before,
                             int curve, int *where)
{
    double worst = 0.0, c = h * h / 12.0;
    int i, j;
    where[0] = where[1] = -1;
    for (i = 0; i < p->n_blocks; i++) {
        Block *b = &p->blocks[i];
        for (j = 0; j < b->n_judged; j++) {
            int k = b->judged[j];
            double a = b->cur[k], e = b->in[k], mean, scale, ratio;
            mean = 0.5 * (a + e);
            if (curve) mean -= c * 2.0 * ((e - a) / h - (a - b->before[k]) / step_before) /
                               (h + step_before);
            scale = fabs(e) > fabs(a) ? fabs(e) : fabs(a); /* Python's max(|a|, |e|) */
            ratio = fabs(b->used[k] - mean) / (atol + rtol * scale);
            if (!(ratio <= worst)) {
                worst = ratio;
                where[0] = i;
                where[1] = k;
            }
        }
    }
    return worst;
}
