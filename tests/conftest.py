"""Make the helper modules of this directory (``cases``) importable from every test file."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
