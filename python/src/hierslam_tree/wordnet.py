"""A reader for the WordNet 3.0 noun database as Debian's ``wordnet-base`` ships it.

Only what the tree builder needs: lemma -> senses (``index.noun``, senses in
WordNet's frequency order), synset -> words, lexicographer file, hypernyms,
part holonyms, topic domains and gloss (``data.noun``, where a synset's id *is*
its byte offset, so records are read by seeking).  ``noun.exc`` gives irregular plurals.  The directory is
``$HIERSLAM_WORDNET_DIR`` or ``/usr/share/wordnet``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

DEFAULT_DIR = "/usr/share/wordnet"

# Lexicographer file numbers (WordNet's lexnames) that matter here.
LEX_NAMES = {3: "Tops", 4: "act", 5: "animal", 6: "artifact", 7: "attribute", 8: "body",
             9: "cognition", 10: "communication", 11: "event", 12: "feeling", 13: "food",
             14: "group", 15: "location", 16: "motive", 17: "object", 18: "person",
             19: "phenomenon", 20: "plant", 21: "possession", 22: "process",
             23: "quantity", 24: "relation", 25: "shape", 26: "state", 27: "substance",
             28: "time"}


class WordNetError(RuntimeError):
    """The WordNet database is missing or unreadable."""


@dataclass(frozen=True)
class Synset:
    """One noun synset."""

    offset: str                 # eight digits, e.g. "03001627"
    lexfile: int
    words: tuple[str, ...]      # lemmas, underscores for spaces
    hypernyms: tuple[str, ...]  # '@' and '@i' pointers, in file order
    gloss: str
    holonyms: tuple[str, ...] = ()   # '#p' pointers: the wholes this is a part of
    domains: tuple[str, ...] = ()    # ';c' pointers: the topic domains it belongs to

    @property
    def lexname(self) -> str:
        return LEX_NAMES.get(self.lexfile, str(self.lexfile))

    @property
    def name(self) -> str:
        """The first lemma with spaces, e.g. 'kitchen cabinet'."""
        return self.words[0].replace("_", " ")


class WordNet:
    """Lazy reader of one WordNet database directory."""

    def __init__(self, directory: str | None = None):
        self.directory = directory or os.environ.get("HIERSLAM_WORDNET_DIR") or DEFAULT_DIR
        data = os.path.join(self.directory, "data.noun")
        index = os.path.join(self.directory, "index.noun")
        if not (os.path.isfile(data) and os.path.isfile(index)):
            raise WordNetError(
                f"WordNet database not found in {self.directory} (need data.noun and "
                "index.noun; on Debian: apt-get install wordnet-base, or set "
                "HIERSLAM_WORDNET_DIR)")
        with open(data, "rb") as f:
            self._data = f.read()
        self._index: dict[str, tuple[str, ...]] = {}
        with open(index, encoding="latin-1") as f:
            for line in f:
                if line.startswith(" "):
                    continue
                parts = line.split()
                p_cnt = int(parts[3])
                offsets = parts[4 + p_cnt + 2:]
                self._index[parts[0]] = tuple(offsets)
        self._exc: dict[str, str] = {}
        exc = os.path.join(self.directory, "noun.exc")
        if os.path.isfile(exc):
            with open(exc, encoding="latin-1") as f:
                for line in f:
                    parts = line.split()
                    if len(parts) >= 2:
                        self._exc.setdefault(parts[0], parts[1])
        self._cache: dict[str, Synset] = {}

    def synset(self, offset: str) -> Synset:
        """The synset at ``offset`` (eight digits)."""
        offset = offset.zfill(8)
        hit = self._cache.get(offset)
        if hit is not None:
            return hit
        pos = int(offset)
        end = self._data.find(b"\n", pos)
        line = self._data[pos:end].decode("latin-1")
        if not line.startswith(offset + " "):
            raise KeyError(f"no noun synset {offset} in {self.directory}/data.noun")
        head, _, gloss = line.partition(" | ")
        f = head.split()
        w_cnt = int(f[3], 16)
        words = tuple(f[4 + 2 * i].lower() for i in range(w_cnt))
        k = 4 + 2 * w_cnt
        p_cnt = int(f[k])
        pointers: dict[str, list[str]] = {}
        for i in range(p_cnt):
            sym, target, pos_ = f[k + 1 + 4 * i], f[k + 2 + 4 * i], f[k + 3 + 4 * i]
            if pos_ == "n":
                pointers.setdefault("@" if sym == "@i" else sym, []).append(target)
        hyper = pointers.get("@", [])          # '@' and '@i' together, in file order
        s = Synset(offset, int(f[1]), words, tuple(hyper), gloss.strip(),
                   tuple(pointers.get("#p", [])), tuple(pointers.get(";c", [])))
        self._cache[offset] = s
        return s

    def senses(self, lemma: str) -> tuple[str, ...]:
        """Synset offsets of a lemma as written (spaces or underscores), most frequent first."""
        return self._index.get(lemma.strip().lower().replace(" ", "_").replace("-", "_"), ())

    def base_forms(self, word: str) -> list[str]:
        """Candidate singular forms of one word (the word itself first), as WordNet's morphy."""
        word = word.lower()
        out = [word]
        if word in self._exc:
            out.append(self._exc[word])
        for suffix, repl in (("ses", "s"), ("xes", "x"), ("zes", "z"), ("ches", "ch"),
                             ("shes", "sh"), ("men", "man"), ("ies", "y"), ("s", "")):
            if word.endswith(suffix) and len(word) > len(suffix) + 1:
                out.append(word[: -len(suffix)] + repl)
        return [w for i, w in enumerate(out) if w not in out[:i]]

    def lookup(self, name: str) -> tuple[str, ...]:
        """Senses of a possibly plural, possibly multi-word name.

        Tries the whole name, then its last word in singular forms, then drops
        words from the left ("shower curtain rod" -> "curtain rod" -> "rod").
        """
        words = [w for w in name.lower().replace("-", " ").replace("_", " ").split() if w]
        for start in range(len(words)):
            head, last = words[start:-1], words[-1]
            for base in self.base_forms(last):
                hits = self.senses("_".join(head + [base]))
                if hits:
                    return hits
        return ()

    def hypernym_paths(self, offset: str, limit: int = 64) -> list[list[str]]:
        """Every path from ``offset`` up to a root, each starting with ``offset``."""
        paths: list[list[str]] = []

        def walk(path: list[str]) -> None:
            if len(paths) >= limit:
                return
            s = self.synset(path[-1])
            if not s.hypernyms:
                paths.append(path)
                return
            for h in s.hypernyms:
                if h not in path:
                    walk(path + [h])

        walk([offset.zfill(8)])
        return paths
