"""The set of runs a suite names: the product of its lists (or its explicit "runs" list),
each named by its parameters, with the hierslam_run command line that performs it."""
from __future__ import annotations

import itertools
import os
from dataclasses import asdict, dataclass
from typing import Any, Dict, List, Optional

from .schema import SEMANTIC_MODES, Suite, SuiteError

# The parameters of a run, in the order of names, tables and results.csv columns.
PARAMETERS = ("dataset", "sequence", "config", "semantic", "tree", "backend", "seed")


@dataclass(frozen=True)
class Run:
    dataset: str              # the suite's dataset name
    sequence: str
    config: str               # the suite's config name
    semantic: str             # none, flat or hier
    tree: Optional[str]       # the suite's tree name (None with semantic none)
    backend: str
    seed: Optional[int]       # None: the config's own run.seed

    @property
    def name(self) -> str:
        """The run's folder name: every parameter, so that adding values to a list later leaves
        the existing runs' names (and so their results) in place."""
        mode = self.semantic if self.tree is None else f"{self.semantic}-{self.tree}"
        parts = [f"{self.dataset}-{self.sequence}", self.config, mode, self.backend]
        if self.seed is not None:
            parts.append(f"seed{self.seed}")
        return ".".join(parts)

    def parameters(self) -> Dict[str, Any]:
        return asdict(self)


def expand_runs(suite: Suite) -> List[Run]:
    """Every run of the suite, in a stable order (the product's order, or the explicit list's)."""
    runs = _explicit(suite) if suite.explicit_runs is not None else _product(suite)
    seen: Dict[str, int] = {}
    for i, r in enumerate(runs):
        if r.name in seen:
            raise SuiteError(f"{suite.path}: runs[{i}]: the same run as runs[{seen[r.name]}] ({r.name})")
        seen[r.name] = i
    return runs


def _product(suite: Suite) -> List[Run]:
    runs = []
    for ds in suite.datasets.values():
        for seq, config, mode, backend, seed in itertools.product(
                ds.sequences, suite.configs, suite.semantic, suite.backends, suite.seeds):
            # A tree matters only to the semantic modes: "none" runs once, not once per tree.
            for tree in ([None] if mode == "none" else list(suite.trees)):
                runs.append(Run(ds.name, seq, config, mode, tree, backend, seed))
    return runs


def _explicit(suite: Suite) -> List[Run]:
    runs = []
    for i, entry in enumerate(suite.explicit_runs or []):
        key = f"runs[{i}]"

        def pick(field: str, choices: List[Any], default: Any = "__required__") -> Any:
            if field in entry:
                value = entry[field]
                if value not in choices:
                    shown = ", ".join(str(c) for c in choices)
                    raise SuiteError(f"{suite.path}: {key}.{field}: {value!r} is not one the suite names ({shown})")
                return value
            if len(choices) == 1:
                return choices[0]
            if default != "__required__":
                return default
            raise SuiteError(f"{suite.path}: {key}.{field}: missing (the suite has several: "
                             f"{', '.join(str(c) for c in choices)})")

        ds_name = pick("dataset", list(suite.datasets))
        ds = suite.datasets[ds_name]
        seq = pick("sequence", ds.sequences)
        config = pick("config", list(suite.configs))
        mode = pick("semantic", list(SEMANTIC_MODES), "none")
        tree = None
        if mode != "none":
            if not suite.trees:
                raise SuiteError(f"{suite.path}: {key}.semantic: {mode} needs \"trees\"")
            tree = pick("tree", list(suite.trees))
        elif "tree" in entry:
            raise SuiteError(f"{suite.path}: {key}.tree: given with semantic none (a tree applies to flat and hier)")
        backend = pick("backend", suite.backends, "cpu")
        seed = pick("seed", suite.seeds)
        runs.append(Run(ds_name, seq, config, mode, tree, backend, seed))
    return runs


def run_command(suite: Suite, run: Run, binary: str, out_dir: str, config_path: str) -> List[str]:
    """The hierslam_run command line of a fresh start of `run` (absolute paths throughout)."""
    ds = suite.datasets[run.dataset]
    cmd = [binary, "--dataset", ds.kind, "--data-root", ds.data_root, "--seq", run.sequence,
           "--config", config_path, "--out", out_dir, "--backend", run.backend,
           "--semantic", run.semantic, "--quiet"]
    if run.tree is not None:
        cmd += ["--tree", suite.trees[run.tree]]
    if suite.max_frames != -1:
        cmd += ["--max-frames", str(suite.max_frames)]
    if suite.stride != 1:
        cmd += ["--stride", str(suite.stride)]
    if suite.decode is not None and run.semantic == "hier":
        cmd += ["--decode", suite.decode]
    return cmd


def resume_command(binary: str, out_dir: str) -> List[str]:
    """Continue the interrupted run in out_dir with the settings it saved (hierslam_run --resume)."""
    return [binary, "--resume", out_dir, "--quiet"]


def find_binary(explicit: Optional[str] = None, build_dir: Optional[str] = None) -> str:
    """hierslam_run: --bin, else --build-dir/bin, else $HIERSLAM_RUN, else PATH."""
    import shutil

    if explicit:
        candidates = [("--bin", explicit)]
    elif build_dir:
        candidates = [("--build-dir", os.path.join(build_dir, "bin", "hierslam_run"))]
    elif os.environ.get("HIERSLAM_RUN"):
        candidates = [("HIERSLAM_RUN", os.environ["HIERSLAM_RUN"])]
    else:
        found = shutil.which("hierslam_run")
        if found is None:
            raise SuiteError("hierslam_run not found: pass --build-dir BUILD (the CMake build folder, "
                             "holding bin/hierslam_run) or --bin PATH, set HIERSLAM_RUN, or put it on PATH")
        candidates = [("PATH", found)]
    origin, path = candidates[0]
    path = os.path.abspath(path)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise SuiteError(f"hierslam_run not found: {path} ({origin}) is not an executable file")
    return path
