#include "emit.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *category_of(fmi2Status status) {
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                       "logStatusFatal", "logAll"};
    return status >= fmi2OK && status <= fmi2Pending ? categories[status] : "logAll";
}

void emit(const char *instance_name, const fmi2CallbackFunctions *callbacks, int logging_on, fmi2Status status,
          const char *text) {
    if (!logging_on && status < fmi2Warning) return;
    if (text == NULL) text = "(the message could not be formatted: out of memory)";
    if (callbacks == NULL || callbacks->logger == NULL) {
        fprintf(stderr, "%s: %s\n", instance_name, text);
        return;
    }
    /* The logger takes a printf format: a literal '%' is doubled, and no arguments follow. */
    size_t length = strlen(text), percents = 0;
    for (size_t i = 0; i < length; ++i) percents += text[i] == '%';
    char *format = malloc(length + percents + 1);
    if (format == NULL) {
        callbacks->logger(callbacks->componentEnvironment, instance_name, status, category_of(status),
                          "(a message was lost: out of memory)");
        return;
    }
    char *out = format;
    for (size_t i = 0; i < length; ++i) {
        *out++ = text[i];
        if (text[i] == '%') *out++ = '%';
    }
    *out = '\0';
    callbacks->logger(callbacks->componentEnvironment, instance_name, status, category_of(status), format);
    free(format);
}
