"""Public benchmark data for hinav: ``barn/``, ``mrpb/`` and ``ros_maps/`` beside this file.

Data only, no code: :func:`hinav.io.datasets.find_dataset` finds this package (after
``$HINAV_DATA_DIR``) and reads the folders here. Each folder keeps its upstream licence
and README; ``PROVENANCE.md`` says what was copied from where.
"""

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent
"""The folder holding ``barn/``, ``mrpb/`` and ``ros_maps/``."""

__all__ = ["DATA_DIR"]
