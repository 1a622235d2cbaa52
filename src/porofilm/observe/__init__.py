"""The files a run writes: CSV tables that truncate on resume, ``.vtp`` particle snapshots,
PNG renders. Plain arrays and rows in, files out: nothing here knows the simulator."""
