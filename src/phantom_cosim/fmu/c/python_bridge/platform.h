/* What the binary needs of its operating system, in one place: Linux and macOS (POSIX) and
 * Windows. Every path is UTF-8 text; on Windows it is converted to the wide form the system
 * calls take, so a folder such as "C:\Users\Jürgen\FMUs" works. */
#ifndef PHANTOM_PLATFORM_H
#define PHANTOM_PLATFORM_H

#include <stdio.h>

#ifdef _WIN32
#include <windows.h>
typedef SRWLOCK ProcessLock;
#define PROCESS_LOCK_INIT SRWLOCK_INIT
typedef INIT_ONCE RunOnce;
#define RUN_ONCE_INIT INIT_ONCE_STATIC_INIT
#define EXPORTED __declspec(dllexport)
#define PATH_LIST_SEPARATOR ';'
#define PATH_LIST_SEPARATOR_TEXT "';'"
/* UTF-8 and the wide text of Windows' calls, newly allocated; NULL when out of memory. */
wchar_t *wide_of_utf8(const char *text);
char *utf8_of_wide(const wchar_t *wide);
#else
#include <pthread.h>
typedef pthread_mutex_t ProcessLock;
#define PROCESS_LOCK_INIT PTHREAD_MUTEX_INITIALIZER
typedef pthread_once_t RunOnce;
#define RUN_ONCE_INIT PTHREAD_ONCE_INIT
#define EXPORTED __attribute__((visibility("default")))
#define PATH_LIST_SEPARATOR ':'
#define PATH_LIST_SEPARATOR_TEXT "':'"
#endif

void process_lock(ProcessLock *lock);
void process_unlock(ProcessLock *lock);
void run_once(RunOnce *once, void (*function)(void));

/* A shared library loaded so that the libraries it loads later (Python's extension modules)
 * see its symbols; NULL with *error set to a newly allocated text. */
void *library_load(const char *path, char **error);
void *library_symbol(void *library, const char *name);
/* The Python library already in the process (a Python host), or NULL. */
void *loaded_python(void);
/* The exported object `name` of the earliest loaded library that has one, that library then
 * kept loaded for the life of the process; NULL if none has (or out of memory). */
void *earliest_exported(const char *name);

int is_file(const char *path);
int is_directory(const char *path);
#ifndef _WIN32
/* The real path of an existing file (symbolic links resolved), newly allocated, or NULL. */
char *real_path(const char *path);
#endif
FILE *open_for_reading(const char *path);
/* The next line of `file` without its line end, newly allocated; NULL at the end. */
char *read_line(FILE *file);
/* An environment variable as UTF-8, newly allocated; NULL when unset or empty. */
char *environment_value(const char *name);

#endif
