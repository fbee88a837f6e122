"""Everyday motion: what people do with their arms and body when they are not miming.

Each act starts from whatever pose the previous one left and appends itself to the
timeline; most end with the arms back at rest, some (arms crossed, hands on hips, hands
in pockets) stay in their pose until the next act moves them. Every act leaves the trunk
upright again (habitual lean), the head level and the person facing their spot's heading.
Lengths are for a 1.75 m adult and scale with reach (level body frame, :mod:`.person`;
``sign`` +1 for the left hand, -1 for the right). The hand that acts alone is the
dominant one unless said otherwise.

================  ==========  ===================================================================
act (label)       weight      what and ranges
================  ==========  ===================================================================
idle              12          arms to rest, stand 1-6 s; 40 % a weight shift (3-6 cm sideways,
                              0.5-1 s each way), 40 % a glance (yaw 5-15 degrees)
talking           12          3-10 s of beats: every 0.25-0.7 s one or both hands jump to a
                              point at lateral ``sign * [-0.05, 0.30]``, up ``[-0.30, 0.10]``,
                              forward ``[0.12, 0.35]``; 30 % short holds (0.1-0.6 s)
scratching        7           hand to the head, chin, nose, side of the neck or the other upper
                              arm (0.4-0.8 s), rubbing 8-20 mm at 3-6 Hz for 0.6-2 s, back
wave_hello        7           hand to lateral ``sign * [0.15, 0.35]``, up ``[0.30, 0.50]``,
                              forward ``[0.05, 0.25]``, 3-7 half-waves of +-4-14 cm at 1.5-3 Hz
pointing          7           arm 80-92 % extended, 20 degrees across to 70 degrees out, 25
                              degrees down to 20 up; held 0.5-2 s; 30 % points somewhere else
phone             7           one or both (70 %) hands in front of the belly (up ``[-0.20,
                              0.00]``, forward ``[0.20, 0.30]``), head bent 15-35 degrees, thumb
                              taps (3-6 mm, 2-4 Hz) for 2-8 s
watch             5           the non-dominant wrist brought across to the chest, head bent
                              15-25 degrees, 0.5-1.5 s
drinking          5           cup from belly height to the mouth (0.5-1 s), tipped for 0.8-2 s
                              (rising 2-4 cm, head back 5-15 degrees), down, back
arms_crossed      6           hands to the other arm's elbow, held 3-10 s with 0-2 fidgets
hands_on_hips     5           both hands on the hips, 3-8 s
stretching        5           both arms overhead (leaning back 3-8 degrees), out to the sides, or
                              forward at shoulder height; held 1-2 s
reaching          6           one arm 80-90 % extended towards a point 30 degrees across to 60
                              out and 50 degrees down to 10 up, the trunk leaning 5-25 degrees
                              for low points; 0.2-0.8 s there; 50 % bring the object to the belly
pockets           4           hands into the front pockets, 3-8 s
touch_face        4           glasses or hair: hand to the forehead or the side of the head,
                              0.3-1 s, back
shrug             3           both hands out, palms up (0.3-0.5 s), 0.2-0.6 s, back
turning_away      3           turn 40-90 degrees either way (0.6-1.2 s), 1-3 s, turn back
clapping          2           2-6 claps at 2-4 Hz, hands 15-30 cm apart between claps
walking           4           walk 1-2.5 m away (40 %: out of the camera's view) at 0.7-1.4 m/s,
                              1-4 s there, and back to the spot
================  ==========  ===================================================================

Walking (also the ``walk_in`` that may open a session): arms drop to the sides and the
person turns to the heading (0.3-0.6 s), walks with a plateau speed profile at 1.6-2.1
steps/s, bobbing 1-2.5 cm and swinging the arms +-6-18 cm in opposition, then turns to
face their heading again (0.5-0.9 s).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .person import LEFT, RIGHT, Person, side_sign
from .profiles import plateau
from .scene import Camera, Spot
from .timeline import Timeline, glide


def _reach(person: Person, side: int, point: np.ndarray, lean: float = 0.0) -> np.ndarray:
    """``point``, pulled towards the shoulder if the arm cannot reach it."""
    shoulder = person.shoulder(side, lean)
    offset = np.asarray(point, dtype=float) - shoulder
    distance = float(np.linalg.norm(offset))
    limit = 0.92 * person.reach
    return shoulder + offset * (limit / distance) if distance > limit else np.asarray(point, float)


def _at(rng: np.random.Generator, person: Person, side: int, lateral, up, forward) -> np.ndarray:
    k = person.scale
    point = np.array(
        [
            side_sign(side) * rng.uniform(*lateral) * k,
            rng.uniform(*up) * k,
            rng.uniform(*forward) * k,
        ]
    )
    return _reach(person, side, point)


def _back(
    timeline: Timeline,
    rng: np.random.Generator,
    person: Person,
    spot: Spot,
    seconds: float | None = None,
) -> None:
    """Arms to rest, trunk upright, head level, facing the spot's heading."""
    state = timeline.state
    body = {}
    if state.lean != person.lean:
        body["lean"] = glide(np.array(state.lean), np.array(person.lean))
    if state.nod != 0.0:
        body["nod"] = glide(np.array(state.nod), np.array(0.0))
    if state.yaw != spot.yaw:
        body["yaw"] = glide(np.array(state.yaw), np.array(spot.yaw))
    timeline.move_hands(
        seconds or rng.uniform(0.4, 0.9),
        targets={LEFT: person.rest[LEFT], RIGHT: person.rest[RIGHT]},
        bow=0.05,
        rng=rng,
        **body,
    )


def _oscillate(
    timeline: Timeline,
    seconds: float,
    side: int,
    direction: np.ndarray,
    amplitude: float,
    hertz: float,
) -> None:
    """One hand shakes about where it is (rubbing, waving, tapping): ``amplitude`` along
    ``direction``, starting and ending at its centre."""
    held = timeline.state.hands.copy()
    cycles = max(1, round(seconds * hertz * 2)) / 2.0  # whole half-cycles: back at the centre
    seconds = cycles / hertz

    def hands(s: np.ndarray) -> np.ndarray:
        out = np.broadcast_to(held, (len(s), 2, 3)).copy()
        out[:, side] += amplitude * np.sin(2 * np.pi * cycles * s)[:, None] * direction
        return out

    timeline.add(seconds, hands=hands)


def idle(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    _back(tl, rng, person, spot)
    seconds = rng.uniform(1.0, 6.0)
    end = tl.now + seconds
    if rng.random() < 0.4:
        shift = side_sign(int(rng.integers(2))) * rng.uniform(0.03, 0.06)
        home = tl.state.root.copy()
        there = home + np.array([shift * np.cos(spot.yaw), 0.0, -shift * np.sin(spot.yaw)])
        tl.add(rng.uniform(0.5, 1.0), root=glide(home, there))
        tl.hold(rng.uniform(0.3, 1.5))
        tl.add(rng.uniform(0.5, 1.0), root=glide(there, home))
    if rng.random() < 0.4:
        glance = spot.yaw + side_sign(int(rng.integers(2))) * np.radians(rng.uniform(5, 15))
        tl.add(rng.uniform(0.3, 0.7), yaw=glide(np.array(spot.yaw), np.array(glance)))
        tl.hold(rng.uniform(0.3, 1.5))
        tl.add(rng.uniform(0.3, 0.7), yaw=glide(np.array(glance), np.array(spot.yaw)))
    if tl.now < end:
        tl.hold(end - tl.now)


def talking(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    both = rng.random() < 0.6
    sides = [LEFT, RIGHT] if both else [person.dominant]
    end = tl.now + rng.uniform(3.0, 10.0)
    first = True
    while tl.now < end:
        targets: dict[int, np.ndarray] = {}
        for side in sides:
            if both and not first and rng.random() < 0.3:
                continue  # this hand stays where it is for this beat
            point = _at(rng, person, side, (-0.05, 0.30), (-0.30, 0.10), (0.12, 0.35))
            targets[side] = point
        if first and not both:
            targets[1 - person.dominant] = person.rest[1 - person.dominant]
        first = False
        tl.move_hands(rng.uniform(0.25, 0.7), bow=0.1, rng=rng, targets=targets)
        if rng.random() < 0.3:
            tl.hold(rng.uniform(0.1, 0.6))
    _back(tl, rng, person, spot)


def scratching(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side = person.dominant if rng.random() < 0.8 else 1 - person.dominant
    k, sign, head = person.scale, side_sign(side), person.head
    where = int(rng.integers(5))
    target = [
        head + np.array([sign * 0.07, 0.07, 0.0]) * k,  # top of the head
        head + np.array([0.0, -0.10, 0.08]) * k,  # chin
        head + np.array([0.0, -0.03, 0.10]) * k,  # nose
        np.array([sign * 0.06 * k, person.neck_above_torso, 0.03 * k]),  # side of the neck
        person.shoulder(1 - side) + np.array([0.0, -0.12, 0.06]) * k,  # the other upper arm
    ][where]
    tl.move_hands(
        rng.uniform(0.4, 0.8), bow=0.1, rng=rng, targets={side: _reach(person, side, target)}
    )
    direction = rng.normal(size=3)
    _oscillate(
        tl,
        rng.uniform(0.6, 2.0),
        side,
        direction / np.linalg.norm(direction),
        rng.uniform(0.008, 0.02),
        rng.uniform(3.0, 6.0),
    )
    _back(tl, rng, person, spot)


def wave_hello(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side = person.dominant if rng.random() < 0.85 else 1 - person.dominant
    hand = _at(rng, person, side, (0.15, 0.35), (0.30, 0.50), (0.05, 0.25))
    tl.move_hands(rng.uniform(0.4, 0.8), bow=0.1, rng=rng, targets={side: hand})
    hertz = rng.uniform(1.5, 3.0)
    half_waves = int(rng.integers(3, 8))
    _oscillate(
        tl,
        half_waves / (2 * hertz),
        side,
        np.array([1.0, 0.0, 0.0]),
        rng.uniform(0.04, 0.14) * person.scale,
        hertz,
    )
    _back(tl, rng, person, spot)


def _towards(
    person: Person, side: int, azimuth: float, elevation: float, extent: float, lean: float = 0.0
) -> np.ndarray:
    """A point ``extent`` of the reach from the shoulder, ``azimuth`` out to the arm's side
    from straight ahead and ``elevation`` above level (radians)."""
    direction = np.array(
        [
            side_sign(side) * np.sin(azimuth) * np.cos(elevation),
            np.sin(elevation),
            np.cos(azimuth) * np.cos(elevation),
        ]
    )
    return person.shoulder(side, lean) + extent * person.reach * direction


def pointing(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side = person.dominant if rng.random() < 0.8 else 1 - person.dominant
    for _ in range(2 if rng.random() < 0.3 else 1):
        target = _towards(
            person,
            side,
            np.radians(rng.uniform(-20, 70)),
            np.radians(rng.uniform(-25, 20)),
            rng.uniform(0.80, 0.92),
        )
        tl.move_hands(rng.uniform(0.4, 0.8), bow=0.05, rng=rng, targets={side: target})
        tl.hold(rng.uniform(0.5, 2.0))
    _back(tl, rng, person, spot)


def phone(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    k = person.scale
    up, forward = rng.uniform(-0.20, 0.00) * k, rng.uniform(0.20, 0.30) * k
    targets = {person.dominant: np.array([side_sign(person.dominant) * 0.04 * k, up, forward])}
    if rng.random() < 0.7:
        other = 1 - person.dominant
        targets[other] = np.array([side_sign(other) * 0.05 * k, up - 0.01, forward])
    bend = np.radians(rng.uniform(15, 35))
    tl.move_hands(
        rng.uniform(0.5, 0.9),
        bow=0.1,
        rng=rng,
        nod=glide(np.array(tl.state.nod), np.array(bend)),
        targets=targets,
    )
    _oscillate(
        tl,
        rng.uniform(2.0, 8.0),
        person.dominant,
        np.array([0.0, 0.3, 1.0]) / np.hypot(0.3, 1.0),
        rng.uniform(0.003, 0.006),
        rng.uniform(2.0, 4.0),
    )
    _back(tl, rng, person, spot)


def watch(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side = 1 - person.dominant
    wrist = _at(rng, person, side, (-0.08, 0.02), (-0.05, 0.10), (0.22, 0.30))
    bend = np.radians(rng.uniform(15, 25))
    tl.move_hands(
        rng.uniform(0.4, 0.7),
        bow=0.1,
        rng=rng,
        nod=glide(np.array(tl.state.nod), np.array(bend)),
        targets={side: wrist},
    )
    tl.hold(rng.uniform(0.5, 1.5))
    _back(tl, rng, person, spot)


def drinking(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side, k = person.dominant, person.scale
    cup = _at(rng, person, side, (0.05, 0.15), (-0.15, -0.05), (0.20, 0.30))
    mouth = _reach(person, side, person.head + np.array([0.0, -0.07, 0.10]) * k)
    tl.move_hands(rng.uniform(0.4, 0.8), bow=0.1, rng=rng, targets={side: cup})
    tl.hold(rng.uniform(0.2, 0.6))
    tl.move_hands(rng.uniform(0.5, 1.0), bow=0.1, rng=rng, targets={side: mouth})
    tipped = mouth + np.array([0.0, rng.uniform(0.02, 0.04), 0.0])
    back = -np.radians(rng.uniform(5, 15))
    tl.move_hands(
        rng.uniform(0.8, 2.0), nod=glide(np.array(0.0), np.array(back)), targets={side: tipped}
    )
    tl.move_hands(
        rng.uniform(0.5, 0.9),
        bow=0.1,
        rng=rng,
        nod=glide(np.array(back), np.array(0.0)),
        targets={side: cup},
    )
    tl.hold(rng.uniform(0.3, 1.0))
    _back(tl, rng, person, spot)


def arms_crossed(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    k = person.scale
    targets: dict[int, np.ndarray] = {}
    for side in (LEFT, RIGHT):
        elbow_of_other = np.array(
            [
                -side_sign(side) * person.shoulder_half_width * 0.8,
                person.shoulder_above_torso - (0.14 + 0.04 * side) * k,
                (0.12 + 0.02 * side) * k,
            ]
        )
        targets[side] = _reach(person, side, elbow_of_other)
    tl.move_hands(rng.uniform(0.6, 1.0), bow=0.1, rng=rng, targets=targets)
    end = tl.now + rng.uniform(3.0, 10.0)
    for _ in range(int(rng.integers(0, 3))):
        tl.hold(rng.uniform(0.5, 2.0))
        side = int(rng.integers(2))
        nudge = tl.state.hands[side] + rng.normal(size=3) * 0.015 * k
        tl.move_hands(rng.uniform(0.3, 0.6), targets={side: _reach(person, side, nudge)})
    if tl.now < end:
        tl.hold(end - tl.now)


def _both_hold(
    tl: Timeline, rng: np.random.Generator, poses: np.ndarray, hold: tuple[float, float]
) -> None:
    tl.move_hands(rng.uniform(0.5, 1.0), targets=dict(enumerate(poses)), bow=0.1, rng=rng)
    tl.hold(rng.uniform(*hold))


def hands_on_hips(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    k = person.scale
    poses = np.array(
        [
            [
                side_sign(side) * (person.shoulder_half_width + 0.02 * k),
                -person.torso_above_hip + 0.03 * k,
                -0.02 * k,
            ]
            for side in (LEFT, RIGHT)
        ]
    )
    _both_hold(tl, rng, poses, (3.0, 8.0))


def pockets(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    k = person.scale
    poses = np.array(
        [
            [
                side_sign(side) * (person.shoulder_half_width - 0.03 * k),
                -person.torso_above_hip - 0.04 * k,
                0.07 * k,
            ]
            for side in (LEFT, RIGHT)
        ]
    )
    _both_hold(tl, rng, poses, (3.0, 8.0))


def stretching(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    variant = int(rng.integers(3))
    poses = np.zeros((2, 3))
    body = {}
    for side in (LEFT, RIGHT):
        if variant == 0:  # overhead
            poses[side] = _towards(
                person, side, np.radians(10), np.radians(rng.uniform(70, 85)), 0.9
            )
        elif variant == 1:  # out to the sides
            poses[side] = _towards(
                person, side, np.radians(85), np.radians(rng.uniform(-5, 10)), 0.9
            )
        else:  # forward, hands together
            poses[side] = _towards(
                person, side, np.radians(-12), np.radians(rng.uniform(-5, 10)), 0.88
            )
    if variant == 0:
        body["lean"] = glide(np.array(tl.state.lean), np.array(-np.radians(rng.uniform(3, 8))))
    tl.move_hands(rng.uniform(0.6, 1.2), targets=dict(enumerate(poses)), bow=0.1, rng=rng, **body)
    tl.hold(rng.uniform(1.0, 2.0))
    _back(tl, rng, person, spot, rng.uniform(0.6, 1.2))


def reaching(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side = person.dominant if rng.random() < 0.7 else 1 - person.dominant
    elevation = np.radians(rng.uniform(-50, 10))
    lean = np.radians(rng.uniform(5, 25)) if elevation < np.radians(-20) else person.lean
    target = _towards(
        person, side, np.radians(rng.uniform(-30, 60)), elevation, rng.uniform(0.80, 0.90), lean
    )
    tl.move_hands(
        rng.uniform(0.5, 1.0),
        bow=0.1,
        rng=rng,
        lean=glide(np.array(tl.state.lean), np.array(lean)),
        targets={side: target},
    )
    tl.hold(rng.uniform(0.2, 0.8))
    if rng.random() < 0.5:
        belly = _at(rng, person, side, (0.0, 0.12), (-0.15, 0.0), (0.18, 0.28))
        tl.move_hands(
            rng.uniform(0.5, 0.9),
            bow=0.1,
            rng=rng,
            lean=glide(np.array(lean), np.array(person.lean)),
            targets={side: belly},
        )
        tl.hold(rng.uniform(0.3, 1.0))
    _back(tl, rng, person, spot)


def touch_face(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    side = person.dominant if rng.random() < 0.7 else 1 - person.dominant
    k, sign = person.scale, side_sign(side)
    offset = [np.array([sign * 0.04, 0.03, 0.10]), np.array([sign * 0.09, 0.08, -0.02])][
        int(rng.integers(2))
    ]
    tl.move_hands(
        rng.uniform(0.4, 0.8),
        bow=0.1,
        rng=rng,
        targets={side: _reach(person, side, person.head + offset * k)},
    )
    tl.hold(rng.uniform(0.3, 1.0))
    _back(tl, rng, person, spot)


def shrug(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    k = person.scale
    poses = np.array(
        [
            [side_sign(side) * (person.shoulder_half_width + 0.08 * k), -0.15 * k, 0.18 * k]
            for side in (LEFT, RIGHT)
        ]
    )
    tl.move_hands(rng.uniform(0.3, 0.5), targets=dict(enumerate(poses)), bow=0.05, rng=rng)
    tl.hold(rng.uniform(0.2, 0.6))
    _back(tl, rng, person, spot)


def turning_away(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    _back(tl, rng, person, spot)
    away = spot.yaw + side_sign(int(rng.integers(2))) * np.radians(rng.uniform(40, 90))
    tl.add(rng.uniform(0.6, 1.2), yaw=glide(np.array(spot.yaw), np.array(away)))
    tl.hold(rng.uniform(1.0, 3.0))
    tl.add(rng.uniform(0.6, 1.2), yaw=glide(np.array(away), np.array(spot.yaw)))


def clapping(tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot) -> None:
    k = person.scale
    up, forward = rng.uniform(-0.05, 0.15) * k, rng.uniform(0.22, 0.32) * k
    apart = rng.uniform(0.15, 0.30) * k
    centre = np.array([0.0, up, forward])
    tl.move_hands(
        rng.uniform(0.4, 0.7),
        targets={LEFT: centre + [apart / 2, 0, 0], RIGHT: centre - [apart / 2, 0, 0]},
        bow=0.1,
        rng=rng,
    )
    claps, hertz = int(rng.integers(2, 7)), rng.uniform(2.0, 4.0)
    touch = 0.04 * k  # hand joints are mid-palm: they never meet

    def hands(s: np.ndarray) -> np.ndarray:
        gap = touch + (apart - touch) * 0.5 * (1 + np.cos(2 * np.pi * claps * s))
        out = np.zeros((len(s), 2, 3))
        out[:, LEFT] = centre + gap[:, None] / 2 * np.array([1.0, 0.0, 0.0])
        out[:, RIGHT] = centre - gap[:, None] / 2 * np.array([1.0, 0.0, 0.0])
        return out

    tl.add(claps / hertz, hands=hands)
    _back(tl, rng, person, spot)


def walk_to(
    tl: Timeline, rng: np.random.Generator, person: Person, target: np.ndarray, final_yaw: float
) -> None:
    """Walk from where the person stands to ``target`` (a world floor point), then face
    ``final_yaw`` (ranges in the module docstring)."""
    start = tl.state.root.copy()
    start[1] = 0.0
    step = target - start
    distance = float(np.hypot(step[0], step[2]))
    heading = float(np.arctan2(step[0], step[2]))
    yaw = tl.state.yaw
    heading = yaw + (heading - yaw + np.pi) % (2 * np.pi) - np.pi  # turn the short way
    tl.move_hands(
        rng.uniform(0.3, 0.6),
        targets={LEFT: person.hang[LEFT], RIGHT: person.hang[RIGHT]},
        yaw=glide(np.array(yaw), np.array(heading)),
        lean=glide(np.array(tl.state.lean), np.array(person.lean)),
        nod=glide(np.array(tl.state.nod), np.array(0.0)),
    )
    if distance > 0.05:
        seconds = max(distance / rng.uniform(0.7, 1.4), 0.6)
        cadence = rng.uniform(1.6, 2.1)
        steps = max(2, round(seconds * cadence))
        bob = rng.uniform(0.01, 0.025)
        swing = rng.uniform(0.06, 0.18) * person.scale
        progress = plateau(0.15)
        hang = person.hang.copy()

        def root(s: np.ndarray) -> np.ndarray:
            out = start + step * progress(s)[:, None]
            out[:, 1] = bob * 0.5 * (1 - np.cos(2 * np.pi * steps * s))
            return out

        def hands(s: np.ndarray) -> np.ndarray:
            arm = swing * np.sin(np.pi * steps * s)  # one arm swing per two steps
            out = np.broadcast_to(hang, (len(s), 2, 3)).copy()
            out[:, LEFT, 2] += arm
            out[:, RIGHT, 2] -= arm
            return out

        tl.add(steps / cadence, root=root, hands=hands)
    tl.add(rng.uniform(0.5, 0.9), yaw=glide(np.array(heading), np.array(final_yaw)))


def walking(
    tl: Timeline, rng: np.random.Generator, person: Person, spot: Spot, camera: Camera | None = None
) -> None:
    home = spot.root
    if camera is not None and rng.random() < 0.4:
        # out of the picture: past the edge of the view at the person's depth
        edge = -spot.z * np.tan(camera.half_fov_x) + rng.uniform(0.6, 1.2)
        away = np.array(
            [edge * side_sign(int(rng.integers(2))), 0.0, spot.z + rng.uniform(-0.5, 0.5)]
        )
    else:
        bearing = rng.uniform(0, 2 * np.pi)
        away = home + rng.uniform(1.0, 2.5) * np.array([np.sin(bearing), 0.0, np.cos(bearing)])
        away[2] = min(away[2], -1.0)  # never walk into the camera
    walk_to(tl, rng, person, away, tl.state.yaw)
    tl.hold(rng.uniform(1.0, 4.0))
    walk_to(tl, rng, person, home, spot.yaw)
    _back(tl, rng, person, spot)


Act = Callable[[Timeline, np.random.Generator, Person, Spot], None]

ACTS: dict[str, tuple[float, Act]] = {
    "idle": (12, idle),
    "talking": (12, talking),
    "scratching": (7, scratching),
    "wave_hello": (7, wave_hello),
    "pointing": (7, pointing),
    "phone": (7, phone),
    "watch": (5, watch),
    "drinking": (5, drinking),
    "arms_crossed": (6, arms_crossed),
    "hands_on_hips": (5, hands_on_hips),
    "stretching": (5, stretching),
    "reaching": (6, reaching),
    "pockets": (4, pockets),
    "touch_face": (4, touch_face),
    "shrug": (3, shrug),
    "turning_away": (3, turning_away),
    "clapping": (2, clapping),
    "walking": (4, walking),  # type: ignore[dict-item]
}


def everyday(
    tl: Timeline,
    rng: np.random.Generator,
    person: Person,
    spot: Spot,
    camera: Camera,
    exclude: tuple[str, ...] = (),
) -> str:
    """Append one everyday act, drawn by weight; returns its label."""
    names = [n for n in ACTS if n not in exclude]
    weights = np.array([ACTS[n][0] for n in names], dtype=float)
    name = names[int(rng.choice(len(names), p=weights / weights.sum()))]
    if name == "walking":
        walking(tl, rng, person, spot, camera)
    else:
        ACTS[name][1](tl, rng, person, spot)
    return name


__all__ = ["ACTS", "everyday", "walk_to"]
