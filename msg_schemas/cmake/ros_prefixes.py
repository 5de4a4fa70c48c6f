"""Print, one per line, the install prefixes that hold ROS 2 wheels' share/ament_index.

Used at CMake configure time. Covers both a plain venv (sys.prefix) and pip's isolated
build environments, whose packages live under other prefixes on sys.path.
"""

import os
import sys

candidates = [sys.prefix, sys.base_prefix]
for entry in sys.path:
    if os.path.basename(entry) == "site-packages":
        # <prefix>/lib/pythonX.Y/site-packages -> <prefix>
        candidates.append(os.path.dirname(os.path.dirname(os.path.dirname(entry))))

seen: list[str] = []
for prefix in candidates:
    prefix = os.path.realpath(prefix)
    if prefix not in seen and os.path.isdir(os.path.join(prefix, "share", "ament_index")):
        seen.append(prefix)
print("\n".join(seen))
