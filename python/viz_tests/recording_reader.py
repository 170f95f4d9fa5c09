"""What a .rrd recording holds, read back with Rerun's own API (rerun.chunk.RrdReader)."""
from __future__ import annotations

import collections

import rerun as rr

from hierslam.viz import entities as E


class Recording:
    """Per entity: the frames it was logged at, whether it is static, and its component rows."""

    def __init__(self, path: str):
        self.frames = collections.defaultdict(set)
        self.static = set()
        self.rows = collections.defaultdict(list)  # (entity, component) -> [(frame, value)]
        for chunk in rr.chunk.RrdReader(path).stream().to_chunks():
            batch = chunk.to_record_batch()
            entity = chunk.entity_path
            names = batch.schema.names
            frames = batch.column(E.TIMELINE).to_pylist() if E.TIMELINE in names else [None] * batch.num_rows
            if chunk.is_static:
                self.static.add(entity)
            else:
                self.frames[entity].update(f for f in frames if f is not None)
            for name in names:
                if ":" in name:
                    for f, v in zip(frames, batch.column(name).to_pylist()):
                        if v is not None:
                            self.rows[(entity, name)].append((f, v))

    @property
    def entities(self) -> set:
        return set(self.frames) | self.static

    def values(self, entity: str, component: str) -> list:
        return [v for _, v in sorted(self.rows[("/" + entity.lstrip("/"), component)],
                                     key=lambda fv: -1 if fv[0] is None else fv[0])]

    def frames_of(self, entity: str) -> set:
        return self.frames.get("/" + entity.lstrip("/"), set())
