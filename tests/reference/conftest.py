import sys
from pathlib import Path

# tests/reference/labfiles.py: files written the way lab software writes them
sys.path.insert(0, str(Path(__file__).parent))
