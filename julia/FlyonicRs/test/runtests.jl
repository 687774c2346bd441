# Tests of FlyonicRs (`julia --project=julia/FlyonicRs -e 'using Pkg; Pkg.test()'`), with
# libflyonic built (`cargo build --release -p flyonic-capi`) or ENV["FLYONIC_LIB"] set. Julia does
# not run where this package was written: the file is parsed by .ci/check-julia-syntax.sh and the
# points it covers are read by tests/suite/cases_julia_harness.rs.

using Test
using Random
using FlyonicRs
import ReinforcementLearningBase
const RLBase = ReinforcementLearningBase

const ROOT = normpath(joinpath(@__DIR__, "..", "..", ".."))
# A policy of the quadrotor3d fast phase (21 observations, 4 actions).
const CHECKPOINT = joinpath(ROOT, "results", "quadrotor3d_fast_improved", "checkpoint.safetensors")
const FAST = "env = \"quadrotor3d\"\nphase = \"fast\"\noff_path_limit = 1.0"

@testset "FlyonicRs" begin
    @testset "state(env) is a copy that the next step does not overwrite" begin
        env = FlyonicEnv(FAST; seed = 7)
        s0 = RLBase.state(env)
        before = copy(s0)
        env(fill(0.3, 4))
        @test s0 == before
        @test RLBase.state(env) != s0          # the step moved the vehicle
        @test env.state == RLBase.state(env)   # the original's field, a copy as well
        @test env.state !== env.state
        close(env)
    end

    @testset "without seed or rng each env draws its seed from the global RNG" begin
        # The first observation shows the first targets, so different courses differ in it.
        first_states() = [RLBase.state(FlyonicEnv(FAST)) for _ in 1:2]
        Random.seed!(11)
        a = first_states()
        @test a[1] != a[2]
        Random.seed!(11)
        @test first_states() == a
        # An explicit seed is the `flyonic fly --seed` course, whatever the global RNG holds.
        @test RLBase.state(FlyonicEnv(FAST; seed = 3)) == RLBase.state(FlyonicEnv(FAST; seed = 3))
    end

    @testset "errors name the field; the queries of the constructor throw FlyonicError" begin
        err = try
            FlyonicEnv("env = \"quadrotor3d\"\nr_tol = -1.0")
            nothing
        catch e
            e
        end
        @test err isa FlyonicError && occursin("r_tol", err.message)
        # `bounds` (called inside the constructor's try, which frees the handle) refuses NULL.
        @test_throws FlyonicError FlyonicRs.bounds(C_NULL, 4, true)
    end

    @testset "FlyonicPolicy is an RLBase.AbstractPolicy and flies an episode" begin
        @test FlyonicPolicy <: RLBase.AbstractPolicy
        p = FlyonicPolicy(CHECKPOINT; seed = 3)
        env = FlyonicEnv(FAST; seed = 3)
        @test length(p(env)) == 4
        if isdefined(RLBase, :plan!)
            @test length(RLBase.plan!(p, env)) == 4
        end
        # The loop of RLCore's run(policy, env, StopAfterEpisode(1), hook), without RLCore.
        steps = 0
        while !RLBase.is_terminated(env)
            env(p(env))
            steps += 1
        end
        @test steps > 0 && info(env).end_reason !== nothing
        close(p)
        close(env)
    end
end
