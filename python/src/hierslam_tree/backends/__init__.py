"""Models that answer grouping requests, behind one small interface.

``Backend.answer(request) -> str`` returns the model's raw answer text; the
validator decides what of it is usable.  ``make_backend`` builds one by name.
"""
from __future__ import annotations

from .base import Backend, BackendError
from .recording import Recorder
from .replay import ReplayBackend, ReplayError


def make_backend(name: str, classes, replay_path: str | None = None, branching: int = 6):
    """The backend called ``name`` ('openai', 'wordnet' or 'replay') for a class list.

    ``branching`` is the WordNet backend's largest number of children per group.
    """
    if name == "openai":
        from .openai import OpenAIBackend
        return OpenAIBackend.from_env()
    if name == "wordnet":
        from .wordnet import WordNetBackend
        return WordNetBackend(classes, branching=branching)
    if name == "replay":
        if not replay_path:
            raise BackendError("the replay backend needs --replay FILE (a transcript)")
        return ReplayBackend(replay_path)
    raise BackendError(f"unknown backend {name!r} (openai, wordnet or replay)")


__all__ = ["Backend", "BackendError", "Recorder", "ReplayBackend", "ReplayError", "make_backend"]
