"""python -m hierslam_suite: the hierslam-suite command."""
import sys

from .cli import main

sys.exit(main())
