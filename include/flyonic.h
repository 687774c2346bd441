/*
 * flyonic.h: the C ABI of flyonic-rs (libflyonic.so, built by `cargo build --release -p flyonic-capi`).
 *
 * Environments, vector environments and trained policies behind opaque handles; see docs/interop.md.
 *
 * Conventions:
 *   - Every object is made by a *_create / *_load function and released by the matching *_free
 *     (NULL is accepted by *_free). On failure *out is set to NULL.
 *   - Every function but flyonic_last_error_message returns an int status: FLYONIC_OK (0) or a
 *     negative FLYONIC_ERR_* code; flyonic_last_error_message() then says what went wrong.
 *   - Buffers are owned by the caller and passed with their lengths (in elements), which must
 *     match exactly. Flags are written as uint8_t 1 or 0.
 *   - A handle must be used from one thread at a time; different handles are independent.
 *   - Nothing panics or aborts across the boundary; NULL pointers are FLYONIC_ERR_NULL.
 */
#ifndef FLYONIC_H
#define FLYONIC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes. */
#define FLYONIC_OK 0
#define FLYONIC_ERR_NULL (-1)    /* a pointer argument was NULL */
#define FLYONIC_ERR_INVALID (-2) /* invalid argument or config value (buffer length, range, non-finite) */
#define FLYONIC_ERR_IO (-3)      /* a file could not be read */
#define FLYONIC_ERR_PARSE (-4)   /* a config string or file, or a checkpoint, could not be parsed or used */
#define FLYONIC_ERR_OTHER (-5)   /* any other error (stepping an env not reset, or whose episode ended) */
#define FLYONIC_ERR_PANIC (-6)   /* a bug in flyonic (caught); free the handle */
#define FLYONIC_ERR_MEMORY (-7)  /* num_envs or n asks for more memory than this process can allocate */

/* Indices of the array written by flyonic_env_info. */
#define FLYONIC_INFO_T 0               /* simulated time [s] */
#define FLYONIC_INFO_STEPS 1           /* steps of this episode */
#define FLYONIC_INFO_REACHED 2         /* targets reached, the start point included */
#define FLYONIC_INFO_N_TARGETS 3       /* N, the number of targets including the start point */
#define FLYONIC_INFO_PROGRESS 4        /* progress along the path [m] */
#define FLYONIC_INFO_PATH_LENGTH 5     /* length of the path [m] */
#define FLYONIC_INFO_SPEED 6           /* speed |v_B| [m/s] */
#define FLYONIC_INFO_OFF_PATH 7        /* distance to the path [m] */
#define FLYONIC_INFO_RETURN 8          /* sum of the rewards so far */
#define FLYONIC_INFO_COMPLETION_TIME 9 /* t_end [s] once every target is reached, else NaN */
#define FLYONIC_INFO_END_REASON 10     /* a FLYONIC_END_* code, -1 while the episode runs */
#define FLYONIC_INFO_LEN 11

/* End reasons (FLYONIC_INFO_END_REASON). */
#define FLYONIC_END_BODY_RATE 0
#define FLYONIC_END_SPEED 1
#define FLYONIC_END_CRASHED 2
#define FLYONIC_END_TIME_LIMIT 3
#define FLYONIC_END_OFF_PATH 4
#define FLYONIC_END_SUCCESS 5
#define FLYONIC_END_INVALID_ACTION 6
#define FLYONIC_END_NON_FINITE 7

typedef struct flyonic_env flyonic_env;
typedef struct flyonic_vec_env flyonic_vec_env;
typedef struct flyonic_policy flyonic_policy;

/* The message of the last failed call on this thread ("" if none). Valid until the next failing
 * call on the same thread. */
const char *flyonic_last_error_message(void);

/* ---- One environment ---------------------------------------------------------------------- */

/* Create an environment from a TOML text with the keys of the [env] table (docs/environments.md);
 * `env = "quadrotor3d" | "vtol2d" | "office" | "vtol3d"` is required, e.g. "env = \"vtol2d\"\nr_tol = 0.3".
 * A whole run config (with an [env] table) gives the env `flyonic eval` flies its policy on:
 * [eval] env and the last [[curriculum.phase]]'s env over [env]. Reset it before stepping. */
int flyonic_env_create(const char *config_toml, flyonic_env **out);
int flyonic_env_free(flyonic_env *env);
int flyonic_env_sizes(const flyonic_env *env, size_t *obs_dim, size_t *action_dim);
/* Action bounds, action_dim each: declared == 0 gives the range that has an effect (3D
 * [0, 65535/22000], 2D [0.1, 1.2]); declared != 0 the original's declared space (3D [0, 1], 2D [0, 2]). */
int flyonic_env_action_space(const flyonic_env *env, int declared, double *low, double *high, size_t len);
/* Start an episode. seed != NULL: the course RNG restarts at env_rng(*seed, 0), as
 * `flyonic fly --seed` and the Python package do; NULL: the stream's next course. */
int flyonic_env_reset(flyonic_env *env, const uint64_t *seed, double *obs, size_t obs_len);
/* One step with a raw action (finite; clamped by the env to the effective range). Stepping before
 * the first reset or after the episode ended is FLYONIC_ERR_OTHER. */
int flyonic_env_step(flyonic_env *env, const double *action, size_t action_len, double *obs, size_t obs_len,
                     double *reward, uint8_t *terminated, uint8_t *truncated);
/* The episode's info, FLYONIC_INFO_LEN doubles indexed by FLYONIC_INFO_*. */
int flyonic_env_info(const flyonic_env *env, double *info, size_t len);

/* ---- N environments with auto-reset -------------------------------------------------------- */

/* num_envs in 1..=2^20 envs of config_toml, stepped on up to `threads` threads (at most one per
 * 64 envs; results do not depend on it). Env i draws from env_rng(seed, i), seed 0 until reset.
 * More envs than this process can hold in memory is FLYONIC_ERR_MEMORY. */
int flyonic_vec_env_create(const char *config_toml, size_t num_envs, size_t threads, flyonic_vec_env **out);
int flyonic_vec_env_free(flyonic_vec_env *env);
int flyonic_vec_env_sizes(const flyonic_vec_env *env, size_t *num_envs, size_t *obs_dim, size_t *action_dim);
int flyonic_vec_env_action_space(const flyonic_vec_env *env, int declared, double *low, double *high,
                                 size_t len);
/* Reset every env; obs is num_envs x obs_dim, row-major. seed != NULL: env i restarts at
 * env_rng(*seed, i); NULL: each env's next course. */
int flyonic_vec_env_reset(flyonic_vec_env *env, const uint64_t *seed, double *obs, size_t obs_len);
/* Step every env (actions: num_envs x action_dim). rewards/terminated/truncated hold num_envs
 * values. An env whose episode ends is reset within the step (its obs row starts the next
 * episode); a non-finite action ends that env's episode (FLYONIC_END_INVALID_ACTION). Stepping
 * before the first flyonic_vec_env_reset is FLYONIC_ERR_OTHER. */
int flyonic_vec_env_step(flyonic_vec_env *env, const double *actions, size_t actions_len, double *obs,
                         size_t obs_len, double *rewards, uint8_t *terminated, uint8_t *truncated,
                         size_t num_envs);

/* ---- Trained policies ---------------------------------------------------------------------- */

/* Load a `flyonic train` checkpoint. Stochastic actions draw their noise from stream 3 of seed
 * (as `flyonic fly --controller PATH --seed S`). */
int flyonic_policy_load(const char *path, uint64_t seed, flyonic_policy **out);
int flyonic_policy_free(flyonic_policy *policy);
int flyonic_policy_sizes(const flyonic_policy *policy, size_t *obs_dim, size_t *action_dim);
/* Restart the action noise at stream 3 of seed. */
int flyonic_policy_seed(flyonic_policy *policy, uint64_t seed);
/* Actions for n >= 1 observations (obs_len = n * obs_dim, actions_len = n * action_dim, lengths
 * no buffer exceeds; every observation value finite, else FLYONIC_ERR_INVALID naming the first
 * other one): the mean with deterministic != 0 (as `flyonic eval --deterministic`), else a sample;
 * squashed as in training. Any n the buffers hold works: large batches go through in pieces. */
int flyonic_policy_act(flyonic_policy *policy, const double *obs, size_t obs_len, size_t n, int deterministic,
                       double *actions, size_t actions_len);

#ifdef __cplusplus
}
#endif

#endif /* FLYONIC_H */
