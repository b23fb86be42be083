/* The resource location FMI 2.0 hands to fmi2Instantiate, as a local folder. */
#include "instance.h"

#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

static int hex_value(char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* file:///p, file:/p, file://localhost/p (percent-encoded), or a plain absolute path. */
char *resource_folder(const char *location, const char **why) {
    if (location == NULL || *location == '\0') {
        *why = "no resource location was given";
        return NULL;
    }
    const char *path = location;
    if (strncasecmp(location, "file:", 5) == 0) {
        path = location + 5;
        if (strncmp(path, "//", 2) == 0) {
            path += 2;
            if (strncasecmp(path, "localhost/", 10) == 0) path += 9;
            else if (*path != '/') {
                *why = "it names a file on another host (only file:///path, file:/path and "
                       "file://localhost/path are local)";
                return NULL;
            }
        }
    } else if (strstr(location, "://") != NULL) {
        *why = "it is not a file URI";
        return NULL;
    }
    if (*path != '/') {
        *why = "its path is not absolute";
        return NULL;
    }
    char *folder = malloc(strlen(path) + 1);
    if (folder == NULL) {
        *why = "out of memory";
        return NULL;
    }
    char *out = folder;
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
    while (out - folder > 1 && out[-1] == '/') *--out = '\0';
    struct stat info;
    if (stat(folder, &info) != 0 || !S_ISDIR(info.st_mode)) {
        free(folder);
        *why = "that folder does not exist";
        return NULL;
    }
    return folder;
}
