#!/usr/bin/env python3
"""Writes matrix.csv, the test matrix of plan.yaml (run from this folder; the committed file is
its output): build A's matrix (../cpa_unmodified/make_matrix.py: the same speeds, torques and
order tones) with damper tones dense about this build's lightly damped 15.5 Hz mode (with the
straight spring pinned only the arc spring's loss damps it), random phases of seed 527."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "cpa_unmodified"))
from make_matrix import write_matrix  # noqa: E402

write_matrix([5, 8, 10, 12, 13, 14, 14.5, 15, 15.2, 15.35, 15.5, 15.65, 15.8, 16, 16.5, 17, 18, 20, 25, 30, 35], 527)
