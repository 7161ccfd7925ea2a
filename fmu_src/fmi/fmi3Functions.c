/* FMI 3.0 co-simulation front end over fmi_common.  Each function checks the state (FMI 3.0,
 * section 4.2, state machine of co-simulation without event mode: Instantiated ->
 * Initialization Mode -> Step Mode -> Terminated) and returns fmi3Error with a logged message in
 * a wrong one.  Value reference 0 is the independent variable time.  Functions of Model
 * Exchange, Scheduled Execution, clocks and configuration mode exist and refuse. */
#include "fmi_common.h" /* first: its fb_prefix.h defines FMI3_FUNCTION_PREFIX in a source FMU */

#include "fmi3Functions.h"

#include <stdlib.h>
#include <string.h>

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} front3;

static void fmi3_log(void *env, const char *instance, int status, const char *category, const char *message)
{
    front3 *f = env;
    (void)instance;
    if (f && f->log) f->log(f->env, (fmi3Status)status, category, message);
}

#define INST ((fb_instance *)c)
#define CHECK(fn, states) \
    do { if (!c) return fmi3Error; if (!fb_allowed(INST, fn, states)) return fmi3Error; } while (0)
/* (FMI 3.0.2 allows the getters in Instantiated: start values, and here what they give) */
#define GETTABLE (FBM_INSTANTIATED | FBM_INIT | FBM_STEP | FBM_TERMINATED | FBM_ERROR)
#define SETTABLE (FBM_INSTANTIATED | FBM_INIT | FBM_STEP)
#define STATEFUL (FBM_INSTANTIATED | FBM_INIT | FBM_STEP | FBM_TERMINATED | FBM_ERROR)

static fmi3Status ret(fmi3Instance c, int status) { return (fmi3Status)fb_status(INST, status); }

static fmi3Status refuse(fmi3Instance c, const char *fn, int states, const char *why)
{
    CHECK(fn, states);
    fb_log(INST, FBS_ERROR, "%s: %s", fn, why);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    CHECK("fmi3SetDebugLogging", FBM_LIVE);
    (void)nCategories;
    (void)categories;
    INST->logging_on = loggingOn != fmi3False;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateModelExchange: this FMU implements co-simulation only");
    (void)instanceName;
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                               "fmi3InstantiateScheduledExecution: this FMU implements co-simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    front3 *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->env = instanceEnvironment;
    f->log = logMessage;
    fb_instance tmp = {0};
    tmp.env = f;
    tmp.logger = fmi3_log;
    if (eventModeUsed || nRequiredIntermediateVariables) {
        if (eventModeUsed)
            fb_log(&tmp, FBS_ERROR, "fmi3InstantiateCoSimulation: eventModeUsed is true, but this FMU has no event "
                   "mode (hasEventMode is false)");
        else  /* (fmusim --record-intermediate-values asks for every output) */
            fb_log(&tmp, FBS_ERROR, "fmi3InstantiateCoSimulation: requiredIntermediateVariables lists %zu "
                   "variables, but none of this FMU's has intermediateUpdate = true (providesIntermediateUpdate "
                   "is false): pass none", nRequiredIntermediateVariables);
        free(f);
        return NULL;
    }
    /* FMI 3.0 gives a path (with a trailing separator), taken as it is; a file URI is decoded */
    char path[4096];
    if (!resourcePath || fb_resource_path(3, resourcePath, path, sizeof path)) {
        fb_log(&tmp, FBS_ERROR, "fmi3InstantiateCoSimulation: the resource path '%s' is not usable",
               resourcePath ? resourcePath : "(null)");
        free(f);
        return NULL;
    }
    fb_instance *inst = fb_instantiate(3, instanceName, path, instantiationToken, f, fmi3_log, loggingOn != fmi3False);
    if (!inst) {
        free(f);
        return NULL;
    }
    inst->front = f;
    return inst;
}

void fmi3FreeInstance(fmi3Instance c) { fb_free_instance(INST); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    CHECK("fmi3EnterInitializationMode", FBM_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    if (stopTimeDefined && !(stopTime >= startTime)) {
        fb_log(INST, FBS_ERROR, "fmi3EnterInitializationMode: stop time %g before the start time %g", stopTime,
               startTime);
        return ret(c, FBS_ERROR);
    }
    int rc = fb_setup(INST, startTime);
    if (rc == FBS_OK) rc = fb_enter_init(INST);
    if (rc == FBS_OK) INST->state = FBM_INIT;
    return ret(c, rc);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    CHECK("fmi3ExitInitializationMode", FBM_INIT);
    int rc = fb_exit_init(INST);
    if (rc == FBS_OK) INST->state = FBM_STEP;
    return ret(c, rc);
}

fmi3Status fmi3EnterEventMode(fmi3Instance c)
{
    return refuse(c, "fmi3EnterEventMode", FBM_LIVE, "this FMU has no event mode (hasEventMode is false)");
}

fmi3Status fmi3Terminate(fmi3Instance c)
{
    CHECK("fmi3Terminate", FBM_STEP);
    INST->state = FBM_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    CHECK("fmi3Reset", FBM_LIVE);
    return ret(c, fb_reset(INST));
}

/* ------------------------------------------------------------------ values */

static int scalar_counts(fmi3Instance c, const char *fn, size_t nvr, size_t nv)
{
    if (nvr == nv) return 0;
    fb_log(INST, FBS_ERROR, "%s: %zu values for %zu value references (every variable is a scalar)", fn, nv, nvr);
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nv)
{
    CHECK("fmi3GetFloat64", GETTABLE);
    if (scalar_counts(c, "fmi3GetFloat64", nvr, nv)) return ret(c, FBS_ERROR);
    return ret(c, fb_get_real(INST, vr, nvr, values));
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nv)
{
    CHECK("fmi3SetFloat64", SETTABLE);
    if (scalar_counts(c, "fmi3SetFloat64", nvr, nv)) return ret(c, FBS_ERROR);
    return ret(c, fb_set_real(INST, vr, nvr, values));
}

#define NONE(fn, states)                                                     \
    CHECK(fn, states);                                                       \
    (void)vr;                                                                \
    (void)values;                                                            \
    (void)nv;                                                                \
    if (nvr == 0) return fmi3OK;                                             \
    fb_log(INST, FBS_ERROR, "%s: the FMU has no variables of this type", fn); \
    return ret(c, FBS_ERROR);

#define GETTER(T, name) \
    fmi3Status name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nv) \
    { NONE(#name, GETTABLE) }
#define SETTER(T, name) \
    fmi3Status name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const T values[], size_t nv) \
    { NONE(#name, SETTABLE) }

GETTER(fmi3Float32, fmi3GetFloat32)
GETTER(fmi3Int8, fmi3GetInt8)
GETTER(fmi3UInt8, fmi3GetUInt8)
GETTER(fmi3Int16, fmi3GetInt16)
GETTER(fmi3UInt16, fmi3GetUInt16)
GETTER(fmi3Int32, fmi3GetInt32)
GETTER(fmi3UInt32, fmi3GetUInt32)
GETTER(fmi3Int64, fmi3GetInt64)
GETTER(fmi3UInt64, fmi3GetUInt64)
GETTER(fmi3Boolean, fmi3GetBoolean)
GETTER(fmi3String, fmi3GetString)
SETTER(fmi3Float32, fmi3SetFloat32)
SETTER(fmi3Int8, fmi3SetInt8)
SETTER(fmi3UInt8, fmi3SetUInt8)
SETTER(fmi3Int16, fmi3SetInt16)
SETTER(fmi3UInt16, fmi3SetUInt16)
SETTER(fmi3Int32, fmi3SetInt32)
SETTER(fmi3UInt32, fmi3SetUInt32)
SETTER(fmi3Int64, fmi3SetInt64)
SETTER(fmi3UInt64, fmi3SetUInt64)
SETTER(fmi3Boolean, fmi3SetBoolean)
SETTER(fmi3String, fmi3SetString)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nv)
{ (void)valueSizes; NONE("fmi3GetBinary", GETTABLE) }
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nv)
{ (void)valueSizes; NONE("fmi3SetBinary", SETTABLE) }
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{ size_t nv = 0; NONE("fmi3GetClock", GETTABLE) }
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{ size_t nv = 0; NONE("fmi3SetClock", SETTABLE) }

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return refuse(c, "fmi3GetNumberOfVariableDependencies", FBM_LIVE, "providesPerElementDependencies is false");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return refuse(c, "fmi3GetVariableDependencies", FBM_LIVE, "providesPerElementDependencies is false");
}

/* ------------------------------------------------------------------ FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK("fmi3GetFMUState", STATEFUL);
    fb_fmu_state *s = FMUState ? (fb_fmu_state *)*FMUState : NULL;
    int rc = fb_state_get(INST, FMUState ? &s : NULL);
    if (rc == FBS_OK) *FMUState = s;
    return ret(c, rc);
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState)
{
    CHECK("fmi3SetFMUState", STATEFUL);
    return ret(c, fb_state_set(INST, (const fb_fmu_state *)FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK("fmi3FreeFMUState", FBM_LIVE);
    return ret(c, fb_state_release(INST, (void **)FMUState, "fmi3FreeFMUState"));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size)
{
    CHECK("fmi3SerializedFMUStateSize", STATEFUL);
    if (!FMUState || !size) {
        fb_log(INST, FBS_ERROR, "fmi3SerializedFMUStateSize: NULL arguments");
        return ret(c, FBS_ERROR);
    }
    *size = fb_state_image_size(INST);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    CHECK("fmi3SerializeFMUState", STATEFUL);
    return ret(c, fb_state_serialize(INST, (const fb_fmu_state *)FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    CHECK("fmi3DeserializeFMUState", STATEFUL);
    fb_fmu_state *s = FMUState ? (fb_fmu_state *)*FMUState : NULL;
    int rc = fb_state_deserialize(INST, serializedState, size, FMUState ? &s : NULL);
    if (rc == FBS_OK) *FMUState = s;
    return ret(c, rc);
}

/* ------------------------------------------------------------------ derivatives */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    /* the standard partials of the declared model structure are zero in step mode
     * (dependencies=""); the response after a step is flexbeam.linear.fmu_linear's step sensitivity */
    return refuse(c, "fmi3GetDirectionalDerivative", GETTABLE, "providesDirectionalDerivatives is false (no output "
                  "depends directly on an input in step mode: the partials are zero); the response of the outputs to "
                  "the inputs over a step is what flexbeam.linearize_fmu measures");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return refuse(c, "fmi3GetAdjointDerivative", GETTABLE, "providesAdjointDerivatives is false");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nv)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nv;
    return refuse(c, "fmi3GetOutputDerivatives", GETTABLE, "maxOutputDerivativeOrder is 0");
}

/* ------------------------------------------------------------------ stepping */

fmi3Status fmi3EnterStepMode(fmi3Instance c)
{
    return refuse(c, "fmi3EnterStepMode", FBM_LIVE, "this FMU has no event mode: it is in step mode after "
                  "fmi3ExitInitializationMode");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    CHECK("fmi3DoStep", FBM_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime) {
        fb_log(INST, FBS_ERROR, "fmi3DoStep: NULL output arguments");
        return ret(c, FBS_ERROR);
    }
    int rc = fb_do_step(INST, currentCommunicationPoint, communicationStepSize);
    /* no events, never an early return; on Discard the FMU is still at the step's start */
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = INST->time;
    return ret(c, rc);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference, fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return refuse(c, "fmi3ActivateModelPartition", FBM_LIVE, "this FMU implements co-simulation only");
}

/* ------------------------------------------------------------------ not supported */

#define NOPE(fn) return refuse(c, fn, FBM_LIVE, "not supported by this co-simulation FMU")

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { NOPE("fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { NOPE("fmi3ExitConfigurationMode"); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{ (void)vr; (void)nvr; (void)intervals; (void)qualifiers; NOPE("fmi3GetIntervalDecimal"); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers; NOPE("fmi3GetIntervalFraction"); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{ (void)vr; (void)nvr; (void)shifts; NOPE("fmi3GetShiftDecimal"); }
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions; NOPE("fmi3GetShiftFraction"); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 intervals[])
{ (void)vr; (void)nvr; (void)intervals; NOPE("fmi3SetIntervalDecimal"); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions; NOPE("fmi3SetIntervalFraction"); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[])
{ (void)vr; (void)nvr; (void)shifts; NOPE("fmi3SetShiftDecimal"); }
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{ (void)vr; (void)nvr; (void)counters; (void)resolutions; NOPE("fmi3SetShiftFraction"); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { NOPE("fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    NOPE("fmi3UpdateDiscreteStates");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { NOPE("fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{ (void)noSet; (void)enterEventMode; (void)terminateSimulation; NOPE("fmi3CompletedIntegratorStep"); }
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) { (void)time; NOPE("fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx)
{ (void)x; (void)nx; NOPE("fmi3SetContinuousStates"); }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 d[], size_t nx)
{ (void)d; (void)nx; NOPE("fmi3GetContinuousStateDerivatives"); }
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 ei[], size_t n)
{ (void)ei; (void)n; NOPE("fmi3GetEventIndicators"); }
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{ (void)x; (void)nx; NOPE("fmi3GetContinuousStates"); }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{ (void)x; (void)nx; NOPE("fmi3GetNominalsOfContinuousStates"); }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { (void)n; NOPE("fmi3GetNumberOfEventIndicators"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { (void)n; NOPE("fmi3GetNumberOfContinuousStates"); }
