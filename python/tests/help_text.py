"""The defaults that the command line's `--help` and the module's signatures print, for the
tests that keep the two the same (test_refine.py, test_online.py)."""

import re


def flag_defaults(help_text):
    """{flag: its default as printed, "" when none}, underscores for dashes."""
    flags = {}
    for name, rest in re.findall(r"^  --([\w-]+)(?:=\S+)?\n      (.*)$", help_text, re.M):
        found = re.search(r"\(default: ([^()]*)\)$", rest)
        flags[name.replace("-", "_")] = found.group(1) if found else ""
    return flags


def signature_defaults(function):
    """{keyword: its default as pybind11's signature line prints it}."""
    signature = function.__doc__.splitlines()[0]
    return dict(re.findall(r"(\w+): [\w.\[\]]+ = ('[^']*'|\[[^]]*\]|[^,)]+)", signature))
