/*
 * The FMI 3.0 co-simulation layer of the frame (frame.h): each fmi3* function checks its
 * instance and hands the call to frame.c, in the standard's names and types. Co-simulation
 * only, without event mode, clocks or intermediate updates; Float64, Int32 and Boolean
 * variables (the FMI 2.0 Real, Integer and Boolean of the same model), scalars only.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "frame.h"

/* the model's Integer values are fmi2Integer (int): the FMI 3 Int32 of the same width */
typedef char int32_is_fmi2_integer[sizeof(fmi3Int32) == sizeof(fmi2Integer) ? 1 : -1];

static const FrameNames NAMES = {{"fmi3InstantiateCoSimulation", "fmi3Reset",
                                  "fmi3EnterInitializationMode", "fmi3ExitInitializationMode",
                                  "fmi3Terminate", "fmi3DoStep"}};

#define ENTER(f, instance, function)                                                           \
    Frame *f = (Frame *)(instance);                                                            \
    do {                                                                                       \
        fmi2Status entered_ = frame_enter(f, function);                                        \
        if (entered_ != fmi2OK) {                                                              \
            return (fmi3Status)entered_;                                                       \
        }                                                                                      \
    } while (0)

static void log_to_host(const void *host, const char *instance, fmi2Status status,
                        const char *category, const char *message)
{
    const FrameHost *h = (const FrameHost *)host;
    fmi3LogMessageCallback log_message = (fmi3LogMessageCallback)h->fmi3.log_message;
    (void)instance; /* FMI 3.0 messages carry the host's environment instead */
    if (log_message != NULL) {
        log_message(h->fmi3.environment, (fmi3Status)status, category, message);
    }
}

static fmi3Status not_provided(fmi3Instance instance, const char *function, const char *why)
{
    ENTER(f, instance, function);
    return (fmi3Status)frame_fail(f, "%s is not provided (%s)", function, why);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    ENTER(f, instance, "fmi3SetDebugLogging");
    return (fmi3Status)frame_set_debug_logging(f, loggingOn ? fmi2True : fmi2False, nCategories,
                                               categories, "fmi3SetDebugLogging");
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    FrameHost host;
    Frame *f;
    (void)earlyReturnAllowed; /* a step never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    memset(&host, 0, sizeof host);
    host.fmi3.environment = instanceEnvironment;
    host.fmi3.log_message = (void (*)(void))logMessage;
    if (eventModeUsed || nRequiredIntermediateVariables > 0) {
        if (logMessage != NULL) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       eventModeUsed ? "fmi3InstantiateCoSimulation: the FMU has no event mode "
                                       "(hasEventMode = false)"
                                     : "fmi3InstantiateCoSimulation: the FMU provides no "
                                       "intermediate variables");
        }
        return NULL;
    }
    /* resourcePath is a local folder (FMI 3.0, 2.3.1), not a URI */
    f = frame_instantiate(instanceName, 1, instantiationToken, resourcePath, resourcePath,
                          log_to_host, &host, &NAMES, visible ? fmi2True : fmi2False,
                          loggingOn ? fmi2True : fmi2False);
    return f;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn;
    if (logMessage != NULL) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "this is a co-simulation FMU only: model exchange is not provided");
    }
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage != NULL) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "this is a co-simulation FMU only: scheduled execution is not provided");
    }
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    frame_free((Frame *)instance); /* NULL, made up or already freed: nothing happens */
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmi2Status st;
    ENTER(f, instance, "fmi3EnterInitializationMode");
    st = frame_setup_experiment(f, toleranceDefined ? fmi2True : fmi2False, tolerance,
                                startTime, stopTimeDefined ? fmi2True : fmi2False, stopTime,
                                "fmi3EnterInitializationMode");
    if (st > fmi2Warning) {
        return (fmi3Status)st;
    }
    return (fmi3Status)frame_enter_initialization(f, "fmi3EnterInitializationMode");
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    ENTER(f, instance, "fmi3ExitInitializationMode");
    return (fmi3Status)frame_exit_initialization(f, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    ENTER(f, instance, "fmi3Terminate");
    return (fmi3Status)frame_terminate(f, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    ENTER(f, instance, "fmi3Reset");
    return (fmi3Status)frame_reset(f);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EnterEventMode", "hasEventMode = false");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EnterStepMode", "no event mode: the instance is in "
                        "step mode after fmi3ExitInitializationMode");
}

/* ------------------------------------------------------------------ values */
static int scalars(Frame *f, size_t nvr, size_t n_values, const char *function)
{
    if (nvr != n_values) {
        frame_fail(f, "%s: %u values for %u value references (the variables are scalars)",
                   function, (unsigned)n_values, (unsigned)nvr);
        return 0;
    }
    return 1;
}

/* The independent variable (time) follows the model's table: its value is the frame's time. */
#define VR_TIME ((fmi3ValueReference)FRAME_MODEL.n_vars)

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    fmi2Status st = fmi2OK;
    size_t i;
    ENTER(f, instance, "fmi3GetFloat64");
    if (!scalars(f, nvr, nValues, "fmi3GetFloat64")) {
        return fmi3Error;
    }
    for (i = 0; vr != NULL && values != NULL && i < nvr && vr[i] != VR_TIME; i++) {
    }
    if (vr == NULL || values == NULL || i == nvr) { /* no time among them */
        return (fmi3Status)frame_get(f, TYPE_REAL, vr, nvr, values, "fmi3GetFloat64");
    }
    for (i = 0; i < nvr && st <= fmi2Warning; i++) {
        if (vr[i] == VR_TIME) {
            values[i] = f->time;
        } else {
            st = frame_get(f, TYPE_REAL, vr + i, 1, values + i, "fmi3GetFloat64");
        }
    }
    return (fmi3Status)st;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    size_t i;
    ENTER(f, instance, "fmi3SetFloat64");
    if (!scalars(f, nvr, nValues, "fmi3SetFloat64")) {
        return fmi3Error;
    }
    for (i = 0; vr != NULL && i < nvr; i++) {
        if (vr[i] == VR_TIME) {
            return (fmi3Status)frame_fail(f, "%s", "fmi3SetFloat64: time is the independent "
                                          "variable: it cannot be set");
        }
    }
    return (fmi3Status)frame_set(f, TYPE_REAL, vr, nvr, values, "fmi3SetFloat64");
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    ENTER(f, instance, "fmi3GetInt32");
    if (!scalars(f, nvr, nValues, "fmi3GetInt32")) {
        return fmi3Error;
    }
    return (fmi3Status)frame_get(f, TYPE_INTEGER, vr, nvr, values, "fmi3GetInt32");
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    ENTER(f, instance, "fmi3SetInt32");
    if (!scalars(f, nvr, nValues, "fmi3SetInt32")) {
        return fmi3Error;
    }
    return (fmi3Status)frame_set(f, TYPE_INTEGER, vr, nvr, values, "fmi3SetInt32");
}

/* fmi3Boolean is C's bool, the frame's fmi2Boolean an int: converted through a copy. */
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
{
    fmi2Boolean *copy;
    fmi2Status st;
    size_t i;
    ENTER(f, instance, "fmi3GetBoolean");
    if (!scalars(f, nvr, nValues, "fmi3GetBoolean")) {
        return fmi3Error;
    }
    if (nvr > 0 && values == NULL) {
        return (fmi3Status)frame_get(f, TYPE_BOOLEAN, vr, nvr, NULL, "fmi3GetBoolean");
    }
    if ((copy = (fmi2Boolean *)calloc(nvr > 0 ? nvr : 1, sizeof *copy)) == NULL) {
        return (fmi3Status)frame_fail(f, "%s", "fmi3GetBoolean: out of memory");
    }
    st = frame_get(f, TYPE_BOOLEAN, vr, nvr, copy, "fmi3GetBoolean");
    for (i = 0; st <= fmi2Warning && i < nvr; i++) {
        values[i] = copy[i] ? fmi3True : fmi3False;
    }
    free(copy);
    return (fmi3Status)st;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    fmi2Boolean *copy;
    fmi2Status st;
    size_t i;
    ENTER(f, instance, "fmi3SetBoolean");
    if (!scalars(f, nvr, nValues, "fmi3SetBoolean")) {
        return fmi3Error;
    }
    if (nvr > 0 && values == NULL) {
        return (fmi3Status)frame_set(f, TYPE_BOOLEAN, vr, nvr, NULL, "fmi3SetBoolean");
    }
    if ((copy = (fmi2Boolean *)calloc(nvr > 0 ? nvr : 1, sizeof *copy)) == NULL) {
        return (fmi3Status)frame_fail(f, "%s", "fmi3SetBoolean: out of memory");
    }
    for (i = 0; i < nvr; i++) { /* any byte but 0 is true, also one a host left at 2 */
        copy[i] = ((const unsigned char *)values)[i] != 0 ? fmi2True : fmi2False;
    }
    st = frame_set(f, TYPE_BOOLEAN, vr, nvr, copy, "fmi3SetBoolean");
    free(copy);
    return (fmi3Status)st;
}

/* Types the model has no variables of: every value reference is refused by the frame. */
#define NO_SUCH_TYPE(get, set, ctype)                                                          \
    fmi3Status get(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,           \
                   ctype values[], size_t nValues)                                             \
    {                                                                                          \
        ENTER(f, instance, #get);                                                              \
        (void)values;                                                                          \
        (void)nValues;                                                                         \
        return nvr == 0     ? fmi3OK                                                           \
               : vr == NULL ? (fmi3Status)frame_fail(f, "%s: NULL value-reference array", #get) \
                            : (fmi3Status)frame_fail(f, "%s: no variable of this type with "   \
                                                     "value reference %u", #get,               \
                                                     (unsigned)vr[0]);                         \
    }                                                                                          \
    fmi3Status set(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,           \
                   const ctype values[], size_t nValues)                                       \
    {                                                                                          \
        ENTER(f, instance, #set);                                                              \
        (void)values;                                                                          \
        (void)nValues;                                                                         \
        return nvr == 0     ? fmi3OK                                                           \
               : vr == NULL ? (fmi3Status)frame_fail(f, "%s: NULL value-reference array", #set) \
                            : (fmi3Status)frame_fail(f, "%s: no variable of this type with "   \
                                                     "value reference %u", #set,               \
                                                     (unsigned)vr[0]);                         \
    }

NO_SUCH_TYPE(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32)
NO_SUCH_TYPE(fmi3GetInt8, fmi3SetInt8, fmi3Int8)
NO_SUCH_TYPE(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8)
NO_SUCH_TYPE(fmi3GetInt16, fmi3SetInt16, fmi3Int16)
NO_SUCH_TYPE(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16)
NO_SUCH_TYPE(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32)
NO_SUCH_TYPE(fmi3GetInt64, fmi3SetInt64, fmi3Int64)
NO_SUCH_TYPE(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64)
NO_SUCH_TYPE(fmi3GetString, fmi3SetString, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)valueSizes; (void)values; (void)nValues;
    return not_provided(instance, "fmi3GetBinary", "no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)vr; (void)nvr; (void)valueSizes; (void)values; (void)nValues;
    return not_provided(instance, "fmi3SetBinary", "no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)vr; (void)nvr; (void)values;
    return not_provided(instance, "fmi3GetClock", "no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)vr; (void)nvr; (void)values;
    return not_provided(instance, "fmi3SetClock", "no clocks");
}

/* ------------------------------------------------------------------ stepping */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    fmi2Status st;
    ENTER(f, instance, "fmi3DoStep");
    st = frame_do_step(f, currentCommunicationPoint, communicationStepSize,
                       noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    if (eventHandlingNeeded != NULL) {
        *eventHandlingNeeded = fmi3False;
    }
    if (terminateSimulation != NULL) {
        *terminateSimulation = fmi3False; /* the FMU never asks the host to stop */
    }
    if (earlyReturn != NULL) {
        *earlyReturn = fmi3False;
    }
    if (lastSuccessfulTime != NULL) {
        *lastSuccessfulTime = f->time;
    }
    return (fmi3Status)st;
}

/* ------------------------------------------------------------------ FMU states */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER(f, instance, "fmi3GetFMUState");
    return (fmi3Status)frame_get_state(f, FMUState, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    ENTER(f, instance, "fmi3SetFMUState");
    return (fmi3Status)frame_set_state(f, FMUState, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER(f, instance, "fmi3FreeFMUState");
    return (fmi3Status)frame_free_state(f, FMUState, "fmi3FreeFMUState");
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size)
{
    ENTER(f, instance, "fmi3SerializedFMUStateSize");
    return (fmi3Status)frame_state_size(f, FMUState, size, "fmi3SerializedFMUStateSize");
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    ENTER(f, instance, "fmi3SerializeFMUState");
    return (fmi3Status)frame_serialize(f, FMUState, serializedState, size,
                                       "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    ENTER(f, instance, "fmi3DeserializeFMUState");
    return (fmi3Status)frame_deserialize(f, serializedState, size, FMUState,
                                         "fmi3DeserializeFMUState");
}

/* ------------------------------------------------------------------ not provided */
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return not_provided(instance, "fmi3GetNumberOfVariableDependencies",
                        "the dependencies are in the modelDescription's ModelStructure");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return not_provided(instance, "fmi3GetVariableDependencies",
                        "the dependencies are in the modelDescription's ModelStructure");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return not_provided(instance, "fmi3GetDirectionalDerivative",
                        "providesDirectionalDerivatives = false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return not_provided(instance, "fmi3GetAdjointDerivative",
                        "providesAdjointDerivatives = false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return not_provided(instance, "fmi3GetIntervalDecimal", "no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return not_provided(instance, "fmi3GetIntervalFraction", "no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return not_provided(instance, "fmi3GetShiftDecimal", "no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return not_provided(instance, "fmi3GetShiftFraction", "no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{
    (void)vr; (void)nvr; (void)intervals;
    return not_provided(instance, "fmi3SetIntervalDecimal", "no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return not_provided(instance, "fmi3SetIntervalFraction", "no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr; (void)nvr; (void)shifts;
    return not_provided(instance, "fmi3SetShiftDecimal", "no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return not_provided(instance, "fmi3SetShiftFraction", "no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EvaluateDiscreteStates", "hasEventMode = false");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged; (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined; (void)nextEventTime;
    return not_provided(instance, "fmi3UpdateDiscreteStates", "hasEventMode = false");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return not_provided(instance, "fmi3EnterContinuousTimeMode", "co-simulation only");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return not_provided(instance, "fmi3CompletedIntegratorStep", "co-simulation only");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return not_provided(instance, "fmi3SetTime", "co-simulation only");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return not_provided(instance, "fmi3SetContinuousStates", "co-simulation only");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives; (void)nContinuousStates;
    return not_provided(instance, "fmi3GetContinuousStateDerivatives", "co-simulation only");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    (void)eventIndicators; (void)nEventIndicators;
    return not_provided(instance, "fmi3GetEventIndicators", "co-simulation only");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates; (void)nContinuousStates;
    return not_provided(instance, "fmi3GetContinuousStates", "co-simulation only");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    (void)nominals; (void)nContinuousStates;
    return not_provided(instance, "fmi3GetNominalsOfContinuousStates", "co-simulation only");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return not_provided(instance, "fmi3GetNumberOfEventIndicators", "co-simulation only");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return not_provided(instance, "fmi3GetNumberOfContinuousStates", "co-simulation only");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return not_provided(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return not_provided(instance, "fmi3ActivateModelPartition", "co-simulation only");
}
