#include "text.h"

#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>

char *text_vformat(const char *format, va_list args) {
    va_list copy;
    va_copy(copy, args);
    int length = vsnprintf(NULL, 0, format, copy);
    va_end(copy);
    if (length < 0) return NULL;
    char *text = malloc((size_t)length + 1);
    if (text != NULL) vsnprintf(text, (size_t)length + 1, format, args);
    return text;
}

char *text_format(const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    return text;
}

const char *float_repr(double value, char text[FLOAT_TEXT]) {
    if (isnan(value)) return strcpy(text, "nan");
    if (isinf(value)) return strcpy(text, value > 0 ? "inf" : "-inf");
    /* The fewest significant digits that read back as the same double. */
    char digits[32];
    int precision = 1;
    for (; precision < 17; ++precision) {
        snprintf(digits, sizeof digits, "%.*e", precision - 1, value);
        if (strtod(digits, NULL) == value) break;
    }
    snprintf(digits, sizeof digits, "%.*e", precision - 1, value);
    /* digits: [-]d[.ddd]e[+-]XX; Python writes the exponent form outside 1e-4 <= |value| < 1e16. */
    char *mark = strchr(digits, 'e');
    if (mark == NULL) return strcpy(text, digits); /* never: %e always writes an exponent */
    int exponent = atoi(mark + 1);
    *mark = '\0';
    const char *sign = digits[0] == '-' ? "-" : "";
    char mantissa[20] = {0};
    size_t n = 0;
    for (const char *p = digits + (*sign ? 1 : 0); *p; ++p)
        if (*p != '.') mantissa[n++] = *p;
    if (exponent < -4 || exponent >= 16) {
        if (n == 1) snprintf(text, FLOAT_TEXT, "%s%ce%c%02d", sign, mantissa[0], exponent < 0 ? '-' : '+', abs(exponent));
        else snprintf(text, FLOAT_TEXT, "%s%c.%se%c%02d", sign, mantissa[0], mantissa + 1, exponent < 0 ? '-' : '+',
                      abs(exponent));
    } else if (exponent < 0) {
        snprintf(text, FLOAT_TEXT, "%s0.%0*d%s", sign, -exponent - 1, 0, mantissa);
        if (exponent == -1) snprintf(text, FLOAT_TEXT, "%s0.%s", sign, mantissa);
    } else if ((size_t)exponent + 1 >= n) {
        snprintf(text, FLOAT_TEXT, "%s%s%0*d.0", sign, mantissa, exponent + 1 - (int)n, 0);
        if ((size_t)exponent + 1 == n) snprintf(text, FLOAT_TEXT, "%s%s.0", sign, mantissa);
    } else {
        snprintf(text, FLOAT_TEXT, "%s%.*s.%s", sign, exponent + 1, mantissa, mantissa + exponent + 1);
    }
    return text;
}

const char *interface_name(int model_exchange) { return model_exchange ? "Model Exchange" : "Co-Simulation"; }
