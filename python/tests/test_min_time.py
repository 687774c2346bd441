"""flyonic.min_time: the CasADi transcription against the Rust transition, the open-loop replay,
and one solve that the Rust env confirms (skipped where CasADi is not installed)."""

import pathlib

import numpy as np
import pytest

pytest.importorskip("casadi")

import flyonic  # noqa: E402
from flyonic import min_time  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
POLICY = ROOT / "results/vtol3d/checkpoint.safetensors"


def test_the_transcription_is_the_rust_transition():
    assert min_time.check_transcription(rows=200, seed=3) < 1e-10
    assert min_time.check_transcription(rows=200, seed=3, kind="vtol2d") < 1e-10
    with pytest.raises(ValueError, match="quadrotor3d"):
        min_time.transition_expression("quadrotor3d")


def test_a_replay_of_a_flights_actions_is_the_flight():
    policy = flyonic.Policy.load(POLICY)
    course = min_time.course_of(4)
    flight = min_time.policy_flight(policy, course)
    assert len(flight.reach) == 3
    again = min_time.replay(course, flight.actions)
    assert again.reach == flight.reach
    np.testing.assert_array_equal(again.states, flight.states)


def test_a_solve_beats_the_policy_and_the_env_confirms_it():
    """The first segment of a policy flight as a one-target course: the plan needs fewer steps
    and its actions, replayed in the env, reach the target at the reported step."""
    policy = flyonic.Policy.load(POLICY)
    full = min_time.course_of(4)
    flight = min_time.policy_flight(policy, full)
    r0 = flight.reach[0]
    course = full[[0, 1, 2]]  # start, target 1, the dummy point
    first = min_time.Flight(flight.states[: r0 + 1], flight.actions[:r0], [r0])
    config = {"num_waypoints": 2}
    ref = min_time.solve(course, first, config=config)
    assert ref is not None and ref.steps < r0, (ref and ref.history, r0)
    again = min_time.replay(course, ref.actions, config)
    assert again.reach == [ref.steps]
    assert ref.continuous_time <= ref.time + 1e-9
