import sys

from rbplatform.cli import main

sys.exit(main())
