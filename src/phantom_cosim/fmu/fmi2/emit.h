/* The one way a message of the FMI 2.0 binaries reaches the host's logger. */
#ifndef PHANTOM_EMIT_H
#define PHANTOM_EMIT_H

#include "fmi2Functions.h"

/* Sends `text` to the host's logger (stderr when it has none); `text` may hold '%'. Messages
 * below fmi2Warning go out only while logging is on. */
void emit(const char *instance_name, const fmi2CallbackFunctions *callbacks, int logging_on, fmi2Status status,
          const char *text);

#endif
