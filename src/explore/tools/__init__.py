"""Command-line tools: import_map, benchmark, ..."""
