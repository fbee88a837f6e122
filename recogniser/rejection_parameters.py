"""Fitted parameters of :mod:`recogniser.rejection` (written by ``python -m
evaluation.fit_rejection --write``; do not edit by hand)."""

PARAMETERS: dict = {}
