"""porofilm: porous scaffolds that steer biofilm growth."""

import os as _os

# OpenMP threads that finish a parallel kernel early spin while they wait for the others: on a
# machine shared with other jobs they hold cores those jobs need, and a kernel's barrier then
# waits for a thread that lost its core. Waiting threads sleep instead, unless the user chose
# otherwise. (Read when numba's or torch's OpenMP runtime starts, after this import.)
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
_os.environ.setdefault("KMP_BLOCKTIME", "0")

__version__ = "0.1.0"
