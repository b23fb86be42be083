/* Finding a Python for a host that has none (python_search.c). */
#ifndef PHANTOM_PYTHON_SEARCH_H
#define PHANTOM_PYTHON_SEARCH_H

typedef struct {
    char *library; /* its shared library */
    char *home;    /* its sys.base_prefix; NULL lets Python find it */
    char *paths;   /* site folders to add, PATH_LIST_SEPARATOR-separated; NULL if none */
    char *origin;  /* where it was found, for messages */
} PythonCandidate;

/* The Python to start: 0 with *chosen filled (free it with free_candidate), or -1. Either way
 * *looked is a newly allocated text of the places passed over and why (NULL if none). */
int find_python(const char *resources, PythonCandidate *chosen, char **looked);
void free_candidate(PythonCandidate *candidate);

/* The next item of a `separator`-separated list at *cursor (then moved on), newly allocated;
 * NULL at the end. */
char *next_path(const char **cursor, char separator);

#endif
