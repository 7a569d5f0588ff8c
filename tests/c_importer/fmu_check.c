/*
 * fmu_check: a small FMI 2.0 co-simulation importer in plain C that loads the binary of an
 * unpacked freexo FMU (the controller `freexo` or the plant `freexo_plant`: one shared library
 * under two names) and runs the checks the fmpy tests (tests/python/test_fmu.py) run: the ADL
 * trajectory replay, the misuse checks and the state save/restore checks.
 *
 * The same source builds for Linux (cc, dlopen: binaries/linux64/freexo.so) and for Windows
 * (x86_64-w64-mingw32-gcc, LoadLibrary: binaries/win64/freexo.dll, run under Wine in the tests),
 * so tests/python/test_windows.py can compare the two platforms' θ on the same inputs.
 *
 * usage: fmu_check <unzipped FMU dir> <config> <trajectory.csv> <theta_out.csv>
 *   <unzipped FMU dir>: a native absolute path (C:\... or Z:\... on Windows), used both to load
 *     the binary and to build the resource URI file:///.../resources (percent-encoded);
 *   <config>: lines `model <freexo|freexo_plant>` (the model identifier: the binary's name and
 *     which inputs, outputs and model-specific checks apply), `guid <GUID>` and
 *     `vr <name> <value reference>` (written by the test from modelDescription.xml);
 *   <trajectory.csv>: time + the 7 input columns per 1 ms (the controller: wrist targets,
 *     target/fmu/adl_wrist.csv; the plant: joint commands, target/fmu/adl_theta.csv);
 *   <theta_out.csv>: written with the first 7 outputs (the controller's θ1..θ7, the plant's
 *     measured θ1..θ7; rad, %.17g) after each of the REPLAY_STEPS steps.
 * Prints `PASS <check>`, `FAIL <check>: <reason>` or `SKIP <check>` (a check of the other
 * model) per check; the exit code is the number of failed checks (2 for a usage or set-up
 * error before any check ran: `SETUP <reason>`).
 *
 * The FMI 2.0 types, loading and the resource URI are in fmi2_import.h (shared with
 * fmu_cycle.c), so the importer needs no header beyond the C library and the OS loader.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_import.h"

#ifndef _WIN32
#include <pthread.h>
#endif

static const char *const ALL_FUNCTIONS[34] = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
};

/* ---- inputs ---------------------------------------------------------------------------- */
#define REPLAY_STEPS 2000
#define TICK 0.001
#define MAX_ROWS 20000
#define N_THETA 7
#define N_OUT 9 /* the outputs test_fmu.py's tests compare (Case.compared there) */

static double traj[MAX_ROWS][7];
static int n_rows;
static char guid[128];
static char model[64];
static char resource_uri[4096];
static char unzipped[2048];

/* What differs between the two models: inputs, compared outputs, an output (the first), a
   parameter fixed after initialisation with a valid value, the parameter naming a resource. */
static const struct Model {
    const char *identifier;
    const char *inputs[7];
    const char *outputs[N_OUT];
    const char *fixed_parameter;
    double fixed_value;
    const char *resource_parameter;
} MODELS[] = {
    {"freexo",
     {"target_px", "target_py", "target_pz", "target_qw", "target_qx", "target_qy", "target_qz"},
     {"theta_1", "theta_2", "theta_3", "theta_4", "theta_5", "theta_6", "theta_7",
      "orientation_error", "girdle_error_1"},
     "damping_position", 0.01, "model_file"},
    {"freexo_plant",
     {"theta_cmd_1", "theta_cmd_2", "theta_cmd_3", "theta_cmd_4", "theta_cmd_5", "theta_cmd_6",
      "theta_cmd_7"},
     {"measured_theta_1", "measured_theta_2", "measured_theta_3", "measured_theta_4",
      "measured_theta_5", "measured_theta_6", "measured_theta_7", "velocity_6", "torque_6"},
     "bandwidth_hz", 5.0, "kinematics_file"},
};
static const struct Model *m;
static int is_controller(void) { return strcmp(m->identifier, "freexo") == 0; }

static fmi2ValueReference vr_in[7], vr_out[N_OUT];
static fmi2ValueReference vr_status, vr_enable, vr_fixed_parameter, vr_resource_parameter;

#define MAX_VARS 256
static struct {
    char name[64];
    fmi2ValueReference vr;
} vars[MAX_VARS];
static int n_vars;

static int lookup(const char *name, fmi2ValueReference *out) {
    for (int i = 0; i < n_vars; i++)
        if (strcmp(vars[i].name, name) == 0) {
            *out = vars[i].vr;
            return 1;
        }
    fprintf(stdout, "SETUP the config has no value reference for %s\n", name);
    return 0;
}

static int read_config(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("SETUP cannot open config %s\n", path);
        return 0;
    }
    char key[16], a[128];
    unsigned b;
    while (fscanf(f, "%15s", key) == 1) {
        if (strcmp(key, "guid") == 0 && fscanf(f, "%127s", guid) == 1) continue;
        if (strcmp(key, "model") == 0 && fscanf(f, "%63s", model) == 1) continue;
        if (strcmp(key, "vr") == 0 && n_vars < MAX_VARS && fscanf(f, "%63s %u", a, &b) == 2) {
            strcpy(vars[n_vars].name, a);
            vars[n_vars++].vr = b;
            continue;
        }
        printf("SETUP bad config line starting with `%s` in %s\n", key, path);
        fclose(f);
        return 0;
    }
    fclose(f);
    for (size_t i = 0; i < sizeof MODELS / sizeof MODELS[0]; i++)
        if (strcmp(MODELS[i].identifier, model) == 0) m = &MODELS[i];
    if (!m) {
        printf("SETUP the config names no known model (`model %s`)\n", model);
        return 0;
    }
    int ok = guid[0] != 0;
    for (int j = 0; j < 7; j++) ok = ok && lookup(m->inputs[j], &vr_in[j]);
    for (int j = 0; j < N_OUT; j++) ok = ok && lookup(m->outputs[j], &vr_out[j]);
    return ok && lookup("status", &vr_status) &&
           (!is_controller() || lookup("enable", &vr_enable)) &&
           lookup(m->fixed_parameter, &vr_fixed_parameter) &&
           lookup(m->resource_parameter, &vr_resource_parameter);
}

static int read_trajectory(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) {
        printf("SETUP cannot open trajectory %s\n", path);
        return 0;
    }
    char line[1024];
    if (!fgets(line, sizeof line, f)) { /* header */
        fclose(f);
        return 0;
    }
    while (n_rows < MAX_ROWS && fgets(line, sizeof line, f)) {
        char *p = line, *end;
        strtod(p, &end); /* time */
        for (int j = 0; j < 7; j++) {
            p = end + 1;
            traj[n_rows][j] = strtod(p, &end);
        }
        n_rows++;
    }
    fclose(f);
    if (n_rows < 6000) {
        printf("SETUP trajectory %s has %d rows, need 6000\n", path, n_rows);
        return 0;
    }
    return 1;
}

/* ---- logger: records (status, message) of the current check -------------------------- */
#define MAX_LOG 64
static struct {
    fmi2Status status;
    char name[64];
    char format[16];
    char message[512];
} logs[MAX_LOG];
static int n_logs;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String format, ...) {
    (void)env;
    (void)category;
    if (n_logs >= MAX_LOG) return;
    va_list ap;
    va_start(ap, format);
    vsnprintf(logs[n_logs].message, sizeof logs[n_logs].message, format, ap);
    va_end(ap);
    logs[n_logs].status = status;
    snprintf(logs[n_logs].name, sizeof logs[n_logs].name, "%s", name ? name : "");
    snprintf(logs[n_logs].format, sizeof logs[n_logs].format, "%s", format ? format : "");
    n_logs++;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* A message of at least `min_status` contains `text`. */
static int logged(fmi2Status min_status, const char *text) {
    for (int i = 0; i < n_logs; i++)
        if (logs[i].status >= min_status && strstr(logs[i].message, text)) return 1;
    return 0;
}

/* ---- helpers --------------------------------------------------------------------------- */
static char why[8192];
#define REQUIRE(cond, ...)                                                                    \
    do {                                                                                      \
        if (!(cond)) {                                                                        \
            snprintf(why, sizeof why, __VA_ARGS__);                                           \
            return 0;                                                                         \
        }                                                                                     \
    } while (0)
#define OK(call) REQUIRE((call) == fmi2OK, "%s (line %d) did not return fmi2OK", #call, __LINE__)
#define FAILS(call)                                                                           \
    REQUIRE((call) >= fmi2Error, "%s (line %d) was accepted, expected fmi2Error", #call,      \
            __LINE__)

static fmi2Component instantiate_uri(const char *name, const char *uri, int logging_on) {
    return fmi.Instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, 0, logging_on);
}
static fmi2Component instantiate(const char *name) {
    return instantiate_uri(name, resource_uri, 0);
}
static int start(fmi2Component c, double t0) {
    return fmi.SetupExperiment(c, 0, 0.0, t0, 0, 0.0) == fmi2OK &&
           fmi.EnterInitializationMode(c) == fmi2OK && fmi.ExitInitializationMode(c) == fmi2OK;
}
static int set_target(fmi2Component c, int row) {
    return fmi.SetReal(c, vr_in, 7, traj[row % n_rows]) == fmi2OK;
}
static int outputs(fmi2Component c, double out[N_OUT]) {
    return fmi.GetReal(c, vr_out, N_OUT, out) == fmi2OK;
}
static int status_of(fmi2Component c) {
    fmi2Integer s = -1;
    fmi.GetInteger(c, &vr_status, 1, &s);
    return s;
}
/* Steps rows t0..t0+n-1 (set target, 1 ms step from row·1 ms), outputs into out[n][N_OUT]. */
static int run(fmi2Component c, int t0, int n, double (*out)[N_OUT]) {
    for (int k = 0; k < n; k++) {
        if (!set_target(c, t0 + k)) return 0;
        if (fmi.DoStep(c, (t0 + k) * TICK, TICK, 1) != fmi2OK) return 0;
        if (!outputs(c, out[k])) return 0;
    }
    return 1;
}
static double run_a[600][N_OUT], run_b[600][N_OUT];
static int same(int n) { return memcmp(run_a, run_b, sizeof(double) * N_OUT * (size_t)n) == 0; }

/* ---- checks ---------------------------------------------------------------------------- */
static const char *theta_path;

static int check_exports(void) {
    for (int i = 0; i < 34; i++)
        REQUIRE(symbol(ALL_FUNCTIONS[i]), "%s is not exported", ALL_FUNCTIONS[i]);
    REQUIRE(strcmp(fmi.GetVersion(), "2.0") == 0, "fmi2GetVersion = %s", fmi.GetVersion());
    REQUIRE(strcmp(fmi.GetTypesPlatform(), "default") == 0, "fmi2GetTypesPlatform = %s",
            fmi.GetTypesPlatform());
    return 1;
}

static int check_replay_2000_steps(void) {
    fmi2Component c = instantiate("replay");
    REQUIRE(c, "fmi2Instantiate with %s returned NULL: %s", resource_uri,
            n_logs ? logs[0].message : "no log message");
    REQUIRE(start(c, 0.0), "initialisation failed: %s", n_logs ? logs[0].message : "no log");
    FILE *f = fopen(theta_path, "w");
    REQUIRE(f, "cannot write %s", theta_path);
    fprintf(f, "step,theta_1,theta_2,theta_3,theta_4,theta_5,theta_6,theta_7,status\n");
    int bad = -1;
    for (int k = 0; k < REPLAY_STEPS; k++) {
        double out[N_OUT];
        if (!set_target(c, k) || fmi.DoStep(c, k * TICK, TICK, 1) != fmi2OK || !outputs(c, out)) {
            bad = k;
            break;
        }
        int s = status_of(c);
        fprintf(f, "%d", k);
        for (int j = 0; j < N_THETA; j++) {
            fprintf(f, ",%.17g", out[j]);
            if (!isfinite(out[j])) bad = k;
        }
        fprintf(f, ",%d\n", s);
        if (s != 1 && s != 2) bad = k;
        if (bad >= 0) break;
    }
    fclose(f);
    fmi.FreeInstance(c);
    REQUIRE(bad < 0, "step %d failed, gave a non-finite θ or a status other than 1, 2", bad);
    return 1;
}

static int check_do_step_before_initialisation_is_an_error(void) {
    fmi2Component c = instantiate("early");
    REQUIRE(c, "instantiate failed");
    FAILS(fmi.DoStep(c, 0.0, TICK, 1));
    REQUIRE(logged(fmi2Error, "not allowed"), "no error message saying `not allowed`");
    fmi.FreeInstance(c);
    return 1;
}

static int check_step_size_must_be_a_multiple_of_1ms(void) {
    fmi2Component c = instantiate("h");
    REQUIRE(c && start(c, 0.0), "set-up failed");
    OK(fmi.DoStep(c, 0.0, 0.0010000000000000009, 1)); /* fmpy-style jitter: one tick */
    OK(fmi.DoStep(c, 0.001, 0.002, 1));                /* two ticks */
    FAILS(fmi.DoStep(c, 0.003, 0.0015, 1));
    REQUIRE(logged(fmi2Error, "multiple"), "no error message saying `multiple`");
    OK(fmi.Reset(c));
    REQUIRE(start(c, 0.0), "restart failed");
    FAILS(fmi.DoStep(c, 0.0, -0.001, 1));
    fmi.FreeInstance(c);
    return 1;
}

static int check_communication_point_must_match_instance_time(void) {
    fmi2Component c = instantiate("t");
    REQUIRE(c && start(c, 1.0), "set-up failed");
    OK(fmi.DoStep(c, 1.0, TICK, 1));
    FAILS(fmi.DoStep(c, 1.5, TICK, 1));
    REQUIRE(logged(fmi2Error, "currentCommunicationPoint"),
            "no error message naming currentCommunicationPoint");
    fmi.FreeInstance(c);
    return 1;
}

static int check_unknown_value_reference_and_setting_an_output_are_errors(void) {
    fmi2Component c = instantiate("vr");
    REQUIRE(c && start(c, 0.0), "set-up failed");
    fmi2ValueReference unknown = 100000;
    double x = 0.0;
    FAILS(fmi.GetReal(c, &unknown, 1, &x));
    OK(fmi.Reset(c));
    REQUIRE(start(c, 0.0), "restart failed");
    FAILS(fmi.SetReal(c, &vr_out[0], 1, &x)); /* an output */
    OK(fmi.Reset(c));
    REQUIRE(start(c, 0.0), "restart failed");
    x = m->fixed_value;
    FAILS(fmi.SetReal(c, &vr_fixed_parameter, 1, &x)); /* fixed after initialisation */
    REQUIRE(logged(fmi2Error, "100000") && logged(fmi2Error, "output") &&
                logged(fmi2Error, "fixed"),
            "the error messages do not name 100000, output and fixed");
    fmi.FreeInstance(c);
    return 1;
}

static int check_nan_and_non_unit_quaternion_hold_last_output_with_warning(void) {
    if (!is_controller()) return -1;
    fmi2Component c = instantiate_uri("nan", resource_uri, 1);
    REQUIRE(c && start(c, 0.0), "set-up failed");
    double good[N_OUT], now[N_OUT];
    REQUIRE(set_target(c, 0) && fmi.DoStep(c, 0.0, TICK, 1) == fmi2OK && outputs(c, good),
            "first step failed");
    double nan = NAN, two = 2.0;
    OK(fmi.SetReal(c, &vr_in[0], 1, &nan));
    REQUIRE(fmi.DoStep(c, 0.001, TICK, 0) == fmi2Warning, "NaN input: not a warning");
    REQUIRE(outputs(c, now) && memcmp(now, good, sizeof good) == 0, "NaN: outputs not held");
    REQUIRE(status_of(c) == 3, "NaN: status %d, expected 3", status_of(c));
    REQUIRE(set_target(c, 1), "set target");
    OK(fmi.SetReal(c, &vr_in[3], 1, &two));
    REQUIRE(fmi.DoStep(c, 0.002, TICK, 0) == fmi2Warning, "|q| = 2: not a warning");
    REQUIRE(outputs(c, now) && memcmp(now, good, sizeof good) == 0, "|q| = 2: outputs not held");
    REQUIRE(logged(fmi2Warning, "norm"), "no warning naming the quaternion norm");
    REQUIRE(set_target(c, 3), "set target");
    OK(fmi.DoStep(c, 0.003, TICK, 1));
    int s = status_of(c);
    REQUIRE(s == 1 || s == 2, "no recovery after valid input: status %d", s);
    fmi.FreeInstance(c);
    return 1;
}

static int check_disabled_holds_outputs(void) {
    if (!is_controller()) return -1;
    fmi2Component c = instantiate("off");
    REQUIRE(c && start(c, 0.0), "set-up failed");
    double good[N_OUT], now[N_OUT];
    REQUIRE(set_target(c, 0) && fmi.DoStep(c, 0.0, TICK, 1) == fmi2OK && outputs(c, good),
            "first step failed");
    fmi2Boolean off = 0;
    OK(fmi.SetBoolean(c, &vr_enable, 1, &off));
    REQUIRE(set_target(c, 500), "set target");
    OK(fmi.DoStep(c, 0.001, TICK, 1));
    REQUIRE(outputs(c, now) && memcmp(now, good, sizeof good) == 0, "outputs not held");
    REQUIRE(status_of(c) == 4, "status %d, expected 4", status_of(c));
    fmi.FreeInstance(c);
    return 1;
}

/* The plant: a non-finite command holds the last valid one (fmi2Warning, status 3, finite
   outputs). */
static int check_non_finite_command_holds_the_last_one_with_warning(void) {
    if (is_controller()) return -1;
    fmi2Component c = instantiate_uri("nan", resource_uri, 1);
    REQUIRE(c && start(c, 0.0), "set-up failed");
    double now[N_OUT], nan = NAN;
    REQUIRE(set_target(c, 0) && fmi.DoStep(c, 0.0, TICK, 1) == fmi2OK, "first step failed");
    OK(fmi.SetReal(c, &vr_in[5], 1, &nan));
    REQUIRE(fmi.DoStep(c, 0.001, TICK, 0) == fmi2Warning, "NaN command: not a warning");
    REQUIRE(status_of(c) == 3, "NaN command: status %d, expected 3", status_of(c));
    REQUIRE(outputs(c, now), "outputs");
    for (int j = 0; j < N_OUT; j++) REQUIRE(isfinite(now[j]), "output %d not finite", j);
    REQUIRE(logged(fmi2Warning, "theta_cmd"), "no warning naming theta_cmd");
    REQUIRE(set_target(c, 2), "set command");
    OK(fmi.DoStep(c, 0.002, TICK, 1));
    REQUIRE(status_of(c) == 1, "no recovery after a valid command: status %d", status_of(c));
    fmi.FreeInstance(c);
    return 1;
}

static int check_wrong_guid_and_null_resource_location_fail_instantiation(void) {
    fmi2Component c = fmi.Instantiate("g", fmi2CoSimulation, "{wrong}", resource_uri, &callbacks,
                                      0, 0);
    REQUIRE(!c, "a wrong GUID was accepted");
    REQUIRE(logged(fmi2Error, "GUID"), "no error message naming the GUID");
    c = instantiate_uri("n", NULL, 0);
    REQUIRE(!c, "a NULL resource location was accepted");
    REQUIRE(logged(fmi2Error, "NULL"), "no error message saying NULL");
    return 1;
}

/* The URI forms an importer may pass all reach the resources: file:///, file:/,
   file://localhost/ and (Windows) the drive letter in the other case. The folder's name has a
   space, so every form is percent-encoded. */
static int check_resource_uri_forms(void) {
    char uri[4200];
    const char *prefixes[] = {"file:///", "file:/", "file://localhost/", "file:///"};
    for (int form = 0; form < 4; form++) {
        char dir[2048];
        snprintf(dir, sizeof dir, "%s", unzipped);
#ifdef _WIN32
        if (form == 3) dir[0] = (char)(dir[0] ^ 0x20); /* the other case of the drive letter */
#endif
        make_uri(prefixes[form], dir, uri, sizeof uri);
        n_logs = 0;
        fmi2Component c = instantiate_uri("uri", uri, 0);
        REQUIRE(c, "instantiate with %s failed", uri);
        int ok = start(c, 0.0);
        fmi.FreeInstance(c);
        REQUIRE(ok, "initialisation with %s failed: %s", uri, n_logs ? logs[0].message : "");
    }
    return 1;
}

static int check_logger_is_called_with_percent_s_and_own_name(void) {
    fmi2Component c = instantiate_uri("who%d", resource_uri, 0);
    REQUIRE(c, "instantiate failed");
    FAILS(fmi.DoStep(c, 0.0, TICK, 1));
    REQUIRE(n_logs > 0, "no log message");
    for (int i = 0; i < n_logs; i++) {
        REQUIRE(strcmp(logs[i].format, "%s") == 0, "format `%s`, expected %%s", logs[i].format);
        REQUIRE(strcmp(logs[i].name, "who%d") == 0, "instance name `%s`", logs[i].name);
    }
    fmi.FreeInstance(c);
    return 1;
}

static int check_set_debug_logging_accepts_declared_categories_only(void) {
    fmi2Component c = instantiate("cat");
    REQUIRE(c, "instantiate failed");
    fmi2String good[] = {"logEvents", "logStatusWarning"}, bad[] = {"noSuchCategory"};
    OK(fmi.SetDebugLogging(c, 1, 2, good));
    FAILS(fmi.SetDebugLogging(c, 1, 1, bad));
    REQUIRE(logged(fmi2Error, "noSuchCategory"), "no error message naming noSuchCategory");
    fmi.FreeInstance(c);
    return 1;
}

static int check_get_set_fmu_state_reproduces_outputs(void) {
    fmi2Component c = instantiate("st");
    REQUIRE(c && start(c, 0.0), "set-up failed");
    REQUIRE(run(c, 0, 200, run_a), "warm-up failed");
    fmi2FMUstate s = NULL;
    OK(fmi.GetFMUstate(c, &s));
    REQUIRE(run(c, 200, 300, run_a), "run a failed");
    OK(fmi.SetFMUstate(c, s));
    REQUIRE(run(c, 200, 300, run_b), "run b failed");
    REQUIRE(same(300), "outputs after fmi2SetFMUstate differ");
    OK(fmi.FreeFMUstate(c, &s));
    fmi.FreeInstance(c);
    return 1;
}

static int check_serialized_state_restores_into_a_fresh_instance(void) {
    fmi2Component a = instantiate("s1"), b = instantiate("s2");
    REQUIRE(a && b && start(a, 0.0), "set-up failed");
    REQUIRE(run(a, 0, 150, run_a), "warm-up failed");
    fmi2FMUstate s = NULL, t = NULL;
    size_t n = 0;
    OK(fmi.GetFMUstate(a, &s));
    OK(fmi.SerializedFMUstateSize(a, s, &n));
    REQUIRE(n > 0 && n < (1u << 26), "serialized size %zu", n);
    fmi2Byte *blob = malloc(n);
    REQUIRE(blob, "malloc");
    OK(fmi.SerializeFMUstate(a, s, blob, n));
    REQUIRE(run(a, 150, 200, run_a), "run a failed");
    int ok = fmi.DeSerializeFMUstate(b, blob, n, &t) == fmi2OK;
    free(blob);
    REQUIRE(ok, "fmi2DeSerializeFMUstate failed");
    OK(fmi.SetFMUstate(b, t));
    REQUIRE(run(b, 150, 200, run_b), "run b failed");
    REQUIRE(same(200), "the fresh instance's outputs differ");
    OK(fmi.FreeFMUstate(a, &s));
    OK(fmi.FreeFMUstate(b, &t));
    fmi.FreeInstance(a);
    fmi.FreeInstance(b);
    return 1;
}

static int check_reset_returns_to_just_instantiated(void) {
    fmi2Component c = instantiate("r");
    REQUIRE(c && start(c, 0.0) && run(c, 0, 100, run_a), "first run failed");
    OK(fmi.Reset(c));
    REQUIRE(start(c, 0.0) && run(c, 0, 100, run_b), "second run failed");
    REQUIRE(same(100), "outputs after fmi2Reset differ");
    fmi.FreeInstance(c);
    return 1;
}

static int check_two_instances_do_not_interfere(void) {
    fmi2Component alone = instantiate("alone");
    REQUIRE(alone && start(alone, 0.0) && run(alone, 0, 300, run_a), "reference run failed");
    fmi.FreeInstance(alone);
    fmi2Component a = instantiate("a"), b = instantiate("b");
    REQUIRE(a && b && start(a, 0.0) && start(b, 0.0), "set-up failed");
    for (int k = 0; k < 300; k++) {
        REQUIRE(set_target(a, k) && set_target(b, 5000 + 7 * k), "set target");
        OK(fmi.DoStep(b, k * TICK, TICK, 1));
        OK(fmi.DoStep(a, k * TICK, TICK, 1));
        REQUIRE(outputs(a, run_b[k]), "outputs");
    }
    REQUIRE(same(300), "instance a was disturbed by instance b");
    fmi.FreeInstance(a);
    fmi.FreeInstance(b);
    return 1;
}

/* As test_fmu.py's test_instances_in_threads_are_independent: four instances, each in its own
   thread at once, give the outputs of one instance run alone. */
#define N_THREADS 4
#define THREAD_STEPS 400
static double thread_out[N_THREADS][THREAD_STEPS][N_OUT];
static int thread_ok[N_THREADS];
static void thread_body(int i) {
    char name[16];
    snprintf(name, sizeof name, "t%d", i);
    fmi2Component c = instantiate(name);
    thread_ok[i] = c && start(c, 0.0) && run(c, 0, THREAD_STEPS, thread_out[i]);
    if (c) fmi.FreeInstance(c);
}
#ifdef _WIN32
static DWORD WINAPI thread_main(LPVOID arg) {
    thread_body((int)(intptr_t)arg);
    return 0;
}
#else
static void *thread_main(void *arg) {
    thread_body((int)(intptr_t)arg);
    return NULL;
}
#endif

static int check_instances_in_threads_are_independent(void) {
    fmi2Component ref = instantiate("ref");
    REQUIRE(ref && start(ref, 0.0) && run(ref, 0, THREAD_STEPS, run_a), "reference run failed");
    fmi.FreeInstance(ref);
    int started = 0;
#ifdef _WIN32
    HANDLE threads[N_THREADS];
    for (; started < N_THREADS; started++) {
        threads[started] = CreateThread(NULL, 0, thread_main, (LPVOID)(intptr_t)started, 0, NULL);
        if (!threads[started]) break;
    }
    for (int i = 0; i < started; i++) {
        WaitForSingleObject(threads[i], INFINITE);
        CloseHandle(threads[i]);
    }
#else
    pthread_t threads[N_THREADS];
    for (; started < N_THREADS; started++)
        if (pthread_create(&threads[started], NULL, thread_main, (void *)(intptr_t)started) != 0)
            break;
    for (int i = 0; i < started; i++) pthread_join(threads[i], NULL);
#endif
    REQUIRE(started == N_THREADS, "only %d threads started", started);
    for (int i = 0; i < N_THREADS; i++) {
        REQUIRE(thread_ok[i], "thread %d: instantiate, initialise or step failed", i);
        REQUIRE(memcmp(thread_out[i], run_a, sizeof thread_out[i]) == 0,
                "thread %d: outputs differ from the instance run alone", i);
    }
    return 1;
}

static int check_missing_resource_file_fails_initialisation_naming_it(void) {
    fmi2Component c = instantiate("m");
    REQUIRE(c, "instantiate failed");
    fmi2String name = "no_such_model.json";
    OK(fmi.SetString(c, &vr_resource_parameter, 1, &name));
    OK(fmi.SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0));
    OK(fmi.EnterInitializationMode(c));
    FAILS(fmi.ExitInitializationMode(c));
    REQUIRE(logged(fmi2Error, "no_such_model.json"), "the error does not name the file");
    OK(fmi.Reset(c));
    REQUIRE(start(c, 0.0), "no recovery after fmi2Reset");
    fmi.FreeInstance(c);
    return 1;
}

static int check_multi_tick_step_equals_single_ticks_with_held_input(void) {
    fmi2Component a = instantiate("m1"), b = instantiate("m2");
    REQUIRE(a && b && start(a, 0.0) && start(b, 0.0), "set-up failed");
    REQUIRE(set_target(a, 0) && set_target(b, 0), "set target");
    OK(fmi.DoStep(a, 0.0, 0.010, 1)); /* ten ticks in one call */
    for (int k = 0; k < 10; k++) OK(fmi.DoStep(b, k * TICK, TICK, 1));
    REQUIRE(outputs(a, run_a[0]) && outputs(b, run_b[0]) && same(1),
            "one 10 ms step differs from ten 1 ms steps");
    fmi.FreeInstance(a);
    fmi.FreeInstance(b);
    return 1;
}

static const struct {
    const char *name;
    int (*run)(void);
} CHECKS[] = {
#define CHECK(f) {#f, check_##f}
    CHECK(exports),
    CHECK(replay_2000_steps),
    CHECK(do_step_before_initialisation_is_an_error),
    CHECK(step_size_must_be_a_multiple_of_1ms),
    CHECK(communication_point_must_match_instance_time),
    CHECK(unknown_value_reference_and_setting_an_output_are_errors),
    CHECK(nan_and_non_unit_quaternion_hold_last_output_with_warning),
    CHECK(disabled_holds_outputs),
    CHECK(non_finite_command_holds_the_last_one_with_warning),
    CHECK(wrong_guid_and_null_resource_location_fail_instantiation),
    CHECK(resource_uri_forms),
    CHECK(logger_is_called_with_percent_s_and_own_name),
    CHECK(set_debug_logging_accepts_declared_categories_only),
    CHECK(get_set_fmu_state_reproduces_outputs),
    CHECK(serialized_state_restores_into_a_fresh_instance),
    CHECK(reset_returns_to_just_instantiated),
    CHECK(two_instances_do_not_interfere),
    CHECK(instances_in_threads_are_independent),
    CHECK(missing_resource_file_fails_initialisation_naming_it),
    CHECK(multi_tick_step_equals_single_ticks_with_held_input),
#undef CHECK
};

int main(int argc, char **argv) {
    setvbuf(stdout, NULL, _IONBF, 0);
    if (argc != 5) {
        printf("SETUP usage: fmu_check <unzipped FMU dir> <config> <trajectory.csv> "
               "<theta_out.csv>\n");
        return 2;
    }
    folder_arg(argv[1], unzipped, sizeof unzipped);
    theta_path = argv[4];
    if (!read_config(argv[2]) || !read_trajectory(argv[3])) return 2;
    make_uri("file:///", unzipped, resource_uri, sizeof resource_uri);

    char path[2300];
    if (!load_fmu(unzipped, m->identifier, path, sizeof path)) return 2;
    printf("INFO binary %s\nINFO resources %s\n", path, resource_uri);

    int failed = 0;
    for (size_t i = 0; i < sizeof CHECKS / sizeof CHECKS[0]; i++) {
        n_logs = 0;
        why[0] = 0;
        int r = CHECKS[i].run();
        if (r < 0) {
            printf("SKIP %s (not a check of %s)\n", CHECKS[i].name, m->identifier);
        } else if (r) {
            printf("PASS %s\n", CHECKS[i].name);
        } else {
            printf("FAIL %s: %s\n", CHECKS[i].name, why);
            failed++;
        }
    }
    return failed;
}
