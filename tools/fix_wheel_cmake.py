#!/usr/bin/env python3
"""
Repair the include folders that the ROS 2 Jazzy PyPI wheels export to CMake.

The wheels were built in a container whose Python lived under /opt/python, and their
``*__rosidl_generator_pyExport.cmake`` files name that machine's Python and numpy include
folders. CMake refuses an imported target with a non-existent include folder, so an
interface package that depends on std_msgs cannot be configured. This rewrites every such
folder to this interpreter's (or numpy's) include folder and drops any other folder that
does not exist. Running it again changes nothing.
"""

import pathlib
import re
import sys
import sysconfig

import numpy

_INCLUDES = re.compile(r'(INTERFACE_INCLUDE_DIRECTORIES\s+")([^"]*)(")')


def _replacement(folder: str) -> str | None:
    if pathlib.Path(folder).exists() or folder.startswith('$') or '${' in folder:
        return folder
    if '/numpy/' in folder and folder.endswith('/include'):
        return numpy.get_include()
    if re.search(r'/include/python3\.\d+$', folder):
        return sysconfig.get_paths()['include']
    return None


def _fix_text(text: str) -> str:
    def fix(match: re.Match) -> str:
        kept = []
        for folder in match.group(2).split(';'):
            new = _replacement(folder) if folder else None
            if new and new not in kept:
                kept.append(new)
        return match.group(1) + ';'.join(kept) + match.group(3)
    return _INCLUDES.sub(fix, text)


def main(argv: list[str]) -> int:
    prefix = pathlib.Path(argv[1] if len(argv) > 1 else sys.prefix)
    changed = 0
    for path in sorted(prefix.glob('share/*/cmake/*Export*.cmake')):
        text = path.read_text()
        new = _fix_text(text)
        if new != text:
            path.write_text(new)
            changed += 1
    print(f'fix_wheel_cmake: {changed} CMake export file(s) repaired under {prefix}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
