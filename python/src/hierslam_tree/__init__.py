"""hierslam_tree: build, check and show hierslam class-hierarchy files.

The builder turns a list of class names into the tree file described in
docs/formats.md ("hierslam-tree", version 1).  The tree is grown leaf to root by a
"model" (an LLM behind an OpenAI-compatible endpoint, the offline WordNet
backend, or a replayed transcript) whose answers are validated level by level.
"""

__version__ = "0.1.0"
