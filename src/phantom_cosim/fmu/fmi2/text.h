/* Texts of any length for messages, and the one way a message reaches the host's logger. */
#ifndef PHANTOM_TEXT_H
#define PHANTOM_TEXT_H

#include <stdarg.h>

#include "fmi2Functions.h"

/* A newly allocated printf-formatted text, or NULL when memory is exhausted. */
char *text_format(const char *format, ...) __attribute__((format(printf, 1, 2)));
char *text_vformat(const char *format, va_list args);

/* Sends `text` to the host's logger (stderr when it has none); `text` may hold '%'. Messages
 * below fmi2Warning go out only while logging is on. */
void emit(const char *instance_name, const fmi2CallbackFunctions *callbacks, int logging_on, fmi2Status status,
          const char *text);

/* `value` as Python's repr() writes it (the shortest text that reads back as the same double),
 * in `text`, which it returns. */
enum { FLOAT_TEXT = 48 };
const char *float_repr(double value, char text[FLOAT_TEXT]);

#endif
