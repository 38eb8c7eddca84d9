"""A local worker process of :class:`rigkit.batch.LocalExecutor`: reads one task per line
(JSON) on stdin, runs it, writes its row as one JSON line; ends at EOF. Started as
``python -m rigkit.batch.worker``, so it works whatever the driver's ``__main__`` is (a
script, stdin, Jupyter)."""

import json
import os
import sys

from .task import execute


def main() -> None:
    # The protocol owns the real stdout; anything printed goes to stderr.
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    for line in sys.stdin:
        task = json.loads(line)
        if task is None:
            return
        out.write(json.dumps(execute(task)) + "\n")
        out.flush()


if __name__ == "__main__":
    main()
