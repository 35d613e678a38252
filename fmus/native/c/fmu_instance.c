/*
 * The FMI-version-independent part of every native FMU: variables by value reference, phase
 * rules, parameter ranges, logging and the FMU state (fmu.h). Every failure is a status and a
 * logged message; nothing here aborts, exits or writes outside the instance.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu.h"
#include "hc_kernel.h"

#define HC_DEFINE_VARIABLES
#include "config.h"

static const char *category_of(Status status)
{
    switch (status) {
        case Warning: return "logStatusWarning";
        case Discard: return "logStatusDiscard";
        case Error: return "logStatusError";
        case Fatal: return "logStatusFatal";
        default: return "logAll";
    }
}

void hc_log(Instance *S, Status status, const char *fmt, ...)
{
    char text[1024];
    va_list args;
    if (S == NULL || S->log == NULL || (status == OK && !S->logging_on)) return;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    S->log(S, status, category_of(status), text);
}

static char *copy_text(const char *text)
{
    size_t n = strlen(text == NULL ? "" : text) + 1;
    char *out = (char *)malloc(n);
    if (out != NULL) memcpy(out, text == NULL ? "" : text, n);
    return out;
}

static int set_defaults(Instance *S)
{
    unsigned vr;
    for (vr = 0; vr < N_VARIABLES; ++vr) {
        const VariableInfo *v = &VARIABLES[vr];
        S->reals[vr] = v->type == TYPE_REAL ? v->start : 0.0;
        S->integers[vr] =
            v->type == TYPE_INTEGER || v->type == TYPE_ENUMERATION ? (int)v->start : 0;
        S->booleans[vr] = v->boolean_start;
        free(S->strings[vr]);
        S->strings[vr] = NULL;
        if (v->type == TYPE_STRING && (S->strings[vr] = copy_text(v->string_start)) == NULL)
            return 0;
    }
    S->start_time = S->time = 0.0;
    S->inputs_version = 0;
    return 1;
}

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

char *hc_resource_path_from_uri(const char *uri)
{
    const char *p;
    char *out, *q;
    size_t n;
    if (uri == NULL || strncmp(uri, "file:", 5) != 0) return NULL;
    p = uri + 5;
    if (strncmp(p, "///", 3) == 0)
        p += 2; /* file:///path: an empty authority */
    else if (strncmp(p, "//localhost/", 12) == 0)
        p += 11;
#ifdef _WIN32
    /* file:///C:/dir: the drive letter follows the slash */
    if (p[0] == '/' && ((p[1] >= 'A' && p[1] <= 'Z') || (p[1] >= 'a' && p[1] <= 'z')) &&
        p[2] == ':')
        ++p;
#endif
    n = strlen(p);
    if ((out = (char *)malloc(n + 2)) == NULL) return NULL;
    for (q = out; *p; ++p) { /* percent-decoding */
        int hi, lo;
        if (p[0] == '%' && (hi = hex_digit(p[1])) >= 0 && (lo = hex_digit(p[2])) >= 0) {
            *q++ = (char)(hi * 16 + lo);
            p += 2;
        } else
            *q++ = *p;
    }
    if (q > out && q[-1] != '/' && q[-1] != '\\') *q++ = '/';
    *q = '\0';
    return out;
}

static void free_table(void *table) { hc_suter_free((HcSuter *)table); }

const HcSuter *hc_instance_table(Instance *S, const char *block)
{
    static const char *file = "characteristic.csv"; /* interface.CHARACTERISTIC_RESOURCE */
    HcSuter *table = NULL;
    HcError err;
    char *path;
    FILE *probe;
    if (S->resource_data != NULL) return (const HcSuter *)S->resource_data;
    if (S->resources == NULL ||
        (path = (char *)malloc(strlen(S->resources) + strlen(file) + 1)) == NULL) {
        hc_log(S, Error,
               "%s: characteristic_turbine = true needs the table resources/%s, which this FMU "
               "does not carry (an FMU built with a table: [fmus] turbine = \"characteristic\")",
               block, file);
        return NULL;
    }
    strcpy(path, S->resources);
    strcat(path, file);
    if ((probe = fopen(path, "rb")) == NULL) {
        hc_log(S, Error,
               "%s: characteristic_turbine = true needs the table resources/%s, which this FMU "
               "does not carry (an FMU built with a table: [fmus] turbine = \"characteristic\")",
               block, file);
        free(path);
        return NULL;
    }
    fclose(probe);
    if (hc_suter_read_file(path, &table, &err)) {
        hc_log(S, Error, "%s: %s", block, err.message);
        free(path);
        return NULL;
    }
    free(path);
    S->resource_data = table;
    S->free_resource_data = free_table;
    return table;
}

Instance *hc_instantiate(const char *name, const char *token, const char *resources,
                         LogFunction log, AnyFunction callback, void *environment,
                         int logging_on)
{
    Instance *S = (Instance *)calloc(1, sizeof(Instance));
    Instance probe;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)(name == NULL ? MODEL_NAME : name);
    probe.log = log;
    probe.log_callback = callback;
    probe.log_environment = environment;
    if (token == NULL || strcmp(token, INSTANTIATION_TOKEN) != 0) {
        hc_log(&probe, Error,
               "%s: instantiation token '%s' is not this FMU's %s (a model description of "
               "another build?)",
               MODEL_NAME, token == NULL ? "" : token, INSTANTIATION_TOKEN);
        free(S);
        return NULL;
    }
    if (S == NULL || (S->model = calloc(1, model_data_size())) == NULL ||
        (S->name = copy_text(probe.name)) == NULL) {
        hc_log(&probe, Error, "%s: out of memory", MODEL_NAME);
        hc_free_instance(S);
        return NULL;
    }
    S->log = log;
    S->log_callback = callback;
    S->log_environment = environment;
    S->logging_on = logging_on;
    S->phase = INSTANTIATED;
    if (resources != NULL && resources[0] != '\0') {
        size_t n = strlen(resources);
        int slash = resources[n - 1] == '/' || resources[n - 1] == '\\';
        if ((S->resources = (char *)malloc(n + 2)) == NULL) {
            hc_log(&probe, Error, "%s: out of memory", MODEL_NAME);
            hc_free_instance(S);
            return NULL;
        }
        memcpy(S->resources, resources, n);
        if (!slash) S->resources[n++] = '/';
        S->resources[n] = '\0';
    }
    if (!set_defaults(S) || model_reset(S) > Warning) {
        hc_log(S, Error, "%s: the model could not be built from its default parameters",
               MODEL_NAME);
        hc_free_instance(S);
        return NULL;
    }
    return S;
}

void hc_free_instance(Instance *S)
{
    unsigned vr;
    if (S == NULL) return;
    for (vr = 0; vr < N_VARIABLES; ++vr) free(S->strings[vr]);
    if (S->resource_data != NULL && S->free_resource_data != NULL)
        S->free_resource_data(S->resource_data);
    free(S->resources);
    free(S->model);
    free(S->name);
    free(S);
}

static Status require(Instance *S, int phases, const char *function)
{
    if (S == NULL) return Error;
    if (phases & (1 << S->phase)) return OK;
    hc_log(S, Error, "%s: %s is not allowed %s", MODEL_NAME, function,
           S->phase == INSTANTIATED     ? "before initialisation"
           : S->phase == INITIALIZATION ? "in initialisation mode"
           : S->phase == STEPPING       ? "in step mode"
           : S->phase == TERMINATED     ? "after termination"
                                        : "after an error (free or reset the instance)");
    return Error;
}

#define IN(p) (1 << (p))

Status hc_enter_initialization(Instance *S, double start_time)
{
    char buf[32];
    Status status = require(S, IN(INSTANTIATED), "entering initialisation mode");
    if (status != OK) return status;
    if (!isfinite(start_time)) { /* the clocks of the law and the MOC start there */
        hc_log(S, Error, "%s: the start time must be a finite number of seconds, got %s",
               MODEL_NAME, hc_repr(start_time, buf, sizeof buf));
        return Error;
    }
    S->start_time = S->time = start_time;
    S->phase = INITIALIZATION;
    status = model_reset(S);
    if (status > Warning) S->phase = FAILED;
    return status;
}

Status hc_exit_initialization(Instance *S)
{
    Status status = require(S, IN(INITIALIZATION), "leaving initialisation mode");
    if (status != OK) return status;
    S->phase = STEPPING;
    status = model_reset(S); /* as the shells: the model is rebuilt once more on leaving */
    if (status > Warning) S->phase = FAILED;
    return status;
}

Status hc_terminate(Instance *S)
{
    Status status = require(S, IN(STEPPING) | IN(INITIALIZATION), "terminating");
    if (status == OK) S->phase = TERMINATED;
    return status;
}

Status hc_reset(Instance *S)
{
    Status status;
    if (S == NULL) return Error;
    if (!set_defaults(S)) {
        S->phase = FAILED;
        return Error;
    }
    S->phase = INSTANTIATED;
    status = model_reset(S);
    if (status > Warning) S->phase = FAILED;
    return status;
}

#define TYPES(t) (1u << (t))
#define INTEGERS (TYPES(TYPE_INTEGER) | TYPES(TYPE_ENUMERATION))

static const char *type_names(unsigned types)
{
    if (types == TYPES(TYPE_REAL)) return "Real";
    if (types == TYPES(TYPE_BOOLEAN)) return "Boolean";
    if (types == TYPES(TYPE_STRING)) return "String";
    if (types == TYPES(TYPE_INTEGER)) return "Integer";
    if (types == TYPES(TYPE_ENUMERATION)) return "Enumeration";
    return "Integer or Enumeration";
}

static const char *article(unsigned types)
{
    return strchr("AEIOU", type_names(types)[0]) != NULL ? "an" : "a";
}

/* the variable at vr if it is of one of `types` (a mask of TYPES(t)), else NULL and an error */
static const VariableInfo *lookup(Instance *S, unsigned vr, unsigned types)
{
    if (vr >= N_VARIABLES || !(types & TYPES(VARIABLES[vr].type))) {
        hc_log(S, Error, "%s: %u is not the value reference of %s %s variable", MODEL_NAME, vr,
               article(types), type_names(types));
        return NULL;
    }
    return &VARIABLES[vr];
}

size_t hc_values_at(Instance *S, unsigned vr, unsigned types, const char *function)
{
    if (vr >= N_VARIABLES || !(types & TYPES(VARIABLES[vr].type)) || VARIABLES[vr].values == 0) {
        hc_log(S, Error, "%s: %s: %u is not the value reference of %s %s variable", MODEL_NAME,
               function, vr, article(types), type_names(types));
        return 0;
    }
    return (size_t)VARIABLES[vr].values;
}

/* May this variable be set now? Parameters before and during initialisation, inputs always. */
static Status settable(Instance *S, const VariableInfo *v)
{
    if (v->causality == PARAMETER) {
        if (S->phase == INSTANTIATED || S->phase == INITIALIZATION) return OK;
        hc_log(S, Error, "%s: parameter %s is fixed after initialisation", MODEL_NAME, v->name);
        return Error;
    }
    if (v->causality == INPUT) {
        if (S->phase != TERMINATED && S->phase != FAILED) return OK;
        return require(S, 0, "setting an input");
    }
    hc_log(S, Error, "%s: %s is an %s, it cannot be set", MODEL_NAME, v->name,
           v->causality == OUTPUT ? "output" : "independent variable");
    return Error;
}

Status hc_get_real(Instance *S, unsigned vr, double *value)
{
    const VariableInfo *v = lookup(S, vr, TYPES(TYPE_REAL));
    if (v == NULL) return Error;
    if (v->causality == INDEPENDENT) {
        *value = S->time;
        return OK;
    }
    if (v->causality != OUTPUT) {
        *value = S->reals[vr];
        return OK;
    }
    if (S->phase == FAILED) {
        *value = NAN;
        return require(S, 0, "reading an output");
    }
    if (S->phase == INITIALIZATION) { /* outputs from the parameters as they are now */
        Status status = model_reset(S);
        if (status > Warning) {
            *value = NAN;
            return status;
        }
    }
    return model_get_output(S, vr, value);
}

/* OK if a Real may take value: a parameter is finite (as the Python shells require) and
   within its catalogue range, each bound inclusive unless excluded; NaN fails every test. */
static Status in_range(const VariableInfo *v, double value)
{
    if (v->causality == PARAMETER && !isfinite(value)) return Error;
    if (v->has_min && !(v->min_exclusive ? value > v->min : value >= v->min)) return Error;
    if (v->has_max && !(v->max_exclusive ? value < v->max : value <= v->max)) return Error;
    if (v->integer && value != floor(value)) return Error; /* a count: a whole number */
    return OK;
}

Status hc_set_real(Instance *S, unsigned vr, double value)
{
    const VariableInfo *v = lookup(S, vr, TYPES(TYPE_REAL));
    Status status;
    char buf[32], lo[32], hi[32];
    if (v == NULL) return Error;
    if ((status = settable(S, v)) != OK) return status;
    if (in_range(v, value) != OK) {
        hc_log(S, Error, "%s: %s = %s is %s its range %c%s, %s%c (parameters.toml)", MODEL_NAME,
               v->name, hc_repr(value, buf, 32),
               v->integer && isfinite(value) && value != floor(value) ? "not a whole number in"
                                                                      : "outside",
               v->has_min && !v->min_exclusive ? '[' : '(',
               v->has_min ? hc_repr(v->min, lo, 32) : "-inf",
               v->has_max ? hc_repr(v->max, hi, 32) : "inf",
               v->has_max && !v->max_exclusive ? ']' : ')');
        return Error;
    }
    S->reals[vr] = value;
    if (v->causality == INPUT) ++S->inputs_version;
    return OK;
}

Status hc_get_integer(Instance *S, unsigned vr, int *value)
{
    const VariableInfo *v = lookup(S, vr, INTEGERS);
    if (v == NULL) return Error;
    *value = S->integers[vr];
    return OK;
}

Status hc_set_integer(Instance *S, unsigned vr, int value)
{
    const VariableInfo *v = lookup(S, vr, INTEGERS);
    Status status;
    if (v == NULL) return Error;
    if ((status = settable(S, v)) != OK) return status;
    if ((v->has_min && value < v->min) || (v->has_max && value > v->max)) {
        hc_log(S, Error, "%s: %s = %d is outside its range [%.0f, %.0f]", MODEL_NAME, v->name,
               value, v->min, v->max);
        return Error;
    }
    S->integers[vr] = value;
    return OK;
}

Status hc_get_boolean(Instance *S, unsigned vr, int *value)
{
    const VariableInfo *v = lookup(S, vr, TYPES(TYPE_BOOLEAN));
    if (v == NULL) return Error;
    *value = S->booleans[vr];
    return OK;
}

Status hc_set_boolean(Instance *S, unsigned vr, int value)
{
    const VariableInfo *v = lookup(S, vr, TYPES(TYPE_BOOLEAN));
    Status status;
    if (v == NULL) return Error;
    if ((status = settable(S, v)) != OK) return status;
    S->booleans[vr] = value != 0;
    return OK;
}

Status hc_get_string(Instance *S, unsigned vr, const char **value)
{
    const VariableInfo *v = lookup(S, vr, TYPES(TYPE_STRING));
    if (v == NULL) return Error;
    *value = S->strings[vr];
    return OK;
}

Status hc_set_string(Instance *S, unsigned vr, const char *value)
{
    const VariableInfo *v = lookup(S, vr, TYPES(TYPE_STRING));
    Status status;
    char *copy;
    if (v == NULL) return Error;
    if ((status = settable(S, v)) != OK) return status;
    if ((copy = copy_text(value)) == NULL) {
        hc_log(S, Error, "%s: out of memory", MODEL_NAME);
        return Error;
    }
    free(S->strings[vr]);
    S->strings[vr] = copy;
    return OK;
}

Status hc_do_step(Instance *S, double t, double h)
{
    Status status = require(S, IN(STEPPING), "doStep");
    if (status != OK) return status;
    if (!(h >= 0.0 && isfinite(h)) || !isfinite(t)) {
        hc_log(S, Error,
               "%s: doStep needs a finite time and a finite step >= 0, got t = %g s, "
               "step %g s",
               MODEL_NAME, t, h);
        return Error;
    }
    status = model_do_step(S, t, h);
    if (status <= Warning)
        S->time = t + h;
    else if (status >= Error)
        S->phase = FAILED;
    return status;
}

/* ---- FMU state ------------------------------------------------------------------------ */

typedef struct {
    unsigned long magic; /* checks a deserialised state belongs to this model */
    Phase phase;
    double start_time, time;
    double reals[N_VARIABLES];
    int integers[N_VARIABLES];
    int booleans[N_VARIABLES];
    unsigned long inputs_version;
    size_t string_size[N_VARIABLES]; /* strlen + 1, 0 for a non-String variable */
    char *strings[N_VARIABLES];
    /* followed by model_data_size() bytes of model data */
} State;

static unsigned long state_magic(void)
{
    /* a hash of the instantiation token: a state of another model or build is refused */
    unsigned long h = 5381;
    const char *p;
    for (p = INSTANTIATION_TOKEN; *p; ++p) h = h * 33u + (unsigned char)*p;
    return h;
}

static void *model_part(const State *state) { return (char *)state + sizeof(State); }

/* Why a state cannot be used, or NULL: every field of it checked, as a state may come from a
   file or another tool (a count or a phase out of its range would index outside the model's
   arrays or shift by more than an int holds). */
static const char *state_problem(const State *s, int with_strings, char *why, size_t size)
{
    unsigned vr;
    int phase;
    char buf[32];
    memcpy(&phase, &s->phase, sizeof phase);
    if (phase < (int)INSTANTIATED || phase > (int)FAILED) {
        snprintf(why, size, "phase %d is not a phase of an instance", phase);
        return why;
    }
    if (!isfinite(s->start_time) || !isfinite(s->time)) {
        snprintf(why, size, "the start time and time must be finite");
        return why;
    }
    for (vr = 0; vr < N_VARIABLES; ++vr) {
        const VariableInfo *v = &VARIABLES[vr];
        int string = v->type == TYPE_STRING;
        if (string != (s->string_size[vr] != 0) ||
            (with_strings && string != (s->strings[vr] != NULL))) {
            snprintf(why, size, "variable %s %s", v->name,
                     string ? "has no text" : "is not a String but has a text");
            return why;
        }
        if (v->type == TYPE_BOOLEAN && s->booleans[vr] != 0 && s->booleans[vr] != 1) {
            snprintf(why, size, "Boolean %s is %d", v->name, s->booleans[vr]);
            return why;
        }
        if (v->type == TYPE_REAL && v->causality == PARAMETER && in_range(v, s->reals[vr])) {
            snprintf(why, size, "parameter %s = %s is outside its range", v->name,
                     hc_repr(s->reals[vr], buf, sizeof buf));
            return why;
        }
        if ((v->type == TYPE_INTEGER || v->type == TYPE_ENUMERATION) &&
            ((v->has_min && s->integers[vr] < v->min) ||
             (v->has_max && s->integers[vr] > v->max))) { /* a count indexes the arrays */
            snprintf(why, size, "%s = %d is outside its range [%.0f, %.0f]", v->name,
                     s->integers[vr], v->min, v->max);
            return why;
        }
    }
    return model_check(model_part(s), why, size) ? why : NULL;
}

void hc_free_state(void *state)
{
    State *s = (State *)state;
    unsigned vr;
    if (s == NULL) return;
    for (vr = 0; vr < N_VARIABLES; ++vr) free(s->strings[vr]);
    free(s);
}

void *hc_get_state(Instance *S, void *reuse)
{
    State *s = (State *)reuse;
    unsigned vr;
    if (s != NULL && s->magic != state_magic()) { /* another FMU's state: not ours to fill */
        hc_log(S, Error, "%s: the FMU state to reuse is not a state of this model", MODEL_NAME);
        return NULL;
    }
    if (s == NULL && (s = (State *)calloc(1, sizeof(State) + model_data_size())) == NULL) {
        hc_log(S, Error, "%s: out of memory for the FMU state", MODEL_NAME);
        return NULL;
    }
    s->magic = state_magic();
    s->phase = S->phase;
    s->start_time = S->start_time;
    s->time = S->time;
    memcpy(s->reals, S->reals, sizeof s->reals);
    memcpy(s->integers, S->integers, sizeof s->integers);
    memcpy(s->booleans, S->booleans, sizeof s->booleans);
    s->inputs_version = S->inputs_version;
    for (vr = 0; vr < N_VARIABLES; ++vr) {
        free(s->strings[vr]);
        s->strings[vr] = NULL;
        s->string_size[vr] = 0;
        if (S->strings[vr] != NULL) {
            if ((s->strings[vr] = copy_text(S->strings[vr])) == NULL) {
                hc_log(S, Error, "%s: out of memory for the FMU state", MODEL_NAME);
                if (reuse == NULL) hc_free_state(s);
                return NULL;
            }
            s->string_size[vr] = strlen(S->strings[vr]) + 1;
        }
    }
    memcpy(model_part(s), S->model, model_data_size());
    return s;
}

Status hc_set_state(Instance *S, const void *state)
{
    const State *s = (const State *)state;
    char *copies[N_VARIABLES], why[256];
    unsigned vr;
    if (s == NULL || s->magic != state_magic()) {
        hc_log(S, Error, "%s: not an FMU state of this model", MODEL_NAME);
        return Error;
    }
    if (state_problem(s, 1, why, sizeof why) != NULL) {
        hc_log(S, Error, "%s: a corrupt FMU state: %s", MODEL_NAME, why);
        return Error;
    }
    for (vr = 0; vr < N_VARIABLES; ++vr) { /* copy first: on failure nothing has changed */
        copies[vr] = NULL;
        if (s->strings[vr] != NULL && (copies[vr] = copy_text(s->strings[vr])) == NULL) {
            while (vr-- > 0) free(copies[vr]);
            hc_log(S, Error, "%s: out of memory restoring the FMU state", MODEL_NAME);
            return Error;
        }
    }
    for (vr = 0; vr < N_VARIABLES; ++vr) {
        free(S->strings[vr]);
        S->strings[vr] = copies[vr];
    }
    S->phase = s->phase;
    S->start_time = s->start_time;
    S->time = s->time;
    memcpy(S->reals, s->reals, sizeof S->reals);
    memcpy(S->integers, s->integers, sizeof S->integers);
    memcpy(S->booleans, s->booleans, sizeof S->booleans);
    S->inputs_version = s->inputs_version + 1; /* output caches computed since are stale */
    memcpy(S->model, model_part(s), model_data_size());
    return OK;
}

/* serialised: the State with its string pointers zeroed, the model data, then the strings */
size_t hc_serialized_size(const void *state)
{
    const State *s = (const State *)state;
    size_t n = sizeof(State) + model_data_size();
    unsigned vr;
    for (vr = 0; vr < N_VARIABLES; ++vr) n += s->string_size[vr];
    return n;
}

Status hc_serialize(const void *state, char *buffer, size_t size)
{
    const State *s = (const State *)state;
    State *out = (State *)buffer;
    char *p = buffer + sizeof(State) + model_data_size();
    unsigned vr;
    if (s == NULL || buffer == NULL || size < hc_serialized_size(s)) return Error;
    memcpy(buffer, s, sizeof(State) + model_data_size());
    for (vr = 0; vr < N_VARIABLES; ++vr) {
        out->strings[vr] = NULL;
        if (s->string_size[vr]) {
            memcpy(p, s->strings[vr], s->string_size[vr]);
            p += s->string_size[vr];
        }
    }
    return OK;
}

void *hc_deserialize(Instance *S, const char *buffer, size_t size)
{
    State *s;
    const char *p = buffer + sizeof(State) + model_data_size();
    size_t head = sizeof(State) + model_data_size(), need = head;
    unsigned vr;
    char why[256];
    if (buffer == NULL || size < head) {
        hc_log(S, Error, "%s: a serialised FMU state of %lu bytes is too short", MODEL_NAME,
               (unsigned long)size);
        return NULL;
    }
    if ((s = (State *)malloc(head)) == NULL) return NULL;
    memcpy(s, buffer, head);
    for (vr = 0; vr < N_VARIABLES; ++vr) s->strings[vr] = NULL; /* not pointers of ours */
    if (s->magic != state_magic()) {
        hc_log(S, Error, "%s: not a serialised FMU state of this model", MODEL_NAME);
        free(s);
        return NULL;
    }
    for (vr = 0; vr < N_VARIABLES; ++vr) { /* need <= size throughout: no sum can wrap */
        if (s->string_size[vr] > size - need) break;
        need += s->string_size[vr];
    }
    if (vr < N_VARIABLES || need != size) {
        hc_log(S, Error,
               "%s: a corrupt serialised FMU state: its texts do not fill its %lu "
               "bytes",
               MODEL_NAME, (unsigned long)size);
        free(s);
        return NULL;
    }
    if (state_problem(s, 0, why, sizeof why) != NULL) {
        hc_log(S, Error, "%s: a corrupt serialised FMU state: %s", MODEL_NAME, why);
        free(s);
        return NULL;
    }
    for (vr = 0; vr < N_VARIABLES; ++vr) {
        size_t n = s->string_size[vr];
        if (!n) continue;
        if (memchr(p, '\0', n) != p + n - 1 || (s->strings[vr] = (char *)malloc(n)) == NULL) {
            hc_log(S, Error, "%s: a corrupt serialised FMU state: the text of %s", MODEL_NAME,
                   VARIABLES[vr].name);
            hc_free_state(s);
            return NULL;
        }
        memcpy(s->strings[vr], p, n);
        p += n;
    }
    return s;
}
