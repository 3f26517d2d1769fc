"""check_rig: the conformance check every backend passes (after Gymnasium's ``check_env``).

It drives a rig only through the ``Rig`` protocol, so the same function runs on
``SimRig`` and on ``GantryRig`` (over the mock serial port, or real hardware with
``deterministic=False``). It closes the rig at the end.
"""

from __future__ import annotations

import math

import numpy as np

from rig.interface import Observation, Optics, Rig, ToytownError
from rig.scene import Scene, cylinder


class RigCheckError(ToytownError, AssertionError):
    """A backend broke the Rig contract; the message says which check and how."""


def _require(cond: bool, check: str, message: str) -> None:
    if not cond:
        raise RigCheckError(f"check_rig: {check}: {message}")


def _start_poses(scene: Scene, robots: int, rng: np.random.Generator) -> np.ndarray:
    """Random poses within half the arena's inscribed radius of the centre."""
    r = 0.5 * scene.arena.inscribed() * np.sqrt(rng.uniform(0.0, 1.0, robots))
    a = rng.uniform(-math.pi, math.pi, robots)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, robots)], axis=1)


def _check_obs(obs: object, robots: int, k: int, check: str) -> Observation:
    _require(isinstance(obs, Observation), check, f"expected an Observation, got {type(obs).__name__}")
    for name, want in (("eyes", (robots, k)), ("touch", (robots, 6))):
        a = getattr(obs, name)
        _require(isinstance(a, np.ndarray), check, f"{name} must be a numpy array, got {type(a).__name__}")
        _require(a.shape == want, check, f"{name} has shape {a.shape}, expected {want}")
        _require(np.issubdtype(a.dtype, np.floating), check, f"{name} must be floating point, got {a.dtype}")
        _require(bool(np.all(np.isfinite(a))), check, f"{name} has non-finite values")
        _require(bool(np.all((a >= 0) & (a <= 1))), check,
                 f"{name} outside [0, 1]: min {a.min(initial=0):.3g}, max {a.max(initial=0):.3g}")
    _require(isinstance(obs.time, (float, int)) and math.isfinite(obs.time), check, f"time must be a finite number, got {obs.time!r}")
    return obs


def _check_poses(rig: Rig, scene: Scene, check: str) -> np.ndarray:
    p = rig.poses()
    _require(isinstance(p, np.ndarray) and p.shape == (rig.robots, 3), check,
             f"poses() must be a ({rig.robots}, 3) array, got {getattr(p, 'shape', type(p).__name__)}")
    _require(bool(np.all(np.isfinite(p))), check, "poses() has non-finite values")
    reach = np.hypot(p[:, 0], p[:, 1]).max()
    _require(reach <= scene.arena.half_extent + 1e-9, check, f"a robot's centre is outside the arena ({reach:.3f} m from the centre)")
    return p


def _episode(rig: Rig, scene: Scene, optics, poses: np.ndarray, motors: np.ndarray, seed: int):
    obs = [rig.reset(scene, optics, poses, seed=seed)]
    for m in motors:
        obs.append(rig.step(m))
    return obs, rig.poses()


def check_rig(rig: Rig, scene: Scene | None = None, steps: int = 20, seed: int = 0, *, deterministic: bool = True) -> list[str]:
    """Run the Rig contract's checks on ``rig``; return the names of the checks run.

    Raises ``RigCheckError`` naming the first check that fails. ``deterministic=False``
    skips the same-seed-same-run check (for real hardware). The rig is closed at the end.
    """
    scene = scene if scene is not None else cylinder()
    rng = np.random.default_rng(seed)
    done: list[str] = []
    n = getattr(rig, "robots", None)
    _require(isinstance(n, (int, np.integer)) and n >= 1, "robots", f"rig.robots must be a positive int, got {n!r}")
    done.append("robots")

    optics = Optics.paired(math.pi / 2, math.pi / 4)
    poses = _start_poses(scene, n, rng)
    motors = rng.uniform(-1.0, 1.0, (steps, n, 2))

    obs = _check_obs(rig.reset(scene, optics, poses, seed=seed), n, 2, "reset observation")
    _require(obs.time == 0, "reset observation", f"time after reset must be 0, got {obs.time}")
    _check_poses(rig, scene, "poses after reset")
    done += ["reset observation", "poses after reset"]

    p = rig.poses()
    p[:] = np.nan
    _require(bool(np.all(np.isfinite(rig.poses()))), "poses copy", "changing the array poses() returned changed the rig")
    done.append("poses copy")

    t = obs.time
    for i, m in enumerate(motors):
        obs = _check_obs(rig.step(m), n, 2, f"step {i + 1} observation")
        _require(obs.time > t, f"step {i + 1} observation", f"time did not increase ({t} -> {obs.time})")
        t = obs.time
        _check_poses(rig, scene, f"poses after step {i + 1}")
    done += ["step observations", "time increasing", "poses after steps"]

    try:
        rig.step(np.zeros((n + 1, 2)))
    except (ValueError, ToytownError):
        pass
    else:
        _require(False, "bad motor shape", f"step accepted motors of shape {(n + 1, 2)} for {n} robots")
    done.append("bad motor shape")

    if deterministic:
        a, pa = _episode(rig, scene, optics, poses, motors, seed)
        b, pb = _episode(rig, scene, optics, poses, motors, seed)
        for i, (oa, ob) in enumerate(zip(a, b)):
            same = np.array_equal(oa.eyes, ob.eyes) and np.array_equal(oa.touch, ob.touch) and oa.time == ob.time
            _require(same, "determinism", f"two runs with seed {seed} differ at step {i}")
        _require(np.array_equal(pa, pb), "determinism", f"two runs with seed {seed} end at different poses")
        done.append("determinism")

    _check_obs(rig.reset(scene, Optics.blind(), poses, seed=seed), n, 0, "blind optics")
    _check_obs(rig.step(np.zeros((n, 2))), n, 0, "blind optics")
    done.append("blind optics")

    if n >= 2:
        mixed = [Optics.blind() if i % 2 == 0 else Optics(math.pi / 3, (math.pi / 4, 0.0, -math.pi / 4)) for i in range(n)]
        obs = _check_obs(rig.reset(scene, mixed, poses, seed=seed), n, 3, "mixed optics")
        _require(bool(np.all(obs.eyes[0::2] == 0)), "mixed optics", "robots without receptors must read 0 in every column")
        done.append("mixed optics")

    rig.close()
    try:
        rig.close()
    except Exception as e:  # noqa: BLE001 - any failure of a second close breaks the contract
        raise RigCheckError(f"check_rig: close idempotent: a second close raised {type(e).__name__}: {e}") from e
    done.append("close idempotent")
    try:
        rig.step(np.zeros((n, 2)))
    except ToytownError:
        pass
    else:
        _require(False, "step after close", "step after close must raise a RigError")
    done.append("step after close")
    return done
