"""Allow ``python -m hierslam_tree``."""
from .cli import main

raise SystemExit(main())
