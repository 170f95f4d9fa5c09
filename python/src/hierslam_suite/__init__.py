"""hierslam-suite: evaluation suites of hierslam_run (docs/suites.md).

A suite file names datasets, sequences, configs, semantic modes, trees, backends and seeds; their
product (or an explicit list) is the set of runs, each one hierslam_run invocation with its own
folder under the suite folder. A local pool (concurrent.futures) or Ray tasks run them; re-running
skips finished runs; results.csv, results.md and plots tabulate them; ``compare`` diffs two suites.

It only launches hierslam_run and reads the files it writes: it needs neither the compiled
extension (hierslam._core) nor numpy, and Ray only for ``--engine ray`` (the extra ``ray``).

    from hierslam_suite import load_suite, run_suite, LocalEngine, find_binary
    suite = load_suite("suite.json")
    run_suite(suite, LocalEngine(jobs=2, threads=1), find_binary(build_dir="build"))
"""
__version__ = "0.1.0"

from .driver import SuiteOutcome, run_suite  # noqa: E402
from .engines import LocalEngine, RayEngine  # noqa: E402
from .runs import Run, expand_runs, find_binary  # noqa: E402
from .schema import Suite, SuiteError, load_suite, parse_suite  # noqa: E402

__all__ = ["LocalEngine", "RayEngine", "Run", "Suite", "SuiteError", "SuiteOutcome", "expand_runs",
           "find_binary", "load_suite", "parse_suite", "run_suite", "__version__"]
