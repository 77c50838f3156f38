"""File input and output: readers, writers and atomic file replacement.

This layer may import the numerical core; the core never imports it.
"""

from railmodal.io.atomic import atomic_write, atomic_write_bytes, atomic_write_text
from railmodal.io.results import read_modeset, write_json, write_modeset_csv, write_modeset_json

__all__ = [
    "atomic_write",
    "atomic_write_bytes",
    "atomic_write_text",
    "read_modeset",
    "write_json",
    "write_modeset_csv",
    "write_modeset_json",
]
