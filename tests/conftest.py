import os

# Tests must not depend on the number of threads of the machine they run on.
os.environ.setdefault("NUMBA_NUM_THREADS", "2")

