/*
 * The FMI 2.0 co-simulation layer of the frame (frame.h): each fmi2* function checks its
 * instance and hands the call to frame.c, in the standard's names.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "frame.h"

static const FrameNames NAMES = {{"fmi2Instantiate", "fmi2Reset", "fmi2EnterInitializationMode",
                                  "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2DoStep"}};

/* A live instance that the model lets go on, or return its status. */
#define ENTER(f, comp, function)                                                               \
    Frame *f = (Frame *)(comp);                                                                \
    do {                                                                                       \
        fmi2Status entered_ = frame_enter(f, function);                                        \
        if (entered_ != fmi2OK) {                                                              \
            return entered_;                                                                   \
        }                                                                                      \
    } while (0)

static void log_to_host(const void *host, const char *instance, fmi2Status status,
                        const char *category, const char *message)
{
    const fmi2CallbackFunctions *cb = &((const FrameHost *)host)->fmi2;
    if (cb->logger != NULL) {
        cb->logger(cb->componentEnvironment, instance, status, category, "%s", message);
    }
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    ENTER(f, c, "fmi2SetDebugLogging");
    return frame_set_debug_logging(f, loggingOn, nCategories, categories, "fmi2SetDebugLogging");
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    FrameHost host;
    char *folder;
    Frame *f;
    if (functions == NULL) {
        return NULL;
    }
    memset(&host, 0, sizeof host);
    host.fmi2 = *functions;
    folder = frame_resource_folder(fmuResourceLocation);
    f = frame_instantiate(instanceName, fmuType == fmi2CoSimulation, fmuGUID, folder,
                          fmuResourceLocation, log_to_host, &host, &NAMES, visible, loggingOn);
    free(folder);
    return f;
}

void fmi2FreeInstance(fmi2Component c)
{
    frame_free((Frame *)c); /* NULL, made up or already freed: nothing happens */
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ENTER(f, c, "fmi2SetupExperiment");
    return frame_setup_experiment(f, toleranceDefined, tolerance, startTime, stopTimeDefined,
                                  stopTime, "fmi2SetupExperiment");
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER(f, c, "fmi2EnterInitializationMode");
    return frame_enter_initialization(f, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ENTER(f, c, "fmi2ExitInitializationMode");
    return frame_exit_initialization(f, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER(f, c, "fmi2Terminate");
    return frame_terminate(f, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ENTER(f, c, "fmi2Reset");
    return frame_reset(f);
}

#define GETTER(name, ctype, type)                                                              \
    fmi2Status name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, ctype value[]) \
    {                                                                                          \
        ENTER(f, c, #name);                                                                    \
        return frame_get(f, type, vr, nvr, value, #name);                                      \
    }
#define SETTER(name, ctype, type)                                                              \
    fmi2Status name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,                \
                    const ctype value[])                                                       \
    {                                                                                          \
        ENTER(f, c, #name);                                                                    \
        return frame_set(f, type, vr, nvr, value, #name);                                      \
    }

GETTER(fmi2GetReal, fmi2Real, TYPE_REAL)
GETTER(fmi2GetInteger, fmi2Integer, TYPE_INTEGER)
GETTER(fmi2GetBoolean, fmi2Boolean, TYPE_BOOLEAN)
GETTER(fmi2GetString, fmi2String, TYPE_STRING)
SETTER(fmi2SetReal, fmi2Real, TYPE_REAL)
SETTER(fmi2SetInteger, fmi2Integer, TYPE_INTEGER)
SETTER(fmi2SetBoolean, fmi2Boolean, TYPE_BOOLEAN)
SETTER(fmi2SetString, fmi2String, TYPE_STRING)

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    ENTER(f, c, "fmi2DoStep");
    return frame_do_step(f, currentCommunicationPoint, communicationStepSize,
                         noSetFMUStatePriorToCurrentPoint);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    ENTER(f, c, "fmi2CancelStep");
    return frame_fail(f, "%s", "fmi2CancelStep: doStep runs synchronously, there is no step to "
                      "cancel");
}

/* ------------------------------------------------------------------ FMU states */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    ENTER(f, c, "fmi2GetFMUstate");
    return frame_get_state(f, state, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    ENTER(f, c, "fmi2SetFMUstate");
    return frame_set_state(f, state, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    ENTER(f, c, "fmi2FreeFMUstate");
    return frame_free_state(f, state, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    ENTER(f, c, "fmi2SerializedFMUstateSize");
    return frame_state_size(f, state, size, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    ENTER(f, c, "fmi2SerializeFMUstate");
    return frame_serialize(f, state, (unsigned char *)bytes, size, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    ENTER(f, c, "fmi2DeSerializeFMUstate");
    return frame_deserialize(f, (const unsigned char *)bytes, size, state,
                             "fmi2DeSerializeFMUstate");
}

/* ------------------------------------------------------------------ not provided */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    ENTER(f, c, "fmi2GetDirectionalDerivative");
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return frame_fail(f, "%s", "fmi2GetDirectionalDerivative is not provided "
                      "(providesDirectionalDerivative = false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    ENTER(f, c, "fmi2SetRealInputDerivatives");
    (void)vr; (void)nvr; (void)order; (void)value;
    return frame_fail(f, "%s", "fmi2SetRealInputDerivatives is not provided "
                      "(canInterpolateInputs = false: inputs are held over each step)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    ENTER(f, c, "fmi2GetRealOutputDerivatives");
    (void)vr; (void)nvr; (void)order; (void)value;
    return frame_fail(f, "%s", "fmi2GetRealOutputDerivatives is not provided "
                      "(maxOutputDerivativeOrder = 0)");
}

static fmi2Status no_status(Frame *f, const char *function)
{
    frame_log(f, fmi2Discard, "%s: no such status (doStep runs synchronously)", function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    ENTER(f, c, "fmi2GetStatus");
    (void)s;
    (void)value;
    return no_status(f, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER(f, c, "fmi2GetRealStatus");
    if (value == NULL) {
        return frame_fail(f, "%s", "fmi2GetRealStatus: NULL value pointer");
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = f->time;
        return fmi2OK;
    }
    return no_status(f, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    ENTER(f, c, "fmi2GetIntegerStatus");
    (void)s;
    (void)value;
    return no_status(f, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ENTER(f, c, "fmi2GetBooleanStatus");
    if (value == NULL) {
        return frame_fail(f, "%s", "fmi2GetBooleanStatus: NULL value pointer");
    }
    if (s == fmi2Terminated) {
        *value = fmi2False; /* the FMU never asks the host to stop */
        return fmi2OK;
    }
    return no_status(f, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    ENTER(f, c, "fmi2GetStringStatus");
    (void)s;
    (void)value;
    return no_status(f, "fmi2GetStringStatus");
}
