"""The `hierslam-view` command's entry point: hierslam.viz.cli, or, without the viewer extra,
a one-line message that says how to install it (rather than a traceback)."""
import sys


def main() -> int:
    try:
        from .viz.cli import main as view_main
    except ImportError as e:
        print(f"hierslam-view: {e}", file=sys.stderr)
        return 2
    return view_main()


if __name__ == "__main__":
    sys.exit(main())
