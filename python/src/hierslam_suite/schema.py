"""The suite file: read it, check every key and type, and resolve its paths.

The schema is documented in docs/suites.md; every error names the file and the key at fault
(``SUITE.json: configs.fast.set: must be an object``) and is raised as SuiteError, which the
command prints on one line (no traceback). Relative paths in the file are relative to the
folder holding the file, so a suite travels with the files it names.
"""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

SEMANTIC_MODES = ("none", "flat", "hier")
DATASET_KINDS = ("replica", "scannet", "tum", "icl")
DECODERS = ("path_head", "path", "greedy")
# Names that become parts of run folder names.
NAME_PATTERN = re.compile(r"^[A-Za-z0-9_+-]+$")
SEQUENCE_PATTERN = re.compile(r"^[A-Za-z0-9_+.-]+$")

TOP_KEYS = {
    "format", "name", "description", "out", "datasets", "configs", "semantic", "trees",
    "backends", "seeds", "max_frames", "stride", "decode", "resources", "runs",
}
RUN_KEYS = {"dataset", "sequence", "config", "semantic", "tree", "backend", "seed"}


class SuiteError(Exception):
    """A bad suite file, folder or argument: the message names the file and the problem."""


@dataclass
class DatasetEntry:
    name: str          # the name runs use (default: the kind)
    kind: str          # hierslam_run --dataset
    data_root: str     # absolute
    sequences: List[str]


@dataclass
class ConfigEntry:
    name: str
    file: str                      # absolute path of the base config
    overrides: Dict[str, Any]      # deep-merged over the file ("set")


@dataclass
class Resources:
    cpus: int = 1                  # OpenMP threads of a run, and Ray's num_cpus
    memory_mb: Optional[int] = None  # Ray's memory (None: not declared)
    max_retries: int = 1           # Ray's max_retries (system failures: a worker or node lost)


@dataclass
class Suite:
    path: str                      # the suite file, absolute
    name: str
    description: str
    out: Optional[str]             # absolute, or None (the command's default)
    datasets: Dict[str, DatasetEntry]
    configs: Dict[str, ConfigEntry]
    semantic: List[str]
    trees: Dict[str, str]          # name -> absolute path
    backends: List[str]
    seeds: List[Optional[int]]     # [None]: the config's own run.seed
    max_frames: int = -1
    stride: int = 1
    decode: Optional[str] = None
    resources: Resources = field(default_factory=Resources)
    explicit_runs: Optional[List[Dict[str, Any]]] = None
    document: Dict[str, Any] = field(default_factory=dict)  # the file as read


def _type_name(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "true/false",
            int: "an integer", float: "a number", type(None): "null"}.get(type(value), type(value).__name__)


class _Checker:
    """Helpers that raise SuiteError with the file and the key path."""

    def __init__(self, path: str):
        self.path = path
        self.base = os.path.dirname(os.path.abspath(path))

    def fail(self, key: str, problem: str) -> "SuiteError":
        where = f"{self.path}: {key}: " if key else f"{self.path}: "
        return SuiteError(where + problem)

    def obj(self, value: Any, key: str, allowed: Optional[set] = None) -> Dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"must be an object, got {_type_name(value)}")
        if allowed is not None:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.fail(f"{key}.{unknown[0]}" if key else unknown[0],
                                f"unknown key (known: {', '.join(sorted(allowed))})")
        return value

    def string(self, value: Any, key: str, pattern: Optional[re.Pattern] = None) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"must be a non-empty string, got {_type_name(value)}")
        if pattern is not None and not pattern.match(value):
            raise self.fail(key, f"'{value}' may hold only letters, digits and {_chars(pattern)}")
        return value

    def integer(self, value: Any, key: str, minimum: Optional[int] = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, got {_type_name(value)}")
        if minimum is not None and value < minimum:
            raise self.fail(key, f"must be at least {minimum}, got {value}")
        return value

    def str_list(self, value: Any, key: str, pattern: Optional[re.Pattern] = None,
                 choices: Optional[tuple] = None) -> List[str]:
        if not isinstance(value, list) or not value:
            raise self.fail(key, f"must be a non-empty list, got {_type_name(value)}")
        out = []
        for i, item in enumerate(value):
            s = self.string(item, f"{key}[{i}]", pattern)
            if choices is not None and s not in choices:
                raise self.fail(f"{key}[{i}]", f"'{s}' is not one of {', '.join(choices)}")
            if s in out:
                raise self.fail(f"{key}[{i}]", f"'{s}' is listed twice")
            out.append(s)
        return out

    def file(self, value: Any, key: str) -> str:
        p = self.resolve(self.string(value, key))
        if not os.path.isfile(p):
            raise self.fail(key, f"{p} does not exist")
        return p

    def resolve(self, p: str) -> str:
        return os.path.normpath(os.path.join(self.base, os.path.expanduser(p)))


def _chars(pattern: re.Pattern) -> str:
    return {NAME_PATTERN.pattern: "_ + -", SEQUENCE_PATTERN.pattern: "_ + - ."}.get(pattern.pattern, "")


def load_suite(path: str) -> Suite:
    """Read and check the suite file at `path` (SuiteError on any problem)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise SuiteError(f"{path}: cannot read the suite file ({e.strerror})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise SuiteError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    return parse_suite(doc, path)


def parse_suite(doc: Any, path: str) -> Suite:
    """Check a suite document read from `path` (named in the errors; paths resolve beside it)."""
    c = _Checker(path)
    c.obj(doc, "", TOP_KEYS)
    if "format" in doc and doc["format"] != "hierslam-suite":
        raise c.fail("format", f"must be \"hierslam-suite\", got {json.dumps(doc['format'])}")
    for required in ("name", "datasets", "configs"):
        if required not in doc:
            raise c.fail(required, "missing (required)")
    name = c.string(doc["name"], "name", NAME_PATTERN)
    description = c.string(doc["description"], "description") if "description" in doc else ""
    out = c.resolve(c.string(doc["out"], "out")) if "out" in doc else None

    datasets: Dict[str, DatasetEntry] = {}
    if not isinstance(doc["datasets"], list) or not doc["datasets"]:
        raise c.fail("datasets", f"must be a non-empty list of objects, got {_type_name(doc['datasets'])}")
    for i, entry in enumerate(doc["datasets"]):
        key = f"datasets[{i}]"
        c.obj(entry, key, {"kind", "name", "data_root", "sequences"})
        for required in ("kind", "data_root", "sequences"):
            if required not in entry:
                raise c.fail(f"{key}.{required}", "missing (required)")
        kind = c.string(entry["kind"], f"{key}.kind")
        if kind not in DATASET_KINDS:
            raise c.fail(f"{key}.kind", f"'{kind}' is not one of {', '.join(DATASET_KINDS)}")
        ds_name = c.string(entry.get("name", kind), f"{key}.name", NAME_PATTERN)
        if ds_name in datasets:
            raise c.fail(f"{key}.name", f"a second dataset named '{ds_name}' (give each a distinct \"name\")")
        root = c.resolve(c.string(entry["data_root"], f"{key}.data_root"))
        if not os.path.isdir(root):
            raise c.fail(f"{key}.data_root", f"{root} is not a folder")
        seqs = c.str_list(entry["sequences"], f"{key}.sequences", SEQUENCE_PATTERN)
        for j, seq in enumerate(seqs):
            if not os.path.isdir(os.path.join(root, seq)) and not os.path.isdir(os.path.join(root, "rgbd_dataset_" + seq)):
                raise c.fail(f"{key}.sequences[{j}]", f"sequence '{seq}' not found: {os.path.join(root, seq)} is not a folder")
        datasets[ds_name] = DatasetEntry(ds_name, kind, root, seqs)

    configs: Dict[str, ConfigEntry] = {}
    c.obj(doc["configs"], "configs")
    if not doc["configs"]:
        raise c.fail("configs", "must name at least one config")
    for cname, value in doc["configs"].items():
        key = f"configs.{cname}"
        c.string(cname, key, NAME_PATTERN)
        if isinstance(value, str):
            configs[cname] = ConfigEntry(cname, c.file(value, key), {})
        else:
            c.obj(value, key, {"file", "set"})
            if "file" not in value:
                raise c.fail(f"{key}.file", "missing (required)")
            overrides = c.obj(value.get("set", {}), f"{key}.set")
            configs[cname] = ConfigEntry(cname, c.file(value["file"], f"{key}.file"), overrides)
        _read_config(configs[cname], c, key)  # fail early on a config that is not JSON

    semantic = c.str_list(doc.get("semantic", ["none"]), "semantic", choices=SEMANTIC_MODES)
    trees: Dict[str, str] = {}
    if "trees" in doc:
        c.obj(doc["trees"], "trees")
        for tname, value in doc["trees"].items():
            c.string(tname, f"trees.{tname}", NAME_PATTERN)
            trees[tname] = c.file(value, f"trees.{tname}")
    backends = c.str_list(doc.get("backends", ["cpu"]), "backends")
    for i, b in enumerate(backends):
        if b not in ("cpu", "vulkan", "auto") and not b.startswith("vulkan:"):
            raise c.fail(f"backends[{i}]", f"'{b}' is not cpu, vulkan, vulkan:<device> or auto")
    seeds: List[Optional[int]] = [None]
    if "seeds" in doc:
        if not isinstance(doc["seeds"], list) or not doc["seeds"]:
            raise c.fail("seeds", f"must be a non-empty list of integers, got {_type_name(doc['seeds'])}")
        seeds = [c.integer(s, f"seeds[{i}]", 0) for i, s in enumerate(doc["seeds"])]
        if len(set(seeds)) != len(seeds):
            raise c.fail("seeds", "lists a seed twice")
    max_frames = c.integer(doc.get("max_frames", -1), "max_frames", -1)
    if max_frames == 0:
        raise c.fail("max_frames", "must be -1 (all frames) or at least 1")
    stride = c.integer(doc.get("stride", 1), "stride", 1)
    decode = None
    if "decode" in doc:
        decode = c.string(doc["decode"], "decode")
        if decode not in DECODERS:
            raise c.fail("decode", f"'{decode}' is not one of {', '.join(DECODERS)}")

    resources = Resources()
    if "resources" in doc:
        r = c.obj(doc["resources"], "resources", {"cpus", "memory_mb", "max_retries"})
        resources = Resources(
            cpus=c.integer(r.get("cpus", 1), "resources.cpus", 1),
            memory_mb=c.integer(r["memory_mb"], "resources.memory_mb", 1) if "memory_mb" in r else None,
            max_retries=c.integer(r.get("max_retries", 1), "resources.max_retries", 0))

    if any(m != "none" for m in semantic) and not trees:
        raise c.fail("trees", "missing: semantic modes flat and hier need a class tree (\"trees\": {\"NAME\": \"FILE\"})")

    explicit = None
    if "runs" in doc:
        if not isinstance(doc["runs"], list) or not doc["runs"]:
            raise c.fail("runs", f"must be a non-empty list of objects, got {_type_name(doc['runs'])}")
        explicit = []
        for i, r in enumerate(doc["runs"]):
            explicit.append(dict(c.obj(r, f"runs[{i}]", RUN_KEYS)))

    return Suite(path=os.path.abspath(path), name=name, description=description, out=out,
                 datasets=datasets, configs=configs, semantic=semantic, trees=trees,
                 backends=backends, seeds=seeds, max_frames=max_frames, stride=stride,
                 decode=decode, resources=resources, explicit_runs=explicit, document=doc)


def _read_config(entry: ConfigEntry, c: _Checker, key: str) -> Dict[str, Any]:
    try:
        with open(entry.file, encoding="utf-8") as f:
            base = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise c.fail(key, f"{entry.file}: not a readable JSON config ({e})") from None
    if not isinstance(base, dict):
        raise c.fail(key, f"{entry.file}: a config must be a JSON object")
    return base


def merged_config(entry: ConfigEntry, seed: Optional[int]) -> Dict[str, Any]:
    """The config a run gets: the file, its "set" overrides deep-merged, and the suite's seed
    as run.seed. hierslam_run checks the result (an unknown key fails the run, naming it)."""
    with open(entry.file, encoding="utf-8") as f:
        config = json.load(f)
    _deep_merge(config, entry.overrides)
    if seed is not None:
        config.setdefault("run", {})
        if not isinstance(config["run"], dict):
            raise SuiteError(f"{entry.file}: \"run\" is not an object; cannot set the seed")
        config["run"]["seed"] = seed
    return config


def _deep_merge(into: Dict[str, Any], over: Dict[str, Any]) -> None:
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(into.get(k), dict):
            _deep_merge(into[k], v)
        else:
            into[k] = v
