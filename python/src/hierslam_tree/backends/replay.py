"""The replay backend: answers from a recorded transcript, offline and bit for bit.

It checks that it is asked the same questions, in the same order, as the run
that recorded the transcript; a different question is an error, since its
recorded answer would then mean something else.
"""
from __future__ import annotations

import json

from ..request import GroupingRequest
from .base import Backend, BackendError
from .recording import TRANSCRIPT_FORMAT


class ReplayError(BackendError):
    """The transcript is unreadable, exhausted, or was asked something else."""


class ReplayBackend(Backend):
    """Replays a transcript written by ``Recorder``."""

    name = "replay"

    def __init__(self, path: str):
        self.path = path
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except OSError as e:
            raise ReplayError(f"{path}: cannot read transcript: {e}") from e
        except json.JSONDecodeError as e:
            raise ReplayError(f"{path}: transcript is not valid JSON: {e}") from e
        if not isinstance(data, dict) or data.get("format") != TRANSCRIPT_FORMAT:
            raise ReplayError(f"{path}: not a hierslam transcript (format "
                              f"{TRANSCRIPT_FORMAT!r} expected)")
        self.source = dict(data.get("source", {}))
        self.exchanges = list(data.get("exchanges", []))
        self.position = 0

    def answer(self, request: GroupingRequest) -> str:
        if self.position >= len(self.exchanges):
            raise ReplayError(f"{self.path}: transcript has only {len(self.exchanges)} "
                              "answers; the build asked for more")
        ex = self.exchanges[self.position]
        if ex.get("request") != request.to_json():
            raise ReplayError(f"{self.path}: exchange {self.position} was recorded for a "
                              "different request (other class list, theta or options?)")
        self.position += 1
        return ex["answer"]

    def describe(self) -> dict:
        """The recorded run's backend description, so the rebuilt tree has the same bytes."""
        return {k: v for k, v in self.source.items() if k != "backend"}

    @property
    def recorded_backend(self) -> str:
        return self.source.get("backend", "replay")
