"""The five mimes as one hand's strokes (the hand is the quadrotor).

Positions are in the level body frame (:mod:`.person`): ``(left, up, forward)`` from the
upright torso joint; ``sign`` is +1 for the left hand and -1 for the right, so a lateral
``sign * 0.2`` is 0.2 m out to the miming hand's side (negative values cross the
midline). Every length is for a 1.75 m adult and scales with the person's reach ``k``
(children get smaller mimes). A drawn stroke the hand cannot reach (:meth:`Person.reachable`)
is drawn again, each retry 1 % smaller (at most 50 % smaller).

========== ================================================================================
behaviour  stroke (ranges, uniform unless stated)
========== ================================================================================
take_off   starts lateral ``sign * [-0.05, 0.28]``, up ``[-0.30, 0.20]`` (belly to chest),
           forward ``[0.15, 0.45]``; rises ``[0.12, 0.50]`` m straight up, drifting
           sideways and forwards by up to 25 % of the rise and bowing horizontally by up to
           10 %; lasts 0.5-2.5 s (log-uniform); 15 % rise in two pushes (first 40-60 %,
           pause 10-25 % of the time).
land       the same, starting up ``[0.00, 0.45]`` (chest to above the head) and sinking
           ``[0.12, 0.50]`` m, never below 0.40 m under the torso.
hover      the hand held at lateral ``sign * [-0.05, 0.28]``, up ``[-0.05, 0.40]``, forward
           ``[0.20, 0.50]`` for 0.8-3.0 s; drifts by at most 12 mm; 30 % bob gently up and
           down (5-15 mm at 0.5-1.2 Hz) like a hovering drone. No holds around it: the hold
           is the stroke.
summon     50 % one pull: from lateral ``sign * [0, 0.25]``, up ``[-0.10, 0.35]``, forward
           ``[0.35, 0.60]`` the hand comes ``[0.15, 0.40]`` m towards the body (ending at
           least 0.08 m in front of it), rising or dropping by up to 30 % and drifting
           sideways by up to 10 % of the pull, in 0.5-1.8 s (log-uniform). 50 % beckoning:
           2, 3 or 4 beckons of ``[0.08, 0.30]`` m, each a pull in 0.2-0.45 s curling up by
           up to 40 % of the beckon, and (but the last) a return 1-1.5 times as slow; the
           beckons creep towards the body by up to half a beckon in all. The stroke starts
           at the first pull and ends with the last.
circle     centre lateral ``sign * [0, 0.25]``, up ``[-0.15, 0.35]``, forward
           ``[0.25, 0.45]``; radius ``[0.07, 0.32]`` m; plane facing the body's front
           (35 %), flat (25 %), sideways (15 %) or tilted (25 %: the facing plane tipped
           20-70 degrees back and turned up to 35 degrees); 1-2 turns either way, from any
           angle; an ellipse of aspect 0.8-1.0 at any orientation, wobbling by up to 4 %
           (2 or 3 times a turn), its centre drifting up to 3 cm (and 15 % of the radius);
           0.6-2.0 s a turn, at most 3.2 s in all, mostly at a steady speed
           (:func:`.profiles.draw_profile`, steady).
========== ================================================================================
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .episode import Stroke
from .person import Person, side_sign
from .profiles import draw_profile, minimum_jerk, stepped

BEHAVIOURS: tuple[str, ...] = ("take_off", "land", "hover", "summon", "circle")

UP = np.array([0.0, 1.0, 0.0])
FORWARD = np.array([0.0, 0.0, 1.0])
LEFTWARD = np.array([1.0, 0.0, 0.0])


def draw_mime(rng: np.random.Generator, person: Person, behaviour: str, side: int) -> Stroke:
    """A stroke of ``behaviour`` by the hand ``side`` that the person can reach."""
    draw = _DRAWERS.get(behaviour)
    if draw is None:
        raise ValueError(f"unknown behaviour {behaviour!r}; known: {', '.join(BEHAVIOURS)}")
    return fitted(rng, person, side, lambda shrink: draw(rng, person, side, shrink))


def fitted(
    rng: np.random.Generator, person: Person, side: int, draw: Callable[[float], Stroke]
) -> Stroke:
    """Draw until the hand can reach the whole stroke, 1 % smaller at each retry."""
    for attempt in range(200):
        stroke = draw(max(0.5, 1.0 - 0.01 * attempt))
        if person.reachable(stroke.points(), side):
            return stroke
    raise RuntimeError(f"could not fit a {stroke.label} stroke in the reach of {person}")


def _point(
    rng: np.random.Generator,
    person: Person,
    side: int,
    lateral: tuple[float, float],
    up: tuple[float, float],
    forward: tuple[float, float],
) -> np.ndarray:
    k = person.scale
    return np.array(
        [
            side_sign(side) * rng.uniform(*lateral) * k,
            rng.uniform(*up) * k,
            rng.uniform(*forward) * k,
        ]
    )


def _log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(np.exp(rng.uniform(np.log(low), np.log(high))))


def _vertical(
    rng: np.random.Generator, person: Person, side: int, shrink: float, rising: bool
) -> Stroke:
    """A take-off (rising) or a land (sinking)."""
    k = person.scale
    if rising:
        start = _point(rng, person, side, (-0.05, 0.28), (-0.30, 0.20), (0.15, 0.45))
        travel = rng.uniform(0.12, 0.50) * k * shrink
    else:
        start = _point(rng, person, side, (-0.05, 0.28), (0.00, 0.45), (0.15, 0.45))
        travel = min(rng.uniform(0.12, 0.50) * k * shrink, start[1] + 0.40 * k)
    drift = rng.uniform(-0.25, 0.25, size=2) * travel
    end = start + np.array([drift[0], travel if rising else -travel, drift[1]])
    heading = rng.uniform(0, 2 * np.pi)
    bow = rng.uniform(0.0, 0.10) * travel * np.array([np.cos(heading), 0.0, np.sin(heading)])
    profile = draw_profile(rng)
    progress = profile.progress
    steps = 1
    if rng.random() < 0.15:
        steps = 2
        progress = stepped(progress, float(rng.uniform(0.4, 0.6)), float(rng.uniform(0.10, 0.25)))
    seconds = _log_uniform(rng, 0.5, 2.5)

    def path(s: np.ndarray) -> np.ndarray:
        p = progress(s)[:, None]
        return start + (end - start) * p + bow * np.sin(np.pi * p)

    name = "take_off" if rising else "land"
    amount = "rise_m" if rising else "sink_m"
    detail = {
        amount: float(travel),
        "drift_lateral_m": float(drift[0]),
        "drift_forward_m": float(drift[1]),
        "start_up_m": float(start[1]),
        "start_forward_m": float(start[2]),
        "bow_m": float(np.linalg.norm(bow)),
        "steps": steps,
        "profile": profile.name,
        "profile_parameter": profile.parameter,
    }
    return Stroke(
        name, side, seconds, path, detail, {"start": start, "end": end}, hold_before=(0.05, 0.6)
    )


def take_off(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    return _vertical(rng, person, side, shrink, rising=True)


def land(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    return _vertical(rng, person, side, shrink, rising=False)


def hover(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    point = _point(rng, person, side, (-0.05, 0.28), (-0.05, 0.40), (0.20, 0.50))
    # a hand that cannot be held where drawn is held a little nearer the chest
    point = point * np.array([1.0, 1.0, shrink])
    seconds = float(rng.uniform(0.8, 3.0))
    direction = rng.normal(size=3)
    drift = direction / np.linalg.norm(direction) * rng.uniform(0.0, 0.012)
    bob = rng.uniform(0.005, 0.015) if rng.random() < 0.3 else 0.0
    bob_hz = float(rng.uniform(0.5, 1.2))
    phase = rng.uniform(0, 2 * np.pi)

    def path(s: np.ndarray) -> np.ndarray:
        wave = np.sin(2 * np.pi * bob_hz * s * seconds + phase) - np.sin(phase)
        return point + drift * minimum_jerk(s)[:, None] + bob * wave[:, None] * UP

    detail = {
        "hold_s": seconds,
        "up_m": float(point[1]),
        "forward_m": float(point[2]),
        "drift_m": float(np.linalg.norm(drift)),
        "bob_m": float(bob),
        "bob_hz": bob_hz,
    }
    return Stroke(
        "hover",
        side,
        seconds,
        path,
        detail,
        {"position": point},
        hold_before=(0.0, 0.0),
        hold_after=(0.0, 0.0),
    )


def summon(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    if rng.random() < 0.5:
        return _pull(rng, person, side, shrink)
    return _beckons(rng, person, side, shrink)


def _pull(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    k = person.scale
    start = _point(rng, person, side, (0.0, 0.25), (-0.10, 0.35), (0.35, 0.60))
    pull = min(rng.uniform(0.15, 0.40) * k * shrink, start[2] - 0.08 * k)
    towards_midline = -side_sign(side) * rng.uniform(-0.1, 0.1) * pull
    end = start + np.array([towards_midline, rng.uniform(-0.3, 0.3) * pull, -pull])
    profile = draw_profile(rng)
    seconds = _log_uniform(rng, 0.5, 1.8)

    def path(s: np.ndarray) -> np.ndarray:
        return start + (end - start) * profile.progress(s)[:, None]

    detail = {
        "variant": "pull",
        "beckons": 1,
        "pull_m": float(pull),
        "start_forward_m": float(start[2]),
        "start_up_m": float(start[1]),
        "profile": profile.name,
        "profile_parameter": profile.parameter,
    }
    return Stroke("summon", side, seconds, path, detail, {"start": start, "end": end})


def _beckons(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    k = person.scale
    count = int(rng.choice([2, 3, 4]))
    outer = _point(rng, person, side, (0.0, 0.25), (-0.15, 0.30), (0.30, 0.55))
    size = rng.uniform(0.08, 0.30) * k * shrink
    creep = rng.uniform(0.0, 0.5) * size / max(count - 1, 1)
    size = min(size, outer[2] - 0.06 * k - (count - 1) * creep)
    curl = rng.uniform(0.0, 0.4) * size
    # waypoints: outer_i -> inner_i (a pull) -> outer_(i+1) (a return), the last pull ends it
    waypoints, durations = [outer], []
    for i in range(count):
        here = outer - i * creep * FORWARD
        waypoints.append(here - size * FORWARD + curl * UP)
        durations.append(rng.uniform(0.2, 0.45))
        if i < count - 1:
            waypoints.append(here - creep * FORWARD)
            durations.append(durations[-1] * rng.uniform(1.0, 1.5))
    points = np.array(waypoints)
    ends = np.cumsum(durations) / np.sum(durations)
    starts = np.concatenate([[0.0], ends[:-1]])

    def path(s: np.ndarray) -> np.ndarray:
        leg = np.clip(np.searchsorted(ends, s, side="right"), 0, len(ends) - 1)
        local = np.clip((s - starts[leg]) / (ends[leg] - starts[leg]), 0.0, 1.0)
        p = minimum_jerk(local)[:, None]
        return points[leg] + (points[leg + 1] - points[leg]) * p

    detail = {
        "variant": "beckon",
        "beckons": count,
        "beckon_m": float(size),
        "pull_m": float(points[0, 2] - points[-1, 2]),
        "curl_m": float(curl),
        "start_forward_m": float(outer[2]),
        "start_up_m": float(outer[1]),
    }
    return Stroke(
        "summon",
        side,
        float(np.sum(durations)),
        path,
        detail,
        {"start": points[0], "end": points[-1]},
    )


def _plane(rng: np.random.Generator) -> tuple[str, np.ndarray, float]:
    """A circle's plane: its name, unit normal (level frame) and tilt in degrees."""
    kind = ("facing", "flat", "sideways", "tilted")[int(rng.choice(4, p=[0.35, 0.25, 0.15, 0.25]))]
    if kind == "facing":
        return kind, FORWARD.copy(), 0.0
    if kind == "flat":
        return kind, UP.copy(), 90.0
    if kind == "sideways":
        return kind, LEFTWARD.copy(), 0.0
    tilt = np.radians(rng.uniform(20.0, 70.0))
    turn = np.radians(rng.uniform(-35.0, 35.0))
    normal = np.array([np.cos(tilt) * np.sin(turn), np.sin(tilt), np.cos(tilt) * np.cos(turn)])
    return kind, normal, float(np.degrees(tilt))


def plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors spanning the plane, with ``e1 x e2 = normal``."""
    helper = UP if abs(normal @ UP) < 0.9 else LEFTWARD
    e1 = helper - normal * (normal @ helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def circle(rng: np.random.Generator, person: Person, side: int, shrink: float) -> Stroke:
    k = person.scale
    centre = _point(rng, person, side, (0.0, 0.25), (-0.15, 0.35), (0.25, 0.45))
    radius = rng.uniform(0.07, 0.32) * k * shrink
    plane, normal, tilt = _plane(rng)
    e1, e2 = plane_basis(normal)
    orientation = rng.uniform(0, np.pi)
    major = np.cos(orientation) * e1 + np.sin(orientation) * e2
    minor = np.cross(normal, major)
    turns = float(rng.uniform(1.0, 2.0))
    direction = 1 if rng.random() < 0.5 else -1
    start_angle = rng.uniform(0, 2 * np.pi)
    aspect = float(rng.uniform(0.8, 1.0))
    wobble = rng.uniform(0.0, 0.04)
    wobble_cycles = int(rng.choice([2, 3]))
    wobble_phase = rng.uniform(0, 2 * np.pi)
    heading = rng.normal(size=3)
    drift = heading / np.linalg.norm(heading) * rng.uniform(0.0, min(0.03, 0.15 * radius))
    period = float(rng.uniform(0.6, 2.0))
    seconds = min(turns * period, 3.2)
    profile = draw_profile(rng, steady=True)

    def path(s: np.ndarray) -> np.ndarray:
        p = profile.progress(s)
        angle = start_angle + direction * 2 * np.pi * turns * p
        r = radius * (1.0 + wobble * np.sin(wobble_cycles * angle + wobble_phase))
        local = (r * np.cos(angle))[:, None] * major + (r * aspect * np.sin(angle))[:, None] * minor
        return centre + drift * (p[:, None] - 0.5) + local

    detail = {
        "plane": plane,
        "tilt_deg": tilt,
        "radius_m": float(radius * (1 + aspect) / 2),
        "radius_major_m": float(radius),
        "aspect": aspect,
        "turns": turns,
        "direction": direction,
        "period_s": seconds / turns,
        "wobble": float(wobble),
        "centre_drift_m": float(np.linalg.norm(drift)),
        "profile": profile.name,
        "profile_parameter": profile.parameter,
    }
    return Stroke("circle", side, seconds, path, detail, {"centre": centre}, {"normal": normal})


_DRAWERS: dict[str, Callable[[np.random.Generator, Person, int, float], Stroke]] = {
    "take_off": take_off,
    "land": land,
    "hover": hover,
    "summon": summon,
    "circle": circle,
}
