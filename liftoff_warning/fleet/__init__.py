"""``liftoff-fleet``: batch replay of many drives on Dask, and a fleet report.

Modules, one concern each: :mod:`.adapter` (the only link to the replay tool and the
service layer), :mod:`.inputs` (globs, URLs, the trailer map), :mod:`.tasks` (the pure
per-drive work a worker runs), :mod:`.metrics` (per-drive figures from the replay series),
:mod:`.store` (part files and cache keys), :mod:`.runner` (the Dask client and bounded
submission), :mod:`.aggregate` (Parquet outputs and fleet figures), :mod:`.report`
(report.html), :mod:`.cli` (the command line).
"""
