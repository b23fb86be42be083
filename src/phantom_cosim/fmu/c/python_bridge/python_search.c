/* Which Python a host without one gets: the PHANTOM_COSIM_* variables when set (then only
 * they, with resources/python.txt for what they leave out); else the Python recorded in
 * resources/python.txt at build time; else a Python 3.10 to 3.13 installed in a standard way
 * (Windows: the registry entries of PEP 514, which the py launcher reads, then python3X.dll on
 * PATH; Linux and macOS: python3.X on PATH, then /usr/local and /usr). A Python is chosen only
 * if its library and standard library exist and one of its site folders holds numpy. */
#include "python_search.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "platform.h"
#include "python_api.h"
#include "text.h"

#ifdef _WIN32
#define SEPARATOR "\\"
#else
#define SEPARATOR "/"
#endif
#define NEWEST_PYTHON_MINOR 13
#ifdef _WIN32
#define STANDARD_PLACES "the registry's PythonCore entries, python3X.dll on PATH"
#elif defined(__APPLE__)
#define STANDARD_PLACES "python3.X on PATH, /usr/local, /usr, /opt/homebrew, /Library/Frameworks/Python.framework"
#else
#define STANDARD_PLACES "python3.X on PATH, /usr/local, /usr"
#endif

void free_candidate(PythonCandidate *candidate) {
    free(candidate->library);
    free(candidate->home);
    free(candidate->paths);
    free(candidate->origin);
    memset(candidate, 0, sizeof *candidate);
}

static void replace(char **field, char *value) {
    if (value == NULL) return;
    free(*field);
    *field = value;
}

/* Adds `path` to a PATH_LIST_SEPARATOR-separated list unless it is there already. */
static void append_path(char **paths, const char *path) {
    if (*path == '\0') return;
    size_t n = strlen(path);
    for (const char *at = *paths; at != NULL; at = strchr(at, PATH_LIST_SEPARATOR), at = at ? at + 1 : NULL)
        if (strncmp(at, path, n) == 0 && (at[n] == '\0' || at[n] == PATH_LIST_SEPARATOR)) return;
    char *joined = *paths ? text_format("%s%c%s", *paths, PATH_LIST_SEPARATOR, path) : strdup(path);
    if (joined == NULL) return;
    free(*paths);
    *paths = joined;
}

/* The next item of a separated list from *cursor (advanced), newly allocated; NULL at the end. */
char *next_path(const char **cursor, char separator) {
    while (*cursor != NULL && **cursor == separator) ++*cursor;
    if (*cursor == NULL || **cursor == '\0') return NULL;
    const char *end = strchr(*cursor, separator);
    size_t n = end ? (size_t)(end - *cursor) : strlen(*cursor);
    char *item = malloc(n + 1);
    if (item != NULL) {
        memcpy(item, *cursor, n);
        item[n] = '\0';
    }
    *cursor += n;
    return item;
}

static char *trimmed(char *text) {
    while (isspace((unsigned char)*text)) ++text;
    size_t n = strlen(text);
    while (n > 0 && isspace((unsigned char)text[n - 1])) text[--n] = '\0';
    return text;
}

/* resources/python.txt: "key = value" lines (library, home, path; path may repeat). */
static void read_recorded(const char *resources, PythonCandidate *recorded) {
    memset(recorded, 0, sizeof *recorded);
    recorded->origin = text_format("%s" SEPARATOR "python.txt", resources);
    FILE *file = recorded->origin ? open_for_reading(recorded->origin) : NULL;
    for (char *line; file != NULL && (line = read_line(file)) != NULL; free(line)) {
        char *equals = strchr(line, '=');
        if (line[0] == '#' || equals == NULL) continue;
        *equals = '\0';
        const char *key = trimmed(line), *value = trimmed(equals + 1);
        if (strcmp(key, "library") == 0) replace(&recorded->library, strdup(value));
        else if (strcmp(key, "home") == 0) replace(&recorded->home, strdup(value));
        else if (strcmp(key, "path") == 0) append_path(&recorded->paths, value);
    }
    if (file != NULL) fclose(file);
}

/* The minor version a Python library's path names (libpython3.11.so.1.0, python311.dll,
 * Python.framework/Versions/3.11/Python), or -1. */
static int minor_of(const char *library) {
    const char *marks[] = {"python3.", "python3", "Versions/3."};
    for (size_t i = 0; i < sizeof marks / sizeof *marks; ++i) {
        const char *at = NULL;
        for (const char *found = strstr(library, marks[i]); found; found = strstr(found + 1, marks[i])) at = found;
        if (at != NULL && isdigit((unsigned char)at[strlen(marks[i])])) return atoi(at + strlen(marks[i]));
    }
    return -1;
}

/* A candidate's site folders that exist: its own, then its home's standard ones. */
static char *site_folders(const PythonCandidate *candidate, int minor) {
    char *folders = NULL;
    const char *cursor = candidate->paths;
    for (char *path; (path = next_path(&cursor, PATH_LIST_SEPARATOR)) != NULL; free(path))
        if (is_directory(path)) append_path(&folders, path);
    if (candidate->home == NULL || minor < 0) return folders;
    char *user = environment_value(
#ifdef _WIN32
        "APPDATA"
#else
        "HOME"
#endif
    );
    char *standard[4] = {NULL, NULL, NULL, NULL};
#ifdef _WIN32
    standard[0] = text_format("%s\\Lib\\site-packages", candidate->home);
    if (user) standard[1] = text_format("%s\\Python\\Python3%d\\site-packages", user, minor);
#else
    standard[0] = text_format("%s/lib/python3.%d/site-packages", candidate->home, minor);
    standard[1] = text_format("%s/local/lib/python3.%d/dist-packages", candidate->home, minor); /* Debian's */
    standard[2] = text_format("%s/lib/python3/dist-packages", candidate->home);
#ifdef __APPLE__
    if (user) standard[3] = text_format("%s/Library/Python/3.%d/lib/python/site-packages", user, minor);
#else
    if (user) standard[3] = text_format("%s/.local/lib/python3.%d/site-packages", user, minor);
#endif
#endif
    for (int i = 0; i < 4; ++i) {
        if (standard[i] && is_directory(standard[i])) append_path(&folders, standard[i]);
        free(standard[i]);
    }
    free(user);
    return folders;
}

#ifdef _WIN32
/* The machine a Windows library is built for (IMAGE_FILE_MACHINE_*), or 0 if unreadable. */
static unsigned machine_of(const char *library) {
    FILE *file = open_for_reading(library);
    unsigned char header[64], signature[6];
    unsigned machine = 0;
    if (file && fread(header, 1, sizeof header, file) == sizeof header && header[0] == 'M' && header[1] == 'Z') {
        long offset = (long)(header[60] | header[61] << 8 | header[62] << 16 | (unsigned long)header[63] << 24);
        if (fseek(file, offset, SEEK_SET) == 0 && fread(signature, 1, 6, file) == 6 && memcmp(signature, "PE\0\0", 4) == 0)
            machine = signature[4] | signature[5] << 8;
    }
    if (file) fclose(file);
    return machine;
}
#endif

/* Why `candidate` cannot be chosen (newly allocated), or NULL; its paths then name a folder
 * with numpy. */
static char *problem_of(PythonCandidate *candidate) {
    if (candidate->library == NULL) return strdup("it names no Python library");
    if (!is_file(candidate->library)) return text_format("the Python library '%s' does not exist", candidate->library);
#ifdef _WIN32
    unsigned machine = machine_of(candidate->library);
    if (machine != 0 && machine != IMAGE_FILE_MACHINE_AMD64)
        return text_format("'%s' is a library for another architecture (machine type 0x%x); this FMU's binary is "
                           "64-bit x86 (0x8664)", candidate->library, machine);
#endif
    int minor = minor_of(candidate->library);
    if (minor >= 0 && minor < OLDEST_PYTHON_MINOR)
        return text_format("'%s' is Python 3.%d; the FMU runs in Python " SUPPORTED_PYTHONS, candidate->library, minor);
    if (candidate->home != NULL && minor >= 0) {
#ifdef _WIN32
        char *stdlib = text_format("%s\\Lib\\encodings\\__init__.py", candidate->home);
        char *zipped = text_format("%s\\python3%d.zip", candidate->home, minor); /* the embeddable Python's */
        int found = (stdlib && is_file(stdlib)) || (zipped && is_file(zipped));
        free(zipped);
#else
        /* Without its codecs, Python 3.10 to 3.13 end the process when they start. */
        char *stdlib = text_format("%s/lib/python3.%d/encodings/__init__.py", candidate->home, minor);
        int found = stdlib && is_file(stdlib);
#endif
        char *why = found ? NULL
                          : text_format("the Python home '%s' has no standard library of Python 3.%d (no %s)",
                                        candidate->home, minor, stdlib ? stdlib : "os.py");
        free(stdlib);
        if (why != NULL) return why;
    }
    char *folders = site_folders(candidate, minor);
    const char *cursor = folders;
    int numpy = 0;
    for (char *folder; !numpy && (folder = next_path(&cursor, PATH_LIST_SEPARATOR)) != NULL; free(folder)) {
        char *init = text_format("%s" SEPARATOR "numpy" SEPARATOR "__init__.py", folder);
        if (init && is_file(init)) {
            numpy = 1;
            append_path(&candidate->paths, folder);
        }
        free(init);
    }
    char *why = numpy ? NULL : text_format("no site folder of it holds numpy (looked in: %s)",
                                           folders ? folders : "none exists");
    free(folders);
    return why;
}

/* -- the standard places ------------------------------------------------------------------------ */

typedef struct {
    PythonCandidate *items;
    size_t count, capacity;
} CandidateList;

static void add_candidate(CandidateList *list, char *library, char *home, char *paths, char *origin) {
    int known = origin == NULL;
    for (size_t i = 0; !known && library && i < list->count; ++i)
        known = list->items[i].library && strcmp(list->items[i].library, library) == 0;
    if (!known && list->count == list->capacity) {
        size_t capacity = list->capacity ? 2 * list->capacity : 16;
        PythonCandidate *items = realloc(list->items, capacity * sizeof *items);
        if (items == NULL) known = 1;
        else list->items = items, list->capacity = capacity;
    }
    if (known) {
        free(library), free(home), free(paths), free(origin);
        return;
    }
    list->items[list->count++] = (PythonCandidate){library, home, paths, origin};
}

#ifdef _WIN32
static char *registry_install_path(HKEY root, int minor) {
    wchar_t key[64], value[MAX_PATH];
    DWORD size = sizeof value;
    swprintf(key, 64, L"Software\\Python\\PythonCore\\3.%d\\InstallPath", minor);
    if (RegGetValueW(root, key, NULL, RRF_RT_REG_SZ | RRF_SUBKEY_WOW6464KEY, NULL, value, &size) != ERROR_SUCCESS)
        return NULL;
    size_t n = wcslen(value);
    while (n > 0 && (value[n - 1] == L'\\' || value[n - 1] == L'/')) value[--n] = L'\0';
    return utf8_of_wide(value);
}

static void standard_places(CandidateList *list) {
    HKEY roots[2] = {HKEY_CURRENT_USER, HKEY_LOCAL_MACHINE};
    const char *root_names[2] = {"HKEY_CURRENT_USER", "HKEY_LOCAL_MACHINE"};
    for (int minor = NEWEST_PYTHON_MINOR; minor >= OLDEST_PYTHON_MINOR; --minor)
        for (int r = 0; r < 2; ++r) {
            char *home = registry_install_path(roots[r], minor);
            if (home == NULL) continue;
            add_candidate(list, text_format("%s\\python3%d.dll", home, minor), home, NULL,
                          text_format("the registry entry %s\\Software\\Python\\PythonCore\\3.%d", root_names[r], minor));
        }
    char *search = environment_value("PATH");
    for (int minor = NEWEST_PYTHON_MINOR; minor >= OLDEST_PYTHON_MINOR; --minor) {
        const char *cursor = search;
        for (char *folder; (folder = next_path(&cursor, ';')) != NULL; free(folder)) {
            char *library = text_format("%s\\python3%d.dll", folder, minor);
            if (library && is_file(library)) add_candidate(list, library, strdup(folder), NULL, strdup("PATH"));
            else free(library);
        }
    }
    free(search);
}
#else
/* The shared library of the Python 3.`minor` installed under `prefix`, or NULL. */
static char *library_under(const char *prefix, int minor) {
#ifdef __APPLE__
    const char *forms[] = {"%s/lib/libpython3.%d.dylib", "%s/Python"};
#elif defined(__aarch64__)
    const char *forms[] = {"%s/lib/libpython3.%d.so.1.0", "%s/lib64/libpython3.%d.so.1.0",
                           "%s/lib/aarch64-linux-gnu/libpython3.%d.so.1.0"};
#else
    const char *forms[] = {"%s/lib/libpython3.%d.so.1.0", "%s/lib64/libpython3.%d.so.1.0",
                           "%s/lib/x86_64-linux-gnu/libpython3.%d.so.1.0"};
#endif
    for (size_t i = 0; i < sizeof forms / sizeof *forms; ++i) {
        char *library = text_format(forms[i], prefix, minor);
        if (library && is_file(library)) return library;
        free(library);
    }
    return NULL;
}

/* The folder two levels above `path` (.../bin/python3.11 -> ...), newly allocated. */
static char *grandparent(const char *path) {
    char *copy = strdup(path);
    for (int level = 0; copy && level < 2; ++level) {
        char *slash = strrchr(copy, '/');
        if (slash == NULL || slash == copy) {
            free(copy);
            return NULL;
        }
        *slash = '\0';
    }
    return copy;
}

static void standard_places(CandidateList *list) {
    char *search = environment_value("PATH");
    for (int minor = NEWEST_PYTHON_MINOR; minor >= OLDEST_PYTHON_MINOR; --minor) {
        const char *cursor = search;
        for (char *folder; (folder = next_path(&cursor, ':')) != NULL; free(folder)) {
            char *program = text_format("%s/python3.%d", folder, minor);
            char *real = program ? real_path(program) : NULL;
            char *prefix = real ? grandparent(real) : NULL;
            char *library = prefix ? library_under(prefix, minor) : NULL;
            /* A virtual environment's python3.X leads to its base Python; its own packages come along. */
            char *environment = text_format("%s/../pyvenv.cfg", folder);
            char *paths = environment && is_file(environment) ? text_format("%s/../lib/python3.%d/site-packages",
                                                                             folder, minor) : NULL;
            if (library) add_candidate(list, library, prefix, paths, text_format("%s on PATH", program));
            else free(prefix), free(paths);
            free(environment), free(real), free(program);
        }
    }
    free(search);
    const char *prefixes[] = {"/usr/local", "/usr",
#ifdef __APPLE__
                              "/opt/homebrew", "/Library/Frameworks/Python.framework/Versions/3.%d"
#endif
    };
    for (int minor = NEWEST_PYTHON_MINOR; minor >= OLDEST_PYTHON_MINOR; --minor)
        for (size_t i = 0; i < sizeof prefixes / sizeof *prefixes; ++i) {
            char *prefix = text_format(prefixes[i], minor);
            char *library = prefix ? library_under(prefix, minor) : NULL;
            if (library)
                add_candidate(list, library, prefix, NULL, text_format("the Python 3.%d under %s", minor, prefix));
            else free(prefix);
        }
}
#endif

/* -- the choice ------------------------------------------------------------------------------------ */

int find_python(const char *resources, PythonCandidate *chosen, char **looked) {
    PythonCandidate recorded;
    read_recorded(resources, &recorded);
    char *library = environment_value("PHANTOM_COSIM_LIBPYTHON");
    char *home = environment_value("PHANTOM_COSIM_PYTHONHOME");
    char *paths = environment_value("PHANTOM_COSIM_PYTHONPATH");
    CandidateList list = {NULL, 0, 0};
    int explicit = library || home || paths;
    if (explicit) {
        replace(&recorded.library, library);
        replace(&recorded.home, home);
        replace(&recorded.paths, paths);
        char *origin = text_format("the PHANTOM_COSIM_* variables (with %s for what they leave out)", recorded.origin);
        replace(&recorded.origin, origin);
        add_candidate(&list, recorded.library, recorded.home, recorded.paths, recorded.origin);
    } else {
        add_candidate(&list, recorded.library, recorded.home, recorded.paths, recorded.origin);
        standard_places(&list);
    }
    *looked = NULL;
    int found = -1;
    for (size_t i = 0; i < list.count; ++i) {
        char *why = found < 0 ? problem_of(&list.items[i]) : NULL;
        if (found < 0 && why == NULL) {
            found = (int)i;
            *chosen = list.items[i];
            continue;
        }
        if (why != NULL) {
            char *more = text_format("%s%s%s: %s", *looked ? *looked : "", *looked ? "; " : "", list.items[i].origin,
                                     why);
            free(*looked);
            *looked = more;
            free(why);
        }
        free_candidate(&list.items[i]);
    }
    if (found < 0 && !explicit && list.count <= 1) {
        char *more = text_format("%s%sno other Python " SUPPORTED_PYTHONS " with a shared library was found in the "
                                 "standard places (" STANDARD_PLACES ")", *looked ? *looked : "", *looked ? "; " : "");
        free(*looked);
        *looked = more;
    }
    free(list.items);
    return found < 0 ? -1 : 0;
}
