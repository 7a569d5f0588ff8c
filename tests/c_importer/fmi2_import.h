/*
 * What the C importers of the tests share (fmu_check.c: the checks on linux64 and, under Wine,
 * win64; fmu_cycle.c: the steady-state cycle's allocation count and timing on linux64): the FMI
 * 2.0 types, loading an unpacked FMU's binary, binding its entry points and the resource URI.
 *
 * The FMI 2.0 types are declared here (fmi2TypesPlatform.h / fmi2FunctionTypes.h, "default"
 * platform) so that the importers need no header beyond the C library and the OS loader.
 */
#ifndef FREEXO_FMI2_IMPORT_H
#define FREEXO_FMI2_IMPORT_H

#include <stdio.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define BINARY_DIR "\\binaries\\win64\\"
#define BINARY_EXT ".dll"
#else
#include <dlfcn.h>
#define BINARY_DIR "/binaries/linux64/"
#define BINARY_EXT ".so"
#endif

/* ---- FMI 2.0 types ("default" platform) ---------------------------------------------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* The entry points the importers call (fmu_check.c also looks up all 34 by name). */
static struct {
    const char *(*GetTypesPlatform)(void);
    const char *(*GetVersion)(void);
    fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetDebugLogging)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
    fmi2Status (*GetBoolean)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Integer[]);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Boolean[]);
    fmi2Status (*SetString)(fmi2Component, const fmi2ValueReference[], size_t,
                            const fmi2String[]);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
} fmi;

/* ---- platform: loading ----------------------------------------------------------------- */
#ifdef _WIN32
static HMODULE lib;
static inline void *symbol(const char *name) { return (void *)GetProcAddress(lib, name); }
static inline int load(const char *path, char *err, size_t n) {
    lib = LoadLibraryA(path);
    if (!lib) snprintf(err, n, "LoadLibrary(%s) failed: error %lu", path, GetLastError());
    return lib != NULL;
}
#else
static void *lib;
static inline void *symbol(const char *name) { return dlsym(lib, name); }
static inline int load(const char *path, char *err, size_t n) {
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) snprintf(err, n, "dlopen(%s) failed: %s", path, dlerror());
    return lib != NULL;
}
#endif

/* Loads `<unzipped><BINARY_DIR><identifier><BINARY_EXT>` and binds every member of `fmi`; on
   failure prints `SETUP <reason>` and returns 0. `path` receives the binary's path. */
static inline int load_fmu(const char *unzipped, const char *identifier, char *path, size_t n) {
    char err[2600];
    snprintf(path, n, "%s%s%s%s", unzipped, BINARY_DIR, identifier, BINARY_EXT);
    if (!load(path, err, sizeof err)) {
        printf("SETUP %s\n", err);
        return 0;
    }
#define BIND(f)                                                                               \
    if (!(*(void **)&fmi.f = symbol("fmi2" #f))) {                                            \
        printf("SETUP fmi2" #f " is not exported by %s\n", path);                             \
        return 0;                                                                             \
    }
    BIND(GetTypesPlatform) BIND(GetVersion) BIND(Instantiate) BIND(FreeInstance)
    BIND(SetDebugLogging) BIND(SetupExperiment) BIND(EnterInitializationMode)
    BIND(ExitInitializationMode) BIND(Terminate) BIND(Reset) BIND(GetReal) BIND(GetInteger)
    BIND(GetBoolean) BIND(SetReal) BIND(SetInteger) BIND(SetBoolean) BIND(SetString)
    BIND(GetFMUstate) BIND(SetFMUstate) BIND(FreeFMUstate) BIND(SerializedFMUstateSize)
    BIND(SerializeFMUstate) BIND(DeSerializeFMUstate) BIND(DoStep)
#undef BIND
    return 1;
}

/* `prefix` + the URI path of <dir>/resources: native separators to '/', unreserved bytes kept,
   others %XX. `dir` is absolute (/tmp/x or C:\x); the leading '/' of a Posix path is dropped so
   that the prefix file:/// gives file:///tmp/x and file:///C:/x alike. */
static inline void make_uri(const char *prefix, const char *dir, char *out, size_t n) {
    size_t k = (size_t)snprintf(out, n, "%s", prefix);
    if (dir[0] == '/') dir++;
    for (const unsigned char *p = (const unsigned char *)dir; *p && k + 4 < n; p++) {
        unsigned char c = *p == '\\' ? '/' : *p;
        if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
            strchr("-._~/:", c))
            out[k++] = (char)c;
        else
            k += (size_t)snprintf(out + k, n - k, "%%%02X", c);
    }
    snprintf(out + k, n - k, "/resources");
}

/* Copies `arg` to `out` without trailing separators (the unpacked FMU's folder). */
static inline void folder_arg(const char *arg, char *out, size_t n) {
    snprintf(out, n, "%s", arg);
    size_t len = strlen(out);
    while (len > 1 && (out[len - 1] == '/' || out[len - 1] == '\\')) out[--len] = 0;
}

#endif
