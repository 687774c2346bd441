/*
 * Drives libflyonic through episodes and prints every observation and reward, so that
 * capi/tests/c_abi.rs can compare them with flyonic's Rust environments (exact equality).
 *
 *   episode env    CONFIG SEED STEPS          one env, the test actions below
 *   episode policy CONFIG SEED STEPS POLICY   one env, the policy's deterministic actions
 *   episode vec    CONFIG SEED STEPS N        N envs with auto-reset, the test actions
 *   episode errors CONFIG POLICY              error paths; prints "errors ok"
 *   episode memory CONFIG POLICY              the largest sizes (run under an address-space
 *                                             limit): each works or is FLYONIC_ERR_MEMORY, never
 *                                             an abort; prints "memory ok"
 *
 * Output lines: "sizes OBS_DIM ACTION_DIM", "obs ROW v...", "step K ROW REWARD TERMINATED
 * TRUNCATED", "info v..." (numbers as %.17g, which reads back exactly).
 *
 * The test action of step k, entry j, in the effective bounds [lo, hi]:
 *   lo[j] + 0.2 * (hi[j] - lo[j]) + 0.01 * ((k * (j + 1)) % 7)
 */
#include "flyonic.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void fail(const char *what, int status) {
    fprintf(stderr, "%s failed with status %d: %s\n", what, status, flyonic_last_error_message());
    exit(1);
}

#define CHECK(call)                                                                                          \
    do {                                                                                                     \
        int status_ = (call);                                                                                \
        if (status_ != FLYONIC_OK) fail(#call, status_);                                                     \
    } while (0)

static void print_row(const char *tag, size_t row, const double *v, size_t n) {
    printf("%s %zu", tag, row);
    for (size_t i = 0; i < n; i++) printf(" %.17g", v[i]);
    printf("\n");
}

static void test_action(const double *lo, const double *hi, size_t k, size_t ad, double *a) {
    for (size_t j = 0; j < ad; j++) a[j] = lo[j] + 0.2 * (hi[j] - lo[j]) + 0.01 * (double)((k * (j + 1)) % 7);
}

static double *alloc(size_t n) {
    double *p = calloc(n ? n : 1, sizeof(double));
    if (!p) {
        fprintf(stderr, "out of memory\n");
        exit(1);
    }
    return p;
}

/* One episode of one env, with the test actions or (policy != NULL) the policy's mean actions. */
static int run_env(const char *config, uint64_t seed, size_t steps, const char *policy_path) {
    flyonic_env *env = NULL;
    flyonic_policy *policy = NULL;
    size_t od = 0, ad = 0;
    CHECK(flyonic_env_create(config, &env));
    CHECK(flyonic_env_sizes(env, &od, &ad));
    printf("sizes %zu %zu\n", od, ad);
    double *obs = alloc(od), *a = alloc(ad), *lo = alloc(ad), *hi = alloc(ad), info[FLYONIC_INFO_LEN];
    CHECK(flyonic_env_action_space(env, 0, lo, hi, ad));
    if (policy_path) CHECK(flyonic_policy_load(policy_path, seed, &policy));
    CHECK(flyonic_env_reset(env, &seed, obs, od));
    print_row("obs", 0, obs, od);
    for (size_t k = 0; k < steps; k++) {
        if (policy)
            CHECK(flyonic_policy_act(policy, obs, od, 1, 1, a, ad));
        else
            test_action(lo, hi, k, ad, a);
        double reward = 0.0;
        uint8_t terminated = 0, truncated = 0;
        CHECK(flyonic_env_step(env, a, ad, obs, od, &reward, &terminated, &truncated));
        printf("step %zu 0 %.17g %u %u\n", k, reward, terminated, truncated);
        print_row("obs", 0, obs, od);
        if (terminated || truncated) break;
    }
    CHECK(flyonic_env_info(env, info, FLYONIC_INFO_LEN));
    print_row("info", 0, info, FLYONIC_INFO_LEN);
    CHECK(flyonic_policy_free(policy));
    CHECK(flyonic_env_free(env));
    free(obs), free(a), free(lo), free(hi);
    return 0;
}

static int run_vec(const char *config, uint64_t seed, size_t steps, size_t n) {
    flyonic_vec_env *env = NULL;
    size_t num = 0, od = 0, ad = 0;
    CHECK(flyonic_vec_env_create(config, n, 2, &env));
    CHECK(flyonic_vec_env_sizes(env, &num, &od, &ad));
    printf("sizes %zu %zu\n", od, ad);
    double *obs = alloc(n * od), *a = alloc(n * ad), *lo = alloc(ad), *hi = alloc(ad), *r = alloc(n);
    uint8_t *term = calloc(n, 1), *trunc = calloc(n, 1);
    CHECK(flyonic_vec_env_action_space(env, 0, lo, hi, ad));
    CHECK(flyonic_vec_env_reset(env, &seed, obs, n * od));
    for (size_t i = 0; i < n; i++) print_row("obs", i, obs + i * od, od);
    for (size_t k = 0; k < steps; k++) {
        for (size_t i = 0; i < n; i++) test_action(lo, hi, k + i, ad, a + i * ad);
        CHECK(flyonic_vec_env_step(env, a, n * ad, obs, n * od, r, term, trunc, n));
        for (size_t i = 0; i < n; i++) {
            printf("step %zu %zu %.17g %u %u\n", k, i, r[i], term[i], trunc[i]);
            print_row("obs", i, obs + i * od, od);
        }
    }
    CHECK(flyonic_vec_env_free(env));
    free(obs), free(a), free(lo), free(hi), free(r), free(term), free(trunc);
    return 0;
}

/* Expect `status` to be `want` with a message containing `needle`. */
static int expect(const char *what, int status, int want, const char *needle) {
    const char *msg = flyonic_last_error_message();
    if (status != want || strstr(msg, needle) == NULL) {
        fprintf(stderr, "%s: status %d (want %d), message \"%s\" (want \"%s\")\n", what, status, want, msg,
                needle);
        return 1;
    }
    return 0;
}

static int run_errors(const char *config, const char *policy_path) {
    int bad = 0;
    flyonic_env *env = (flyonic_env *)1; /* must be overwritten with NULL on failure */
    bad += expect("NULL config", flyonic_env_create(NULL, &env), FLYONIC_ERR_NULL, "config_toml = NULL");
    bad += env != NULL;
    bad += expect("NULL out", flyonic_env_create(config, NULL), FLYONIC_ERR_NULL, "out = NULL");
    bad += expect("no env key", flyonic_env_create("r_tol = 0.3", &env), FLYONIC_ERR_INVALID, "env");
    bad += expect("bad TOML", flyonic_env_create("env = ", &env), FLYONIC_ERR_PARSE, "config_toml");
    bad += expect("bad value", flyonic_env_create("env = \"vtol2d\"\nr_tol = -1.0", &env), FLYONIC_ERR_INVALID,
                  "r_tol");
    bad += expect("unknown key", flyonic_env_create("env = \"vtol2d\"\nbogus = 1", &env), FLYONIC_ERR_PARSE,
                  "bogus");
    CHECK(flyonic_env_create(config, &env));
    size_t od = 0, ad = 0;
    CHECK(flyonic_env_sizes(env, &od, &ad));
    double *obs = alloc(od + 1), *a = alloc(ad + 1), reward = 0.0;
    uint8_t term = 0, trunc = 0;
    bad += expect("NULL env", flyonic_env_sizes(NULL, &od, &ad), FLYONIC_ERR_NULL, "env = NULL");
    bad += expect("short obs", flyonic_env_reset(env, NULL, obs, od - 1), FLYONIC_ERR_INVALID, "obs length");
    bad += expect("NULL obs", flyonic_env_reset(env, NULL, NULL, od), FLYONIC_ERR_NULL, "obs = NULL");
    bad += expect("step before reset", flyonic_env_step(env, a, ad, obs, od, &reward, &term, &trunc),
                  FLYONIC_ERR_OTHER, "reset");
    CHECK(flyonic_env_reset(env, NULL, obs, od));
    bad += expect("long action", flyonic_env_step(env, a, ad + 1, obs, od, &reward, &term, &trunc),
                  FLYONIC_ERR_INVALID, "action length");
    a[0] = NAN;
    bad += expect("NaN action", flyonic_env_step(env, a, ad, obs, od, &reward, &term, &trunc),
                  FLYONIC_ERR_INVALID, "finite");
    a[0] = 0.0; /* all-zero thrust: the drone falls until the episode ends */
    while (flyonic_env_step(env, a, ad, obs, od, &reward, &term, &trunc) == FLYONIC_OK && !term && !trunc) {
    }
    bad += expect("step after the end", flyonic_env_step(env, a, ad, obs, od, &reward, &term, &trunc),
                  FLYONIC_ERR_OTHER, "has ended");
    bad += expect("NULL reward", flyonic_env_step(env, a, ad, obs, od, NULL, &term, &trunc), FLYONIC_ERR_NULL,
                  "reward = NULL");
    flyonic_vec_env *vec = NULL;
    bad += expect("zero envs", flyonic_vec_env_create(config, 0, 1, &vec), FLYONIC_ERR_INVALID, "num_envs");
    CHECK(flyonic_vec_env_create(config, 2, 1, &vec));
    {
        double vobs[64], va[8] = {0}, vr[2];
        uint8_t vterm[2], vtrunc[2];
        bad += expect("vec step before reset",
                      flyonic_vec_env_step(vec, va, 2 * ad, vobs, 2 * od, vr, vterm, vtrunc, 2), FLYONIC_ERR_OTHER,
                      "call reset first");
        CHECK(flyonic_vec_env_reset(vec, NULL, vobs, 2 * od));
        CHECK(flyonic_vec_env_step(vec, va, 2 * ad, vobs, 2 * od, vr, vterm, vtrunc, 2));
    }
    CHECK(flyonic_vec_env_free(vec));
    flyonic_policy *policy = NULL;
    bad += expect("missing policy", flyonic_policy_load("no/such/policy.safetensors", 1, &policy),
                  FLYONIC_ERR_IO, "no/such/policy.safetensors");
    CHECK(flyonic_policy_load(policy_path, 1, &policy));
    bad += expect("no observations", flyonic_policy_act(policy, obs, 0, 0, 1, a, 0), FLYONIC_ERR_INVALID, "n = 0");
    bad += expect("SIZE_MAX observations", flyonic_policy_act(policy, obs, SIZE_MAX, SIZE_MAX, 1, a, SIZE_MAX),
                  FLYONIC_ERR_INVALID, "invalid n = ");
    size_t pod = 0, pad = 0;
    CHECK(flyonic_policy_sizes(policy, &pod, &pad));
    double *pobs = alloc(2 * pod), *pact = alloc(2 * pad);
    pobs[pod + 3] = NAN;
    bad += expect("NaN observation", flyonic_policy_act(policy, pobs, 2 * pod, 2, 1, pact, 2 * pad),
                  FLYONIC_ERR_INVALID, "observations[1, 3] = NaN: must be finite");
    pobs[pod + 3] = -INFINITY;
    bad += expect("inf observation", flyonic_policy_act(policy, pobs, 2 * pod, 2, 0, pact, 2 * pad),
                  FLYONIC_ERR_INVALID, "observations[1, 3] = -inf: must be finite");
    free(pobs), free(pact);
    CHECK(flyonic_policy_free(policy));
    CHECK(flyonic_env_free(env));
    CHECK(flyonic_env_free(NULL));
    free(obs), free(a);
    if (bad) return 1;
    printf("errors ok\n");
    return 0;
}

/* Expect `status` to be FLYONIC_OK or, with a message naming `field`, FLYONIC_ERR_MEMORY. */
static int ok_or_memory(const char *what, int status, const char *field) {
    if (status == FLYONIC_OK) return 0;
    return expect(what, status, FLYONIC_ERR_MEMORY, field);
}

static int run_memory(const char *config, const char *policy_path) {
    int bad = 0;
    flyonic_policy *policy = NULL;
    CHECK(flyonic_policy_load(policy_path, 1, &policy));
    size_t od = 0, ad = 0, n = 2000000;
    CHECK(flyonic_policy_sizes(policy, &od, &ad));
    double *obs = alloc(n * od), *a = alloc(n * ad);
    bad += ok_or_memory("2e6 observations", flyonic_policy_act(policy, obs, n * od, n, 1, a, n * ad), "n = ");
    CHECK(flyonic_policy_free(policy));
    free(obs), free(a);
    flyonic_vec_env *vec = NULL;
    bad += ok_or_memory("2^20 envs", flyonic_vec_env_create(config, (size_t)1 << 20, 1, &vec), "num_envs = 1048576");
    CHECK(flyonic_vec_env_free(vec));
    if (bad) return 1;
    printf("memory ok\n");
    return 0;
}

int main(int argc, char **argv) {
    if (argc == 4 && strcmp(argv[1], "errors") == 0) return run_errors(argv[2], argv[3]);
    if (argc == 4 && strcmp(argv[1], "memory") == 0) return run_memory(argv[2], argv[3]);
    if (argc < 5) {
        fprintf(stderr, "usage: episode env|policy|vec CONFIG SEED STEPS [POLICY|N] | errors|memory CONFIG POLICY\n");
        return 2;
    }
    const char *config = argv[2];
    uint64_t seed = strtoull(argv[3], NULL, 10);
    size_t steps = strtoull(argv[4], NULL, 10);
    if (strcmp(argv[1], "env") == 0) return run_env(config, seed, steps, NULL);
    if (strcmp(argv[1], "policy") == 0 && argc == 6) return run_env(config, seed, steps, argv[5]);
    if (strcmp(argv[1], "vec") == 0 && argc == 6) return run_vec(config, seed, steps, strtoull(argv[5], NULL, 10));
    fprintf(stderr, "unknown mode %s\n", argv[1]);
    return 2;
}
