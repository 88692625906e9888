"""``python -m uavsim._check ROLE:FILE ...``: loads each behaviour file as its agent will
and says, one line per refused file (FILE, a tab, what is wrong), why it cannot run. ROLE is
``uav`` (it needs a uavsim.Behaviour class) or ``station`` (a uavsim.Station)."""

import sys
import traceback

from ._behaviour import BehaviourFileError, load_classes


def problem(path: str, role: str) -> str:
    """What keeps the file at ``path`` from running as ``role``, or an empty string."""
    try:
        with open(path, encoding="utf-8") as f:
            source = f.read()
        compile(source, path, "exec")
    except SyntaxError as e:
        return f"line {e.lineno}: SyntaxError: {e.msg}"
    except (OSError, UnicodeDecodeError) as e:
        return f"cannot be read: {e}"
    try:
        uav, station = load_classes(path)
    except BehaviourFileError as e:
        return str(e)
    except BaseException as e:  # the file's own code raised while it was imported
        last = traceback.format_exception_only(type(e), e)[-1].strip()
        return f"raises when imported: {last}"
    if role == "uav" and uav is None:
        return "defines no behaviour class: a UAV needs a class that subclasses uavsim.Behaviour"
    if role == "station" and station is None:
        return "defines no base station class: the base station needs a class that subclasses uavsim.Station"
    return ""


def main() -> int:
    refused = 0
    for arg in sys.argv[1:]:
        role, _, path = arg.partition(":")
        why = problem(path, role)
        if why:
            refused += 1
            print(f"{path}\t{why}".replace("\n", "\\n"))
    return 1 if refused else 0


if __name__ == "__main__":
    sys.exit(main())
