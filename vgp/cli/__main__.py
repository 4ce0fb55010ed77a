import sys

from vgp.cli.main import main

sys.exit(main())
