/*
 * fmu_cycle: the steady-state cycle of a real-time FMI 2.0 importer, run through the C ABI of
 * an unpacked freexo FMU's linux64 binary (the controller `freexo` or the plant
 * `freexo_plant`). One cycle, every 1 ms of model time:
 *   fmi2SetReal, fmi2SetInteger, fmi2SetBoolean   every input of that type (the inputs named
 *                                                  in the trajectory's header from its row, the
 *                                                  others at their start value; a type without
 *                                                  inputs is called with nvr = 0),
 *   fmi2DoStep(k·1 ms, 1 ms),
 *   fmi2GetReal, fmi2GetInteger, fmi2GetBoolean   every output of that type (a type without
 *                                                  outputs reads the parameters of that type).
 * Every call must return fmi2OK (fmi2DoStep fmi2Warning on the warning path, below). The
 * trajectory is played forwards, then backwards, and so on
 * (row k of 0, 1, …, n−1, n−2, …, 1, 0, 1, …), so the inputs stay continuous over any
 * number of cycles. All buffers are preallocated; the harness allocates nothing while it counts
 * or times.
 *
 * usage: fmu_cycle <unzipped FMU dir> <config> <trajectory.csv> <mode> <cycles> [options]
 *   <config>: lines `model <identifier>`, `guid <GUID>` and, per variable,
 *     `var <name> <value reference> <Real|Integer|Boolean|String> <causality> <start|->`
 *     (written from modelDescription.xml by scripts/fmu_cycle.py);
 *   mode `alloc`: counts heap calls (below) over <cycles> cycles right after initialisation,
 *     then over min(<cycles>, 1000) cycles of the warning path with logging off (the first
 *     trajectory input NaN: fmi2DoStep returns fmi2Warning). Two self-checks come first, so a
 *     zero cannot come from a counter that sees nothing: a deliberate malloc/free of the
 *     harness is seen as exactly one of each, and fmi2Instantiate + initialisation in the
 *     library are seen as more than zero calls. Prints `ALLOC <phase> …` lines;
 *   mode `time`: --warmup cycles (default 200), then <cycles> timed cycles (CLOCK_MONOTONIC):
 *     the whole cycle and fmi2DoStep alone; prints median, p99, p99.9 and max (µs);
 *   mode `log`: the cost of an enabled logging call: the warning path (one fmi2Warning log
 *     message per cycle) timed over <cycles> cycles with logging on, then with logging off
 *     (fmi2SetDebugLogging(c, false, 0, NULL)); heap calls counted in both.
 *   options: --warmup N; --cpu K (pin to CPU K); --mlock (mlockall(MCL_CURRENT | MCL_FUTURE));
 *     --fifo P (SCHED_FIFO priority P). Each prints `INFO` with its outcome; a refusal (no
 *     permission) is reported, not fatal.
 * Exit code 0, or 1 when an FMI call failed or a self-check failed (`FAIL <reason>`), 2 for a
 * usage or set-up error (`SETUP <reason>`). The allocation counts themselves are judged by the
 * caller (tests/python/test_fmu_alloc.py fails on one).
 *
 * The heap counter: this executable defines malloc, calloc, realloc, reallocarray, free,
 * posix_memalign, aligned_alloc, memalign, valloc and pvalloc, counts each call while a phase
 * is counted, and forwards to glibc's own implementation (__libc_malloc & co.). It is linked
 * with -rdynamic, so ELF symbol interposition makes every object of the process — the
 * dlopen'ed FMU binary (Rust's System allocator calls malloc/posix_memalign/realloc/calloc/free)
 * and glibc itself — call these. Linux/glibc only.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "fmi2_import.h"

/* ---- the heap counter ------------------------------------------------------------------ */
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);
extern void *__libc_memalign(size_t, size_t);
extern void *__libc_valloc(size_t);
extern void *__libc_pvalloc(size_t);

enum { C_MALLOC, C_CALLOC, C_REALLOC, C_ALIGNED, C_FREE, N_COUNTERS };
static const char *const COUNTER_NAMES[N_COUNTERS] = {"malloc", "calloc", "realloc",
                                                      "aligned", "free"};
static unsigned long counts[N_COUNTERS];
static unsigned long bytes;
static volatile int counting;
/* What was running at the first call counted in a phase: the FMI function and the cycle. */
static const char *volatile current_call = "-";
static volatile long current_cycle = -1;
static struct {
    const char *function;
    size_t size;
    const char *call;
    long cycle;
} first;

static void note(int counter, const char *function, size_t size) {
    if (!counting) return;
    __atomic_fetch_add(&counts[counter], 1, __ATOMIC_RELAXED);
    __atomic_fetch_add(&bytes, size, __ATOMIC_RELAXED);
    if (!first.function) {
        first.function = function;
        first.size = size;
        first.call = current_call;
        first.cycle = current_cycle;
    }
}

void *malloc(size_t n) {
    note(C_MALLOC, "malloc", n);
    return __libc_malloc(n);
}
void *calloc(size_t a, size_t b) {
    note(C_CALLOC, "calloc", a * b);
    return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n) {
    note(C_REALLOC, "realloc", n);
    return __libc_realloc(p, n);
}
void *reallocarray(void *p, size_t a, size_t b) {
    note(C_REALLOC, "reallocarray", a * b);
    if (b && a > SIZE_MAX / b) {
        errno = ENOMEM;
        return NULL;
    }
    return __libc_realloc(p, a * b);
}
void free(void *p) {
    note(C_FREE, "free", 0);
    __libc_free(p);
}
int posix_memalign(void **out, size_t align, size_t n) {
    note(C_ALIGNED, "posix_memalign", n);
    if (align < sizeof(void *) || (align & (align - 1)) != 0) return EINVAL;
    void *p = __libc_memalign(align, n);
    if (!p) return ENOMEM;
    *out = p;
    return 0;
}
void *aligned_alloc(size_t align, size_t n) {
    note(C_ALIGNED, "aligned_alloc", n);
    return __libc_memalign(align, n);
}
void *memalign(size_t align, size_t n) {
    note(C_ALIGNED, "memalign", n);
    return __libc_memalign(align, n);
}
void *valloc(size_t n) {
    note(C_ALIGNED, "valloc", n);
    return __libc_valloc(n);
}
void *pvalloc(size_t n) {
    note(C_ALIGNED, "pvalloc", n);
    return __libc_pvalloc(n);
}

static void count_start(void) {
    memset(counts, 0, sizeof counts);
    bytes = 0;
    first.function = NULL;
    counting = 1;
}
static unsigned long count_stop(void) {
    counting = 0;
    unsigned long total = 0;
    for (int i = 0; i < N_COUNTERS; i++) total += counts[i];
    return total;
}
/* `ALLOC <phase> cycles <n> total <t> malloc … free … bytes <b> first <fn> <size> <call> <k>` */
static void count_report(const char *phase, long cycles, unsigned long total) {
    printf("ALLOC %s cycles %ld total %lu", phase, cycles, total);
    for (int i = 0; i < N_COUNTERS; i++) printf(" %s %lu", COUNTER_NAMES[i], counts[i]);
    printf(" bytes %lu", bytes);
    if (first.function)
        printf(" first %s %zu %s %ld", first.function, first.size, first.call, first.cycle);
    printf("\n");
}

/* ---- configuration --------------------------------------------------------------------- */
#define TICK 0.001
#define MAX_VARS 256
#define MAX_ROWS 20000
#define MAX_COLS 16
#define MAX_PER_TYPE 64

enum { REAL, INTEGER, BOOLEAN, N_TYPES };
static const char *const TYPE_NAMES[N_TYPES] = {"Real", "Integer", "Boolean"};

static struct {
    char name[64];
    fmi2ValueReference vr;
    int type; /* REAL, INTEGER, BOOLEAN or -1 (String) */
    char causality[32];
    double start;
} vars[MAX_VARS];
static int n_vars;
static char guid[128], model[64], unzipped[2048], resource_uri[4096];

static double traj[MAX_ROWS][MAX_COLS];
static char columns[MAX_COLS][64];
static int n_rows, n_cols;

/* What one cycle sets and gets, per type, and where each Real input's value comes from. */
static struct {
    fmi2ValueReference vr[MAX_PER_TYPE];
    int n;
} set[N_TYPES], get[N_TYPES];
static int real_column[MAX_PER_TYPE]; /* trajectory column of each Real input, or -1 */
static double real_in[MAX_PER_TYPE], real_out[MAX_PER_TYPE];
static fmi2Integer int_in[MAX_PER_TYPE], int_out[MAX_PER_TYPE];
static fmi2Boolean bool_in[MAX_PER_TYPE], bool_out[MAX_PER_TYPE];

static int type_of(const char *s) {
    for (int t = 0; t < N_TYPES; t++)
        if (strcmp(s, TYPE_NAMES[t]) == 0) return t;
    return -1;
}

static int read_config(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("SETUP cannot open config %s\n", path);
        return 0;
    }
    char key[16];
    while (fscanf(f, "%15s", key) == 1) {
        if (strcmp(key, "guid") == 0 && fscanf(f, "%127s", guid) == 1) continue;
        if (strcmp(key, "model") == 0 && fscanf(f, "%63s", model) == 1) continue;
        char type[16], start[64];
        if (strcmp(key, "var") == 0 && n_vars < MAX_VARS &&
            fscanf(f, "%63s %u %15s %31s %63s", vars[n_vars].name, &vars[n_vars].vr, type,
                   vars[n_vars].causality, start) == 5) {
            vars[n_vars].type = type_of(type);
            vars[n_vars].start = strcmp(start, "-") == 0 ? 0.0 : strtod(start, NULL);
            n_vars++;
            continue;
        }
        printf("SETUP bad config line starting with `%s` in %s\n", key, path);
        fclose(f);
        return 0;
    }
    fclose(f);
    if (!guid[0] || !model[0] || !n_vars) {
        printf("SETUP config %s lacks `model`, `guid` or `var` lines\n", path);
        return 0;
    }
    return 1;
}

static int read_trajectory(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("SETUP cannot open trajectory %s\n", path);
        return 0;
    }
    static char line[4096];
    if (!fgets(line, sizeof line, f)) {
        printf("SETUP trajectory %s is empty\n", path);
        fclose(f);
        return 0;
    }
    line[strcspn(line, "\r\n")] = 0;
    for (char *tok = strtok(line, ","); tok && n_cols < MAX_COLS; tok = strtok(NULL, ","))
        snprintf(columns[n_cols++], sizeof columns[0], "%s", tok);
    while (n_rows < MAX_ROWS && fgets(line, sizeof line, f)) {
        char *p = line, *end;
        for (int j = 0; j < n_cols; j++) {
            traj[n_rows][j] = strtod(p, &end);
            p = end + 1;
        }
        n_rows++;
    }
    fclose(f);
    if (n_rows < 2) {
        printf("SETUP trajectory %s has %d rows, need 2\n", path, n_rows);
        return 0;
    }
    return 1;
}

/* The cycle's lists: inputs (set) and outputs (get, or the parameters of a type with none). */
static int plan(void) {
    int from_trajectory = 0;
    for (int i = 0; i < n_vars; i++) {
        int t = vars[i].type;
        if (t < 0 || strcmp(vars[i].causality, "input") != 0) continue;
        if (set[t].n == MAX_PER_TYPE) return 0;
        int k = set[t].n++;
        set[t].vr[k] = vars[i].vr;
        if (t == REAL) {
            real_column[k] = -1;
            real_in[k] = vars[i].start;
            for (int j = 1; j < n_cols; j++)
                if (strcmp(columns[j], vars[i].name) == 0) real_column[k] = j;
            from_trajectory += real_column[k] >= 0;
        } else if (t == INTEGER) {
            int_in[k] = (fmi2Integer)vars[i].start;
        } else {
            bool_in[k] = vars[i].start != 0.0;
        }
    }
    int has_outputs[N_TYPES] = {0};
    for (int pass = 0; pass < 2; pass++)
        for (int i = 0; i < n_vars; i++) {
            int t = vars[i].type;
            const char *wanted = pass == 0 ? "output" : "parameter";
            if (t < 0 || strcmp(vars[i].causality, wanted) != 0) continue;
            if (pass == 0) has_outputs[t] = 1;
            if (pass == 1 && has_outputs[t]) continue;
            if (get[t].n == MAX_PER_TYPE) return 0;
            get[t].vr[get[t].n++] = vars[i].vr;
        }
    if (!from_trajectory) {
        printf("SETUP no column of the trajectory names a Real input of %s\n", model);
        return 0;
    }
    printf("INFO cycle: set Real %d (%d from the trajectory), Integer %d, Boolean %d; get Real "
           "%d, Integer %d, Boolean %d\n",
           set[REAL].n, from_trajectory, set[INTEGER].n, set[BOOLEAN].n, get[REAL].n,
           get[INTEGER].n, get[BOOLEAN].n);
    return 1;
}

/* ---- the logger ------------------------------------------------------------------------ */
static long n_logged;
static char last_message[1024];
/* Formats the message into a static buffer, as a minimal real-time logger would. */
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String format, ...) {
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    va_list ap;
    va_start(ap, format);
    vsnprintf(last_message, sizeof last_message, format, ap);
    va_end(ap);
    n_logged++;
}
static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* ---- the cycle ------------------------------------------------------------------------- */
static long row_of(long k) {
    long period = 2L * (n_rows - 1);
    long j = k % period;
    return j < n_rows ? j : period - j;
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

#define CALL(f, ...) (current_call = "fmi2" #f, fmi.f(__VA_ARGS__))

/* Cycle k; `expect` is the status fmi2DoStep must return; `poison` sets the first trajectory
   input to NaN (the warning path). `step_ns` receives fmi2DoStep's time. 1 when every call
   returned what it must. */
static int cycle(fmi2Component c, long k, fmi2Status expect, int poison, double *step_ns) {
    current_cycle = k;
    const double *row = traj[row_of(k)];
    int poisoned = 0;
    for (int i = 0; i < set[REAL].n; i++)
        if (real_column[i] >= 0) {
            real_in[i] = poison && !poisoned ? NAN : row[real_column[i]];
            poisoned = 1;
        }
    int ok = CALL(SetReal, c, set[REAL].vr, (size_t)set[REAL].n, real_in) == fmi2OK;
    ok &= CALL(SetInteger, c, set[INTEGER].vr, (size_t)set[INTEGER].n, int_in) == fmi2OK;
    ok &= CALL(SetBoolean, c, set[BOOLEAN].vr, (size_t)set[BOOLEAN].n, bool_in) == fmi2OK;
    double t0 = now_ns();
    ok &= CALL(DoStep, c, (double)k * TICK, TICK, 1) == expect;
    *step_ns = now_ns() - t0;
    ok &= CALL(GetReal, c, get[REAL].vr, (size_t)get[REAL].n, real_out) == fmi2OK;
    ok &= CALL(GetInteger, c, get[INTEGER].vr, (size_t)get[INTEGER].n, int_out) == fmi2OK;
    ok &= CALL(GetBoolean, c, get[BOOLEAN].vr, (size_t)get[BOOLEAN].n, bool_out) == fmi2OK;
    current_call = "-";
    current_cycle = -1;
    return ok;
}

static fmi2Component start(int logging_on) {
    fmi2Component c = fmi.Instantiate("cycle", fmi2CoSimulation, guid, resource_uri, &callbacks,
                                      0, logging_on);
    if (!c) return NULL;
    if (fmi.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) != fmi2OK ||
        fmi.EnterInitializationMode(c) != fmi2OK || fmi.ExitInitializationMode(c) != fmi2OK) {
        fmi.FreeInstance(c);
        return NULL;
    }
    return c;
}

/* ---- statistics ------------------------------------------------------------------------ */
#define MAX_CYCLES 2000000
static double cycle_ns[MAX_CYCLES], step_ns[MAX_CYCLES];

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
/* `TIME <what> n <n> median_us … p99_us … p99_9_us … max_us …` (nearest rank: the value at
   round((n − 1)·q) of the sorted times, as fmu/benches/tick.rs). Sorts `ns`. */
static void report_times(const char *what, double *ns, long n) {
    qsort(ns, (size_t)n, sizeof ns[0], by_value);
#define Q(q) (ns[(long)llround((double)(n - 1) * (q))] / 1000.0)
    printf("TIME %s n %ld median_us %.3f p99_us %.3f p99_9_us %.3f max_us %.3f\n", what, n,
           Q(0.5), Q(0.99), Q(0.999), Q(1.0));
#undef Q
}

/* ---- modes ----------------------------------------------------------------------------- */
static int fail(const char *why) {
    printf("FAIL %s\n", why);
    return 1;
}

static int mode_alloc(long cycles) {
    /* Self-check 1: the harness's own malloc/free (through volatile pointers, so the compiler
       cannot drop the pair) are seen as exactly one each. */
    void *(*volatile do_malloc)(size_t) = malloc;
    void (*volatile do_free)(void *) = free;
    count_start();
    do_free(do_malloc(24));
    unsigned long total = count_stop();
    count_report("self_check_harness", 0, total);
    if (counts[C_MALLOC] != 1 || counts[C_FREE] != 1 || total != 2)
        return fail("self-check: a deliberate malloc + free was not counted as one of each");

    /* Self-check 2: the library's allocations are seen (instantiate and initialise allocate). */
    count_start();
    fmi2Component c = start(0);
    total = count_stop();
    count_report("self_check_library_initialisation", 0, total);
    if (!c) return fail("instantiation or initialisation failed");
    if (total == 0)
        return fail("self-check: fmi2Instantiate + initialisation showed no heap call: the "
                    "counter does not see the library's allocations");

    /* The steady cycle, from the first cycle after initialisation. */
    double ns;
    int ok = 1;
    long k = 0;
    count_start();
    for (; k < cycles && ok; k++) ok = cycle(c, k, fmi2OK, 0, &ns);
    total = count_stop();
    count_report("steady_cycle", k, total);
    if (!ok) return fail("an FMI call of the steady cycle did not return fmi2OK");

    /* The warning path with logging off (the default): a disabled category costs nothing. */
    long warn = cycles < 1000 ? cycles : 1000, n_logged_before = n_logged;
    count_start();
    for (long j = 0; j < warn && ok; j++, k++) ok = cycle(c, k, fmi2Warning, 1, &ns);
    total = count_stop();
    count_report("warning_logging_off", warn, total);
    if (!ok) return fail("the warning path did not return fmi2Warning (or another call failed)");
    if (n_logged != n_logged_before) return fail("a message was logged with logging off");

    count_start();
    fmi.FreeInstance(c);
    total = count_stop();
    count_report("free_instance", 0, total);
    return 0;
}

static int mode_time(long cycles, long warmup) {
    fmi2Component c = start(0);
    if (!c) return fail("instantiation or initialisation failed");
    double ns, first_cycle = 0.0;
    long k = 0;
    int ok = 1;
    for (; k < warmup && ok; k++) {
        double t0 = now_ns();
        ok = cycle(c, k, fmi2OK, 0, &ns);
        if (k == 0) first_cycle = now_ns() - t0;
    }
    for (long i = 0; i < cycles && ok; i++, k++) {
        double t0 = now_ns();
        ok = cycle(c, k, fmi2OK, 0, &step_ns[i]);
        cycle_ns[i] = now_ns() - t0;
    }
    fmi.FreeInstance(c);
    if (!ok) return fail("an FMI call of the cycle did not return fmi2OK");
    printf("TIME first_cycle_after_initialisation_us %.3f (warm-up cycles %ld)\n",
           first_cycle / 1000.0, warmup);
    report_times("cycle", cycle_ns, cycles);
    report_times("do_step", step_ns, cycles);
    return 0;
}

static int mode_log(long cycles, long warmup) {
    fmi2Component c = start(1); /* loggingOn = true: every category */
    if (!c) return fail("instantiation or initialisation failed");
    double ns;
    long k = 0;
    int ok = 1;
    for (; k < warmup && ok; k++) ok = cycle(c, k, fmi2OK, 0, &ns);
    for (int on = 1; on >= 0 && ok; on--) {
        if (!on) ok = fmi.SetDebugLogging(c, 0, 0, NULL) == fmi2OK;
        long logged_before = n_logged;
        count_start();
        for (long i = 0; i < cycles && ok; i++, k++) {
            double t0 = now_ns();
            ok = cycle(c, k, fmi2Warning, 1, &step_ns[i]);
            cycle_ns[i] = now_ns() - t0;
        }
        unsigned long total = count_stop();
        const char *phase = on ? "warning_logging_on" : "warning_logging_off";
        if (!ok) break;
        count_report(phase, cycles, total);
        printf("LOG %s messages %ld", phase, n_logged - logged_before);
        if (on) printf(" last_message_bytes %zu last_message %s", strlen(last_message),
                       last_message);
        printf("\n");
        char what[64];
        snprintf(what, sizeof what, "%s_do_step", phase);
        report_times(what, step_ns, cycles);
    }
    fmi.FreeInstance(c);
    return ok ? 0 : fail("the warning path did not return fmi2Warning (or another call failed)");
}

static void options(int argc, char **argv, int from, long *warmup) {
    for (int i = from; i < argc; i++) {
        if (strcmp(argv[i], "--warmup") == 0 && i + 1 < argc) {
            *warmup = atol(argv[++i]);
        } else if (strcmp(argv[i], "--cpu") == 0 && i + 1 < argc) {
            int cpu = atoi(argv[++i]);
            cpu_set_t set_;
            CPU_ZERO(&set_);
            CPU_SET(cpu, &set_);
            int r = sched_setaffinity(0, sizeof set_, &set_);
            printf("INFO pinned to CPU %d: %s\n", cpu, r == 0 ? "ok" : strerror(errno));
        } else if (strcmp(argv[i], "--mlock") == 0) {
            int r = mlockall(MCL_CURRENT | MCL_FUTURE);
            printf("INFO mlockall: %s\n", r == 0 ? "ok" : strerror(errno));
        } else if (strcmp(argv[i], "--fifo") == 0 && i + 1 < argc) {
            struct sched_param p = {.sched_priority = atoi(argv[++i])};
            int r = sched_setscheduler(0, SCHED_FIFO, &p);
            printf("INFO SCHED_FIFO priority %d: %s\n", p.sched_priority,
                   r == 0 ? "ok" : strerror(errno));
        } else {
            printf("INFO unknown option %s ignored\n", argv[i]);
        }
    }
}

int main(int argc, char **argv) {
    setvbuf(stdout, NULL, _IONBF, 0);
    if (argc < 6) {
        printf("SETUP usage: fmu_cycle <unzipped FMU dir> <config> <trajectory.csv> "
               "alloc|time|log <cycles> [--warmup N] [--cpu K] [--mlock] [--fifo P]\n");
        return 2;
    }
    const char *mode = argv[4];
    long cycles = atol(argv[5]), warmup = 200;
    if (cycles < 1 || cycles > MAX_CYCLES) {
        printf("SETUP <cycles> = %s: must be in 1..%d\n", argv[5], MAX_CYCLES);
        return 2;
    }
    folder_arg(argv[1], unzipped, sizeof unzipped);
    if (!read_config(argv[2]) || !read_trajectory(argv[3]) || !plan()) return 2;
    make_uri("file:///", unzipped, resource_uri, sizeof resource_uri);
    char path[2300];
    if (!load_fmu(unzipped, model, path, sizeof path)) return 2;
    printf("INFO binary %s\nINFO trajectory %d rows, played forwards and backwards\n", path,
           n_rows);
    options(argc, argv, 6, &warmup);
    if (strcmp(mode, "alloc") == 0) return mode_alloc(cycles);
    if (strcmp(mode, "time") == 0) return mode_time(cycles, warmup);
    if (strcmp(mode, "log") == 0) return mode_log(cycles, warmup);
    printf("SETUP unknown mode `%s` (alloc, time or log)\n", mode);
    return 2;
}
