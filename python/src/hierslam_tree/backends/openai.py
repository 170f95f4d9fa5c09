"""The ``openai`` backend: any OpenAI-compatible chat-completions endpoint.

Configuration (environment): ``OPENAI_BASE_URL`` (default
``https://api.openai.com/v1``; a local llama.cpp / vLLM / Ollama server on
loopback works the same), ``OPENAI_API_KEY`` (sent as a bearer token, never
logged or recorded; may be empty for local servers) and ``HIERSLAM_LLM_MODEL``
(default ``gpt-4o-mini``).  ``HIERSLAM_LLM_TIMEOUT`` (seconds, default 120)
and ``HIERSLAM_LLM_RETRIES`` (default 4) tune the transport.

Requests ask for JSON output (``response_format: json_object``) at
temperature 0.  Network errors, timeouts, HTTP 429 and 5xx are retried with
exponential back-off; other HTTP errors fail at once.  Only the standard
library is used.
"""
from __future__ import annotations

import json
import logging
import os
import socket
import time
import urllib.error
import urllib.request

from ..request import GroupingRequest, render_messages
from .base import Backend, BackendError

log = logging.getLogger("hierslam_tree")
DEFAULT_BASE_URL = "https://api.openai.com/v1"
DEFAULT_MODEL = "gpt-4o-mini"


class OpenAIBackend(Backend):
    """Chat-completions client with timeouts and retries."""

    name = "openai"

    def __init__(self, base_url: str = DEFAULT_BASE_URL, api_key: str = "",
                 model: str = DEFAULT_MODEL, timeout: float = 120.0, retries: int = 4,
                 backoff: float = 1.0):
        self.url = base_url.rstrip("/") + "/chat/completions"
        self._key = api_key
        self.model = model
        self.timeout = timeout
        self.retries = retries
        self.backoff = backoff

    @classmethod
    def from_env(cls) -> "OpenAIBackend":
        try:
            timeout = float(os.environ.get("HIERSLAM_LLM_TIMEOUT", "120"))
            retries = int(os.environ.get("HIERSLAM_LLM_RETRIES", "4"))
        except ValueError as e:
            raise BackendError(f"bad HIERSLAM_LLM_TIMEOUT / HIERSLAM_LLM_RETRIES: {e}") from e
        return cls(os.environ.get("OPENAI_BASE_URL") or DEFAULT_BASE_URL,
                   os.environ.get("OPENAI_API_KEY", ""),
                   os.environ.get("HIERSLAM_LLM_MODEL") or DEFAULT_MODEL, timeout, retries)

    def __repr__(self) -> str:          # the key stays out of any log line
        return f"OpenAIBackend(url={self.url!r}, model={self.model!r})"

    def describe(self) -> dict:
        return {"model": self.model}

    def _post(self, body: bytes) -> dict:
        headers = {"Content-Type": "application/json"}
        if self._key:
            headers["Authorization"] = "Bearer " + self._key
        req = urllib.request.Request(self.url, data=body, headers=headers, method="POST")
        with urllib.request.urlopen(req, timeout=self.timeout) as resp:
            return json.loads(resp.read().decode("utf-8"))

    def answer(self, request: GroupingRequest) -> str:
        body = json.dumps({"model": self.model, "messages": render_messages(request),
                           "temperature": 0, "response_format": {"type": "json_object"}
                           }).encode("utf-8")
        last = "no attempt"
        for attempt in range(self.retries + 1):
            if attempt:
                delay = self.backoff * 2 ** (attempt - 1)
                log.warning("chat-completions attempt %d failed (%s); retrying in %.1f s",
                            attempt, last, delay)
                time.sleep(delay)
            try:
                data = self._post(body)
            except urllib.error.HTTPError as e:
                last = f"HTTP {e.code}"
                if e.code == 429 or e.code >= 500:
                    continue
                raise BackendError(f"{self.url}: HTTP {e.code} {e.reason}") from None
            except (urllib.error.URLError, socket.timeout, TimeoutError, ConnectionError) as e:
                last = f"{type(e).__name__}: {getattr(e, 'reason', e)}"
                continue
            except (json.JSONDecodeError, UnicodeDecodeError):
                last = "response is not JSON"
                continue
            try:
                return data["choices"][0]["message"]["content"] or ""
            except (KeyError, IndexError, TypeError):
                last = "response has no choices[0].message.content"
                continue
        raise BackendError(f"{self.url}: no answer after {self.retries + 1} attempts ({last})")
