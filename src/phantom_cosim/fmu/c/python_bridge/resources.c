/* The resource location the host hands to the shell (a file URI), as a local folder. */
#include "bridge.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "platform.h"

static int hex_value(char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* Whether `path` is absolute: /p; on Windows C:/p, C:\p or \\server\share. */
static int absolute(const char *path) {
#ifdef _WIN32
    if (isalpha((unsigned char)path[0]) && path[1] == ':' && (path[2] == '/' || path[2] == '\\')) return 1;
    return (path[0] == '\\' && path[1] == '\\') || (path[0] == '/' && path[1] == '/');
#else
    return path[0] == '/';
#endif
}

/* file:///p, file:/p, file://localhost/p (percent-encoded), or a plain absolute path; on
 * Windows also file:///C:/p and file://server/share/p (a UNC path). */
char *resource_folder(const char *location, const char **why) {
    if (location == NULL || *location == '\0') {
        *why = "no resource location was given";
        return NULL;
    }
    const char *path = location;
    int unc = 0;
    if (strncasecmp(location, "file:", 5) == 0) {
        path = location + 5;
        if (strncmp(path, "//", 2) == 0) {
            path += 2;
            if (strncasecmp(path, "localhost/", 10) == 0) path += 9;
            else if (*path != '/') {
#ifdef _WIN32
                unc = 1; /* file://server/share/p is \\server\share\p */
#else
                *why = "it names a file on another host (only file:///path, file:/path and "
                       "file://localhost/path are local)";
                return NULL;
#endif
            }
        }
#ifdef _WIN32
        if (path[0] == '/' && isalpha((unsigned char)path[1]) && path[2] == ':') ++path; /* /C:/p */
#endif
    } else if (strstr(location, "://") != NULL) {
        *why = "it is not a file URI";
        return NULL;
    }
    if (!unc && !absolute(path)) {
        *why = "its path is not absolute";
        return NULL;
    }
    char *folder = malloc(strlen(path) + 3);
    if (folder == NULL) {
        *why = "out of memory";
        return NULL;
    }
    char *out = folder;
    if (unc) *out++ = '/', *out++ = '/';
    for (const char *in = path; *in && *in != '?' && *in != '#'; ++in) {
        if (*in == '%') {
            int high = hex_value(in[1]), low = high < 0 ? -1 : hex_value(in[2]);
            if (low < 0) {
                free(folder);
                *why = "it has a '%' that is not followed by two hexadecimal digits";
                return NULL;
            }
            if (high == 0 && low == 0) {
                free(folder);
                *why = "it holds %00, which no file name can contain";
                return NULL;
            }
            *out++ = (char)(high * 16 + low);
            in += 2;
        } else {
            *out++ = *in;
        }
    }
    *out = '\0';
    while (out - folder > 1 && (out[-1] == '/' || out[-1] == '\\')) *--out = '\0';
#ifdef _WIN32
    for (char *at = folder; *at; ++at)
        if (*at == '/') *at = '\\';
#endif
    if (!is_directory(folder)) {
        free(folder);
        *why = "that folder does not exist";
        return NULL;
    }
    return folder;
}
