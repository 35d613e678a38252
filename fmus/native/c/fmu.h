/*
 * What a native block's model file and the FMI glue share (the Reference-FMUs pattern): the
 * model code (penstock_turbine.c, governor_servo.c, shafting.c, ...) sees only this header and
 * never the FMI version; fmi2_functions.c or fmi3_functions.c turns it into an FMI 2.0 or 3.0
 * co-simulation binary, fmu_instance.c holds the variables, the phases and the FMU state.
 *
 * The generated config.h (hydrocosim.fmus.native.generate, from parameters.toml and
 * fmus/interface.py) names the model, its instantiation token and every variable with the
 * value reference, type, causality, start value and range of the pythonfmu FMU of the block.
 */
#ifndef HC_FMU_H
#define HC_FMU_H

#include <stddef.h>

typedef enum {
    OK = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4
} Status; /* = fmi2/3Status */

/* TYPE_INTEGER: FMI 2.0 Integer, FMI 3.0 Int32; TYPE_ENUMERATION: FMI 2.0 Enumeration (set as
   Integer), FMI 3.0 Enumeration (set as Int64) */
typedef enum {
    TYPE_REAL,
    TYPE_BOOLEAN,
    TYPE_STRING,
    TYPE_INTEGER,
    TYPE_ENUMERATION
} VariableType;
typedef enum { PARAMETER, INPUT, OUTPUT, INDEPENDENT } Causality;

/* One row per value reference of FMI 2.0's view: an array's elements are rows of their own
   (name[1], name[2], ...); FMI 3.0 gives the array the value reference of its first element,
   where `values` is the array's size (0 at its other elements, 1 for a scalar). */
typedef struct {
    const char *name;
    VariableType type;
    Causality causality;
    double start; /* Real, Integer and Enumeration parameters and inputs */
    int boolean_start;
    const char *string_start;
    int has_min, has_max;
    double min, max;                  /* Integer and Enumeration: whole numbers */
    int min_exclusive, max_exclusive; /* the bound itself refused (a mass: > 0) */
    int integer;                      /* a count: whole numbers only (N_p) */
    int values;                       /* values at this value reference (FMI 3.0 arrays) */
} VariableInfo;

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED } Phase;

#include "config.h"
#include "hc_kernel.h"

extern const VariableInfo VARIABLES[N_VARIABLES];

typedef struct Instance Instance;
typedef void (*AnyFunction)(void);
typedef void (*LogFunction)(Instance *S, Status status, const char *category, const char *text);

struct Instance {
    char *name;
    LogFunction log;          /* the glue's adapter to the importer's logger */
    AnyFunction log_callback; /* the importer's logger (cast back by the glue) */
    void *log_environment;    /* the importer's environment pointer */
    int logging_on;
    Phase phase;
    double start_time, time;
    double reals[N_VARIABLES]; /* by value reference: parameters and inputs */
    int integers[N_VARIABLES]; /* Integer and Enumeration parameters */
    int booleans[N_VARIABLES];
    char *strings[N_VARIABLES];
    unsigned long inputs_version; /* changes with every input set (output caches) */
    void *model;                  /* the model's data: plain data, model_data_size() bytes */
    char *resources;              /* the resources folder as a path ending in '/', or NULL */
    void *resource_data;          /* what the model read from it (not in the FMU state) */
    void (*free_resource_data)(void *);
};

/* ---- provided by the model file ------------------------------------------------------- */
size_t model_data_size(void);
/* (Re)build the block from the parameters: the shells' _reset (instantiation, entering and
   leaving initialisation mode, and before each output read while initialising) */
Status model_reset(Instance *S);
/* An output: NaN and a logged warning (status Warning) where the model is undefined */
Status model_get_output(Instance *S, unsigned vr, double *value);
/* Advance from t by h with the inputs held: Discard where the Python shell returns False,
   Error where it raises, a message logged either way */
Status model_do_step(Instance *S, double t, double h);
/* 0 if model data taken from an FMU state (deserialised, or handed back by the importer) can
   be used: every count within its capacity, every switch 0 or 1; else 1 and why */
int model_check(const void *model, char *why, size_t size);

/* ---- provided by fmu_instance.c for the model and the glue ---------------------------- */
void hc_log(Instance *S, Status status, const char *fmt, ...);

/* resources: the resources folder as a native path (FMI 3.0 resourcePath), or NULL */
Instance *hc_instantiate(const char *name, const char *token, const char *resources,
                         LogFunction log, AnyFunction callback, void *environment,
                         int logging_on);
/* The characteristic table of the FMU's resources (read once per instance, kept in
   S->resource_data); NULL with the reason logged (status Error) if it is missing or malformed */
const HcSuter *hc_instance_table(Instance *S, const char *block);
/* The path of an FMI 2.0 fmuResourceLocation (a file: URI), malloc'd; NULL if it is not a
   file: URI (or NULL) */
char *hc_resource_path_from_uri(const char *uri);
void hc_free_instance(Instance *S);
Status hc_enter_initialization(Instance *S, double start_time);
Status hc_exit_initialization(Instance *S);
Status hc_terminate(Instance *S);
Status hc_reset(Instance *S);
Status hc_get_real(Instance *S, unsigned vr, double *value);
Status hc_set_real(Instance *S, unsigned vr, double value);
Status hc_get_integer(Instance *S, unsigned vr, int *value);
Status hc_set_integer(Instance *S, unsigned vr, int value);
/* the number of values the FMI functions take at value reference vr of a variable of one of
   the types in `types` (a mask of 1 << VariableType): 0, with an error logged, if none */
size_t hc_values_at(Instance *S, unsigned vr, unsigned types, const char *function);
Status hc_get_boolean(Instance *S, unsigned vr, int *value);
Status hc_set_boolean(Instance *S, unsigned vr, int value);
Status hc_get_string(Instance *S, unsigned vr, const char **value);
Status hc_set_string(Instance *S, unsigned vr, const char *value);
Status hc_do_step(Instance *S, double t, double h);
/* FMU state: a copy of the variables, the phase and the model data */
void *hc_get_state(Instance *S, void *reuse);
Status hc_set_state(Instance *S, const void *state);
void hc_free_state(void *state);
size_t hc_serialized_size(const void *state);
Status hc_serialize(const void *state, char *buffer, size_t size);
void *hc_deserialize(Instance *S, const char *buffer, size_t size);

#endif
