/* Texts of any length for messages, and numbers written as Python writes them. */
#ifndef PHANTOM_TEXT_H
#define PHANTOM_TEXT_H

#include <stdarg.h>

/* A newly allocated printf-formatted text, or NULL when memory is exhausted. */
char *text_format(const char *format, ...) __attribute__((format(printf, 1, 2)));
char *text_vformat(const char *format, va_list args);

/* `value` as Python's repr() writes it (the shortest text that reads back as the same double),
 * in `text`, which it returns. */
enum { FLOAT_TEXT = 48 };
const char *float_repr(double value, char text[FLOAT_TEXT]);

/* The FMI interface an instance is for, by name: "Model Exchange" or "Co-Simulation". */
const char *interface_name(int model_exchange);

#endif
