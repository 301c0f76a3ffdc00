"""``python -m bench`` runs the benchmarks."""

import sys

from bench.run import main

sys.exit(main())
