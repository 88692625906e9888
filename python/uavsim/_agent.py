"""``python -m uavsim._agent FILE --run NAME --id N``: one agent process of a run, started
by the world with its launch description on standard input."""

import sys

from ._behaviour import BehaviourFileError, load_classes
from ._uavsim import run_agent


def main() -> int:
    if len(sys.argv) < 2:
        print("usage: python -m uavsim._agent FILE (started by the uavsim world)", file=sys.stderr)
        return 2
    path = sys.argv[1]
    try:
        uav, station = load_classes(path)
    except BehaviourFileError as e:
        print(f"uavsim agent: error: {path}: {e}", file=sys.stderr)
        return 1
    return run_agent(uav, station)


if __name__ == "__main__":
    sys.exit(main())
