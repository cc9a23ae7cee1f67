"""Files: recordings, results, fakenect dumps, and the output rule every writing command follows
(atomic writes, the signals they defer, reading user text files)."""
