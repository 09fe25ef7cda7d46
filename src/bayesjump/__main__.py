import sys

from bayesjump.cli import main

sys.exit(main())
