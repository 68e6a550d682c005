import signal
import sys

from .cli import main

try:
    status = main(final=True)
except KeyboardInterrupt:        # landed between main's own handling and its return
    sys.stderr.write("vesiclekit: interrupted\n")
    status = 130
sys.exit(status)
