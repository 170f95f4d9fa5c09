"""Name normalisation: when two spellings of a class or group name are the same.

A model answering a grouping request may change case, separators or number
("Chairs", "tv_monitor") or misspell a long name by a letter.  ``name_key``
gives the canonical key used for comparison and ``NameMatcher`` maps an
answered name back to exactly one of the names that were asked about.
"""
from __future__ import annotations

import re
import unicodedata

_SEPARATORS = re.compile(r"[\s_\-/.,;:]+")


def _singular(word: str) -> str:
    """A crude English singular, good enough for class names."""
    if len(word) <= 3:
        return word
    for suffix, repl in (("ies", "y"), ("ves", "f"), ("ches", "ch"), ("shes", "sh"),
                         ("sses", "ss"), ("xes", "x"), ("zes", "z")):
        if word.endswith(suffix):
            return word[: -len(suffix)] + repl
    if word.endswith("s") and not word.endswith(("ss", "us", "is")):
        return word[:-1]
    return word


def name_key(name: str) -> str:
    """Canonical comparison key: lower case, ASCII, words singular, one space apart."""
    text = unicodedata.normalize("NFKD", str(name)).encode("ascii", "ignore").decode()
    words = [w for w in _SEPARATORS.split(text.lower().strip()) if w]
    return " ".join(_singular(w) for w in words)


def edit_distance(a: str, b: str, limit: int = 2) -> int:
    """Levenshtein distance, stopping early once it exceeds ``limit``."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        if min(cur) > limit:
            return limit + 1
        prev = cur
    return prev[-1]


class NameMatcher:
    """Maps names as a model wrote them onto a fixed set of expected names.

    Exact match first, then equal ``name_key``, then one spelling error for keys
    of six characters or more (only when exactly one expected name is that
    close, so the match is never ambiguous).
    """

    def __init__(self, expected: list[str]):
        self.expected = list(expected)
        self._exact = {n: n for n in self.expected}
        self._by_key: dict[str, list[str]] = {}
        for n in self.expected:
            self._by_key.setdefault(name_key(n), []).append(n)

    def match(self, answered: str) -> str | None:
        """The expected name meant by ``answered``, or None when it matches none."""
        if not isinstance(answered, str):
            return None
        if answered in self._exact:
            return answered
        key = name_key(answered)
        hits = self._by_key.get(key, [])
        if len(hits) == 1:
            return hits[0]
        if hits:  # several expected names share the key: only the exact spelling decides
            return None
        if len(key) < 6:
            return None
        close = [names for k, names in self._by_key.items()
                 if len(names) == 1 and len(k) >= 6 and edit_distance(k, key, 1) <= 1]
        return close[0][0] if len(close) == 1 else None


def unique_labels(names: list[str]) -> list[str]:
    """Make names pairwise distinct under ``name_key`` by appending " 2", " 3", ...

    Used on class lists where two classes have near-identical names, so that
    every class can be told apart in a prompt and in an answer.
    """
    seen: dict[str, int] = {}
    out = []
    taken = set()
    for n in names:
        key = name_key(n)
        label = n
        if key in taken:
            k = seen.get(key, 1)
            while True:
                k += 1
                label = f"{n} {k}"
                if name_key(label) not in taken:
                    break
            seen[key] = k
        taken.add(name_key(label))
        out.append(label)
    return out
