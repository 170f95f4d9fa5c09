"""The interface every model backend implements."""
from __future__ import annotations

from abc import ABC, abstractmethod

from ..request import GroupingRequest


class BackendError(RuntimeError):
    """A backend could not produce an answer (network, configuration, transcript)."""


class Backend(ABC):
    """A model: takes a grouping request, returns its raw answer text."""

    #: written into the tree's "source" as "backend"
    name: str = "backend"

    @abstractmethod
    def answer(self, request: GroupingRequest) -> str:
        """The model's answer to one request (ideally ``{"groups": {...}}`` JSON)."""

    def describe(self) -> dict:
        """Extra fields for the tree's "source" (e.g. the model name); no secrets."""
        return {}
