"""Per-frame cost of the streaming decision maker, against the scikit-learn route as its peer.

Both routes run the same stream on the same scripted sessions in one process: ours
(:class:`recogniser.model.BehaviourModel` inside :class:`recogniser.streaming.DecisionMaker`) and
the same decision maker with the model swapped for the fitted scikit-learn pipeline's
``predict_proba``. Reported: microseconds per frame (median over repeats), the ratio, and
users at 30 frames/s one core would keep up with. Run: ``python -m bench.stream_bench``.
"""

from __future__ import annotations

import time

import numpy as np

from contract.fitted import shipped_rejection
from recogniser.model import BehaviourModel, Scores
from recogniser.pipeline import fit_library
from recogniser.streaming import DecisionMaker
from recogniser.synthetic_flights import synthetic_behaviours
from tracker.scripted_mime import scripted_session

COMMAND = "python -m bench.stream_bench"


class _SklearnRoute(BehaviourModel):
    """The lean model's interface answered by the scikit-learn pipeline (the peer)."""

    pipeline = None

    def score(self, paths):
        # The posterior from predict_proba; the novelty distances as the stream computes them.
        probabilities = self.pipeline.predict_proba(np.transpose(paths, (0, 2, 1)))
        return Scores(probabilities, super().score(paths).nearest)


def _per_frame_us(model, config, sessions, repeats: int) -> float:
    costs = []
    for _ in range(repeats):
        frames = 0
        start = time.perf_counter()
        for track in sessions:
            stream = DecisionMaker(model, config, track.joint_names)
            for t, frame in zip(track.times, track.positions, strict=True):
                stream.push(t, frame)
            frames += track.n_frames
        costs.append((time.perf_counter() - start) / frames * 1e6)
    return float(np.median(costs))


def measure(quick: bool = False) -> list[dict]:
    pipeline, config = fit_library(synthetic_behaviours(100, random_state=0))
    lean = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    peer = _SklearnRoute(**{f: getattr(lean, f) for f in lean.__dataclass_fields__})
    object.__setattr__(peer, "pipeline", pipeline)
    sessions = [scripted_session(random_state=s)[0] for s in range(2 if quick else 5)]
    repeats = 2 if quick else 5
    ours = _per_frame_us(lean, config, sessions, repeats)
    theirs = _per_frame_us(peer, config, sessions, repeats)
    frames = sum(t.n_frames for t in sessions)
    return [
        {
            "quantity": "stream cost per frame, lean numpy route",
            "value": round(ours, 1),
            "unit": "us",
            "command": COMMAND,
        },
        {
            "quantity": "stream cost per frame, scikit-learn predict_proba route (peer)",
            "value": round(theirs, 1),
            "unit": "us",
            "command": COMMAND,
        },
        {
            "quantity": "peer / lean cost ratio",
            "value": round(theirs / ours, 1),
            "unit": "x",
            "command": COMMAND,
        },
        {
            "quantity": "users at 30 frames/s on one core (lean route, recogniser only)",
            "value": int(1e6 / (30 * ours)),
            "unit": "users",
            "command": COMMAND,
        },
        {
            "quantity": "frames streamed per repeat",
            "value": frames,
            "unit": "frames",
            "command": COMMAND,
        },
    ]


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
