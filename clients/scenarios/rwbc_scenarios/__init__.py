"""The scenario runner's package: run the paper's experiments through the real rwbc processes
(processes.py, scenarios.py), evaluate them (evaluate.py, report.py) and plot them (plot.py).
Python standard library plus Debian's python3-matplotlib only."""

import os

SOURCE_DIR = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                           "..", "..", ".."))
CONFIG_DIR = os.path.join(SOURCE_DIR, "config")
