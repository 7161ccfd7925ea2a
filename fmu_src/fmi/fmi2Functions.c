/* FMI 2.0 co-simulation front end over fmi_common (the model and the state machine's states).
 * Each function checks that it may be called in the instance's state (FMI 2.0.4, section
 * 4.2.4, state machine of a co-simulation slave) and returns fmi2Error with a logged message
 * otherwise.  Model Exchange functions exist (importers resolve every symbol) and refuse. */
#include "fmi_common.h" /* first: its fb_prefix.h defines FMI2_FUNCTION_PREFIX in a source FMU */

#include "fmi2Functions.h"

#include <stdlib.h>
#include <string.h>

typedef struct {
    fmi2CallbackFunctions cb;
} front2;

static void fmi2_log(void *env, const char *instance, int status, const char *category, const char *message)
{
    front2 *f = env;
    if (!f || !f->cb.logger) return;
    /* the message is a format string for the importer: escape '%' */
    char buf[2048];
    size_t k = 0;
    for (const char *p = message; *p && k + 2 < sizeof buf; p++) {
        if (*p == '%') buf[k++] = '%';
        buf[k++] = *p;
    }
    buf[k] = '\0';
    f->cb.logger(f->cb.componentEnvironment, instance, (fmi2Status)status, category, buf);
}

#define INST ((fb_instance *)c)
#define CHECK(fn, states) \
    do { if (!c) return fmi2Error; if (!fb_allowed(INST, fn, states)) return fmi2Error; } while (0)
#define GETTABLE (FBM_INIT | FBM_STEP | FBM_STEP_FAILED | FBM_TERMINATED | FBM_ERROR)
#define SETTABLE (FBM_INSTANTIATED | FBM_INIT | FBM_STEP)
#define STATEFUL (FBM_INSTANTIATED | FBM_INIT | FBM_STEP | FBM_STEP_FAILED | FBM_TERMINATED | FBM_ERROR)
/* providesDirectionalDerivative is false: the standard partials of the declared model structure
 * are zero in step mode (dependencies="": no output depends directly on an input), and the
 * response after a step is another quantity, the step sensitivity of flexbeam.linear.fmu_linear */
#define DD_REFUSED "providesDirectionalDerivative is false (no output depends directly on an input in step mode: " \
    "the partials are zero); the response of the outputs to the inputs over a step is what " \
    "flexbeam.linearize_fmu measures"

static fmi2Status ret(fmi2Component c, int status) { return (fmi2Status)fb_status(INST, status); }

static fmi2Status refuse(fmi2Component c, const char *fn, int states, const char *why)
{
    CHECK(fn, states);
    fb_log(INST, FBS_ERROR, "%s: %s", fn, why);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    CHECK("fmi2SetDebugLogging", FBM_LIVE);
    (void)nCategories;
    (void)categories;
    INST->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    front2 *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    if (functions) f->cb = *functions;
    fb_instance tmp = {0};   /* for messages before the instance exists */
    tmp.env = f;
    tmp.logger = fmi2_log;
    tmp.name = (char *)(instanceName ? instanceName : "");
    if (fmuType != fmi2CoSimulation) {
        fb_log(&tmp, FBS_ERROR, "fmi2Instantiate: this FMU implements co-simulation only");
        free(f);
        return NULL;
    }
    char path[4096];
    if (!fmuResourceLocation || fb_resource_path(2, fmuResourceLocation, path, sizeof path)) {
        fb_log(&tmp, FBS_ERROR, "fmi2Instantiate: the resource location '%s' is not a local file URI",
               fmuResourceLocation ? fmuResourceLocation : "(null)");
        free(f);
        return NULL;
    }
    fb_instance *inst = fb_instantiate(2, instanceName, path, fmuGUID, f, fmi2_log, loggingOn != fmi2False);
    if (!inst) {
        free(f);
        return NULL;
    }
    inst->front = f;
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    fb_free_instance(INST);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECK("fmi2SetupExperiment", FBM_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    if (stopTimeDefined && !(stopTime >= startTime)) {
        fb_log(INST, FBS_ERROR, "fmi2SetupExperiment: stop time %g before the start time %g", stopTime, startTime);
        return ret(c, FBS_ERROR);
    }
    return ret(c, fb_setup(INST, startTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK("fmi2EnterInitializationMode", FBM_INSTANTIATED);
    int rc = fb_enter_init(INST);
    if (rc == FBS_OK) INST->state = FBM_INIT;
    return ret(c, rc);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK("fmi2ExitInitializationMode", FBM_INIT);
    int rc = fb_exit_init(INST);
    if (rc == FBS_OK) INST->state = FBM_STEP;
    return ret(c, rc);
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK("fmi2Terminate", FBM_STEP | FBM_STEP_FAILED);
    INST->state = FBM_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK("fmi2Reset", FBM_LIVE);
    return ret(c, fb_reset(INST));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    CHECK("fmi2GetReal", GETTABLE);
    return ret(c, fb_get_real(INST, vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    CHECK("fmi2SetReal", SETTABLE);
    return ret(c, fb_set_real(INST, vr, nvr, value));
}

#define NO_VARIABLES(fn, states)                                                           \
    CHECK(fn, states);                                                                     \
    (void)vr;                                                                              \
    (void)value;                                                                           \
    if (nvr == 0) return fmi2OK;                                                           \
    fb_log(INST, FBS_ERROR, "%s: the FMU has no variables of this type", fn);              \
    return ret(c, FBS_ERROR);

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{ NO_VARIABLES("fmi2GetInteger", GETTABLE) }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{ NO_VARIABLES("fmi2GetBoolean", GETTABLE) }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{ NO_VARIABLES("fmi2GetString", GETTABLE) }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{ NO_VARIABLES("fmi2SetInteger", SETTABLE) }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{ NO_VARIABLES("fmi2SetBoolean", SETTABLE) }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{ NO_VARIABLES("fmi2SetString", SETTABLE) }

/* ------------------------------------------------------------------ FMU state */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK("fmi2GetFMUstate", STATEFUL);
    fb_fmu_state *s = FMUstate ? (fb_fmu_state *)*FMUstate : NULL;
    int rc = fb_state_get(INST, FMUstate ? &s : NULL);
    if (rc == FBS_OK) *FMUstate = s;
    return ret(c, rc);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK("fmi2SetFMUstate", STATEFUL);
    return ret(c, fb_state_set(INST, (const fb_fmu_state *)FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK("fmi2FreeFMUstate", FBM_LIVE);
    return ret(c, fb_state_release(INST, (void **)FMUstate, "fmi2FreeFMUstate"));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    CHECK("fmi2SerializedFMUstateSize", STATEFUL);
    if (!FMUstate || !size) {
        fb_log(INST, FBS_ERROR, "fmi2SerializedFMUstateSize: NULL arguments");
        return ret(c, FBS_ERROR);
    }
    *size = fb_state_image_size(INST);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    CHECK("fmi2SerializeFMUstate", STATEFUL);
    return ret(c, fb_state_serialize(INST, (const fb_fmu_state *)FMUstate, (unsigned char *)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    CHECK("fmi2DeSerializeFMUstate", STATEFUL);
    fb_fmu_state *s = FMUstate ? (fb_fmu_state *)*FMUstate : NULL;
    int rc = fb_state_deserialize(INST, (const unsigned char *)serializedState, size, FMUstate ? &s : NULL);
    if (rc == FBS_OK) *FMUstate = s;
    return ret(c, rc);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return refuse(c, "fmi2GetDirectionalDerivative", GETTABLE, DD_REFUSED);
}

/* ------------------------------------------------------------------ co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return refuse(c, "fmi2SetRealInputDerivatives", SETTABLE, "canInterpolateInputs is false: inputs are held");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    return refuse(c, "fmi2GetRealOutputDerivatives", GETTABLE, "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    CHECK("fmi2DoStep", FBM_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    int rc = fb_do_step(INST, currentCommunicationPoint, communicationStepSize);
    if (rc == FBS_DISCARD) INST->state = FBM_STEP_FAILED;
    return ret(c, rc);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return refuse(c, "fmi2CancelStep", 0, "no asynchronous step is pending");
}

#define STATUS_STATES (FBM_STEP | FBM_STEP_FAILED | FBM_TERMINATED)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK("fmi2GetStatus", STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;  /* fmi2DoStepStatus only after fmi2Pending, which never happens */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK("fmi2GetRealStatus", STATUS_STATES);
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = INST->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK("fmi2GetIntegerStatus", STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK("fmi2GetBooleanStatus", STATUS_STATES);
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False;  /* the slave never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    CHECK("fmi2GetStringStatus", STATUS_STATES);
    (void)s;
    (void)value;
    return fmi2Discard;
}

/* ------------------------------------------------------------------ model exchange: refused */

#define ME_ONLY(fn) return refuse(c, fn, FBM_LIVE, "this FMU implements co-simulation only")

fmi2Status fmi2EnterEventMode(fmi2Component c) { ME_ONLY("fmi2EnterEventMode"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) { (void)info; ME_ONLY("fmi2NewDiscreteStates"); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ME_ONLY("fmi2EnterContinuousTimeMode"); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{ (void)noSet; (void)enterEventMode; (void)terminateSimulation; ME_ONLY("fmi2CompletedIntegratorStep"); }
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { (void)time; ME_ONLY("fmi2SetTime"); }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{ (void)x; (void)nx; ME_ONLY("fmi2SetContinuousStates"); }
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{ (void)derivatives; (void)nx; ME_ONLY("fmi2GetDerivatives"); }
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{ (void)eventIndicators; (void)ni; ME_ONLY("fmi2GetEventIndicators"); }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{ (void)x; (void)nx; ME_ONLY("fmi2GetContinuousStates"); }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{ (void)x_nominal; (void)nx; ME_ONLY("fmi2GetNominalsOfContinuousStates"); }
