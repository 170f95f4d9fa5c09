"""Recording every question and answer of a run into a transcript file.

A transcript is JSON: ``{"format": "hierslam-transcript", "version": 1,
"source": {...backend description...}, "exchanges": [{"request": {...},
"answer": "..."}]}``.  The replay backend reads it back.  The file is rewritten
after every exchange, so a run that fails half-way still leaves what it got.
"""
from __future__ import annotations

import json
import os

from ..request import GroupingRequest
from .base import Backend

TRANSCRIPT_FORMAT = "hierslam-transcript"


def write_transcript(path: str, source: dict, exchanges: list[dict]) -> None:
    data = {"format": TRANSCRIPT_FORMAT, "version": 1, "source": source,
            "exchanges": exchanges}
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1, ensure_ascii=False)
        f.write("\n")
    os.replace(tmp, path)


class Recorder(Backend):
    """Wraps a backend and records what it is asked and answers."""

    def __init__(self, inner: Backend, path: str):
        self.inner = inner
        self.path = path
        self.name = inner.name
        self.exchanges: list[dict] = []

    def answer(self, request: GroupingRequest) -> str:
        text = self.inner.answer(request)
        self.exchanges.append({"request": request.to_json(), "answer": text})
        write_transcript(self.path, self.describe(), self.exchanges)
        return text

    def describe(self) -> dict:
        return {"backend": self.inner.name, **self.inner.describe()}
