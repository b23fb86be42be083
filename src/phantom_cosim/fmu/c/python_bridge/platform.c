/* The operating system's part of the binary (platform.h). */
#ifndef _WIN32
#define _GNU_SOURCE
#endif
#include "platform.h"

#include <stdlib.h>
#include <string.h>

#include "text.h"

/* -- lines of text: the same on every platform ---------------------------------------------- */

char *read_line(FILE *file) {
    size_t capacity = 256, length = 0;
    char *line = malloc(capacity);
    if (line == NULL) return NULL;
    while (fgets(line + length, (int)(capacity - length), file) != NULL) {
        length += strlen(line + length);
        if (length > 0 && line[length - 1] == '\n') break;
        if (length + 1 < capacity) continue; /* the last line, without a line end */
        char *longer = realloc(line, 2 * capacity);
        if (longer == NULL) break;
        line = longer;
        capacity *= 2;
    }
    if (length == 0 && feof(file)) {
        free(line);
        return NULL;
    }
    while (length > 0 && (line[length - 1] == '\n' || line[length - 1] == '\r')) line[--length] = '\0';
    return line;
}

#ifdef _WIN32
/* -- Windows ---------------------------------------------------------------------------------- */
#include <psapi.h>

wchar_t *wide_of_utf8(const char *text) {
    int n = MultiByteToWideChar(CP_UTF8, 0, text, -1, NULL, 0);
    wchar_t *wide = n > 0 ? malloc((size_t)n * sizeof *wide) : NULL;
    if (wide != NULL && MultiByteToWideChar(CP_UTF8, 0, text, -1, wide, n) != n) {
        free(wide);
        wide = NULL;
    }
    return wide;
}

char *utf8_of_wide(const wchar_t *wide) {
    int n = WideCharToMultiByte(CP_UTF8, 0, wide, -1, NULL, 0, NULL, NULL);
    char *text = n > 0 ? malloc((size_t)n) : NULL;
    if (text != NULL && WideCharToMultiByte(CP_UTF8, 0, wide, -1, text, n, NULL, NULL) != n) {
        free(text);
        text = NULL;
    }
    return text;
}

void process_lock(ProcessLock *lock) { AcquireSRWLockExclusive(lock); }
void process_unlock(ProcessLock *lock) { ReleaseSRWLockExclusive(lock); }

static BOOL CALLBACK call_once(PINIT_ONCE once, PVOID function, PVOID *context) {
    (void)once;
    (void)context;
    ((void (*)(void))function)();
    return TRUE;
}

void run_once(RunOnce *once, void (*function)(void)) { InitOnceExecuteOnce(once, call_once, (PVOID)function, NULL); }

static char *system_error_text(DWORD code) {
    char *message = NULL;
    FormatMessageA(FORMAT_MESSAGE_ALLOCATE_BUFFER | FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, NULL,
                   code, 0, (LPSTR)&message, 0, NULL);
    size_t n = message ? strlen(message) : 0;
    while (n > 0 && (message[n - 1] == '\n' || message[n - 1] == '\r' || message[n - 1] == '.')) message[--n] = '\0';
    char *text = text_format("Windows error %lu%s%s", (unsigned long)code, n ? ": " : "", n ? message : "");
    LocalFree(message);
    return text;
}

void *library_load(const char *path, char **error) {
    wchar_t *wide = wide_of_utf8(path);
    /* The library's own folder is searched for what it needs (python3X.dll: vcruntime140.dll). */
    HMODULE module = wide ? LoadLibraryExW(wide, NULL, LOAD_WITH_ALTERED_SEARCH_PATH) : NULL;
    if (module == NULL) *error = wide ? system_error_text(GetLastError()) : text_format("out of memory");
    free(wide);
    return (void *)module;
}

void *library_symbol(void *library, const char *name) { return (void *)GetProcAddress((HMODULE)library, name); }

/* The modules of this process in load order; *count of them; NULL if they cannot be listed. */
static HMODULE *process_modules(DWORD *count) {
    DWORD needed = 0;
    HMODULE *modules = NULL;
    for (DWORD size = 256 * sizeof *modules;; size = needed) {
        HMODULE *more = realloc(modules, size);
        if (more == NULL || !EnumProcessModules(GetCurrentProcess(), more, size, &needed)) {
            free(more ? more : modules);
            return NULL;
        }
        modules = more;
        if (needed <= size) break;
    }
    *count = needed / sizeof *modules;
    return modules;
}

static int named(HMODULE module, const wchar_t *name) {
    wchar_t path[MAX_PATH];
    DWORD n = GetModuleFileNameW(module, path, MAX_PATH);
    const wchar_t *base = path + n;
    while (base > path && base[-1] != L'\\' && base[-1] != L'/') --base;
    return n > 0 && _wcsicmp(base, name) == 0;
}

void *loaded_python(void) {
    DWORD count = 0;
    HMODULE *modules = process_modules(&count);
    void *python = NULL;
    /* python3.dll only forwards the stable ABI to python3X.dll: take the library itself. */
    for (DWORD i = 0; modules && i < count && python == NULL; ++i)
        if (GetProcAddress(modules[i], "Py_IsInitialized") != NULL && !named(modules[i], L"python3.dll"))
            python = (void *)modules[i];
    free(modules);
    return python;
}

void *earliest_exported(const char *name) {
    DWORD count = 0;
    HMODULE *modules = process_modules(&count);
    void *found = NULL;
    for (DWORD i = 0; modules && i < count && found == NULL; ++i) {
        void *address = (void *)GetProcAddress(modules[i], name);
        HMODULE pinned;
        if (address != NULL && GetModuleHandleExW(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_PIN,
                                                  (LPCWSTR)address, &pinned))
            found = address;
    }
    free(modules);
    return found;
}

static DWORD attributes_of(const char *path) {
    wchar_t *wide = wide_of_utf8(path);
    DWORD attributes = wide ? GetFileAttributesW(wide) : INVALID_FILE_ATTRIBUTES;
    free(wide);
    return attributes;
}

int is_file(const char *path) {
    DWORD attributes = attributes_of(path);
    return attributes != INVALID_FILE_ATTRIBUTES && !(attributes & FILE_ATTRIBUTE_DIRECTORY);
}

int is_directory(const char *path) {
    DWORD attributes = attributes_of(path);
    return attributes != INVALID_FILE_ATTRIBUTES && (attributes & FILE_ATTRIBUTE_DIRECTORY);
}

FILE *open_for_reading(const char *path) {
    wchar_t *wide = wide_of_utf8(path);
    FILE *file = wide ? _wfopen(wide, L"rb") : NULL;
    free(wide);
    return file;
}

char *environment_value(const char *name) {
    wchar_t *wide_name = wide_of_utf8(name);
    DWORD n = wide_name ? GetEnvironmentVariableW(wide_name, NULL, 0) : 0;
    wchar_t *value = n > 1 ? malloc(n * sizeof *value) : NULL;
    char *text = NULL;
    if (value != NULL && GetEnvironmentVariableW(wide_name, value, n) == n - 1) text = utf8_of_wide(value);
    free(value);
    free(wide_name);
    return text;
}

#else
/* -- Linux and macOS --------------------------------------------------------------------------- */
#include <dlfcn.h>
#include <sys/stat.h>
#ifdef __APPLE__
#include <mach-o/dyld.h>
#else
#include <link.h>
#endif

void process_lock(ProcessLock *lock) { pthread_mutex_lock(lock); }
void process_unlock(ProcessLock *lock) { pthread_mutex_unlock(lock); }
void run_once(RunOnce *once, void (*function)(void)) { pthread_once(once, function); }

void *library_load(const char *path, char **error) {
    void *library = dlopen(path, RTLD_NOW | RTLD_GLOBAL);
    if (library == NULL) *error = strdup(dlerror());
    return library;
}

void *library_symbol(void *library, const char *name) { return dlsym(library, name); }

void *loaded_python(void) {
    /* The library (or program) that defines Python's functions, as a handle of its own. */
    Dl_info info;
    void *function = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (function == NULL || dladdr(function, &info) == 0 || info.dli_fname == NULL) return NULL;
    void *library = dlopen(info.dli_fname, RTLD_NOLOAD | RTLD_LAZY | RTLD_GLOBAL);
    return library ? library : dlopen(NULL, RTLD_LAZY); /* a Python linked into the program */
}

typedef struct {
    char **names;
    size_t count, capacity;
} NameList;

/* Adds a copy of `name` to the NameList `data`; nonzero when out of memory. gcc 12's analyzer
 * reports the copy, stored in the list that earliest_exported frees, as leaked whenever this is
 * called from another function than the one that owns the list: a false report. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wanalyzer-malloc-leak"
#endif
static int add_name(void *data, const char *name) {
    NameList *list = data;
    if (name == NULL || name[0] == '\0') return 0;
    if (list->count == list->capacity) {
        size_t capacity = list->capacity ? 2 * list->capacity : 64;
        char **names = realloc(list->names, capacity * sizeof *names);
        if (names == NULL) return 1;
        list->names = names;
        list->capacity = capacity;
    }
    char *copy = strdup(name);
    if (copy == NULL) return 1;
    list->names[list->count++] = copy;
    return 0;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#ifdef __APPLE__
static void list_loaded(NameList *list) {
    uint32_t count = _dyld_image_count();
    for (uint32_t i = 0; i < count && add_name(list, _dyld_get_image_name(i)) == 0; ++i) {}
}
#else
static int collect_name(struct dl_phdr_info *info, size_t size, void *list) {
    (void)size;
    return add_name(list, info->dlpi_name);
}

static void list_loaded(NameList *list) { dl_iterate_phdr(collect_name, list); }
#endif

void *earliest_exported(const char *name) {
    NameList list = {NULL, 0, 0};
    list_loaded(&list); /* in load order, the same for every thread */
    void *found = NULL;
    for (size_t i = 0; i < list.count && found == NULL; ++i) {
        void *library = dlopen(list.names[i], RTLD_NOLOAD | RTLD_LAZY);
        if (library == NULL) continue;
        void *address = dlsym(library, name);
        if (address != NULL && dlopen(list.names[i], RTLD_NOLOAD | RTLD_LAZY | RTLD_NODELETE) != NULL) found = address;
        dlclose(library);
    }
    for (size_t i = 0; i < list.count; ++i) free(list.names[i]);
    free(list.names);
    return found;
}

int is_file(const char *path) {
    struct stat info;
    return stat(path, &info) == 0 && S_ISREG(info.st_mode);
}

int is_directory(const char *path) {
    struct stat info;
    return stat(path, &info) == 0 && S_ISDIR(info.st_mode);
}

char *real_path(const char *path) { return realpath(path, NULL); }

FILE *open_for_reading(const char *path) { return fopen(path, "r"); }

char *environment_value(const char *name) {
    const char *value = getenv(name);
    return value && *value ? strdup(value) : NULL;
}
#endif
