"""The ``hierslam-suite`` command.

    hierslam-suite SUITE.json [--out DIR] [--jobs N] [--threads T] [--resume] [--retry-failed]
                   [--build-dir BUILD | --bin HIERSLAM_RUN] [--dry-run]
                   [--engine local|ray] [--address ADDR] [--cpus C] [--memory-mb M] [--max-retries R]
    hierslam-suite results SUITE_DIR       rewrite results.csv, results.md and the plots
    hierslam-suite compare A B             B - A of two suites (folders or results.csv files)

Exit status: 0 every run done, 1 some run failed or is not done, 2 bad input, 130 stopped.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import List, Optional

from . import __version__
from .schema import SuiteError


def _run_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hierslam-suite",
        description="Run an evaluation suite (the product of datasets, sequences, configs, semantic modes, "
                    "trees, backends and seeds) with hierslam_run, and tabulate it. "
                    "Also: hierslam-suite results DIR, hierslam-suite compare A B.",
        epilog="Schema, engines and restart rules: docs/suites.md.")
    p.add_argument("suite", help="the suite file (JSON)")
    p.add_argument("--version", action="version", version=f"hierslam-suite {__version__}")
    p.add_argument("--out", help="the suite folder (default: the file's \"out\", else runs/suites/<name>)")
    p.add_argument("--engine", choices=["local", "ray"], default="local",
                   help="local: a process pool on this machine (default); ray: a Ray task per run")
    p.add_argument("--jobs", type=int, default=1, help="local: runs at a time (default 1)")
    p.add_argument("--threads", type=int,
                   help="local: OpenMP threads per run (default: cores / jobs; jobs x threads <= cores)")
    p.add_argument("--address", help="ray: the cluster (ray.init(address); default: Ray's own default)")
    p.add_argument("--cpus", type=int, help="ray: CPUs per task and its OpenMP threads (default: the suite's resources.cpus)")
    p.add_argument("--memory-mb", type=int, help="ray: memory per task in MB (default: the suite's resources.memory_mb)")
    p.add_argument("--max-retries", type=int, help="ray: retries of a task whose worker or node was lost")
    p.add_argument("--resume", action="store_true", help="continue interrupted runs (hierslam_run --resume)")
    p.add_argument("--retry-failed", action="store_true", help="run failed runs again from the start")
    p.add_argument("--build-dir", help="the CMake build folder holding bin/hierslam_run")
    p.add_argument("--bin", help="the hierslam_run executable (default: $HIERSLAM_RUN, else PATH)")
    p.add_argument("--dry-run", action="store_true", help="list the runs, their state and what would be done")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] == "compare":
            return _compare(argv[1:])
        if argv and argv[0] == "results":
            return _results(argv[1:])
        return _run(argv)
    except SuiteError as e:
        print(f"hierslam-suite: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hierslam-suite: stopped", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `hierslam-suite compare A B | head`
        sys.stderr.close()
        return 0


def _run(argv: List[str]) -> int:
    from .driver import run_suite
    from .engines import LocalEngine, RayEngine, available_cores, split_threads
    from .runs import find_binary
    from .schema import load_suite

    args = _run_parser().parse_args(argv)
    suite = load_suite(args.suite)
    binary = find_binary(args.bin, args.build_dir)
    if args.engine == "ray":
        engine = RayEngine(suite.resources, args.address, args.cpus, args.memory_mb, args.max_retries)
    else:
        engine = LocalEngine(args.jobs, split_threads(args.jobs, args.threads, available_cores()))
    outcome = run_suite(suite, engine, binary, out=args.out, resume=args.resume,
                        retry_failed=args.retry_failed, dry_run=args.dry_run)
    return outcome.exit_code


def _results(argv: List[str]) -> int:
    from .results import write_results
    from .runs import Run

    p = argparse.ArgumentParser(prog="hierslam-suite results",
                                description="Rewrite a suite folder's results.csv, results.md and plots.")
    p.add_argument("folder")
    args = p.parse_args(argv)
    path = os.path.join(args.folder, "runs.json")
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        runs = [Run(**{k: r[k] for k in ("dataset", "sequence", "config", "semantic", "tree", "backend", "seed")})
                for r in doc["runs"]]
        name = doc["suite"]
    except OSError as e:
        raise SuiteError(f"{path}: cannot read ({e.strerror}); is {args.folder} a suite folder?") from None
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise SuiteError(f"{path}: corrupt ({e})") from None
    for line in write_results(os.path.abspath(args.folder), name, runs):
        print(line)
    return 0


def _compare(argv: List[str]) -> int:
    from .compare import compare

    p = argparse.ArgumentParser(prog="hierslam-suite compare",
                                description="The differences B - A of two suites' results, with their sign.")
    p.add_argument("a", help="suite folder (or its results.csv)")
    p.add_argument("b", help="suite folder (or its results.csv)")
    args = p.parse_args(argv)
    for line in compare(args.a, args.b):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
