import sys
from pathlib import Path

# tests/bayes/synth.py: hand-written synthetic studies
sys.path.insert(0, str(Path(__file__).parent))
