"""Command-line tools built on the library: the demo (main job)."""
