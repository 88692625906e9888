"""``python -m uavsim._agent FILE --run NAME --id N``: one agent process of a run, started
by the world with its launch description on standard input."""

import sys
import traceback

from ._behaviour import BehaviourFileError, load_classes
from ._uavsim import _say_last_words, run_agent


def main() -> int:
    if len(sys.argv) < 2:
        print("usage: python -m uavsim._agent FILE (started by the uavsim world)", file=sys.stderr)
        return 2
    path = sys.argv[1]
    try:
        uav, station = load_classes(path)
    except BehaviourFileError as e:
        return _fail(f"{path}: {e}")
    except Exception as e:  # the file's own code raised as it loaded: its traceback, then why
        traceback.print_exc()
        last = traceback.format_exception_only(type(e), e)[-1].strip()
        return _fail(f"{path}: raises when imported: {last}")
    return run_agent(uav, station)


def _fail(message: str) -> int:
    """Says why the agent cannot start, to the user and as its last words for the world."""
    _say_last_words(message)
    print(f"uavsim agent: error: {message}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
