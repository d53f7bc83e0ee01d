import sys
from pathlib import Path

# Worker processes (process pool, Ray) import trial functions from tests/experiments/_trials.py.
_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)
