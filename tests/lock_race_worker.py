"""One contender of the lock race test: take the root's lock ROUNDS times; count double holders.

Inside the lock it creates MARKER exclusively: finding it already there means another process
holds the lock at the same time. Prints "<rounds done> <double holders>".
"""

import os
import random
import sys
import time

from svlight.pipeline.errors import LockError
from svlight.storage.lock import BuildLock
from svlight.storage.store import Store


def main(root: str, marker: str, rounds: int, start_at: float) -> None:
    store = Store(root)
    rng = random.Random(os.getpid())
    done = doubles = 0
    while time.time() < start_at:  # start together
        time.sleep(0.001)
    deadline = time.monotonic() + 30
    while done < rounds and time.monotonic() < deadline:
        try:
            with BuildLock(store):
                try:
                    fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
                except FileExistsError:
                    doubles += 1
                else:
                    os.close(fd)
                    time.sleep(0.0005)
                    os.unlink(marker)
                done += 1
        except LockError:
            time.sleep(rng.uniform(0, 0.002))
    print(done, doubles)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]))
