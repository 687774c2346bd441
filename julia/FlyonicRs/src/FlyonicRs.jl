"""
    FlyonicRs

The flyonic-rs environments (Rust, through the C ABI of `include/flyonic.h`) as
ReinforcementLearning.jl environments, and trained flyonic-rs policies.

The library is `ENV["FLYONIC_LIB"]` if set, else `target/release/libflyonic.so` of the checkout this
package sits in (`cargo build --release -p flyonic-capi`). See README.md and docs/interop.md.
"""
module FlyonicRs

import ReinforcementLearningBase
using IntervalSets
using Libdl
using Random

const RLBase = ReinforcementLearningBase

export FlyonicEnv, VtolEnv, FlyonicPolicy, FlyonicError, effective_action_space, info, act

# ---- The library -------------------------------------------------------------------------------

const LIB = Ref{Ptr{Cvoid}}(C_NULL)

default_library() = normpath(joinpath(@__DIR__, "..", "..", "..", "target", "release", "libflyonic." * Libdl.dlext))

"""The path of libflyonic that is loaded: `ENV["FLYONIC_LIB"]` or the checkout's release build."""
library_path() = get(ENV, "FLYONIC_LIB", default_library())

function __init__()
    path = library_path()
    isfile(path) || error("FlyonicRs: libflyonic not found at $path; build it with " *
                          "`cargo build --release -p flyonic-capi` or set ENV[\"FLYONIC_LIB\"]")
    LIB[] = Libdl.dlopen(path)
end

# The address of an exported function (looked up at run time, so that FLYONIC_LIB is read when the
# package is loaded, not when it is precompiled).
sym(name::Symbol) = Libdl.dlsym(LIB[], name)

"""An error reported by libflyonic: its status code (`FLYONIC_ERR_*` of flyonic.h) and message."""
struct FlyonicError <: Exception
    code::Cint
    message::String
end

Base.showerror(io::IO, e::FlyonicError) = print(io, "FlyonicError(", e.code, "): ", e.message)

function check(status::Cint)
    if status != 0
        msg = unsafe_string(ccall(sym(:flyonic_last_error_message), Cstring, ()))
        throw(FlyonicError(status, msg))
    end
    nothing
end

# ---- One environment ---------------------------------------------------------------------------

# The info array of flyonic_env_info: its length and the (1-based) index of the end reason.
const INFO_END_REASON = 11
const INFO_LEN = 11
const INFO_NAMES = (:t, :steps, :reached, :n_targets, :progress, :path_length, :speed, :off_path,
                    :episode_return, :completion_time, :end_reason)
const END_REASONS = ("body_rate", "speed", "crashed", "time_limit", "off_path", "success",
                     "invalid_action", "non_finite")

"""
    FlyonicEnv(config = "env = \\"quadrotor3d\\""; rng = nothing, seed = nothing, name = "flyonic")

One flyonic-rs environment. `config` is a TOML text with the keys of the `[env]` table
(docs/environments.md), e.g. `"env = \\"vtol2d\\"\\nphase = \\"fast\\""`. Courses are drawn from the
Rust RNG `env_rng(seed, 0)` (as `flyonic fly --seed`); without `seed` it is a `UInt64` drawn from
`rng` if given, else from Julia's global RNG (`Random.default_rng()`), so that envs built one
after the other fly different course streams and `Random.seed!(s)` before building them makes
their seeds reproducible. `Random.seed!(env, s)` restarts the stream at the next reset. The environment is reset
once here, as the original's constructor does. `visualization`/`realtime` of the original are
accepted and ignored (see `flyonic view` for the 3D viewer).
"""
mutable struct FlyonicEnv <: RLBase.AbstractEnv
    handle::Ptr{Cvoid}
    name::String
    obs::Vector{Float64}
    action::Vector{Float64}
    info::Vector{Float64}
    reward::Float64
    terminated::Bool
    truncated::Bool
    pending_seed::Union{Nothing,UInt64}
    action_space::Any
    state_space::Any
    effective_action_space::Any
end

function FlyonicEnv(config::AbstractString = "env = \"quadrotor3d\""; rng = nothing, seed = nothing,
                    name = "flyonic", visualization = false, realtime = false)
    out = Ref{Ptr{Cvoid}}(C_NULL)
    check(ccall(sym(:flyonic_env_create), Cint, (Cstring, Ptr{Ptr{Cvoid}}), config, out))
    handle = out[]
    od, ad = Ref{Csize_t}(0), Ref{Csize_t}(0)
    # Every query that may throw before the finalizer owns the handle frees it on the way out.
    declared, effective = try
        check(ccall(sym(:flyonic_env_sizes), Cint, (Ptr{Cvoid}, Ptr{Csize_t}, Ptr{Csize_t}), handle, od, ad))
        (bounds(handle, Int(ad[]), true), bounds(handle, Int(ad[]), false))
    catch
        ccall(sym(:flyonic_env_free), Cint, (Ptr{Cvoid},), handle)
        rethrow()
    end
    s = seed !== nothing ? UInt64(seed) : rand(something(rng, Random.default_rng()), UInt64)
    env = FlyonicEnv(handle, String(name), zeros(Float64, od[]), zeros(Float64, ad[]), zeros(Float64, INFO_LEN),
                     0.0, false, false, s, make_space(declared...),
                     make_space(fill(-Inf, od[]), fill(Inf, od[])), make_space(effective...))
    finalizer(close, env)
    RLBase.reset!(env)
    env
end

"""
    VtolEnv(; env = "quadrotor3d", config = "", rng, name, kwargs...)

The original scripts' constructor name: `FlyonicEnv` of `env = "<env>"` plus the `config` lines.
"""
VtolEnv(; env::AbstractString = "quadrotor3d", config::AbstractString = "", kwargs...) =
    FlyonicEnv("env = \"$env\"\n" * config; kwargs...)

function bounds(handle::Ptr{Cvoid}, ad::Int, declared::Bool)
    low, high = zeros(Float64, ad), zeros(Float64, ad)
    check(ccall(sym(:flyonic_env_action_space), Cint, (Ptr{Cvoid}, Cint, Ptr{Cdouble}, Ptr{Cdouble}, Csize_t),
                handle, Cint(declared), low, high, ad))
    (low, high)
end

# RLBase 0.9/0.10 (the original's) have `Space`; later releases take a vector of intervals.
function make_space(low::Vector{Float64}, high::Vector{Float64})
    intervals = ClosedInterval{Float64}[l .. h for (l, h) in zip(low, high)]
    isdefined(RLBase, :Space) ? RLBase.Space(intervals) : intervals
end

"""Release the Rust environment (also done by the garbage collector)."""
function Base.close(env::FlyonicEnv)
    if env.handle != C_NULL
        ccall(sym(:flyonic_env_free), Cint, (Ptr{Cvoid},), env.handle)
        env.handle = C_NULL
    end
    nothing
end

function live(env::FlyonicEnv)
    env.handle == C_NULL && throw(FlyonicError(-1, "the environment has been closed"))
    env.handle
end

Random.seed!(env::FlyonicEnv, seed) = (env.pending_seed = UInt64(seed); env)

function RLBase.reset!(env::FlyonicEnv)
    seed = env.pending_seed
    seed_ref = seed === nothing ? Ptr{UInt64}(C_NULL) : Ref{UInt64}(seed)
    check(ccall(sym(:flyonic_env_reset), Cint, (Ptr{Cvoid}, Ptr{UInt64}, Ptr{Cdouble}, Csize_t),
                live(env), seed_ref, env.obs, length(env.obs)))
    env.pending_seed = nothing
    env.reward, env.terminated, env.truncated = 0.0, false, false
    nothing
end

"""One step with the raw action `a` (the callable env of RLBase 0.9; `act!` in later releases)."""
function (env::FlyonicEnv)(a)
    length(a) == length(env.action) ||
        throw(ArgumentError("action has $(length(a)) entries, the environment takes $(length(env.action))"))
    copyto!(env.action, a)
    reward, terminated, truncated = Ref{Cdouble}(0.0), Ref{UInt8}(0), Ref{UInt8}(0)
    check(ccall(sym(:flyonic_env_step), Cint,
                (Ptr{Cvoid}, Ptr{Cdouble}, Csize_t, Ptr{Cdouble}, Csize_t, Ptr{Cdouble}, Ptr{UInt8}, Ptr{UInt8}),
                live(env), env.action, length(env.action), env.obs, length(env.obs), reward, terminated, truncated))
    env.reward, env.terminated, env.truncated = reward[], terminated[] != 0, truncated[] != 0
    nothing
end

if isdefined(RLBase, :act!)
    RLBase.act!(env::FlyonicEnv, a) = env(a)
end

# A copy: the env's buffer is overwritten by the next step (a stored state must not change).
RLBase.state(env::FlyonicEnv) = copy(getfield(env, :obs))
RLBase.reward(env::FlyonicEnv) = env.reward
# The original's `done`: a terminal condition or the time limit.
RLBase.is_terminated(env::FlyonicEnv) = env.terminated || env.truncated
RLBase.state_space(env::FlyonicEnv) = env.state_space
RLBase.action_space(env::FlyonicEnv) = env.action_space

"""The range of actions that has an effect (the env clamps to it); `action_space` is the original's declared one."""
effective_action_space(env::FlyonicEnv) = env.effective_action_space

"""
    info(env) -> NamedTuple

The episode's `info`: `t`, `steps`, `reached` (targets reached, the start included), `n_targets`,
`progress`, `path_length`, `speed`, `off_path`, `episode_return`, `completion_time` (NaN until
every target is reached) and `end_reason` (`nothing` while the episode runs).
"""
function info(env::FlyonicEnv)
    check(ccall(sym(:flyonic_env_info), Cint, (Ptr{Cvoid}, Ptr{Cdouble}, Csize_t), live(env), env.info, INFO_LEN))
    code = Int(env.info[INFO_END_REASON])
    values = (env.info[1:INFO_END_REASON-1]..., code < 0 ? nothing : END_REASONS[code+1])
    NamedTuple{INFO_NAMES}(values)
end

# The fields the original scripts read from their VtolEnv (evaluation loops): t, num_waypoints,
# norm_way, reached_goal, done, state.
function Base.getproperty(env::FlyonicEnv, f::Symbol)
    f === :t && return info(env).t
    f === :num_waypoints && return Int(info(env).n_targets)
    f === :norm_way && return info(env).path_length
    f === :reached_goal && (i = info(env); return BitVector([k <= i.reached for k in 1:Int(i.n_targets)]))
    f === :done && return RLBase.is_terminated(env)
    f === :state && return RLBase.state(env)
    getfield(env, f)
end

# ---- Trained policies --------------------------------------------------------------------------

"""
    FlyonicPolicy(path; seed = 1)

A policy trained by `flyonic train` (its `.safetensors` checkpoint). Stochastic actions draw their
noise from the stream `flyonic fly --controller PATH --seed seed` uses. An `RLBase.AbstractPolicy`:
`policy(env)` is its action (RLBase 0.9, RLCore 0.8), `RLBase.plan!(policy, env)` too where it
exists, so RLCore's `run(policy, env, StopAfterEpisode(1), hook)` flies it.
"""
mutable struct FlyonicPolicy <: RLBase.AbstractPolicy
    handle::Ptr{Cvoid}
    obs_dim::Int
    action_dim::Int
end

function FlyonicPolicy(path::AbstractString; seed::Integer = 1)
    out = Ref{Ptr{Cvoid}}(C_NULL)
    check(ccall(sym(:flyonic_policy_load), Cint, (Cstring, UInt64, Ptr{Ptr{Cvoid}}), path, UInt64(seed), out))
    od, ad = Ref{Csize_t}(0), Ref{Csize_t}(0)
    p = FlyonicPolicy(out[], 0, 0)
    finalizer(close, p)
    check(ccall(sym(:flyonic_policy_sizes), Cint, (Ptr{Cvoid}, Ptr{Csize_t}, Ptr{Csize_t}), p.handle, od, ad))
    p.obs_dim, p.action_dim = Int(od[]), Int(ad[])
    p
end

function Base.close(p::FlyonicPolicy)
    if p.handle != C_NULL
        ccall(sym(:flyonic_policy_free), Cint, (Ptr{Cvoid},), p.handle)
        p.handle = C_NULL
    end
    nothing
end

Random.seed!(p::FlyonicPolicy, seed) =
    (check(ccall(sym(:flyonic_policy_seed), Cint, (Ptr{Cvoid}, UInt64), p.handle, UInt64(seed))); p)

"""
    act(policy, obs; deterministic = false) -> Vector or Matrix

Actions for one observation (a vector) or for the columns of a matrix (one observation per
column, as RLCore stacks them): the mean with `deterministic`, else a sample.
"""
function act(p::FlyonicPolicy, obs::AbstractVecOrMat{<:Real}; deterministic::Bool = false)
    size(obs, 1) == p.obs_dim || throw(ArgumentError("observations have $(size(obs, 1)) rows, the policy takes $(p.obs_dim)"))
    n = size(obs, 2)
    x = Vector{Float64}(vec(obs))   # column-major columns = row-major rows of the C ABI
    out = zeros(Float64, p.action_dim * n)
    p.handle == C_NULL && throw(FlyonicError(-1, "the policy has been closed"))
    check(ccall(sym(:flyonic_policy_act), Cint, (Ptr{Cvoid}, Ptr{Cdouble}, Csize_t, Csize_t, Cint, Ptr{Cdouble}, Csize_t),
                p.handle, x, length(x), n, Cint(deterministic), out, length(out)))
    obs isa AbstractVector ? out : reshape(out, p.action_dim, n)
end

(p::FlyonicPolicy)(env::FlyonicEnv) = act(p, RLBase.state(env))

# RLBase ≥ 0.11 (RLCore ≥ 0.13) asks a policy for its action with `plan!`.
if isdefined(RLBase, :plan!)
    RLBase.plan!(p::FlyonicPolicy, env::FlyonicEnv) = p(env)
end

end # module
