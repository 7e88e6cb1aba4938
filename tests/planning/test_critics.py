"""Each critic's value on a hand-made trajectory; conformance over every registered critic."""

from __future__ import annotations

import numpy as np
import pytest

from hinav.planning.critics import (
    CRITICS,
    CriticConfig,
    CriticInput,
    CriticParams,
    CurvatureCriticConfig,
    GoalDistanceCriticConfig,
)


def data(**over: object) -> CriticInput:
    traj = np.zeros((3, 4, 3))
    traj[0, -1] = [1.0, 0.0, 0.0]  # ends 1 m short of the target, facing it
    traj[1, -1] = [2.0, 1.0, 0.0]  # ends 1 m left of it, facing +x
    traj[2, -1] = [2.0, 0.0, np.pi / 2]  # ends on it
    base = dict(
        trajectories=traj,
        controls=np.array([[0.3, 0.0], [0.2, 0.4], [0.1, -0.2]]),
        target=np.array([2.0, 0.0]),
        clearance=np.array([0.5, 2.0, 0.05]),
        arc_free=np.array([0.4, 3.0, 1.0]),
        last_command=np.array([0.2, 0.2]),
        params=CriticParams(),
        curvature_epsilon=0.1,
    )
    base.update(over)
    return CriticInput(**base)  # type: ignore[arg-type]


def test_heading_is_180_minus_dtheta() -> None:
    s = CRITICS.get("heading")().score(data())
    # 0: facing the target -> 180; 1: target is 90 deg to the right -> 90
    assert s[0] == pytest.approx(180.0)
    assert s[1] == pytest.approx(90.0)


def test_velocity_is_v() -> None:
    np.testing.assert_allclose(CRITICS.get("velocity")().score(data()), [0.3, 0.2, 0.1])


def test_obstacle_saturates_at_tau_obs() -> None:
    p = CriticParams(obstacle={"mode": "clearance", "range": 1.0, "max": 1.2})
    np.testing.assert_allclose(CRITICS.get("obstacle")().score(data(params=p)), [0.5, 1.2, 0.05])
    p = CriticParams(obstacle={"mode": "arc", "range": 1.0, "max": 1.2})
    np.testing.assert_allclose(CRITICS.get("obstacle")().score(data(params=p)), [0.4, 1.2, 1.2])
    # the flat spelling of before the constants moved into the critic's own model
    p = CriticParams(obstacle_mode="arc", obstacle_range=1.0, obstacle_max=1.2)
    np.testing.assert_allclose(CRITICS.get("obstacle")().score(data(params=p)), [0.4, 1.2, 1.2])


def test_goal_distance_is_eq_9() -> None:
    s = CRITICS.get("goal_distance")().score(data())
    eps = GoalDistanceCriticConfig().epsilon
    assert eps == CriticParams().goal_epsilon
    np.testing.assert_allclose(s, [1 / (1 + eps), 1 / (1 + eps), 1 / eps])


def test_curvature_continuity_is_eq_10() -> None:
    s = CRITICS.get("curvature")().score(data())
    k_last = 0.2 / 0.2
    k = np.array([0.0, 2.0, -2.0])
    np.testing.assert_allclose(s, 1.0 / (np.abs(k - k_last) + 0.1))
    # v -> 0 is floored, not a division by zero
    d = data(controls=np.array([[0.0, 0.5], [0.0, 0.0], [-0.0, -0.5]]))
    out = CRITICS.get("curvature")().score(d)
    assert np.all(np.isfinite(out))
    floor = CurvatureCriticConfig().speed_floor
    assert out[0] == pytest.approx(1.0 / (abs(0.5 / floor - k_last) + 0.1))


@pytest.mark.parametrize("name", CRITICS.names())
def test_conformance(name: str) -> None:
    critic = CRITICS.get(name)()
    rng = np.random.default_rng(0)
    k = 50
    d = data(
        trajectories=rng.normal(size=(k, 31, 3)),
        controls=rng.uniform([-0.1, -1], [0.3, 1], size=(k, 2)),
        clearance=rng.uniform(0, 3, size=k),
        arc_free=rng.uniform(0, 3, size=k),
    )
    before = {f: np.copy(getattr(d, f)) for f in ("trajectories", "controls", "clearance")}
    out = critic.score(d)
    assert out.shape == (k,)
    assert np.all(np.isfinite(out)) and np.all(out >= 0)
    np.testing.assert_array_equal(out, critic.score(d))  # deterministic
    for f, v in before.items():
        np.testing.assert_array_equal(getattr(d, f), v)  # inputs not mutated


@pytest.mark.parametrize("name", CRITICS.names())
def test_every_critic_owns_a_config_model(name: str) -> None:
    model = CRITICS.config(name)
    assert model is not None and issubclass(model, CriticConfig)
    assert isinstance(CriticParams().sections[name], model)
    for flat, field in model.flat_keys.items():  # each flat spelling reaches its own field
        assert field in model.model_fields, (flat, field)


def test_heading_in_radians() -> None:
    p = CriticParams(heading={"in_degrees": False})
    s = CRITICS.get("heading")().score(data(params=p))
    assert s[0] == pytest.approx(np.pi) and s[1] == pytest.approx(np.pi / 2)


def test_registry_refuses_duplicates() -> None:
    with pytest.raises(ValueError, match="already registered"):
        CRITICS.register("velocity")(type("X", (), {}))
